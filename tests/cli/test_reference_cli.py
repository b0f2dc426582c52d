"""`sptoolbox reference`: JSON contract, exit codes, one-line errors, fast --help."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from numpy.testing import assert_allclose

from sptoolbox.cli import main

REQUIRED_KEYS = {
    "K_slow",
    "P_slow",
    "J_slow",
    "J_slow_on_full",
    "K_full",
    "J_full",
    "K_composite",
    "J_composite",
    "eig_slow",
    "eig_fast",
}


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_reference_json_paper_numbers(capsys):
    code, out, err = run(capsys, "reference", "chow-kokotovic", "--json")
    assert code == 0 and err == ""
    data = json.loads(out)
    assert REQUIRED_KEYS <= set(data)
    # Paper Section 7.1: Kbar = [3.1623, 1.9962], Jbar = 7.2950; Kbar on the full plant: 7.7845
    assert_allclose(data["K_slow"], [[3.1623, 1.9962]], atol=5e-5)
    assert_allclose(data["J_slow"], 7.2950, atol=5e-5)
    assert_allclose(data["J_slow_on_full"], 7.7845, atol=5e-5)
    assert data["J_full"] <= data["J_composite"] <= data["J_slow_on_full"] + 1e-12


def test_reference_eps_override(capsys):
    code, out, _ = run(capsys, "reference", "chow-kokotovic", "--eps", "0.001", "--json")
    assert code == 0 and json.loads(out)["eps"] == 0.001


def test_reference_table(capsys):
    code, out, _ = run(capsys, "reference", "chow-kokotovic")
    assert code == 0
    assert "Kbar (slow LQR)" in out and "3.1623" in out


def test_reference_from_file(capsys, tmp_path):
    from sptoolbox.models import load_model, save_model

    path = tmp_path / "ck.toml"
    save_model(load_model("chow-kokotovic"), path)
    code, out, _ = run(capsys, "reference", str(path), "--json")
    assert code == 0 and json.loads(out)["system"] == "chow-kokotovic"


def test_bad_eps_argument(capsys):
    with pytest.raises(SystemExit) as info:
        main(["reference", "chow-kokotovic", "--eps", "0"])
    assert info.value.code == 2


def test_help_is_fast_and_lazy():
    # --help must not import numpy/scipy/control/cvxpy/casadi/matplotlib (brief: < 0.5 s).
    code = (
        "import sys, time; t = time.perf_counter(); from sptoolbox.cli import build_parser; "
        "build_parser(); heavy = [m for m in ('numpy', 'scipy', 'control', 'cvxpy', 'casadi', "
        "'matplotlib') if m in sys.modules]; print(heavy)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_console_script_help_runs():
    proc = subprocess.run([sys.executable, "-m", "sptoolbox.cli", "--help"], capture_output=True, text=True)
    assert proc.returncode == 0 and "reference" in proc.stdout


def test_reference_lti_costs_and_labels_in_x(capsys):
    from pathlib import Path

    kundur = Path(__file__).resolve().parents[2] / "examples" / "plants" / "kundur_two_area.json"
    code, out, err = run(capsys, "reference", str(kundur), "--json")
    assert code == 0, err
    data = json.loads(out)
    # the full LQR over x0 ~ N(0, I) in x (tests/reference/test_summary_coordinates.py checks it against scipy)
    assert_allclose(data["J_full"], 4.22728, rtol=1e-5)
    assert data["J_convention"] == "expected over x0 ~ N(0, I) in the model file's coordinates x"
    assert data["state_coordinates"] == "x"
    code, out, err = run(capsys, "reference", str(kundur))
    assert code == 0, err
    assert "expected over x0 ~ N(0, I) in the model file's coordinates x (no x0 in the design table)" in out
    assert "on the model file's x (u = -K x)" in out


def test_reference_names_from_the_model_file(capsys):
    from pathlib import Path

    kundur = Path(__file__).resolve().parents[2] / "examples" / "plants" / "kundur_two_area.json"
    code, out, err = run(capsys, "reference", str(kundur), "--json")
    assert code == 0, err
    names = json.loads(out)["names"]
    assert names["states"] == [f"delta_G{i}" for i in range(1, 5)] + [f"omega_G{i}" for i in range(1, 5)]
    assert names["inputs"] == [f"Pm_G{i}" for i in range(1, 5)]
    assert names["slow"] == ["delta_COI_area1", "delta_COI_area2", "omega_COI_area1", "omega_COI_area2"]
    code, out, err = run(capsys, "reference", str(kundur))
    lines = out.splitlines()
    full = next(i for i, line in enumerate(lines) if "K full LQR" in line)
    assert lines[full].split()[3:] == names["states"]  # the columns of the full gain: the states of x
    assert [lines[full + k].split()[0] for k in range(1, 5)] == names["inputs"]  # its rows: the inputs
    slow = next(i for i, line in enumerate(lines) if "Kbar (slow LQR)" in line)
    assert lines[slow].split()[3:] == names["slow"]


def test_reference_without_names_keeps_one_line_gains(capsys):
    code, out, _ = run(capsys, "reference", "chow-kokotovic", "--json")
    assert json.loads(out)["names"] == {"states": ["x1", "x2", "x3", "x4"], "inputs": ["u1"], "slow": ["y1", "y2"]}
    code, out, _ = run(capsys, "reference", "chow-kokotovic")
    assert "  Kbar (slow LQR)          [[3.1623, 1.9962]]" in out


def test_the_full_order_references_are_skipped_above_max_full_states(capsys):
    # (an 802-state plant spent more than a minute in the full LQR with no word on stderr)
    code, out, err = run(capsys, "reference", "chow-kokotovic", "--json", "--max-full-states", "3")
    assert code == 0 and err == ""
    data = json.loads(out)
    assert data["K_full"] is None and data["J_full"] is None and data["K_composite"] is None
    assert data["J_composite"] is None and data["K_composite_fast"] is None
    assert data["full_order_skipped"].startswith("4 states > max_full_states = 3: the full LQR and the composite")
    assert_allclose(data["K_slow"], [[3.1623, 1.9962]], atol=5e-5)  # the slow references are all there
    code, out, err = run(capsys, "reference", "chow-kokotovic", "--max-full-states", "3")
    assert code == 0 and "full LQR, composite" in out and "not computed (4 states > --max-full-states 3" in out
    assert "K full LQR" not in out
    code, out, _ = run(capsys, "reference", "chow-kokotovic", "--json", "--max-full-states", "4")
    assert json.loads(out)["full_order_skipped"] is None and json.loads(out)["K_full"] is not None


def test_long_steps_are_announced_on_stderr_for_large_plants(capsys, monkeypatch):
    from sptoolbox.cli import reference as cli_reference

    monkeypatch.setattr(cli_reference, "PROGRESS_STATES", 4)
    code, out, err = run(capsys, "reference", "chow-kokotovic", "--json")
    assert code == 0
    lines = err.splitlines()
    assert lines[0] == "reference: computing the cost of Kbar on the full plant (4 states: Lyapunov equations) ..."
    assert "reference: computing the full LQR (4 states: a Riccati equation of size 8) ..." in lines
    json.loads(out)  # stdout stays one JSON object


def test_the_cli_default_limit_is_the_librarys():
    from sptoolbox.cli import reference as cli_reference
    from sptoolbox.reference import MAX_FULL_STATES

    assert cli_reference.MAX_FULL_STATES == MAX_FULL_STATES
