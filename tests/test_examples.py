"""Every script in examples/ runs in its quick mode (CONVENTIONS 11: examples run as tests)."""

from __future__ import annotations

import runpy
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.py"))


@pytest.mark.parametrize("script", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_runs_in_quick_mode(script, monkeypatch, capsys, tmp_path):
    monkeypatch.setenv("SPTOOLBOX_QUICK", "1")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.chdir(tmp_path)  # whatever an example writes stays in tmp_path
    runpy.run_path(str(script), run_name="__main__")
    assert capsys.readouterr().out.strip(), f"{script.name} printed nothing"


def test_noise_study_quick_rows():
    ns = runpy.run_path(str(Path(__file__).resolve().parents[1] / "examples" / "noise_study.py"))
    rows = ns["study"](levels=[0.0, 1e-3], seeds=range(1), setting="200 x 0.1 s")
    assert [r["noise_std"] for r in rows] == [0.0, 1e-3]
    assert rows[0]["K_rel_median"] < rows[1]["K_rel_median"] < 0.01  # long intervals: 0.1 % noise costs little
    assert rows[0]["residual_median"] < rows[1]["residual_median"] and rows[1]["all_stable"] is True
