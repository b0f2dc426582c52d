"""The model-based columns of a gap study on a `kind = "lti"` plant are over x0 ~ N(0, I) in the file's x."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import scipy.linalg as sla
from numpy.testing import assert_allclose

from sptoolbox.models import load_model
from sptoolbox.study._tasks import _references

KUNDUR = Path(__file__).resolve().parents[2] / "examples" / "plants" / "kundur_two_area.json"


def test_reference_columns_in_x():
    data = json.loads(KUNDUR.read_text())
    A, B, T = (np.array(data[k]) for k in ("A", "B", "T"))
    Q, R = (np.array(data["design"][k]) for k in ("Q", "R"))
    P = sla.solve_continuous_are(A, B, T.T @ Q @ T, R)
    plant = load_model(KUNDUR)
    out = _references(plant, ("composite",))
    assert "reference_error" not in out, out.get("reference_error")
    assert_allclose(out["J_full_opt"], np.trace(P), rtol=1e-8)
    s = plant.system.slow()
    Pbar = sla.solve_continuous_are(s.A, s.B, Q, R)
    assert_allclose(out["Jbar"], np.trace(T @ T.T @ Pbar), rtol=1e-8)  # y0 = T x0 has covariance T T'
