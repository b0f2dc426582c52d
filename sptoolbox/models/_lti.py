"""Plain continuous-time LTI plant ``x' = A x + B u``, ``q = C x``."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._checks import as_matrix, check_shape, check_square

__all__ = ["LTISystem", "from_statespace"]


@dataclass(frozen=True, eq=False)
class LTISystem:
    """Continuous-time LTI system ``x' = A x + B u``, ``q = C x``.

    Parameters
    ----------
    A : array_like of shape (n, n)
    B : array_like of shape (n, m)
    C : array_like of shape (p, n), optional
        Output matrix; ``None`` when no output is modelled.

    Examples
    --------
    >>> sys = LTISystem([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]])
    >>> sys.n_states, sys.n_inputs
    (2, 1)
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray | None = field(default=None)

    def __post_init__(self) -> None:
        A = as_matrix(self.A, "A")
        check_square(A, "A")
        n = A.shape[0]
        B = as_matrix(self.B, "B")
        check_shape(B, (n, B.shape[1]), "B", f"B needs one row per state of A, {n}")
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", B)
        if self.C is not None:
            C = as_matrix(self.C, "C")
            check_shape(C, (C.shape[0], n), "C", f"C needs one column per state of A, {n}")
            object.__setattr__(self, "C", C)

    @property
    def n_states(self) -> int:
        """Number of states n."""
        return self.A.shape[0]

    @property
    def n_inputs(self) -> int:
        """Number of inputs m."""
        return self.B.shape[1]

    @property
    def n_outputs(self) -> int:
        """Number of outputs p (0 without ``C``)."""
        return 0 if self.C is None else self.C.shape[0]

    def poles(self) -> np.ndarray:
        """Eigenvalues of ``A``, shape (n,)."""
        return np.linalg.eigvals(self.A)

    def to_statespace(self) -> Any:
        """Return a python-control ``StateSpace`` (``C`` defaults to the identity, ``D`` to zero)."""
        import control  # lazy: python-control takes ~0.6 s to import

        C = np.eye(self.n_states) if self.C is None else self.C
        return control.ss(self.A, self.B, C, np.zeros((C.shape[0], self.n_inputs)))

    def __repr__(self) -> str:
        return f"LTISystem(n_states={self.n_states}, n_inputs={self.n_inputs}, n_outputs={self.n_outputs})"


def from_statespace(sys: Any) -> LTISystem:
    """Convert a continuous-time python-control ``StateSpace`` to :class:`LTISystem`.

    The feedthrough ``D`` must be zero (the theory has none).
    """
    from ..errors import ModelError

    dt = getattr(sys, "dt", 0)
    if dt not in (0, None):
        raise ModelError(f"only continuous-time systems are supported; the StateSpace has dt = {dt}")
    D = np.asarray(sys.D, dtype=float)
    if D.size and np.any(D != 0):
        raise ModelError("the StateSpace has a non-zero feedthrough D; sptoolbox models have D = 0")
    return LTISystem(np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C))
