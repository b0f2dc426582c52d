"""Table 2 (paper Section 7.3, network25): both observer-based designs, each with its status, and the measured
reason why the full-dimensional one fails to learn from the estimate."""

from __future__ import annotations

import pytest

from sptoolbox.paper import table_2


@pytest.fixture(scope="module")
def table():
    return table_2(return_runs=True)


def test_both_designs_have_a_status(table):
    out, runs = table
    assert {out["full"]["status"], out["reduced"]["status"]} <= {"ok", "failed"}
    assert out["reduced"]["status"] == "ok" and out["reduced"]["stable"]
    assert out["reduced"]["K_rel_gap"] < 0.05  # measured 0.77 % from the aggregate Kbar
    assert set(runs) == {"full", "reduced"}


def test_the_full_design_fails_for_a_measured_reason(table):
    out, runs = table
    full = out["full"]
    if full["status"] == "ok":  # should the design ever learn, the diagnosis has nothing to explain
        assert full["diagnosis"] is None
        return
    d = full["diagnosis"]
    # The record is not at fault: with the true state the same data give the full LQR
    assert d["true_state_K_rel_gap"] < 1e-3
    # The behaviour gain is not at fault: the true P_0 (cost of K0 on the plant) is positive definite
    assert d["P0_min_eig_true"] > 0 > d["P0_min_eig_estimate"]
    # The estimate is: its error is far above what this design tolerates (measured 2 % vs 0.008 %)
    assert 0 < d["tolerated_error_relative"] < d["error_relative"] / 10
    assert d["alphas_tried"] and d["tolerated_error_relative"] == pytest.approx(
        d["alphas_tried"][-1] * d["error_relative"])
    # What the figure of the failed design is drawn from
    failed = runs["full"]
    assert failed["observer"].x_hat_.shape == failed["trajectory"].x.shape and failed["discard"] > 0
