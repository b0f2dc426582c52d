"""Q-sizing (paper Theorem 3 and Remark 1): both ends of the q range with their evidence."""

from __future__ import annotations

import json

import numpy as np
import pytest
from certify_plants import second_order_lag, second_order_lag_eps_star
from numpy.testing import assert_allclose

from sptoolbox.certify import q_sizing
from sptoolbox.errors import ModelError

REFINE_RTOL = 1e-3


@pytest.fixture(scope="module")
def lag_sizing():
    grid = np.geomspace(0.01, 1000, 11)
    return q_sizing(
        second_order_lag(0.05),
        Q0=[[1.0]],
        R=[[1.0]],
        K0=[[2.0]],
        q_grid=grid,
        learning_error=0.5,
        refine_rtol=REFINE_RTOL,
    )


def test_lower_end_from_the_learning_error_condition(lag_sizing):
    # lambda_min(q Q0) > lambda_max(R) ||dK||^2 with Q0 = 1, R = 1, ||dK|| = 0.5: q > 0.25
    res = lag_sizing
    assert res.q_low_evidence["binding"] == "theorem3"
    assert_allclose(res.q_low, 0.25, rtol=2 * REFINE_RTOL)
    assert res.q_low >= 0.25  # the reported end satisfies the condition
    assert res.q_low_evidence["inside"]["theorem3_margin"] > 0 > res.q_low_evidence["outside"]["theorem3_margin"]


def test_upper_end_from_eps_star_of_an_intermediate_iterate(lag_sizing):
    res = lag_sizing
    ev = res.q_high_evidence
    assert ev["binding"] == "eps_star" and not ev["at_grid_edge"]
    assert ev["inside"]["min_eps_star"] > 0.05 >= ev["outside"]["min_eps_star"]
    assert ev["outside"]["q"] / ev["inside"]["q"] - 1 <= REFINE_RTOL
    # the binding gain is K_1, the first Kleinman step from K0 = 2, not K0 and not the converged gain
    assert ev["inside"]["weakest_iterate"] == 1
    # independent check: on the exact slow model (scalar As, Bs), K_1 = Bs (q + K0^2) / (2 (Bs K0 - As)),
    # and the Routh bound of the second-order lag reaches eps = 0.05 at k* = 1 + (1 - eps)^2 / eps
    ex = second_order_lag(0.05).exact_slow()
    As, Bs = float(ex.A[0, 0]), float(ex.B[0, 0])
    k_star = 1 + 0.95**2 / 0.05
    assert_allclose(second_order_lag_eps_star(k_star), 0.05, rtol=1e-12)
    q_star = 2 * (Bs * 2.0 - As) * k_star / Bs - 4.0
    assert_allclose(res.q_high, q_star, rtol=2 * REFINE_RTOL)
    assert res.range == (res.q_low, res.q_high)
    # the direct eigenvalue check agrees: every iterate stabilizes the full plant up to q_high, not above
    assert res.direct_range[1] == pytest.approx(res.q_high)


def test_result_object(lag_sizing):
    d = json.loads(json.dumps(lag_sizing.to_dict()))
    assert {"q_low", "q_high", "range", "q_low_evidence", "q_high_evidence", "learning_error", "rows"} <= set(d)
    assert d["q_high_evidence"]["conditions"]["eps_star"]["holds_on"][0][0] == 0.01
    text = str(lag_sizing)
    assert "q_low" in text and "(Thm 3)" in text and "(eps*)" in text


def test_exact_slow_learning_error_model(lag_sizing):
    res = q_sizing(second_order_lag(0.05), Q0=[[1.0]], R=[[1.0]], K0=[[2.0]], q_grid=np.geomspace(0.01, 1000, 7))
    assert res.learning_error.startswith("exact-slow")
    assert res.q_high == pytest.approx(lag_sizing.q_high, rel=2 * REFINE_RTOL)  # same iterates, same upper end
    # the O(eps) learning error is small, so Theorem 3 binds far below the assumed ||dK|| = 0.5 case
    assert res.q_low < lag_sizing.q_low


def test_paper_plant_with_the_papers_learning_error(chow_kokotovic):
    # Paper Section 7.1: the learned K = [3.80, 1.38] is ||K - Kbar|| = 0.89 off; Q0 = the design Q = 10 I
    dK = float(np.linalg.norm(np.array([[3.80, 1.38]]) - np.array([[3.16228, 1.99620]]), 2))
    res = q_sizing(chow_kokotovic, q_grid=np.geomspace(0.01, 100, 9), learning_error=dK)
    assert_allclose(res.q_low, dK**2 / 10.0, rtol=2 * REFINE_RTOL)
    assert res.q_low < 1.0  # the paper's Q = 10 I satisfies the sufficient condition
    assert res.q_high == 100.0 and res.q_high_evidence["at_grid_edge"]  # eps* = inf for this plant's gains


def test_bad_inputs():
    sp = second_order_lag(0.05)
    with pytest.raises(ModelError, match="does not stabilize the slow model"):
        q_sizing(sp, Q0=[[1.0]], R=[[1.0]], K0=[[0.5]])
    with pytest.raises(ModelError, match="learning_error"):
        q_sizing(sp, Q0=[[1.0]], R=[[1.0]], K0=[[2.0]], learning_error="first-order")
    with pytest.raises(ModelError, match="q_grid"):
        q_sizing(sp, Q0=[[1.0]], R=[[1.0]], K0=[[2.0]], q_grid=[-1.0, 1.0])
