"""`certify` and `qsize` commands, tested through `register` on a parser of our own (sptoolbox.cli wires it later)."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sptoolbox.cli import _run
from sptoolbox.cli import certify as _cli_certify

KBAR = [[3.16228, 1.99620]]
REQUIRED = {"stable", "decay_rate", "eps_star", "eps_bar_lmi", "J_bound", "J_on_full", "solver", "status", "method"}


def run(capsys, *argv):
    parser = argparse.ArgumentParser(prog="sptoolbox")
    parser.add_argument("--debug", action="store_true")
    sub = parser.add_subparsers(dest="command", required=True)
    _cli_certify.register(sub)
    args = parser.parse_args(list(argv))
    code = _run(args.func, args)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def gain_json(tmp_path):
    path = tmp_path / "K.json"
    path.write_text(json.dumps({"K": KBAR}))
    return str(path)


def test_certify_json_paper_plant(capsys, gain_json):
    code, out, err = run(capsys, "certify", "chow-kokotovic", "--gain", gain_json, "--json")
    assert code == 0 and err == ""
    data = json.loads(out)
    assert REQUIRED <= set(data)
    assert data["stable"] is True and data["status"] == "optimal" and data["eps_star"] == "inf"
    assert_allclose(data["J_on_full"], 7.7845, atol=5e-5)  # paper Section 7.1


def test_certify_text_and_npz(capsys, tmp_path):
    path = tmp_path / "K.npz"
    np.savez(path, K=np.array(KBAR))
    code, out, _ = run(capsys, "certify", "chow-kokotovic", "--gain", str(path), "--eps", "0.001")
    assert code == 0 and "STABLE" in out and "eps = 0.001" in out


def test_certify_unstable_gain_is_a_verdict(capsys, tmp_path):
    path = tmp_path / "K.json"
    path.write_text(json.dumps({"K": [[-5.0, 30.0]]}))  # As - Bs K not Hurwitz on the paper plant
    code, out, _ = run(capsys, "certify", "chow-kokotovic", "--gain", str(path), "--json")
    data = json.loads(out)
    assert code == 0 and data["stable"] is False and data["eps_star"] == 0.0


def test_certify_no_verdict_exits_1(capsys, gain_json, monkeypatch):
    import cvxpy as cp

    def fail(self, *args, **kwargs):
        raise cp.error.SolverError("forced")

    monkeypatch.setattr(cp.Problem, "solve", fail)
    code, out, err = run(capsys, "certify", "chow-kokotovic", "--gain", gain_json, "--json")
    assert code == 1 and json.loads(out)["status"] == "solver_failed"
    # (exit status 1 came with an empty stderr)
    assert err == ("error: no stability verdict: the certificate's status is 'solver_failed' and the eigenvalues "
                   "say stable (max Re -0.5368); see the notes\n")


@pytest.mark.parametrize(
    "content, message",
    [
        (None, "no such gain file"),
        ("{not json", "not valid JSON"),
        ('{"L": [[1, 2]]}', 'key "K"'),
        ('{"K": [[1, 2, 3]]}', "Incompatible dimensions of K"),
        ('{"K": [["a", 2]]}', "numeric matrix"),
    ],
)
def test_certify_bad_gain_files(capsys, tmp_path, content, message):
    path = tmp_path / "K.json"
    if content is not None:
        path.write_text(content)
    code, out, err = run(capsys, "certify", "chow-kokotovic", "--gain", str(path))
    assert code == 2 and out == ""
    assert err.startswith("error: ") and message in err and len(err.strip().splitlines()) == 1


def test_certify_unknown_extension(capsys, tmp_path):
    path = tmp_path / "K.txt"
    path.write_text("1 2")
    code, _, err = run(capsys, "certify", "chow-kokotovic", "--gain", str(path))
    assert code == 2 and "extension" in err


def test_qsize(capsys):
    code, out, _ = run(capsys, "qsize", "chow-kokotovic", "--points", "5", "--learning-error", "0.89", "--json")
    data = json.loads(out)
    assert code == 0 and data["q_low"] == pytest.approx(0.89**2 / 10, rel=2e-3)
    code, out, _ = run(capsys, "qsize", "chow-kokotovic", "--points", "3")
    assert code == 0 and "Q-sizing" in out
    code, _, err = run(capsys, "qsize", "chow-kokotovic", "--learning-error", "lots")
    assert code == 2 and "learning-error" in err
    code, _, err = run(capsys, "qsize", "chow-kokotovic", "--q-min", "10", "--q-max", "1")
    assert code == 2 and "--q-min" in err


def test_certify_lti_plant_in_x(capsys, tmp_path):
    """`kind = "lti"`: the full-state gain is read and reported on the file's x; costs over x0 ~ N(0, I) in x."""
    from pathlib import Path

    import scipy.linalg as sla

    kundur = Path(__file__).resolve().parents[2] / "examples" / "plants" / "kundur_two_area.json"
    data = json.loads(kundur.read_text())
    A, B, T = (np.array(data[k]) for k in ("A", "B", "T"))
    Q, R = (np.array(data["design"][k]) for k in ("Q", "R"))
    P = sla.solve_continuous_are(A, B, T.T @ Q @ T, R)  # the full LQR in x, independently of sptoolbox
    Kx = np.linalg.solve(R, B.T @ P)
    gain = tmp_path / "K.json"
    gain.write_text(json.dumps({"K": Kx.tolist()}))
    code, out, err = run(capsys, "certify", str(kundur), "--gain", str(gain), "--no-lmi", "--json")
    assert code == 0, err
    cert = json.loads(out)
    assert cert["state_coordinates"] == "x" and cert["gain_kind"] == "full"
    assert_allclose(cert["K"], Kx, rtol=1e-10, atol=1e-12)
    assert_allclose(cert["K_full"], Kx, rtol=1e-10, atol=1e-12)
    assert_allclose(cert["J_on_full"], np.trace(P), rtol=1e-8)  # 4.22728, not 7.98671 ([y; z] ~ N(0, I))
    assert_allclose(cert["J_full"], np.trace(P), rtol=1e-8)
    assert cert["J_convention"] == "expected over x0 ~ N(0, I) in the model file's coordinates x"
    code, out, err = run(capsys, "certify", str(kundur), "--gain", str(gain), "--no-lmi")
    assert code == 0, err
    assert "u = -K x (full-state gain)" in out and "in the model file's coordinates x" in out


def test_certify_lti_slow_gain_reports_k_full_in_x(capsys, tmp_path):
    from pathlib import Path

    kundur = Path(__file__).resolve().parents[2] / "examples" / "plants" / "kundur_two_area.json"
    T = np.array(json.loads(kundur.read_text())["T"])
    K0 = np.array(json.loads(kundur.read_text())["design"]["K0"])
    gain = tmp_path / "K0.json"
    gain.write_text(json.dumps({"K": K0.tolist()}))
    code, out, err = run(capsys, "certify", str(kundur), "--gain", str(gain), "--no-lmi", "--json")
    assert code == 0, err
    cert = json.loads(out)
    assert cert["gain_kind"] == "slow"
    assert_allclose(cert["K"], K0)
    assert_allclose(cert["K_full"], K0 @ T, atol=1e-12)  # u = -K0 y = -K0 T x
