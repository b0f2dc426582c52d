"""The coordinates of a slow/fast split of a generic LTI plant (paper Assumption 1).

This module holds the arithmetic only (which subspace is slow, the change of coordinates, eps); the plant in the
new coordinates is built by :meth:`sptoolbox.models.SingularlyPerturbedSystem.from_lti`, so that neither module
imports the other's caller. See docs/theory/singular-perturbation.md#generic-lti.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import scipy.linalg as sla

from ..errors import DimensionError, ModelError
from ._checks import as_matrix, check_eps, check_shape
from ._lti import LTISystem, from_statespace

__all__ = ["Split", "as_lti", "split_coordinates"]


class Split(NamedTuple):
    """The coordinates ``[y; z] = [T; G] x`` of a split and the plant's blocks in them.

    ``Ah``, ``Bh``, ``Ch`` are ``Tcal A Tcal^-1``, ``Tcal B``, ``C Tcal^-1`` (``Ch`` None without ``C``), unscaled.
    """

    T: np.ndarray
    G: np.ndarray
    Ah: np.ndarray
    Bh: np.ndarray
    Ch: np.ndarray | None
    eps: float
    eps_estimate: float
    gap: float
    slow_eigenvalues: np.ndarray
    fast_eigenvalues: np.ndarray


def as_lti(A: Any, B: Any, C: Any) -> LTISystem:
    """``A`` as an :class:`LTISystem`: an LTISystem, a python-control ``StateSpace``, or a matrix with ``B``."""
    if isinstance(A, LTISystem):
        return A
    if hasattr(A, "A") and hasattr(A, "B") and hasattr(A, "D"):  # python-control StateSpace
        return from_statespace(A)
    if B is None:
        raise ModelError("decompose needs B (or an LTISystem / StateSpace as first argument)")
    return LTISystem(A, B, C)


def split_coordinates(
    lti: LTISystem,
    *,
    n_slow: int | None,
    T: Any,
    G: Any,
    eps: float | None,
    min_gap: float,
) -> Split:
    """The split of ``lti`` as :func:`sptoolbox.models.decompose` documents it (same parameters)."""
    A_, B_, C_ = lti.A, lti.B, lti.C
    n = lti.n_states
    lam = np.linalg.eigvals(A_)
    mods = np.sort(np.abs(lam))
    if T is None:
        if G is not None:
            raise ModelError("G can only be given together with T")
        if n_slow is None:
            raise ModelError("decompose needs n_slow (the number of slow states) or T")
        r = int(n_slow)
        if not 1 <= r < n:
            raise ModelError(f"n_slow must be between 1 and n - 1 = {n - 1}; found {n_slow}")
        lo, hi = mods[r - 1], mods[r]
        gap = np.inf if lo == 0 else hi / lo
        if not gap >= min_gap:
            raise ModelError(
                f"no eigenvalue gap at n_slow = {r}: |lambda_{r}| = {lo:.6g} and |lambda_{r + 1}| = {hi:.6g} "
                f"(ratio {gap:.3g}, need >= {min_gap:g}); choose another n_slow"
            )
        threshold = np.sqrt(lo * hi) if lo > 0 else 0.5 * hi
        _, Z, sdim = sla.schur(A_, output="real", sort=lambda re, im: abs(complex(re, im)) < threshold)
        if sdim != r:  # pragma: no cover - guarded by the gap test above
            raise ModelError(f"the ordered Schur form put {sdim} eigenvalues in the slow block; expected {r}")
        T_ = Z[:, :r].T.copy()
        G_ = Z[:, r:].T.copy()
    else:
        T_ = as_matrix(T, "T")
        r = T_.shape[0]
        check_shape(T_, (r, n), "T", f"one column per state, n = {n}")
        if not 1 <= r < n:
            raise ModelError(f"T must have between 1 and n - 1 = {n - 1} rows; found {r}")
        if G is None:
            G_ = sla.null_space(T_).T
        else:
            G_ = as_matrix(G, "G")
            check_shape(G_, (n - r, n), "G", "n - r rows, one column per state")
        lo, hi = mods[r - 1], mods[r]
        gap = np.inf if lo == 0 else hi / lo
    Tcal = np.vstack([T_, G_])
    if np.linalg.cond(Tcal) > 1e12:
        raise DimensionError(
            "[T; G] is singular (condition > 1e12): T and G must together span the state space"
        )
    eps_estimate = float(lo / hi) if hi > 0 else np.inf
    if eps is None:
        # All-zero slow eigenvalues give no ratio: put the fast rates at unit modulus instead.
        eps_used = eps_estimate if lo > 0 else float(1.0 / hi)
    else:
        eps_used = check_eps(eps)
    Tinv = np.linalg.inv(Tcal)
    order = np.argsort(np.abs(lam), kind="stable")
    return Split(
        T=T_,
        G=G_,
        Ah=Tcal @ A_ @ Tinv,
        Bh=Tcal @ B_,
        Ch=None if C_ is None else C_ @ Tinv,
        eps=eps_used,
        eps_estimate=eps_estimate,
        gap=float(gap),
        slow_eigenvalues=lam[order[:r]],
        fast_eigenvalues=lam[order[r:]],
    )
