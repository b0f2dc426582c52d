"""Outputs are written atomically and never overwritten without --force.

The commands that write files are ``simulate --out`` (a trajectory) and ``demo`` (its convergence figure); in
Python, ``save_model`` and ``plot_convergence`` too. ``learn``, ``certify``, ``qsize`` and ``reference`` write
nothing (checked below). For each writer: an existing file is refused with exit status 2 and left intact, before
anything is computed; ``--force`` replaces it; a failure in the middle of writing leaves neither a partial file
nor a temporary one behind, and an existing file untouched.
"""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import pytest

from sptoolbox.cli import main
from sptoolbox.errors import ModelFileError, WriteError
from sptoolbox.models import load_model, save_model
from sptoolbox.sim import Trajectory

PRECIOUS = "precious data, not to be lost"


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    try:
        code = main(list(argv))
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def only(folder: Path) -> list[str]:
    """Names in ``folder``: a leftover temporary file would show up here."""
    return sorted(p.name for p in folder.iterdir())


def umask_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def fail_if_called(*args: object, **kwargs: object) -> None:
    raise AssertionError("the command computed before refusing its output file")


class DiskFullError(OSError):
    pass


# --------------------------------------------------------------------------- simulate --out
@pytest.mark.parametrize("name", ["data.csv", "data.npz"])
def test_simulate_refuses_an_existing_file_before_simulating(capsys, tmp_path, monkeypatch, name):
    monkeypatch.setattr("sptoolbox.experiment.simulate_experiment", fail_if_called)
    path = tmp_path / name
    path.write_text(PRECIOUS)
    code, out, err = run(capsys, "simulate", "chow-kokotovic", "--out", str(path), "--json")
    assert code == 2 and out == ""
    assert err.startswith(f"error: {path} already exists; pass --force") and err.count("\n") == 1
    assert path.read_text() == PRECIOUS and only(tmp_path) == [name]


@pytest.mark.parametrize("argv, needle", [
    (["--out", "missing/data.csv"], "folder"),
    (["--out", "data.txt"], "extension '.txt'"),
    (["--out", "folder.csv"], "folder.csv: is a directory"),
])
def test_simulate_refuses_an_unwritable_name_before_simulating(capsys, tmp_path, monkeypatch, argv, needle):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr("sptoolbox.experiment.simulate_experiment", fail_if_called)
    (tmp_path / "folder.csv").mkdir()
    code, _, err = run(capsys, "simulate", "chow-kokotovic", *argv)
    assert code == 2 and err.startswith("error: ") and needle in err and err.count("\n") == 1
    assert only(tmp_path) == ["folder.csv"] and not any((tmp_path / "folder.csv").iterdir())


def test_simulate_force_replaces_the_file(capsys, tmp_path):
    path = tmp_path / "data.csv"
    path.write_text(PRECIOUS)
    code, out, err = run(capsys, "simulate", "chow-kokotovic", "--out", str(path), "--samples", "100", "--force",
                         "--json")
    assert code == 0, err
    assert json.loads(out)["out"] == str(path)
    assert Trajectory.load(path).n_samples == json.loads(out)["samples"]
    assert only(tmp_path) == ["data.csv"]
    assert stat.S_IMODE(path.stat().st_mode) == umask_mode()


@pytest.mark.parametrize("existing", [False, True])
def test_simulate_failing_mid_write_leaves_nothing_partial(capsys, tmp_path, monkeypatch, existing):
    path = tmp_path / "data.npz"
    if existing:
        path.write_text(PRECIOUS)
    written = []

    def full_disk(fd: int) -> None:  # the payload is in the temporary file, then the disk fills up
        written.append(fd)
        raise DiskFullError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", full_disk)
    argv = ["simulate", "chow-kokotovic", "--out", str(path), "--samples", "100"] + (["--force"] if existing else [])
    code, out, err = run(capsys, *argv)
    assert written, "the writer was not reached"
    # The message names the user's file, not the temporary one (which is gone).
    assert code == 1 and err == f"error: cannot write {path}: No space left on device; nothing was written\n"
    assert only(tmp_path) == (["data.npz"] if existing else [])
    if existing:
        assert path.read_text() == PRECIOUS


