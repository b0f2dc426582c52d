"""certify(): the verdict, the numbers and the result object (paper Section 7.1 and analytic plants)."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest
from certify_plants import parasitic_lag
from numpy.testing import assert_allclose

from sptoolbox.certify import Certificate, certify
from sptoolbox.errors import DimensionError, ModelError
from sptoolbox.reference import full_lqr, slow_lqr

REQUIRED_KEYS = {
    "stable",
    "decay_rate",
    "eps_star",
    "eps_bar_lmi",
    "J_bound",
    "J_on_full",
    "solver",
    "status",
    "method",
    "eps_star_method",
    "eigenvalues",
    "max_real_eig",
    "stable_eigenvalues",
    "eps_khalil",
    "eps_khalil_note",
    "suboptimality_vs_Jbar",
    "suboptimality_vs_full",
    "proven",
    "statuses",
}


@pytest.fixture
def kbar_certificate(chow_kokotovic):
    d = chow_kokotovic.design
    Kbar = slow_lqr(chow_kokotovic.system, d.Q, d.R).K
    return certify(chow_kokotovic, Kbar)


def test_paper_plant_kbar_is_stable_with_its_cost(kbar_certificate):
    # Paper Section 7.1 (docs/theory/singular-perturbation.md#paper-plant): Kbar = [3.16228, 1.99620], Jbar = 7.29505,
    # Kbar on the full plant 7.7845
    c = kbar_certificate
    assert c.stable is True and c.status == "optimal" and c.method == "lmi" and c.gain_kind == "slow"
    assert c.stable_eigenvalues is True and c.decay.check["verified"]
    assert_allclose(c.K, [[3.16228, 1.99620]], atol=5e-6)
    assert_allclose(c.J_on_full, 7.7845, atol=5e-5)
    assert_allclose(c.J_slow, 7.29505, atol=5e-6)
    assert_allclose(c.suboptimality_vs_Jbar, 7.7845 / 7.29505 - 1, atol=1e-5)
    assert c.J_full <= c.J_on_full and 0 <= c.suboptimality_vs_full < c.suboptimality_vs_Jbar
    assert c.eps_star == np.inf and c.eps_star_method == "pencil"
    assert c.eps_bar_lmi >= c.eps  # the LMI proves every eps up to the plant's and beyond
    assert c.J_on_full <= c.J_bound <= 1.01 * c.J_on_full
    assert 0 < c.eps_khalil < c.eps_bar_lmi
    assert c.decay_rate <= -c.max_real_eig


def test_result_is_frozen_printable_and_json(kbar_certificate):
    c = kbar_certificate
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.stable = False
    text = str(c)
    assert "STABLE" in text and "eps* (pencil)" in text and "conservative" in text and "7.78446" in text
    assert "stable=True" in repr(c)
    d = json.loads(json.dumps(c.to_dict(), allow_nan=False))  # strict JSON: inf is a string
    assert REQUIRED_KEYS <= set(d)
    assert d["eps_star"] == "inf" and d["solver"].startswith("CLARABEL") and d["eps_khalil_note"].startswith("conserv")
    assert {"claim", "eps_range", "method", "margin", "verified"} <= set(d["proven"][0])
    assert all(p["verified"] for p in d["proven"])
    assert "P" in d and "P" not in c.to_dict(matrices=False)


def test_slow_stabilizing_gain_that_destabilizes_the_full_plant():
    # K = [100, 5] stabilizes the slow model (s^2 + 5 s + 100) but eps* = 5/100 = 0.05 < eps = 0.1
    c = certify(parasitic_lag(0.1), [[100.0, 5.0]])
    assert c.stable is False and c.status == "infeasible" and c.stable_eigenvalues is False
    assert_allclose(c.eps_star, 0.05, rtol=1e-8)
    assert c.eps_star < c.eps
    assert c.J_on_full == np.inf and c.decay_rate is None and c.J_bound is None
    assert c.eps_bar_lmi is not None and c.eps_bar_lmi <= c.eps_star
    assert "UNSTABLE" in str(c)
    assert json.loads(json.dumps(c.to_dict()))["J_on_full"] == "inf"


def test_sanity_case_certificate():
    c = certify(parasitic_lag(0.1), [[1.0, np.sqrt(3.0)]])
    assert c.stable is True
    assert_allclose(c.eps_star, np.sqrt(3.0), rtol=1e-8)
    assert 0.99 * np.sqrt(3.0) <= c.eps_bar_lmi <= np.sqrt(3.0)
    assert c.eps_khalil < c.eps_star / 5  # Khalil's bound: valid but conservative


def test_eps_override_and_plant_versus_system(chow_kokotovic):
    d = chow_kokotovic.design
    Kbar = slow_lqr(chow_kokotovic.system, d.Q, d.R).K
    a = certify(chow_kokotovic, Kbar, eps=0.001)
    b = certify(chow_kokotovic.system.with_eps(0.001), Kbar, Q=d.Q, R=d.R, x0=d.x0)
    assert a.eps == b.eps == 0.001
    assert_allclose(a.J_on_full, b.J_on_full, rtol=1e-12)
    assert a.J_on_full < 7.7845  # closer to Jbar = 7.29505 at smaller eps (Theorem 2)


def test_full_state_gain(chow_kokotovic):
    s, d = chow_kokotovic.system, chow_kokotovic.design
    K_full = full_lqr(s, d.Q_full, d.R, x0=d.x0).K
    c = certify(chow_kokotovic, K_full)
    assert c.gain_kind == "full" and c.stable is True
    assert_allclose(c.J_on_full, c.J_full, rtol=1e-9)  # the full optimum costs the full optimum
    # a slow gain padded with zeros and flagged "full" gives the same verdict and eps*
    K = slow_lqr(s, d.Q, d.R).K
    padded = certify(chow_kokotovic, np.hstack([K, np.zeros((1, 2))]), gain="full", lmi=False)
    assert padded.gain_kind == "full" and padded.eps_star == np.inf


def test_bad_gains_are_rejected(chow_kokotovic):
    with pytest.raises(DimensionError, match=r"expected \(1, 2\).*or \(1, 4\)"):
        certify(chow_kokotovic, [[1.0, 2.0, 3.0]])
    with pytest.raises(DimensionError):
        certify(chow_kokotovic, [[1.0, 2.0]], gain="full")
    with pytest.raises(ModelError):
        certify(chow_kokotovic, [[np.nan, 1.0]])
    with pytest.raises(ModelError):
        certify(chow_kokotovic, [[1.0, 2.0]], gain="sideways")


def test_lmi_off_and_size_limit_fall_back_to_lyapunov():
    sp = parasitic_lag(0.1)
    for kwargs in ({"lmi": False}, {"max_lmi_states": 2}):
        c = certify(sp, [[1.0, np.sqrt(3.0)]], **kwargs)
        assert c.method == "lyapunov-equation" and c.status == "solved" and c.stable is True
        assert c.eps_bar_lmi is None and c.to_dict()["eps_bar_method"] == "skipped"
        assert any("Lyapunov equation" in n for n in c.notes)
    c = certify(sp, [[1.0, np.sqrt(3.0)]], max_pencil_states=2, lmi=False)
    assert c.eps_star_method == "eigenvalue-sweep" and not c.eps_star_result.exact
    bad = certify(sp, [[100.0, 5.0]], lmi=False)
    assert bad.stable is False and bad.status == "infeasible"


def test_time_budget_is_respected():
    c = certify(parasitic_lag(0.1), [[1.0, np.sqrt(3.0)]], time_limit=1e-9)
    # the first solve still runs (with the solver's minimum time limit); nothing hangs and nothing is invented:
    # the budget shows in the certificate, and any verdict is backed by the eigenvalue cross-check
    d = c.to_dict()
    assert c.stable in (True, None)
    assert c.stable is None or d["stable_eigenvalues"] is True
    assert d["statuses"]["eps_bar"] == "time_limit"
    assert any("time budget used up" in note for note in d["notes"])


def test_import_does_not_import_cvxpy():
    code = "import sys, sptoolbox.certify; print('cvxpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_certificate_is_exported():
    import sptoolbox.certify as sc

    assert sc.Certificate is Certificate and "certify" in sc.__all__


def test_lti_plant_costs_over_x0_in_x_whatever_the_gain_coordinates():
    """certify(plant, K) keeps K on [y; z] (in_x=True reads it on x); the costs are over x0 ~ N(0, I) in x."""
    from pathlib import Path

    from sptoolbox.models import load_model

    plant = load_model(Path(__file__).resolve().parents[2] / "examples" / "plants" / "kundur_two_area.json")
    s, d = plant.system, plant.design
    sol = full_lqr(s, d.Q_full, d.R_full, S0=plant.initial_covariance)
    on_sp = certify(plant, sol.K, lmi=False)
    on_x = certify(plant, plant.gain_to_original(sol.K), lmi=False, in_x=True)
    for cert in (on_sp, on_x):
        assert_allclose(cert.J_on_full, sol.J, rtol=1e-9)
        assert_allclose(cert.J_full, sol.J, rtol=1e-9)
    assert on_sp.to_dict()["state_coordinates"] == "[y; z]"
    assert_allclose(on_sp.to_dict()["K_full"], sol.K, rtol=1e-12)
    assert on_x.to_dict()["state_coordinates"] == "x"
    assert_allclose(on_x.to_dict()["K_full"], plant.gain_to_original(sol.K), rtol=1e-10, atol=1e-12)
    assert_allclose(on_x.K_full, sol.K, rtol=1e-10, atol=1e-12)


def test_the_eps_bar_cover_decides_when_the_decay_certificate_at_eps_fails(monkeypatch):
    # A stiff loop (eps 6e-8) had its eps_bar cover proven over (0, 0.041] while the decay-rate LMI at eps failed
    # its re-check: "NO VERDICT" although a re-checked certificate held eps.
    import sptoolbox.certify._certify as cc
    from sptoolbox.certify._decay import DecayRate
    from sptoolbox.models import load_model
    from sptoolbox.reference import slow_lqr

    def unverified(loop, **kwargs):
        return DecayRate(value=None, status="unverified", method="lmi", eps=loop.system.eps, alpha_eig=0.5)

    plant = load_model("chow-kokotovic")
    Kbar = slow_lqr(plant.system, plant.design.Q, plant.design.R).K
    monkeypatch.setattr(cc, "decay_rate_lmi", unverified)
    cert = certify(plant, Kbar, rtol=1e-2, max_pieces=2)
    assert cert.stable is True and cert.status == "eps_bar"
    assert cert.eps_bar_lmi >= plant.system.eps
    assert any(n.startswith("verdict from the eps_bar certificate, which covers eps = 0.01") for n in cert.notes)
    # An eps outside the cover gets no such verdict.
    cert = certify(plant, Kbar, rtol=1e-2, max_pieces=2, eps=2e3)
    assert cert.stable is None or cert.status != "eps_bar"
