"""The coordinates of a slow/fast split of a generic LTI plant (paper Assumption 1).

This module holds the arithmetic only (which subspace is slow, the change of coordinates, eps); the plant in the
new coordinates is built by :meth:`sptoolbox.models.SingularlyPerturbedSystem.from_lti`, so that neither module
imports the other's caller. See docs/theory/singular-perturbation.md#generic-lti.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import scipy.linalg as sla

from .._core._checks import is_hurwitz, unstable_modes
from .._core._warn import warn
from ..errors import AssumptionError, DimensionError, ModelError, WeakSeparationWarning
from ._checks import as_matrix, check_eps, check_shape
from ._lti import LTISystem, from_statespace

__all__ = ["SLOW_MODE_MISMATCH", "Split", "WEAK_EPS", "as_lti", "slow_mode_mismatch", "split_coordinates"]

#: From this eps on (the slow model's fastest rate over the fast block's slowest), a split warns
#: (:class:`~sptoolbox.errors.WeakSeparationWarning`): the reduced design then has no O(eps) guarantee.
WEAK_EPS = 0.5
#: Default ``min_gap``: a searched split (``n_slow``) needs the eigenvalue moduli to jump by 2 at ``n_slow``; a
#: given ``T`` needs its fast block 1.5 times faster than its slow model (eps <= 2/3).
MIN_GAP_SEARCH = 2.0
MIN_GAP_GIVEN = 1.5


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


#: A given T whose slow model places a slow mode farther than this (relative to the slowest r modes' largest
#: modulus) from every one of the plant's r slowest modes warns: T does not follow the slow subspace.
SLOW_MODE_MISMATCH = 0.1


def slow_mode_mismatch(lam_slow_model: np.ndarray, lam_plant: np.ndarray) -> float:
    """How far the slow model's modes are from the plant's ``r`` slowest (by modulus), relative to their scale.

    ``max_i min_j |mu_i - lambda_j| / max_j |lambda_j|`` over the slow model's modes ``mu`` and the plant's ``r``
    eigenvalues of smallest modulus ``lambda`` (``r`` = the number of slow states); 0 when every mode sits on one.
    """
    r = lam_slow_model.size
    slowest = lam_plant[np.argsort(np.abs(lam_plant), kind="stable")[:r]]
    scale = float(np.max(np.abs(slowest)))
    if scale == 0:
        return 0.0 if float(np.max(np.abs(lam_slow_model))) == 0 else np.inf
    return float(np.max(np.min(np.abs(lam_slow_model[:, None] - slowest[None, :]), axis=1))) / scale


def _given_split_rates(Ah: np.ndarray, r: int, lam: np.ndarray, *, min_gap: float) -> tuple[float, float]:
    """``(w_slow, w_fast)`` of a given split: the slow model's largest and the fast block's smallest modulus.

    ``lam`` are the plant's eigenvalues (those of ``A``, the same as ``Ah``'s), already computed by the caller.

    Raises
    ------
    AssumptionError
        The fast block is not Hurwitz (named modes), or it is not ``min_gap`` times faster than the slow model.
    """
    A22 = Ah[r:, r:]
    lam_fast = np.linalg.eigvals(A22)
    if not is_hurwitz(A22):
        raise AssumptionError(
            f"the fast block of the split given by T is not Hurwitz ({unstable_modes(lam_fast)}): Assumption 2 "
            "fails for these slow states; damp the fast modes or choose T again"
        )
    lam_slow = np.linalg.eigvals(Ah[:r, :r] - Ah[:r, r:] @ np.linalg.solve(A22, Ah[r:, :r]))
    w_slow = float(np.max(np.abs(lam_slow)))
    w_fast = float(np.min(np.abs(lam_fast)))
    # An inverted split (the "fast" block slower than the slow model) is refused whatever min_gap says: below 1,
    # min_gap would otherwise accept a slow model faster than the modes it neglects.
    if w_slow > 0 and not (w_fast >= min_gap * w_slow and w_fast >= w_slow):
        inverted = w_fast < w_slow
        need = (f"below 1, refused whatever min_gap (now {min_gap:g})" if inverted and min_gap < 1 else
                f"need >= min_gap = {min_gap:g}")
        raise AssumptionError(
            f"the split given by T {'inverts' if inverted else 'does not separate'} the time scales: its fast "
            f"block's slowest mode is {w_fast:.4g} rad/s and the slow model's fastest {w_slow:.4g} rad/s (ratio "
            f"{w_fast / w_slow:.3g}, {need}); choose T (the slow states) again"
            + ("" if inverted else ", or set min_gap lower (model file key, or --min-gap) to accept a weaker split")
        )
    mismatch = slow_mode_mismatch(lam_slow, lam)
    if mismatch > SLOW_MODE_MISMATCH:
        warn(
            f"the slow model of this T misplaces the plant's slow modes by {100 * mismatch:.0f} % (its modes "
            f"{_moduli(lam_slow)} rad/s in modulus, the plant's {r} slowest {_moduli(lam, r)}): T "
            "does not follow the slow subspace, so Kbar and the learned gain are those of a poor slow model; choose "
            "T as aggregates of the coherent groups (e.g. inertia-weighted averages of each area)",
            WeakSeparationWarning)
    return w_slow, w_fast


def _moduli(lam: np.ndarray, r: int | None = None) -> str:
    """The distinct moduli (3 digits; round-off zeros as 0) of ``lam``, or of its ``r`` smallest."""
    mods = np.sort(np.abs(lam))[: lam.size if r is None else r]
    mods = np.where(mods <= 1e-9 * max(1.0, float(mods.max(initial=0.0))), 0.0, mods)
    return ", ".join(dict.fromkeys(f"{m:.3g}" for m in mods))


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
    min_gap: float | None,
) -> Split:
    """The split of ``lti`` as :func:`sptoolbox.models.decompose` documents it (same parameters)."""
    if min_gap is None:
        min_gap = MIN_GAP_SEARCH if T is None else MIN_GAP_GIVEN
    if isinstance(min_gap, bool) or not isinstance(min_gap, int | float | np.integer | np.floating) or not (
        np.isfinite(min_gap) and min_gap > 0
    ):
        raise ModelError(f"min_gap must be a number > 0; found {min_gap!r}")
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
                f"(ratio {gap:.3g}, need >= min_gap = {min_gap:g}); choose another n_slow, or set min_gap lower (model "
                "file key, or --min-gap) to accept a weaker split"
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
        # (rows scaled to unit length first: the rank is about their directions, not a 1e200 against 1e-200 scale)
        peak = np.max(np.abs(T_), axis=1, keepdims=True)  # (max-abs: the 2-norm of a 1e200 row overflows)
        T_unit = T_ / np.where(peak > 0, peak, 1.0)
        sv = np.linalg.svd(T_unit, compute_uv=False)
        rank = int(np.sum(sv > 1e-12 * sv[0])) if sv[0] > 0 else 0
        if rank < r:
            # (the complement G = null(T) would then have more than n - r rows, and [T; G] would not be square)
            raise DimensionError(f"T has rank {rank} but {r} rows: its rows must be linearly independent (each slow "
                                 "state a different combination of the states x)")
        if G is None:
            # From the row-scaled T: null(T) of a row of 1e-17 would see one row fewer and give n - r + 1 rows.
            G_ = sla.null_space(T_unit, rcond=1e-12).T
        else:
            G_ = as_matrix(G, "G")
            check_shape(G_, (n - r, n), "G", "n - r rows, one column per state")
    Tcal = np.vstack([T_, G_])
    if np.linalg.cond(Tcal) > 1e12:
        raise DimensionError(
            "[T; G] is singular (condition > 1e12): T and G must together span the state space"
        )
    Tinv = np.linalg.inv(Tcal)
    Ah = Tcal @ A_ @ Tinv
    if T is not None:
        # A given T is checked like a searched split: the block it calls fast must be faster than the slow model
        # it leaves, by min_gap; eps is their ratio, not that of two eigenvalues of A that T may not separate.
        lo, hi = _given_split_rates(Ah, r, lam, min_gap=min_gap)
        gap = np.inf if lo == 0 else hi / lo
    eps_estimate = float(lo / hi) if hi > 0 else np.inf
    if eps is None:
        # All-zero slow eigenvalues give no ratio: put the fast rates at unit modulus instead.
        eps_used = eps_estimate if lo > 0 else float(1.0 / hi)
    else:
        eps_used = check_eps(eps)
    order = np.argsort(np.abs(lam), kind="stable")
    if not eps_used < WEAK_EPS:
        warn(
            f"eps = {eps_used:.3g} (the slow model's fastest mode over the fast block's slowest): the time scales "
            f"are weakly separated (eps >= {WEAK_EPS:g}), so the reduced design has no O(eps) guarantee; check the "
            "learned gain on the full plant (sptoolbox certify) and its uncertainty",
            WeakSeparationWarning)
    return Split(
        T=T_,
        G=G_,
        Ah=Ah,
        Bh=Tcal @ B_,
        Ch=None if C_ is None else C_ @ Tinv,
        eps=eps_used,
        eps_estimate=eps_estimate,
        gap=float(gap),
        slow_eigenvalues=lam[order[:r]],
        fast_eigenvalues=lam[order[r:]],
    )
