"""`sptoolbox reproduce`: the report of Section 7: files, every published number, --force, exit codes.

One quick run (``--quick``: less data, no full-state 25-agent design) serves the content checks; it replaces a
previous report with --force, so the replacement path is exercised too. The refusals are checked before any
computation, so they cost nothing.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import re

import pytest

from sptoolbox.cli import main

# The paper's Figs. 2-14 but the architecture diagram (Fig. 1) and Fig. 8, whose full-state design --quick skips.
FIGURES = ["fig2_convergence.png", "fig3_slow_state.png", "fig4_network_q.png", "fig5_decoupled.png",
           "fig6_cluster_convergence.png", "fig7_decentralized.png", "fig9_output_convergence.png",
           "fig10_slow_estimates.png", "fig11_fast_estimates.png", "fig12_observer_loop.png",
           "fig13_network_full.png", "fig14_network_reduced.png", "fig14b_network_loop.png"]
# docs/theory/index.md#paper-numbers: every headline number of the paper, as the report prints it.
PUBLISHED = ["[3.8, 1.38]", "7.72", "[3.1623, 1.9962]", "7.295", "[-3.14, -3.18, -3.17, -3.15, -3.16]",
             "[0, -0.128, -0.195, -0.196, -0.2638]", "18.75 s", "0.75 s", "72.19 s", "1.34 s",
             "[3.139, 3.195, 3.13, 3.187, 3.173]", "3.1623", "0.2 s", "298 s", "13.82 s", "0.7 s",
             "[-0.127, -0.191, -0.192, -0.258]", "20 s", "1 s"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """A quick report written over a previous one (--force), with its --json summary."""
    out = tmp_path_factory.mktemp("reproduce") / "report"
    out.mkdir()
    (out / "report.md").write_text("an old report\n")
    (out / "figures").mkdir()
    (out / "figures" / "stale.png").write_text("belongs to the old report\n")
    (out / ".sptoolbox-report.json").write_text('{"written_by": "sptoolbox reproduce", '
                                                '"files": ["report.md", "figures/stale.png"]}')
    buf_out, buf_err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(buf_out), contextlib.redirect_stderr(buf_err):
        code = main(["reproduce", "--out", str(out), "--quick", "--force", "--json"])
    assert code == 0, buf_err.getvalue()
    return out, json.loads(buf_out.getvalue()), buf_err.getvalue()


def test_report_files(report):
    out, summary, err = report
    assert err == ""
    assert summary["out"] == str(out) and summary["quick"] is True
    assert not (out / "figures" / "stale.png").exists()  # the old report was replaced as a whole
    assert out.stat().st_mode & 0o777 == 0o777 & ~_umask()  # not mkdtemp's 0700
    for name in ["report.md", "report.html"] + [f"figures/{f}" for f in FIGURES]:
        assert name in summary["files"], name
        path = out / name
        assert path.is_file() and path.stat().st_size > 500, name
    assert (out / "figures" / FIGURES[0]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # The file name of earlier releases (Figs. 5 and 7 in one) is still written for one release
    assert "figures/fig5_decentralized.png" in summary["files"]
    # nothing temporary left beside the report
    assert [p.name for p in out.parent.iterdir()] == ["report"]


def test_every_published_number_is_in_the_report(report):
    out, summary, _ = report
    md = (out / "report.md").read_text()
    for value in PUBLISHED:
        assert value in md, value
    papers = {r["paper"] for r in summary["rows"]}
    for value in ("18.75 s", "72.19 s", "298 s", "13.82 s"):
        assert value in papers
    for row in summary["rows"]:
        assert row["paper"] and row["ours"] and row["why"], row


def test_rows_compare_our_numbers(report):
    _, summary, _ = report
    rows = {(r["section"], r["quantity"]): r for r in summary["rows"]}
    # Section 7.1: the slow ARE reproduces Kbar and Jbar to the printed digits
    assert rows[("7.1", "ideal reduced gain Kbar")]["ours"] == "[3.1623, 1.9962]"
    assert rows[("7.1", "ideal cost Jbar = y0' Pbar y0")]["ours"] == "7.295"
    # Section 7.2: on decoupled clusters the learner recovers sqrt(10)
    assert rows[("7.2", "decoupled Kbar^alpha (every cluster)")]["ours"] == "[3.1623, 3.1623, 3.1623, 3.1623, 3.1623]"
    # Table 1, quick mode: the reduced design ran, the full-state design did not (and says so)
    assert rows[("Table 1", "ideal min. learning time, reduced (T = 0.01 s)")]["ours"] == "0.40 s"
    assert rows[("Table 1", "CPU time, full-state design")]["ours"] == "not run (--quick)"
    assert "table_1_full" in summary["skipped"]
    # The learned gain differs from the paper's; the row says by how much and why
    learned = rows[("7.1", "learned slow gain K (eps = 0.01)")]
    assert re.match(r"\d+\.\d+ % \(norm\)", learned["difference"]) and "unpublished" in learned["why"]


def test_every_design_has_a_status_and_a_failed_one_is_marked(report):
    out, summary, _ = report
    rows = {(r["section"], r["quantity"]): r for r in summary["rows"]}
    for design in ("full", "reduced"):
        status = rows[("Table 2", f"status, {design} output feedback")]["ours"]
        assert status.startswith(("learns", "FAILED")), status
    full = rows[("Table 2", "status, full output feedback")]
    if full["ours"].startswith("FAILED"):
        # its CPU time says it bought no result, and the figure caption says it failed
        assert rows[("Table 2", "CPU time, full output feedback")]["ours"].endswith("until it failed")
        assert "FAILED to learn" in (out / "report.md").read_text()
        assert "with the true state instead of the estimate the design learns" in full["why"]
    loop = rows[("7.3", "closed loop with the observer in it (Fig. 12)")]
    assert loop["ours"].startswith("stable")
    # --quick skips the shaped full design and says so, in the table and where its figures would stand
    shaped = rows[("Table 2", "status, full output feedback, shaped exploration")]
    assert shaped["ours"].startswith("not run (--quick skips the shaped full design")
    assert rows[("Table 2", "CPU time, full output feedback, shaped exploration")]["ours"] == "not run"
    assert "the shaped full design's figures: not drawn, --quick skips" in (out / "report.md").read_text()
    assert rows[("Table 2", "reduced design with the observer in the loop")]["ours"].startswith("stable")


def test_html_shows_every_figure_and_table(report):
    out, _, _ = report
    page = (out / "report.html").read_text()
    assert page.startswith("<!DOCTYPE html>") and page.rstrip().endswith("</html>")
    for name in FIGURES:
        assert f'<img src="figures/{name}"' in page
    assert page.count("<table>") == 6  # five sections and the run times
    # Fig. 8 is not drawn in --quick, and the report says so where it would stand
    assert "Fig. 8 (the full-state 25-agent gain): not drawn" in page
    assert "<script" not in page
    assert "fig5_decentralized.png" not in page  # the deprecated file is written, not shown


def test_refuses_to_overwrite_a_report_without_force(report, capsys):
    out, _, _ = report
    before = (out / "report.md").read_text()
    code, stdout, err = run(capsys, "reproduce", "--out", str(out), "--quick")
    assert code == 2 and stdout == ""
    assert err.startswith("error:") and len(err.strip().splitlines()) == 1 and "--force" in err
    assert (out / "report.md").read_text() == before


def test_force_never_replaces_a_directory_that_is_not_a_report(tmp_path, capsys):
    (tmp_path / "thesis.tex").write_text("precious")
    code, _, err = run(capsys, "reproduce", "--out", str(tmp_path), "--quick", "--force")
    assert code == 2 and err.startswith("error:") and len(err.strip().splitlines()) == 1
    assert (tmp_path / "thesis.tex").read_text() == "precious"


def test_force_never_deletes_other_files_beside_a_report(tmp_path, capsys):
    (tmp_path / "report.md").write_text("an old report\n")
    (tmp_path / ".sptoolbox-report.json").write_text('{"written_by": "sptoolbox reproduce", "files": ["report.md"]}')
    (tmp_path / "thesis.tex").write_text("precious")
    code, _, err = run(capsys, "reproduce", "--out", str(tmp_path), "--quick", "--force")
    assert code == 2 and "thesis.tex" in err and len(err.strip().splitlines()) == 1
    assert (tmp_path / "thesis.tex").read_text() == "precious"


def test_out_is_a_file(tmp_path, capsys):
    target = tmp_path / "report"
    target.write_text("x")
    code, _, err = run(capsys, "reproduce", "--out", str(target))
    assert code == 2 and "not a directory" in err and len(err.strip().splitlines()) == 1


def test_failed_computation_exits_1_and_writes_nothing(tmp_path, capsys, monkeypatch):
    from sptoolbox import paper
    from sptoolbox.errors import ConvergenceError

    def broken(**_kwargs):
        raise ConvergenceError("Kleinman iteration did not converge in 50 iterations")

    monkeypatch.setattr(paper, "section_7_1", broken)
    code, stdout, err = run(capsys, "reproduce", "--out", str(tmp_path / "r"), "--quick")
    assert code == 1 and stdout == ""
    assert err.strip() == "error: Kleinman iteration did not converge in 50 iterations"
    assert list(tmp_path.iterdir()) == []


def test_help_lists_reproduce(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    assert "reproduce" in capsys.readouterr().out
