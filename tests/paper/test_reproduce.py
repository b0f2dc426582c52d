"""The report builder of `sptoolbox reproduce` (sptoolbox.paper._reproduce): output directory rules,
atomic writes, Table 2 when the output-feedback module provides it, Markdown/HTML rendering."""

from __future__ import annotations

import os

import pytest

from sptoolbox import paper
from sptoolbox.errors import DataError
from sptoolbox.paper import _reproduce as rp
from sptoolbox.paper._output_rows import _section_7_3_rows, _table_2_rows


def test_output_dir_rules(tmp_path):
    assert rp.check_output_dir(tmp_path / "new", force=False) == tmp_path / "new"
    empty = tmp_path / "empty"
    empty.mkdir()
    rp.check_output_dir(empty, force=False)
    old = tmp_path / "old"
    old.mkdir()
    (old / "report.html").write_text("old")
    (old / ".sptoolbox-report.json").write_text('{"written_by": "sptoolbox reproduce", "files": ["report.html"]}')
    with pytest.raises(DataError, match="--force"):
        rp.check_output_dir(old, force=False)
    rp.check_output_dir(old, force=True)
    other = tmp_path / "other"
    other.mkdir()
    (other / "data.csv").write_text("1")
    with pytest.raises(DataError, match="even with --force"):
        rp.check_output_dir(other, force=True)
    (tmp_path / "file").write_text("x")
    with pytest.raises(DataError, match="not a directory"):
        rp.check_output_dir(tmp_path / "file", force=True)
    with pytest.raises(DataError, match="parent folder"):
        rp.check_output_dir(tmp_path / "missing" / "report", force=False)


def _fake_result(**numbers):
    return rp.Section7(numbers=numbers, runs={}, quick=True, seconds={}, skipped={})


def test_failed_write_leaves_the_previous_report_and_no_temporary_files(tmp_path, monkeypatch):
    out = tmp_path / "report"
    out.mkdir()
    (out / "report.md").write_text("previous")
    (out / ".sptoolbox-report.json").write_text('{"written_by": "sptoolbox reproduce", "files": ["report.md"]}')

    def boom(result, folder):
        (folder / "half.png").write_bytes(b"half a figure")
        raise RuntimeError("matplotlib exploded")

    monkeypatch.setattr(rp, "draw_figures", boom)
    with pytest.raises(RuntimeError, match="exploded"):
        rp.write_report(_fake_result(), out, force=True)
    assert (out / "report.md").read_text() == "previous"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]


@pytest.mark.parametrize("wrapped", [False, True])
def test_a_full_disk_names_the_report_folder_not_the_temporary_one(tmp_path, monkeypatch, wrapped):
    from sptoolbox.errors import WriteError

    out = tmp_path / "report"

    def full(result, folder):
        exc = OSError(28, "No space left on device", str(folder / "fig2_convergence.png"))
        if wrapped:  # as the figure writer raises it: a WriteError naming the (temporary) figure
            raise WriteError(f"cannot write {folder / 'fig2_convergence.png'}: No space left on device") from exc
        raise exc

    monkeypatch.setattr(rp, "draw_figures", full)
    with pytest.raises(WriteError, match=f"^cannot write the report {out}: No space left on device; nothing was "
                       "written$"):
        rp.write_report(_fake_result(), out)
    assert list(tmp_path.iterdir()) == []


def test_move_into_place_replaces_an_empty_dir_and_an_old_report(tmp_path):
    for existing in ("empty", "old"):
        target = tmp_path / existing
        target.mkdir()
        if existing == "old":
            (target / "report.md").write_text("old")
        new = tmp_path / f".new-{existing}"
        new.mkdir()
        (new / "report.md").write_text("new")
        rp._move_into_place(new, target)
        assert (target / "report.md").read_text() == "new" and not new.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty", "old"]


