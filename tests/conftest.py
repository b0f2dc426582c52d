"""Shared fixtures: the paper's Section 7.1 plant and random SP systems."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import settings

from sptoolbox.models import SingularlyPerturbedSystem, load_model

# A CI profile that keeps property-based tests within the time budget.
settings.register_profile("ci", max_examples=30, deadline=None)
settings.register_profile("dev", max_examples=60, deadline=None)
settings.load_profile("ci")


@pytest.fixture
def chow_kokotovic():
    """Paper Section 7.1: Chow & Kokotovic (1976) plant, eps = 0.01, Q = 10 I2, R = 1, x0 = [1, 2, 1, 0]."""
    return load_model("chow-kokotovic")


def random_sp_system(
    rng: np.random.Generator, r: int, nf: int, m: int, eps: float
) -> SingularlyPerturbedSystem:
    """A random SP system whose fast block is comfortably Hurwitz."""
    A22 = rng.normal(size=(nf, nf))
    A22 = A22 - (np.max(np.linalg.eigvals(A22).real) + 0.5 + rng.uniform()) * np.eye(nf)
    return SingularlyPerturbedSystem(
        A11=rng.normal(size=(r, r)),
        A12=rng.normal(size=(r, nf)),
        A21=rng.normal(size=(nf, r)),
        A22=A22,
        B1=rng.normal(size=(r, m)),
        B2=rng.normal(size=(nf, m)),
        eps=eps,
    )
