"""One verdict at small eps: `stable`, the cost and the certificate agree when ||Acl|| grows as 1/eps (a campaign
found `learn --eps 1e-8` saying "stabilizes the full plant False" with J = inf while max Re = -0.5346)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sptoolbox.cli import main


def _json(capsys, *argv):
    assert main(list(argv)) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("eps", ["1e-6", "1e-8"])
def test_learn_reference_and_certify_agree_at_small_eps(capsys, tmp_path, eps):
    learned = _json(capsys, "learn", "chow-kokotovic", "--eps", eps, "--json")
    assert learned["certificate"]["stable"] is True and learned["certificate"]["max_real_pole"] < -0.5
    assert learned["J_on_full"] == pytest.approx(7.29505, rel=1e-4)  # -> Jbar as eps -> 0
    ref = _json(capsys, "reference", "chow-kokotovic", "--eps", eps, "--json")
    assert ref["J_slow_on_full"] == pytest.approx(7.29505, rel=1e-4)
    gain = tmp_path / "K.json"
    gain.write_text(json.dumps({"K": ref["K_slow"]}))
    cert = _json(capsys, "certify", "chow-kokotovic", "--gain", str(gain), "--eps", eps, "--json")
    assert cert["stable"] is True and cert["J_on_full"] == pytest.approx(ref["J_slow_on_full"], rel=1e-8)


def test_a_stiff_random_plant_has_a_finite_cost_that_matches_a_scaled_lyapunov_solve():
    import scipy.linalg

    from sptoolbox.reference import slow_gain_cost, slow_lqr
    from tests.conftest import random_sp_system

    s = random_sp_system(np.random.default_rng(7), 2, 3, 1, 3.8e-6)
    K = slow_lqr(s, np.eye(2), np.eye(1)).K
    x0 = np.ones(5)
    J = slow_gain_cost(s, K, np.eye(2), np.eye(1), x0=x0)
    assert np.isfinite(J)
    # The same cost in the fast time-scaled coordinates z~ = sqrt(eps)... : solve A' P + P A + W = 0 on the
    # balanced loop (an independent path: scipy's own balancing, then a dense Lyapunov solve).
    full = s.full()
    Kt = np.hstack([K, np.zeros((1, 3))])
    A = full.A - full.B @ Kt
    W = scipy.linalg.block_diag(np.eye(2), np.zeros((3, 3))) + Kt.T @ Kt
    Ab, (sc, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    D = np.diag(sc)
    P = scipy.linalg.solve_continuous_lyapunov(Ab.T, -(D @ W @ D))
    xb = np.linalg.solve(D, x0)
    assert J == pytest.approx(float(xb @ P @ xb), rel=1e-6)


def test_the_pbh_tests_are_scale_invariant_too(capsys):
    # Before: at eps = 3e-9 the full plant was "not stabilizable: the mode 0+0j cannot be moved by the input"
    ref = _json(capsys, "reference", "chow-kokotovic", "--eps", "3e-9", "--json")
    assert ref["J_full"] == pytest.approx(7.29505, rel=1e-4)


@pytest.mark.parametrize("eps", ["1e-300", "1e-11"])
def test_an_eps_too_small_for_double_precision_is_refused_with_the_reason(capsys, eps):
    assert main(["reference", "chow-kokotovic", "--eps", eps]) == 2
    err = capsys.readouterr().err
    assert "is below 1e-10: the fast block A22 / eps is then too stiff for double precision" in err


def test_a_network_coupling_has_no_such_floor():
    from sptoolbox.models import load_model

    assert load_model("network25").with_eps(1e-12).network.eps == pytest.approx(1e-12)
