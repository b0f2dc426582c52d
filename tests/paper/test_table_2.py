"""Table 2 (paper Section 7.3, network25): the observer-based designs, each with its status; the measured reason
why the full-dimensional one fails to learn from the estimate as the paper explores, and the shaped exploration
with which it learns; every design that learns run with the observer in the loop."""

from __future__ import annotations

import pytest

from sptoolbox.paper import table_2


@pytest.fixture(scope="module")
def table():
    return table_2(return_runs=True)


def test_every_design_has_a_status(table):
    out, runs = table
    assert {out[k]["status"] for k in ("full", "full_shaped", "reduced")} <= {"ok", "failed"}
    assert out["reduced"]["status"] == "ok" and out["reduced"]["stable"]
    assert out["reduced"]["K_rel_gap"] < 0.05  # measured 0.77 % from the aggregate Kbar
    assert set(runs) == {"full", "full_shaped", "reduced"}
    assert out["full"]["within_cluster_gain"] == 1.0 and out["full_shaped"]["within_cluster_gain"] == 20.0


@pytest.mark.parametrize("design", ["full_shaped", "reduced"])
def test_both_learned_designs_are_stable_with_the_observer_in_the_loop(table, design):
    # The target on network25: both output-feedback designs learn, and their observer loops are stable.
    out, runs = table
    row = out[design]
    assert row["status"] == "ok" and row["stable"] is True
    loop = row["closed_loop"]
    assert loop["stable"] is True and loop["failure"] is None
    assert 0 <= loop["J_rel_gap"] < 0.1  # measured +3.6 % (full, shaped) and +3.4 % (reduced)
    assert runs[design].closed_loop is not None
    # The CPU column leaves the loop's simulation out
    assert row["cpu_s"] > 0 and runs[design].timings["closed_loop_cpu_s"] > 0


def test_the_shaped_full_design_learns_a_near_optimal_gain(table):
    out, _ = table
    shaped = out["full_shaped"]
    # Far from the LQR gain (measured 49 %) but close in cost: the within-cluster part of K matters little
    assert shaped["J_ratio"] < 1.05
    assert shaped["n_intervals"] == 24000 and shaped["exploration_time_s"] == pytest.approx(240.0)
    # Whether its own data support it is reported, not assumed (the report marks it FRAGILE when not)
    assert isinstance(shaped["trustworthy"], bool) and shaped["uncertainty"]["n_blocks"] > 1
    # What the shaping buys: a better conditioned data matrix than the unshaped record's, even on the true state
    if out["full"]["diagnosis"] is not None:
        assert shaped["condition"] < out["full"]["diagnosis"]["true_state_condition"]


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
