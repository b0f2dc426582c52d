"""Exact stability bound eps* (docs/theory/certificates.md#eps-star): analytic cases, brute-force sweeps, fallbacks."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from certify_plants import (
    brute_force_eps_star,
    parasitic_lag,
    random_plant,
    second_order_lag,
    second_order_lag_eps_star,
    slow_lqr_gain,
)
from numpy.testing import assert_allclose

from sptoolbox.certify import closed_loop_of, compute_eps_star, eps_star, khalil_bound
from sptoolbox.models import load_model
from sptoolbox.reference import slow_lqr

EXACT_RTOL = 1e-8  # the pencil is exact up to floating point
SWEEP_RTOL = 1e-6  # brute-force bisection in the tests


def test_parasitic_lag_sanity_case():
    # docs/theory/certificates.md#eps-star: x1' = x2, x2' = z, eps z' = -z + u, K = [1, sqrt(3)] gives eps* = sqrt(3)
    # (Routh)
    res = eps_star(parasitic_lag(0.1), [[1.0, np.sqrt(3.0)]])
    assert res.method == "pencil" and res.exact and res.valid
    assert_allclose(res.value, np.sqrt(3.0), rtol=EXACT_RTOL)
    assert res.check["consistent"] and res.check["transversal"]
    assert res.check["max_real_eig_below"] < 0 < res.check["max_real_eig_above"]


@pytest.mark.parametrize("k1, k2", [(1.0, 0.5), (4.0, 1.0), (100.0, 5.0), (0.3, 2.0)])
def test_parasitic_lag_routh(k1, k2):
    # Routh on eps s^3 + s^2 + k2 s + k1: eps* = k2 / k1
    assert_allclose(eps_star(parasitic_lag(0.01), [[k1, k2]]).value, k2 / k1, rtol=EXACT_RTOL)


@pytest.mark.parametrize("k", [2.0, 5.0, 19.05, 100.0])
def test_second_order_lag_routh(k):
    assert_allclose(eps_star(second_order_lag(0.01), [[k]]).value, second_order_lag_eps_star(k), rtol=EXACT_RTOL)


def test_matches_brute_force_sweep_on_random_plants(rng):
    # eps* agrees with a brute-force eps sweep of eigenvalues; keep drawing until 10 finite cases
    finite = infinite = 0
    for _ in range(80):
        r, nf, m = (int(v) for v in rng.integers(1, 4, size=3))
        plant = random_plant(rng, r, nf, min(m, 2), 0.01)
        try:
            K = slow_lqr_gain(plant, 10 ** rng.uniform(0, 3))
        except (np.linalg.LinAlgError, ValueError):
            continue
        res = eps_star(plant, K)
        bf = brute_force_eps_star(plant, K @ plant.T, 1e-5, 1e3)
        if np.isinf(bf):
            infinite += 1
            assert res.value == np.inf or res.value > 1e3
        else:
            finite += 1
            assert_allclose(res.value, bf, rtol=SWEEP_RTOL)
        if finite >= 10:
            break
    assert finite >= 10 and infinite >= 1


def test_symmetric_deflated_pencil_agrees_with_full_kronecker_pencil(rng):
    # docs/theory/certificates.md#eps-star literally: eig(M0, -M1) on the n^2 Kronecker pencil, discarding the (n-r)^2
    # roots at 0
    plant = random_plant(rng, 3, 2, 1, 0.01)
    loop = closed_loop_of(plant, slow_lqr_gain(plant, 30.0))
    AF, r, n = loop.AF, loop.r, loop.n
    D0 = np.diag(np.r_[np.ones(r), np.zeros(n - r)])
    D1 = np.eye(n) - D0
    M0 = np.kron(AF, D0) + np.kron(D0, AF)
    M1 = np.kron(AF, D1) + np.kron(D1, AF)
    lam = sla.eig(M0, -M1, right=False)
    lam = lam[np.isfinite(lam)]
    real_pos = np.sort(lam.real[(np.abs(lam.imag) <= 1e-8 * np.abs(lam)) & (lam.real > 1e-8)])
    ours = compute_eps_star(loop).value
    expected = real_pos[0] if real_pos.size else np.inf
    assert_allclose(ours, expected, rtol=1e-7)


def test_infinite_eps_star_on_the_paper_plant():
    # Paper Section 7.1 plant: Kbar keeps the full loop stable for every eps (checked by a sweep)
    plant = load_model("chow-kokotovic")
    Kbar = slow_lqr(plant.system, plant.design.Q, plant.design.R).K
    res = eps_star(plant, Kbar)
    assert res.value == np.inf and res.method == "pencil"
    assert brute_force_eps_star(plant.system, Kbar @ plant.system.T, 1e-4, 1e4) == np.inf


def test_validity_condition_failure_gives_zero():
    # K = [-1, 1] leaves As - Bs K unstable: the loop is unstable for every small eps
    res = eps_star(parasitic_lag(0.01), [[-1.0, 1.0]])
    assert res.value == 0.0 and res.method == "validity-condition" and not res.valid
    assert "not Hurwitz" in res.note


def test_a_loop_singular_to_machine_precision_is_not_hurwitz_for_every_eps():
    # F0 = -0.9 + 0.3 * 0.9 / 0.3 computes as -1.1e-16: the loop is singular at every eps. The validity test
    # counted that -1.1e-16 as a stable mode and certified "Hurwitz for every eps > 0" (eps* = inf).
    from sptoolbox.certify import certify
    from sptoolbox.models import SingularlyPerturbedSystem

    s = SingularlyPerturbedSystem([[-0.9]], [[0.3]], [[0.9]], [[-0.3]], [[1.0]], [[0.0]], eps=0.01)
    res = eps_star(s, [[0.0]])
    assert res.value == 0.0 and not res.valid and "F0 = As - Bs K is not Hurwitz" in res.note
    assert "on the imaginary axis" in res.note
    cert = certify(s, [[0.0]], Q=[[1.0]], R=[[1.0]])
    assert cert.stable is not True and cert.eps_star == 0.0
    assert any(n.startswith("eigenvalues: 1 eigenvalue(s) on the imaginary axis") for n in cert.notes)


def test_full_state_gain_with_zero_fast_part_equals_slow_gain():
    sp = parasitic_lag(0.1)
    K = np.array([[4.0, 1.0]])
    slow = eps_star(sp, K)
    full = eps_star(sp, np.hstack([K, [[0.0]]]))
    assert_allclose(full.value, slow.value, rtol=EXACT_RTOL)
    # a fast-state feedback changes the bound: u = -K y - kz z gives eps s^3 + (1 + kz) s^2 + k2 s + k1
    assert_allclose(eps_star(sp, [[4.0, 1.0, 0.5]]).value, 1.5 * 1.0 / 4.0, rtol=EXACT_RTOL)


def test_sweep_fallback_above_the_pencil_limit():
    sp = parasitic_lag(0.1)
    res = eps_star(sp, [[1.0, np.sqrt(3.0)]], max_pencil_states=2)
    assert res.method == "eigenvalue-sweep" and not res.exact
    assert_allclose(res.value, np.sqrt(3.0), rtol=1e-8)
    assert "max_pencil_states" in res.note
    skipped = eps_star(sp, [[1.0, np.sqrt(3.0)]], max_pencil_states=2, max_sweep_states=2)
    assert skipped.method == "skipped" and skipped.value is None


def test_khalil_bound_is_valid_and_conservative(rng):
    for _ in range(10):
        plant = random_plant(rng, 2, 2, 1, 0.01)
        loop = closed_loop_of(plant, slow_lqr_gain(plant, 10.0))
        kb, es = khalil_bound(loop), compute_eps_star(loop)
        assert kb.value is not None and 0 < kb.value <= es.value
    # parasitic lag: eps_d = sqrt(3) / 10 here, 10 times below the exact sqrt(3)
    kb = khalil_bound(closed_loop_of(parasitic_lag(0.1), [[1.0, np.sqrt(3.0)]]))
    assert kb.value < np.sqrt(3.0) / 5 and "conservative" in kb.note


def test_an_undecidable_loop_gets_neither_an_eps_star_nor_an_infinite_cost():
    # K = [1e17, 0]: stable in exact arithmetic (slow loop -1.163, full loop -1.184), beyond double precision.
    # It was certified eps* = 0 ("not stable for any small eps") with J_on_full = inf ("does not stabilize").
    from sptoolbox.certify import certify

    plant = load_model("chow-kokotovic")
    cert = certify(plant, [[1e17, 0.0]])
    assert cert.stable is None and cert.stable_eigenvalues is None
    assert cert.eps_star is None and "no eps*: double precision cannot decide whether F0 = As - Bs K is Hurwitz" \
        in cert.eps_star_result.note
    assert np.isnan(cert.J_on_full)
    assert cert.to_dict()["J_on_full"] is None
