"""`judge_sp` (the verdict of `learn --learner slow|full`) on a `kind = "lti"` plant: gains and costs in x.

Independent check in x with scipy alone: the ARE of the file's (A, B) with ``Q_full = T'QT``, ``J = trace(P)``
for ``x0 ~ N(0, I)`` in x (docs/models.md#model-files).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import scipy.linalg as sla
from numpy.testing import assert_allclose

from sptoolbox.experiment._sp import judge_sp
from sptoolbox.models import load_model

KUNDUR = Path(__file__).resolve().parents[2] / "examples" / "plants" / "kundur_two_area.json"
EXACT = dict(rtol=1e-8)


def _in_x():
    data = json.loads(KUNDUR.read_text())
    A, B, T = (np.array(data[k]) for k in ("A", "B", "T"))
    Q, R = (np.array(data["design"][k]) for k in ("Q", "R"))
    return A, B, T, Q, R


def test_full_learner_verdict_in_x():
    A, B, T, Q, R = _in_x()
    P = sla.solve_continuous_are(A, B, T.T @ Q @ T, R)
    Kx = np.linalg.solve(R, B.T @ P)
    plant = load_model(KUNDUR)
    v = judge_sp(plant, "full", Kx)  # the full learner's gain is on x
    assert_allclose(v.reference_K, Kx, rtol=1e-7, atol=1e-9)
    assert v.K_rel_gap < 1e-7
    assert_allclose(v.J_reference, np.trace(P), **EXACT)  # 4.22728 (7.98671 over [y; z] ~ N(0, I))
    assert_allclose(v.J_on_full, np.trace(P), **EXACT)
    assert v.stable
    assert v.extra["J_convention"] == "expected over x0 ~ N(0, I) in the model file's coordinates x"


def test_slow_learner_verdict_costs_in_x():
    A, B, T, Q, R = _in_x()
    plant = load_model(KUNDUR)
    s = plant.system.slow()
    Kbar = np.linalg.solve(R, s.B.T @ sla.solve_continuous_are(s.A, s.B, Q, R))
    v = judge_sp(plant, "slow", Kbar)
    Kx = Kbar @ T  # u = -Kbar y = -Kbar T x
    Acl = A - B @ Kx
    X = sla.solve_continuous_lyapunov(Acl.T, -(T.T @ Q @ T + Kx.T @ R @ Kx))
    assert_allclose(v.J_on_full, np.trace(X), **EXACT)
    assert_allclose(v.J_reference, np.trace(X), rtol=1e-6)
    assert_allclose(v.reference_K, Kbar, rtol=1e-6)


def test_costs_do_not_depend_on_the_gain_coordinates():
    plant = load_model(KUNDUR)
    K_sp = np.random.default_rng(3).normal(scale=0.1, size=(4, 8)) + judge_sp(plant, "full", np.zeros((4, 8)),
                                                                                in_x=False).reference_K
    on_sp = judge_sp(plant, "full", K_sp, in_x=False)
    on_x = judge_sp(plant, "full", plant.gain_to_original(K_sp))
    assert_allclose(on_x.J_on_full, on_sp.J_on_full, rtol=1e-9)
    assert_allclose(on_x.reference_K, plant.gain_to_original(on_sp.reference_K), rtol=1e-9, atol=1e-12)
