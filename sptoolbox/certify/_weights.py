"""Design weights for a certificate: explicit arguments first, then the plant's design table, then identity."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._core._checks import check_length
from ..models import Plant, SingularlyPerturbedSystem
from ..models._checks import weight_matrix

__all__ = ["Weights", "resolve_weights"]


@dataclass(frozen=True, eq=False)
class Weights:
    """Resolved weights.

    Attributes
    ----------
    Q : ndarray of shape (r, r)
        Slow-state weight (for Jbar).
    R : ndarray of shape (m, m)
    Q_full : ndarray of shape (n, n)
        Weight of the cost on the full plant (``T' Q T`` unless given).
    x0 : ndarray of shape (n,) or None
    S0 : ndarray of shape (n, n)
        ``x0 x0'``, or without ``x0`` the covariance on ``[y; z]`` of ``x0 ~ N(0, I)`` in the model file's
        coordinates (``Tcal Tcal'`` for a ``kind = "lti"`` plant, :attr:`Plant.initial_covariance`; the identity
        for an explicit SP plant or a bare system).
    defaulted : tuple of str
        Which of Q, R took the identity default.
    convention : str
        :attr:`initial_state` in full words, naming the coordinates (the ``J_convention`` of the outputs).
    """

    Q: np.ndarray
    R: np.ndarray
    Q_full: np.ndarray
    x0: np.ndarray | None
    S0: np.ndarray
    defaulted: tuple[str, ...]
    convention: str = ""

    @property
    def initial_state(self) -> str:
        """How the costs treat the initial state."""
        return "x0" if self.x0 is not None else "expected over x0 ~ N(0, I)"


def resolve_weights(
    system: SingularlyPerturbedSystem,
    plant: Plant | None,
    *,
    Q: Any = None,
    R: Any = None,
    x0: Any = None,
    Q_full: Any = None,
) -> Weights:
    """Fill in the weights of a certificate (see :class:`Weights`)."""
    r, n, m = system.n_slow, system.n_states, system.n_inputs
    design = plant.design if plant is not None else None
    defaulted = []
    if Q is None and design is not None:
        Q_ = design.Q
        if Q_full is None:
            Q_full = design.Q_full
    elif Q is None:
        Q_, defaulted = np.eye(r), ["Q"]
    else:
        Q_ = weight_matrix(Q, r, "Q", definite=False)
    if R is None and design is not None:
        R_ = design.R
    elif R is None:
        R_ = np.eye(m)
        defaulted.append("R")
    else:
        R_ = weight_matrix(R, m, "R", definite=True)
    T = system.T
    Qf = T.T @ Q_ @ T if Q_full is None else weight_matrix(Q_full, n, "Q_full", definite=False)
    given_x0 = x0 is not None
    if x0 is None and design is not None:
        x0 = design.x0
    if x0 is not None:
        x0 = np.asarray(x0, dtype=float).ravel()
        check_length(x0, n, "x0")
        S0 = np.outer(x0, x0)
        convention = "from the given x0 (on [y; z])" if given_x0 or plant is None else plant.cost_convention
    elif plant is not None:
        # x0 ~ N(0, I) in the model file's coordinates: the original x of a kind = "lti" file
        S0, convention = plant.transform @ plant.transform.T, plant.cost_convention
    else:
        S0, convention = np.eye(n), "expected over x0 ~ N(0, I) on [y; z]"
    return Weights(Q=Q_, R=R_, Q_full=Qf, x0=x0, S0=S0, defaulted=tuple(defaulted), convention=convention)
