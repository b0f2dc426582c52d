"""`sptoolbox import-andes`: a grid case to a model file in one command, checked before it is written.

Skipped, saying why, without the power extra (ANDES).
"""

from __future__ import annotations

import json

import pytest

from sptoolbox.cli import main

pytest.importorskip("andes", reason="the power extra (ANDES) is not installed: pip install 'sptoolbox[power]'")


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_kundur_import_then_learn(capsys, tmp_path):
    out = tmp_path / "kundur.json"
    code, text, err = run(capsys, "import-andes", "kundur", "--out", str(out), "--json")
    assert code == 0, err
    data = json.loads(text)
    assert {"case", "out", "machines", "inputs", "n_states", "n_machines", "n_areas", "areas", "coherency", "eps",
            "slow_modes", "K0_max_real_pole", "timings"} <= set(data)
    assert [a["machines"] for a in data["areas"]] == [["GENROU_1", "GENROU_2"], ["GENROU_3", "GENROU_4"]]
    assert data["K0_max_real_pole"] < 0 and data["n_states"] == 8
    (inter,) = data["slow_modes"]
    assert 0.6 < inter["frequency_hz"] < 0.7
    # The second command: learn on the imported file, with the defaults.
    code, text, err = run(capsys, "learn", str(out), "--json")
    assert code == 0, err
    learned = json.loads(text)
    assert learned["converged"] and learned["certificate"]["stable"]
    assert learned["gap"]["K_rel"] < 0.05


def test_toml_and_named_areas(capsys, tmp_path):
    out = tmp_path / "k.toml"
    code, text, err = run(capsys, "import-andes", "kundur", "--areas", "GENROU_1,GENROU_2;GENROU_3,GENROU_4",
                          "--out", str(out))
    assert code == 0, err
    assert "[[areas]]" in out.read_text() and "GENROU_3, GENROU_4" in text
    code, _, err = run(capsys, "reference", str(out), "--json")
    assert code == 0, err


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["nosuch"], "unknown ANDES case 'nosuch'"),
        (["kundur", "--areas", "9"], "only 4 machines"),
        (["kundur", "--areas", "GENROU_1;GENROU_9"], "unknown machine 'GENROU_9'"),
        (["kundur", "--inputs", "exciter"], "classical model drops"),
        (["kundur", "--machines", "full"], "TGOV1"),
        (["kundur", "--damping", "case"], "give the machines damping (--damping D > 0"),
        # An inverted split is refused whatever --min-gap says.
        (["kundur", "--areas", "GENROU_1,GENROU_3;GENROU_2,GENROU_4", "--min-gap", "0.5"], "inverts the time scales"),
        (["ieee39"], "with 2 areas, the number at the largest gap of M^-1 K; choose another number of areas"),
    ],
)
def test_refusals_are_one_line_exit_2_and_write_nothing(capsys, tmp_path, argv, match):
    out = tmp_path / "m.json"
    code, _, err = run(capsys, "import-andes", *argv, "--out", str(out))
    assert code == 2
    lines = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1 and match in lines[0]
    assert not out.exists() and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(("areas", "match"), [("1", "expected a number of areas >= 2"),
                                             ("-1", "expected a number of areas >= 2"),
                                             ("GENROU_1,GENROU_2,GENROU_3,GENROU_4", "expected at least 2 areas")])
def test_one_area_is_refused_by_the_parser(capsys, tmp_path, areas, match):
    with pytest.raises(SystemExit) as info:
        main(["import-andes", "kundur", "--areas", areas, "--out", str(tmp_path / "k.json")])
    assert info.value.code == 2
    assert match in capsys.readouterr().err


def test_missing_output_folder_is_refused_before_andes_runs(capsys, tmp_path):
    code, _, err = run(capsys, "import-andes", "kundur", "--out", str(tmp_path / "no" / "k.json"))
    assert code == 2 and "does not exist" in err and "warning" not in err


def test_existing_file_and_bad_extension(capsys, tmp_path):
    out = tmp_path / "m.json"
    out.write_text("{}")
    code, _, err = run(capsys, "import-andes", "kundur", "--out", str(out))
    assert code == 2 and "exists" in err and out.read_text() == "{}"
    code, _, err = run(capsys, "import-andes", "kundur", "--out", str(tmp_path / "m.yaml"))
    assert code == 2 and "expected .json or .toml" in err


def test_a_link_and_an_unwritable_folder_are_refused_before_andes_runs(capsys, tmp_path, monkeypatch):
    import os

    target = tmp_path / "kk.json"
    target.write_text("{}")
    (tmp_path / "al.json").symlink_to(target)
    monkeypatch.setattr("sptoolbox.power.from_andes", lambda *a, **k: pytest.fail("ANDES ran before the check"))
    code, _, err = run(capsys, "import-andes", "kundur", "--out", str(tmp_path / "al.json"), "--force")
    assert code == 2 and "is a symbolic link (to " in err and len(err.strip().splitlines()) == 1
    assert (tmp_path / "al.json").is_symlink() and target.read_text() == "{}"
    real_access = os.access
    monkeypatch.setattr(os, "access", lambda p, mode, **kw: False if str(p) == str(tmp_path) else
                        real_access(p, mode))
    code, _, err = run(capsys, "import-andes", "kundur", "--out", str(tmp_path / "k.json"))
    assert code == 2 and "is not writable" in err and len(err.strip().splitlines()) == 1