def test_table_2_rows_without_and_with_paper_table_2():
    absent = _table_2_rows(rp.Section7({}, {}, False, {}, {"table_2": "no table_2 in this build"}))
    assert [r.ours for r in absent] == ["not run"] * 4
    assert {r.paper for r in absent} == {"18.75 s", "0.75 s", "298 s", "13.82 s"}
    t2 = {"full": {"min_learning_time_s": 9.5, "cpu_s": 12.0, "exploration_time_s": 19.0, "status": "ok",
                   "K_rel_gap": 0.01, "stable": True},
          "reduced": {"min_learning_time_s": 0.4, "cpu_s": 0.5, "exploration_time_s": 19.0, "status": "ok",
                      "K_rel_gap": 0.02, "stable": True}}
    rows = {r.quantity: r for r in _table_2_rows(_fake_result(table_2=t2))}
    assert rows["ideal min. learning time, full output feedback"].ours == "9.5 s"
    assert rows["ideal min. learning time, full output feedback"].difference == "-49.33 %"
    assert rows["CPU time, reduced output feedback"].ours == "0.5 s"
    assert rows["CPU time, reduced output feedback"].difference == "-"
    assert rows["learning time, full output feedback"].paper == "20 s"
    assert rows["status, full output feedback"].ours.startswith("learns: K 1 % from the reference")
    # A gain its own data do not support (a jackknife refit failed) is marked in its status
    t2["full"].update(trustworthy=False, uncertainty={"failed": ["block 5: P_0 is indefinite"], "n_blocks": 10})
    rows = {r.quantity: r for r in _table_2_rows(_fake_result(table_2=t2))}
    status = rows["status, full output feedback"].ours
    assert "FRAGILE: refitted without one of its 10 blocks of data, it fails" in status
    assert "FRAGILE" not in rows["status, reduced output feedback"].ours


def test_a_failed_design_is_a_row_of_its_own_never_a_bare_time():
    diagnosis = {"true_state_K_rel_gap": 1e-4, "true_state_condition": 2.8e5, "P0_min_eig_estimate": -18.8,
                 "P0_min_eig_true": 0.094, "error_relative": 0.02, "tolerated_error_relative": 8e-5}
    t2 = {"full": {"min_learning_time_s": 9.5, "cpu_s": 3.0, "exploration_time_s": None, "status": "failed",
                   "error": "learning from the observer's estimate failed (...): iteration 0: P_0 is indefinite",
                   "diagnosis": diagnosis},
          "reduced": {"min_learning_time_s": 0.4, "cpu_s": 0.5, "exploration_time_s": 19.0, "status": "ok",
                      "K_rel_gap": 0.02, "stable": True}}
    rows = {r.quantity: r for r in _table_2_rows(_fake_result(table_2=t2))}
    status = rows["status, full output feedback"]
    assert status.ours.startswith("FAILED: P_0 indefinite")
    assert "condition 2.8e+05" in status.why and "tolerates only 0.008 %" in status.why
    assert rows["CPU time, full output feedback"].ours == "3 s until it failed"
    assert rows["learning time, full output feedback"].ours == "none (learning failed)"
    assert rows["ideal min. learning time, full output feedback"].ours == "9.5 s"  # a count: no "until it failed"
    # Without a diagnosis the row still carries the error
    t2["full"]["diagnosis"] = None
    rows = {r.quantity: r for r in _table_2_rows(_fake_result(table_2=t2))}
    assert "P_0 is indefinite" in rows["status, full output feedback"].why


def test_section_7_3_rows_say_what_was_not_run():
    rows = _section_7_3_rows(rp.Section7({}, {}, False, {}, {"7.3": "not in this build"}))
    assert [(r.paper, r.ours, r.why) for r in rows] == [("0.7 s", "not run", "not in this build")]


def test_table_2_is_called_when_paper_has_it(monkeypatch):
    import sptoolbox.experiment as nw

    calls = {}

    def fake_71(**kw):
        return {"fake": True}, {"slow": None}

    def fake_t1(**kw):
        calls["table_1"] = kw
        return {"fake": True}, {"reduced": None}

    def fake_72(**kw):
        return ({"fake": True}, {"actual": None, "decoupled": None}) if kw.get("return_runs") else {"fake": True}

    def fake_73(**kw):
        calls["7.3"] = kw
        return {"fake": True}, {"output": None}

    def fake_t2(*, quick, seed):
        calls["table_2"] = (quick, seed)
        return {"full": {}, "reduced": {}}

    monkeypatch.setattr(paper, "section_7_1", fake_71)
    monkeypatch.setattr(paper, "table_1", fake_t1)
    monkeypatch.setattr(paper, "section_7_2", fake_72)
    monkeypatch.setattr(paper, "section_7_3", fake_73)
    monkeypatch.setattr(paper, "table_2", fake_t2, raising=False)
    monkeypatch.setattr(nw, "run_network_learning", lambda *a, **k: None)
    result = rp.run_section_7(quick=True, seed=3)
    assert calls["table_2"] == (True, 3) and "table_2" in result.numbers
    assert calls["7.3"] == {"seed": 3, "return_runs": True} and "7.3" in result.numbers
    assert calls["table_1"]["designs"] == ("reduced",) and "table_1_full" in result.skipped
    monkeypatch.delattr(paper, "table_2")
    assert "table_2" in rp.run_section_7(quick=True).skipped


