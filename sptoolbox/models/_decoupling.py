"""Exact slow/fast decoupling of an SP system (Chang transformation).

Kokotovic, Khalil & O'Reilly (1986), *Singular Perturbation Methods in Control*, §2.2;
docs/theory/singular-perturbation.md#chang. ``L`` solves ``A22 L - A21 - eps L (A11 - A12 L) = 0`` and ``H`` solves
``eps (A11 - A12 L) H - H (A22 + eps L A12) + A12 = 0``. In the coordinates

    xs = (I - eps H L) y - eps H z,      xf = z + L y

the system splits into ``xs' = As(eps) xs + Bs(eps) u`` and
``eps xf' = Af(eps) xf + Bf(eps) u`` exactly.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
import scipy.linalg as sla

from ..errors import ComputationError

__all__ = ["ChangDecoupling", "chang_decoupling"]


class _SPBlocks(Protocol):
    """What the decoupling reads of a :class:`~sptoolbox.models.SingularlyPerturbedSystem`.

    A protocol, not the class itself: the class's ``exact_slow`` calls this module, and this module does not
    import the class back (no import cycle).
    """

    A11: np.ndarray
    A12: np.ndarray
    A21: np.ndarray
    A22: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    eps: float

    @property
    def n_slow(self) -> int: ...

    @property
    def n_fast(self) -> int: ...


@dataclass(frozen=True)
class ChangDecoupling:
    """Result of :func:`chang_decoupling`.

    Attributes
    ----------
    L : ndarray of shape (n - r, r)
    H : ndarray of shape (r, n - r)
    As, Bs : ndarray of shape (r, r), (r, m)
        Exact slow model ``As(eps) = A11 - A12 L``, ``Bs(eps) = B1 - H (B2 + eps L B1)``.
    Af, Bf : ndarray of shape (n - r, n - r), (n - r, m)
        Exact fast model (fast time): ``Af = A22 + eps L A12``, ``Bf = B2 + eps L B1``.
    transform : ndarray of shape (n, n)
        ``[xs; xf] = transform @ [y; z]``.
    iterations : int
        Fixed-point iterations used for ``L``.
    """

    L: np.ndarray
    H: np.ndarray
    As: np.ndarray
    Bs: np.ndarray
    Af: np.ndarray
    Bf: np.ndarray
    transform: np.ndarray
    iterations: int


def chang_decoupling(
    system: _SPBlocks, *, tol: float = 1e-13, max_iter: int = 500
) -> ChangDecoupling:
    """Exact slow/fast decoupling of ``system`` at its ``eps``.

    Parameters
    ----------
    system : SingularlyPerturbedSystem
    tol : float
        Relative tolerance on successive ``L`` iterates.
    max_iter : int
        Iteration cap; the fixed point converges for eps below a bound of order
        ``1 / (||A22^-1|| ||A0||)`` (a contraction), so failing to converge means the
        time-scale separation is too weak for the decoupling.

    Returns
    -------
    ChangDecoupling

    Raises
    ------
    ComputationError
        When the fixed-point iteration for ``L`` does not converge.
    """
    A11, A12, A21, A22 = system.A11, system.A12, system.A21, system.A22
    B1, B2, eps = system.B1, system.B2, system.eps
    r, nf = system.n_slow, system.n_fast
    lu = sla.lu_factor(A22)
    L = sla.lu_solve(lu, A21)
    it, converged = 0, False
    # For eps beyond the fixed point's reach the iterates overflow; that is detected below and raised as one
    # ComputationError, not printed as numpy warnings.
    with np.errstate(over="ignore", invalid="ignore"):
        while it < max_iter and not converged:
            it += 1
            L_new = sla.lu_solve(lu, A21 + eps * L @ (A11 - A12 @ L))
            if not np.all(np.isfinite(L_new)):
                break
            converged = bool(np.linalg.norm(L_new - L) <= tol * max(1.0, np.linalg.norm(L_new)))
            L = L_new
        residual = A22 @ L - A21 - eps * L @ (A11 - A12 @ L)
        residual_norm = np.linalg.norm(residual)
    if (
        it > max_iter
        or not np.all(np.isfinite(L))
        or not residual_norm <= 1e-8 * max(1.0, np.linalg.norm(A21))
    ):
        raise ComputationError(
            f"the Chang decoupling equation for L did not converge at eps = {eps:g}: "
            "the time-scale separation is too weak for an exact slow/fast split"
        )
    A0 = A11 - A12 @ L
    Af = A22 + eps * L @ A12
    # eps A0 H - H Af = -A12, i.e. solve_sylvester(a, b, q): a X + X b = q
    H = sla.solve_sylvester(eps * A0, -Af, -A12)
    Bf = B2 + eps * L @ B1
    Bs = B1 - H @ Bf
    transform = np.block([[np.eye(r) - eps * H @ L, -eps * H], [L, np.eye(nf)]])
    return ChangDecoupling(L=L, H=H, As=A0, Bs=Bs, Af=Af, Bf=Bf, transform=transform, iterations=it)
