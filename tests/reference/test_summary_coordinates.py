"""Costs and gains of a `kind = "lti"` plant are in the model file's coordinates x (docs/models.md#model-files).

Each number is checked against an independent computation in x with scipy alone: the ARE of (A, B) with the
weights of the file, ``J = trace(P)`` for ``x0 ~ N(0, I)`` in x. Internally the toolbox works on ``[y; z] = Tcal x``,
whose covariance is then ``Tcal Tcal'`` (not the identity).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
from numpy.testing import assert_allclose

from sptoolbox.models import load_model, parse_model
from sptoolbox.reference import reference_summary

KUNDUR = Path(__file__).resolve().parents[2] / "examples" / "plants" / "kundur_two_area.json"
EXACT = dict(rtol=1e-8)  # two Riccati/Lyapunov solves of the same problem in two coordinate systems


def _x_cost(A, B, K, Q, R):
    """Cost of u = -K x on x' = A x + B u for x0 ~ N(0, I): trace of the closed-loop Lyapunov solution."""
    Acl = A - B @ K
    X = sla.solve_continuous_lyapunov(Acl.T, -(Q + K.T @ R @ K))
    return float(np.trace(X))


def _scrambled_n_slow_file():
    """The Section 7.1 plant in scrambled coordinates x = S [y; z], split by n_slow, no x0, Q_full = I in x."""
    sp = load_model("chow-kokotovic").system.full()
    rng = np.random.default_rng(7)
    S = np.eye(4) + 0.3 * rng.normal(size=(4, 4))
    return {"kind": "lti", "A": (S @ sp.A @ np.linalg.inv(S)).tolist(), "B": (S @ sp.B).tolist(), "n_slow": 2,
            "design": {"Q": 10.0, "R": 1.0, "K0": [[1.0, 0.0]], "Q_full": 1.0}}


def test_kundur_full_lqr_cost_is_over_x0_in_x():
    data = json.loads(KUNDUR.read_text())
    A, B, T = (np.array(data[k]) for k in ("A", "B", "T"))
    Q, R = (np.array(data["design"][k]) for k in ("Q", "R"))
    Qx = T.T @ Q @ T  # the default Q_full, in x
    P = sla.solve_continuous_are(A, B, Qx, R)
    Kx = np.linalg.solve(R, B.T @ P)

    plant = load_model(KUNDUR)
    summary = reference_summary(plant)
    out = summary.to_dict()
    # Measured: 4.22728 in x; 7.98671 when [y; z] ~ N(0, I) was (wrongly) used.
    assert_allclose(summary.full.J, np.trace(P), **EXACT)
    assert_allclose(out["J_full"], 4.22728, rtol=1e-5)
    assert_allclose(out["K_full"], Kx, rtol=1e-7, atol=1e-9)
    # the slow design and the composite controller, judged in x with the same weights
    Kbar = np.array(out["K_slow"])
    assert_allclose(out["J_slow_on_full"], _x_cost(A, B, Kbar @ T, Qx, R), **EXACT)  # weight T'(Q + K'RK)T
    assert_allclose(out["J_composite"], _x_cost(A, B, np.array(out["K_composite"]), Qx, R), **EXACT)
    # Jbar = E[y0' Pbar y0] with y0 = T x0: trace(T T' Pbar)
    assert_allclose(out["J_slow"], np.trace(T @ T.T @ np.array(out["P_slow"])), **EXACT)
    assert out["J_convention"] == "expected over x0 ~ N(0, I) in the model file's coordinates x"
    assert out["cost_initial_state"] == "expected over x0 ~ N(0, I)"  # the key users already read, unchanged


def test_n_slow_plant_full_lqr_cost_is_over_x0_in_x():
    data = _scrambled_n_slow_file()
    A, B = np.array(data["A"]), np.array(data["B"])
    P = sla.solve_continuous_are(A, B, np.eye(4), np.eye(1))
    out = reference_summary(parse_model(data, source="scrambled.json")).to_dict()
    assert_allclose(out["J_full"], np.trace(P), **EXACT)
    assert_allclose(out["K_full"], B.T @ P, rtol=1e-7, atol=1e-9)


def test_an_x0_of_the_file_is_in_x():
    data = json.loads(KUNDUR.read_text())
    x0 = np.arange(1.0, 9.0) / 8
    data["design"]["x0"] = x0.tolist()
    A, B, T = (np.array(data[k]) for k in ("A", "B", "T"))
    Q, R = (np.array(data["design"][k]) for k in ("Q", "R"))
    P = sla.solve_continuous_are(A, B, T.T @ Q @ T, R)
    plant = parse_model(data, source="kundur_x0.json")
    out = reference_summary(plant).to_dict()
    assert_allclose(out["J_full"], x0 @ P @ x0, **EXACT)
    assert_allclose(out["x0"], x0, rtol=1e-12)
    assert out["J_convention"] == "from the model file's x0 (in its coordinates x)"
    assert plant.initial_covariance is None


def test_sp_plant_convention_is_its_own_coordinates():
    plant = load_model("chow-kokotovic")
    out = reference_summary(plant).to_dict()
    assert out["J_convention"] == "from the model file's x0 (in its coordinates [y; z])"
    data = {k: v for k, v in plant.raw.items()}
    data["design"] = {k: v for k, v in data["design"].items() if k != "x0"}
    no_x0 = parse_model(data, source="ck.toml")
    assert_allclose(no_x0.initial_covariance, np.eye(4))
    assert reference_summary(no_x0).to_dict()["J_convention"] == (
        "expected over x0 ~ N(0, I) in the model file's coordinates [y; z]")


@pytest.mark.parametrize("make", [lambda: load_model(KUNDUR), lambda: parse_model(_scrambled_n_slow_file())],
                         ids=["T", "n_slow"])
def test_gain_round_trip_between_x_and_sp(make):
    plant = make()
    K = np.random.default_rng(0).normal(size=(plant.system.n_inputs, plant.system.n_states))
    assert_allclose(plant.gain_to_original(plant.gain_from_original(K)), K, rtol=1e-10, atol=1e-12)
    Tcal = plant.transform
    assert_allclose(plant.initial_covariance, Tcal @ Tcal.T, rtol=1e-12)