def test_rendering_escapes():
    blocks = [("h1", "a <b> & c"), ("p", "use `x | y` and **bold**"),
              ("table", ("q", "v"), [("a|b", "<1>")]), ("figure", "figures/f.png", "cap \"x\"")]
    md = rp.render_markdown(blocks)
    assert "| a\\|b | <1> |" in md and "![cap \"x\"](figures/f.png)" in md
    page = rp.render_html(blocks)
    assert "<h1>a &lt;b&gt; &amp; c</h1>" in page
    assert "<code>x | y</code>" in page and "<strong>bold</strong>" in page
    assert "<td>&lt;1&gt;</td>" in page and 'alt="cap &quot;x&quot;"' in page


# --------------------------------------------------------------------------- --force replaces only a report
def _write_fake_report(out, monkeypatch, force=False):
    def draw(result, folder):
        (folder / "fig2_convergence.png").write_bytes(b"\x89PNG fake")
        return []

    monkeypatch.setattr(rp, "draw_figures", draw)
    monkeypatch.setattr(rp, "comparison_rows", lambda result: [])
    return rp.write_report(_fake_result(), out, force=force)


def test_force_never_deletes_user_files_inside_figures(tmp_path):
    # The data loss a campaign found: report.md beside figures/precious.csv and figures/thesis/chapter1.tex
    out = tmp_path / "r"
    (out / "figures" / "thesis").mkdir(parents=True)
    (out / "report.md").write_text("old report")
    (out / "figures" / "precious.csv").write_text("1,2,3")
    (out / ".sptoolbox-report.json").write_text('{"written_by": "sptoolbox reproduce", "files": ["report.md"]}')
    (out / "figures" / "thesis" / "chapter1.tex").write_text("\\chapter{One}")
    with pytest.raises(DataError, match=r"holds a report and other files \(figures/precious.csv, figures/thesis/"):
        rp.check_output_dir(out, force=True)
    assert (out / "figures" / "precious.csv").read_text() == "1,2,3"
    assert (out / "figures" / "thesis" / "chapter1.tex").is_file()


def test_a_report_with_its_manifest_is_replaced_and_one_with_a_user_file_is_not(tmp_path, monkeypatch):
    out = tmp_path / "r"
    first = _write_fake_report(out, monkeypatch)
    assert (out / rp.MANIFEST).is_file() and rp.MANIFEST not in first["files"]
    assert "figures/fig2_convergence.png" in first["files"]
    _write_fake_report(out, monkeypatch, force=True)  # our own files only: replaced
    (out / "figures" / "notes.png").write_bytes(b"mine")  # a user's file, even with a report's suffix
    with pytest.raises(DataError, match=r"other files \(figures/notes.png\)"):
        _write_fake_report(out, monkeypatch, force=True)
    assert (out / "figures" / "notes.png").read_bytes() == b"mine"


@pytest.mark.parametrize("manifest", [None, "{}", '{"written_by": "me", "files": ["report.md"]}', "not json"])
def test_a_report_without_the_toolboxs_manifest_is_never_replaced(tmp_path, manifest):
    # A user's own report.md (a campaign's thesis chapter) was replaced by --force when it looked like an old
    # report: only two pages and figures/*.png, no manifest.
    out = tmp_path / "r"
    (out / "figures").mkdir(parents=True)
    (out / "report.md").write_text("my thesis")
    (out / "report.html").write_text("mine")
    (out / "figures" / "fig3_slow_state.png").write_bytes(b"png")
    if manifest is not None:
        (out / rp.MANIFEST).write_text(manifest)
    with pytest.raises(DataError, match=r"holds report.md, report.html but no \.sptoolbox-report\.json .* not "
                       "replaced even with --force"):
        rp.check_output_dir(out, force=True)
    assert (out / "report.md").read_text() == "my thesis"


def test_a_symlink_and_the_current_folder_are_refused_before_computing(tmp_path, monkeypatch):
    real = tmp_path / "real"
    real.mkdir()
    (tmp_path / "link").symlink_to(real)
    with pytest.raises(DataError, match="is a symbolic link"):
        rp.check_output_dir(tmp_path / "link", force=True)
    monkeypatch.chdir(real)
    (real / "report.md").write_text("old")
    with pytest.raises(DataError, match="is the current folder"):
        rp.check_output_dir(".", force=True)


def test_a_read_only_parent_is_refused_before_computing(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    try:
        if os.access(locked, os.W_OK):
            pytest.skip("running as a user who can write anywhere (root)")
        with pytest.raises(DataError, match="cannot write in"):
            rp.check_output_dir(locked / "report", force=False)
    finally:
        locked.chmod(0o755)