# --------------------------------------------------------------------------- demo --figure
def test_demo_refuses_an_existing_figure_before_learning(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr("sptoolbox.experiment.run_learning", fail_if_called)
    (tmp_path / "fig.png").write_text(PRECIOUS)
    code, out, err = run(capsys, "demo", "--figure", "fig.png", "--json")
    assert code == 2 and out == ""
    assert err.startswith("error: fig.png already exists; pass --force") and err.count("\n") == 1
    assert (tmp_path / "fig.png").read_text() == PRECIOUS


def test_demo_keeps_an_existing_default_figure_and_says_so(capsys, tmp_path, monkeypatch):
    # The README's `sptoolbox demo`, run a second time: the results again, the first figure untouched, a note.
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sptoolbox-demo-convergence.png").write_text(PRECIOUS)
    code, out, err = run(capsys, "demo", "--json")
    assert code == 0, err
    result = json.loads(out)
    assert result["figure"] is None
    assert "sptoolbox-demo-convergence.png exists" in result["figure_note"]
    assert (tmp_path / "sptoolbox-demo-convergence.png").read_text() == PRECIOUS
    code, out, err = run(capsys, "demo")
    assert code == 0 and "note: figure not written: sptoolbox-demo-convergence.png exists" in out
    assert only(tmp_path) == ["sptoolbox-demo-convergence.png"]


def test_demo_force_replaces_the_figure(capsys, tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    monkeypatch.chdir(tmp_path)
    (tmp_path / "fig.png").write_text(PRECIOUS)
    code, out, err = run(capsys, "demo", "--figure", "fig.png", "--force", "--json")
    assert code == 0, err
    assert json.loads(out)["figure"] == "fig.png"
    assert (tmp_path / "fig.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert only(tmp_path) == ["fig.png"]
    assert stat.S_IMODE((tmp_path / "fig.png").stat().st_mode) == umask_mode()


@pytest.mark.parametrize("existing", [False, True])
def test_figure_failing_mid_write_leaves_nothing_partial(tmp_path, monkeypatch, existing):
    pytest.importorskip("matplotlib")
    from matplotlib.figure import Figure

    from sptoolbox.experiment import LearningSettings, simulate_experiment
    from sptoolbox.learn import SlowStateADP
    from sptoolbox.report import plot_convergence

    plant = load_model("chow-kokotovic")
    traj, _, discard, w = simulate_experiment(plant, "slow", LearningSettings(n_intervals=300))
    history = SlowStateADP(Q=w["Q"], R=w["R"], K0=w["K0"], discard=discard).fit(traj).history_
    path = tmp_path / "fig.png"
    if existing:
        path.write_text(PRECIOUS)

    def half_written(self, fname, *args, **kwargs):
        Path(fname).write_bytes(b"\x89PNG half")  # some bytes reach the disk, then the writer dies
        raise DiskFullError(28, "No space left on device")

    monkeypatch.setattr(Figure, "savefig", half_written)
    with pytest.raises(WriteError, match=f"^cannot write {path}: No space left on device") as info:
        plot_convergence(history, path)
    assert isinstance(info.value, OSError) and isinstance(info.value.__cause__, DiskFullError)
    assert only(tmp_path) == (["fig.png"] if existing else [])
    if existing:
        assert path.read_text() == PRECIOUS


# --------------------------------------------------------------------------- save_model (Python API)
@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_save_model_failing_mid_write_keeps_the_old_file(tmp_path, monkeypatch, suffix):
    plant = load_model("chow-kokotovic")
    path = tmp_path / f"p{suffix}"
    path.write_text(PRECIOUS)

    class DiesHalfWay:
        def __init__(self, *args, **kwargs):
            self.fh = open(*args, **kwargs)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.fh.close()

        def write(self, text):
            self.fh.write(text[: len(text) // 2])
            raise DiskFullError(28, "No space left on device")

    monkeypatch.setattr("sptoolbox._core._io.open", DiesHalfWay, raising=False)  # save_model writes through it
    with pytest.raises(WriteError, match=f"^cannot write {path}: No space left on device"):
        save_model(plant, path, overwrite=True)
    monkeypatch.undo()
    assert path.read_text() == PRECIOUS and only(tmp_path) == [path.name]
    with pytest.raises(ModelFileError, match="exists; refusing to overwrite"):
        save_model(plant, path)
    save_model(plant, path, overwrite=True)
    assert load_model(path).system.eps == 0.01 and only(tmp_path) == [path.name]
    assert stat.S_IMODE(path.stat().st_mode) == umask_mode()


# --------------------------------------------------------------------------- the other commands write nothing
@pytest.mark.parametrize("argv", [
    ["reference", "chow-kokotovic", "--json"],
    ["learn", "chow-kokotovic", "--samples", "300", "--json"],
    ["certify", "chow-kokotovic", "--gain", "K.json", "--no-lmi", "--json"],
    ["qsize", "chow-kokotovic", "--points", "3", "--learning-error", "0.5", "--json"],
])
def test_commands_without_an_output_option_write_nothing(capsys, tmp_path, monkeypatch, argv):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "K.json").write_text(json.dumps({"K": [[3.16228, 1.99620]]}))
    code, out, err = run(capsys, *argv)
    assert code == 0, err
    json.loads(out)
    assert only(tmp_path) == ["K.json"]


# --------------------------------------------------------------------------- checks before the computation
@pytest.mark.parametrize("command", [
    ["simulate", "chow-kokotovic", "--out", "{dir}/data.csv"],
    ["gap", "chow-kokotovic", "--seeds", "0", "--out", "{dir}/gap"],
    ["atlas", "chow-kokotovic", "--out", "{dir}/atlas"],
])
def test_an_unwritable_folder_is_refused_before_the_computation(capsys, tmp_path, monkeypatch, command):
    # (access(2) is what reports a read-only filesystem too; the test stands in for one, as root ignores 0555)
    real_access = os.access
    monkeypatch.setattr(os, "access", lambda p, mode, **kw: False if Path(p) == tmp_path else real_access(p, mode))
    monkeypatch.setattr("sptoolbox.models.load_model", fail_if_called)
    code, out, err = run(capsys, *(a.format(dir=tmp_path) for a in command))
    assert code == 2 and out == ""
    assert err.startswith("error: cannot write ") and f"folder {tmp_path} is not writable" in err
    assert only(tmp_path) == []


@pytest.mark.parametrize("command,name", [
    (["simulate", "chow-kokotovic", "--out", "{dir}/data.csv", "--force"], "data.csv"),
    (["gap", "chow-kokotovic", "--seeds", "0", "--out", "{dir}", "--force"], "gap.json"),
    (["atlas", "chow-kokotovic", "--out", "{dir}", "--force"], "atlas.png"),
])
def test_an_output_that_is_a_symbolic_link_is_refused_even_with_force(capsys, tmp_path, monkeypatch, command, name):
    target = tmp_path / "elsewhere.txt"
    target.write_text(PRECIOUS)
    (tmp_path / name).symlink_to(target)
    monkeypatch.setattr("sptoolbox.models.load_model", fail_if_called)
    code, out, err = run(capsys, *(a.format(dir=tmp_path) for a in command))
    assert code == 2 and "is a symbolic link (to " in err and "give the target's path" in err
    assert (tmp_path / name).is_symlink() and target.read_text() == PRECIOUS


def test_an_out_folder_that_is_a_link_to_a_folder_is_written_into(capsys, tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    (tmp_path / "link").symlink_to(real)
    code, out, err = run(capsys, "gap", "chow-kokotovic", "--seeds", "0", "--eps", "0.1,0.01", "--out",
                         str(tmp_path / "link"))
    assert code == 0, err
    assert (tmp_path / "link").is_symlink() and {"gap.csv", "gap.json"} <= set(only(real))


# --------------------------------------------------------------------------- several files: all or none
@pytest.mark.parametrize("command,files", [
    (["gap", "chow-kokotovic", "--seeds", "0", "--eps", "0.1,0.01"], ("gap.csv", "gap.png", "gap.json")),
    (["atlas", "chow-kokotovic", "--seeds", "1", "--band-ratios", "0.1", "--intervals", "500"],
     ("atlas.png", "atlas.json")),
])
def test_a_full_disk_at_the_last_file_leaves_none_and_a_rerun_works(capsys, tmp_path, monkeypatch, command, files):
    # (files in the order they are written: the JSON last, so that it holds "out")
    out_dir = tmp_path / "out"
    real_fsync = os.fsync
    calls = []

    def full_at_the_last(fd: int) -> None:
        calls.append(fd)
        if len(calls) == len(files):
            raise DiskFullError(28, "No space left on device")
        real_fsync(fd)

    monkeypatch.setattr(os, "fsync", full_at_the_last)
    code, out, err = run(capsys, *command, "--out", str(out_dir))
    assert len(calls) == len(files), "not every file was reached"
    assert code == 1, err
    assert err.strip().splitlines()[-1] == (f"error: cannot write {out_dir / files[-1]}: No space left on device; "
                                            "nothing was written")
    assert only(tmp_path) == [], "a file of the group, a temporary file or the folder was left"
    monkeypatch.setattr(os, "fsync", real_fsync)
    code, out, err = run(capsys, *command, "--out", str(out_dir))  # the rerun is not refused
    assert code == 0, err
    assert set(files) <= set(only(out_dir))


@pytest.mark.parametrize("argv", [["gap", "chow-kokotovic", "--seeds", "0", "--out", ""],
                                  ["atlas", "chow-kokotovic", "--out", " "],
                                  ["simulate", "chow-kokotovic", "--out", ""],
                                  ["learn", "chow-kokotovic", "--data", ""]])
def test_an_empty_path_is_refused_not_taken_as_no_path(capsys, argv):
    # (`--out ''` from an unset shell variable: exit 0, nothing written)
    code, out, err = run(capsys, *argv)
    assert code == 2 and "expected a path, got an empty string" in err and out == ""


@pytest.mark.parametrize(("command", "name"), [(["gap", "chow-kokotovic", "--seeds", "0"], "gap.csv"),
                                               (["atlas", "chow-kokotovic"], "atlas.png")])
def test_an_output_name_that_is_a_folder_is_refused_before_computing(capsys, tmp_path, monkeypatch, command, name):
    (tmp_path / name).mkdir()
    monkeypatch.setattr("sptoolbox.models.load_model", fail_if_called)
    code, out, err = run(capsys, *command, "--out", str(tmp_path), "--force")
    assert code == 2 and f"{tmp_path / name}: is a directory" in err


def test_an_output_file_name_with_a_trailing_slash_is_refused_before_computing(capsys, tmp_path, monkeypatch):
    # (simulate computed, then wrote or with --force replaced the file a.csv that "a.csv/" does not name)
    (tmp_path / "a.csv").write_text(PRECIOUS)
    monkeypatch.setattr("sptoolbox.models.load_model", fail_if_called)
    for name in ("a.csv/", "new.csv/"):
        code, out, err = run(capsys, "simulate", "chow-kokotovic", "--out", f"{tmp_path}/{name}", "--force")
        assert code == 2 and "ends with a slash, which names a folder" in err
    assert (tmp_path / "a.csv").read_text() == PRECIOUS and only(tmp_path) == ["a.csv"]
