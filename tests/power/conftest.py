"""Swing networks for the power tests (no ANDES needed)."""

from __future__ import annotations

import numpy as np
import pytest

from sptoolbox.power import SwingNetwork


def _two_area(eps: float = 0.05, lossy: float = 0.0) -> SwingNetwork:
    """Four machines, {G1, G2} and {G3, G4} tightly coupled inside, eps between; optional asymmetry (losses)."""
    W = np.array([[0, 10, eps, 0], [10, 0, 0, eps], [eps, 0, 0, 8], [0, eps, 8, 0]], dtype=float)
    W = W * (1 + lossy * np.triu(np.ones((4, 4)), 1))  # one direction stronger
    K = np.diag(W.sum(axis=1)) - W
    return SwingNetwork(M=[2.0, 3.0, 1.0, 1.5], D=[0.2, 0.3, 0.1, 0.15], K=K, omega_s=10.0)


@pytest.fixture
def two_area():
    """A factory ``two_area(eps=0.05, lossy=0.0)`` of the four-machine two-area swing network."""
    return _two_area
