"""Checks shared by the whole toolbox: the one Hurwitz test, the length of a state vector, a partition into clusters,
the time stamps of a record.

numpy only.

The tolerance rule: a matrix is Hurwitz when the largest real part of its eigenvalues is below
``-HURWITZ_RTOL * max(1, scale)``, where ``scale`` is ``||A||_1`` of the *balanced* matrix (or, when only some
eigenvalues are at hand, as for a large sparse loop, their largest modulus). An eigenvalue this close to the
imaginary axis is numerically marginal, not stable: a zero eigenvalue computes as +-1e-15 and must not pass as
Hurwitz. A stiff matrix (a singularly perturbed loop at small eps, whose fast rows grow as 1/eps) has a large norm
although its slow eigenvalues are computed accurately; for the eigenvalues in the band between ``-tol`` and
``+tol`` the test falls back to each eigenvalue's own error bound (machine precision times ``||A||`` times its
condition number), so that the verdict does not depend on how far the fast modes lie.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from sptoolbox.errors import DataError, DimensionError, ModelError

__all__ = [
    "HURWITZ_RTOL",
    "Stability",
    "check_length",
    "check_partition",
    "check_time_grid",
    "format_agents",
    "hurwitz_margin",
    "is_hurwitz",
    "is_hurwitz_eigenvalues",
    "stability",
    "unstable_modes",
]

HURWITZ_RTOL = 1e-9
# An eigenvalue's error bound is this many machine epsilons times ||A|| times its condition number (a generous
# multiple of the backward-stable bound of the QR algorithm).
EIG_SAFETY = 1000.0
# Relative spread of the sample spacing up to which a record counts as uniformly sampled: float time stamps
# (t = k h, or a CSV of printed times) scatter far below it; one dropped sample gives a spread of 1.
TIME_GRID_RTOL = 1e-6


def hurwitz_margin(A: Any) -> float:
    """Largest real part of the eigenvalues of ``A`` (negative means stable); ``-inf`` for an empty matrix."""
    A = np.asarray(A)
    if A.size == 0:
        return -np.inf
    return float(np.max(np.linalg.eigvals(A).real))


@dataclass(frozen=True)
class Stability:
    """The one verdict on whether a matrix is Hurwitz, with the reason when it is not.

    Every "stable" of the toolbox (a learned gain on the full plant, the finite cost of ``reference``, the
    eigenvalue cross-check of ``certify``) comes from :func:`stability`, so that they cannot disagree.

    Attributes
    ----------
    stable : bool
        Every eigenvalue is left of the imaginary axis beyond its round-off error.
    status : {"stable", "unstable", "marginal", "unresolved"}
        ``"unstable"``: an eigenvalue right of the axis beyond round-off; ``"marginal"``: one on the axis, known to
        round-off at its own size (a zero or undamped mode); ``"unresolved"``: one within its own error bound of
        the axis, a bound larger than round-off at its size (the matrix's entries span too many orders of
        magnitude, or the eigenvalue is ill-conditioned: double precision cannot decide).
    margin : float
        Largest real part of the computed eigenvalues (``-inf`` for an empty matrix, ``nan`` with a non-finite
        entry).
    reason : str
        Empty when stable; otherwise one phrase naming the offending eigenvalues, e.g. ``"2 eigenvalue(s) on the
        imaginary axis (+-7.193j): undamped or integrating modes"``.
    """

    stable: bool
    status: str
    margin: float
    reason: str = ""

    def __bool__(self) -> bool:
        return self.stable


def stability(A: Any, margin: float | None = None, *, scale: float | None = None) -> Stability:
    """The Hurwitz verdict on ``A`` (:class:`Stability`): the test of :func:`is_hurwitz`, with its reason.

    First the cheap test: the largest real part below ``-HURWITZ_RTOL * max(1, ||Ab||_1)``, with ``Ab`` the
    balanced ``A``. Only when it is not (the largest real part is within that band of the axis, as for the slow
    modes of a stiff loop) are the eigenvalues' condition numbers computed: then every eigenvalue must lie left of
    its own error bound ``EIG_SAFETY * machine eps * ||Ab||_1 * kappa_i``, and those inside the band must lie left
    of ``-HURWITZ_RTOL * |lambda_i|`` too (a relative margin, independent of the other modes' size).

    Parameters
    ----------
    A : array_like of shape (n, n)
    margin : float, optional
        Largest real part, when already computed (:func:`hurwitz_margin`).
    scale : float, optional
        The size of the numbers ``A`` was computed from, when larger than ``A`` itself: a matrix formed by
        cancellation (a Schur complement ``F11 - F12 F22^-1 F21`` whose terms cancel) carries round-off at the
        terms' size, so a true zero eigenvalue computes as ``-1e-16`` and must not pass. The norm used is the
        larger of ``||Ab||_1`` and ``scale``.

    Returns
    -------
    Stability
    """
    A = np.asarray(A, dtype=float)
    if A.size == 0:
        return Stability(True, "stable", -np.inf)
    if not np.all(np.isfinite(A)):
        return Stability(False, "unresolved", float("nan"), "the matrix has a non-finite entry (inf or NaN)")
    if margin is None:
        margin = hurwitz_margin(A)
    Ab = _balanced(A)
    norm = max(float(np.linalg.norm(Ab, 1)), 0.0 if scale is None else float(scale))
    scale = max(1.0, norm)
    if margin < -HURWITZ_RTOL * scale:
        return Stability(True, "stable", margin)
    if margin >= HURWITZ_RTOL * scale or not math.isfinite(scale):
        lam = np.linalg.eigvals(A)
        return Stability(False, _status(lam, scale), margin, unstable_modes(lam, scale))
    # The band around the axis: decide by each eigenvalue's own accuracy (stiff loops land here).
    lam, bound, ok = _pair_bounds(Ab, scale, norm)
    if np.all(ok):
        return Stability(True, "stable", margin)
    relative = HURWITZ_RTOL * np.abs(lam)
    # Why not: right of the axis beyond the error (unstable); on the axis at the eigenvalue's own size, within
    # HURWITZ_RTOL max(1, |lambda|), and known to that accuracy (marginal: a zero or undamped mode); otherwise
    # within an error bound too large to tell (unresolved: double precision cannot decide).
    fail = ~ok
    lam_f, bound_f = lam[fail], bound[fail]
    unstable = lam_f.real > np.maximum(bound_f, relative[fail])
    own = HURWITZ_RTOL * np.maximum(1.0, np.abs(lam_f))
    # On the axis only when the eigenvalue is known that well: a huge gain's slow eigenvalue -0.4 may compute as 0
    # with an error bound of 6e4, which is no zero mode.
    marginal = ~unstable & (np.abs(lam_f.real) <= own) & (bound_f <= own)
    if np.any(unstable):
        status, reason = "unstable", f"{int(unstable.sum())} unstable eigenvalue(s) ({_listed(lam_f[unstable])})"
    elif not np.any(marginal):
        status = "unresolved"
        i = int(np.argmax(bound_f))
        reason = (f"{lam_f.size} eigenvalue(s) ({_listed(lam_f)}) within round-off of the imaginary axis (error "
                  f"bound {bound_f[i]:.2g}; the matrix's norm is {norm:.3g}): on the axis, or off it by less than "
                  "double precision resolves")
    else:
        axis = lam_f[marginal]
        status = "marginal"
        reason = (f"{axis.size} eigenvalue(s) on the imaginary axis ({_listed(axis)}): undamped or integrating "
                  "modes")
    return Stability(False, status, margin, reason)


def _pair_bounds(M: np.ndarray, scale: float, norm: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eigenvalues of ``M``, their error bounds ``EIG_SAFETY * machine eps * norm * kappa_i`` (``norm`` at least
    ``||M||_1``), and which of them pass (see :func:`stability`)."""
    # (on M / ||M||: the eigenvectors and condition numbers are the same, and nothing overflows for entries
    # near 1e154, whose squares do not fit in a float)
    size = float(np.linalg.norm(M, 1))
    unit = size if size > 0 else 1.0
    lam, vl, vr = scipy.linalg.eig(M / unit, left=True, right=True)
    lam = lam * unit
    overlap = np.abs(np.sum(np.conj(vl) * vr, axis=0))
    kappa = np.where(overlap > 0, 1.0 / np.maximum(overlap, np.finfo(float).tiny), np.inf)
    with np.errstate(over="ignore"):  # (an overflowing bound is inf: the eigenvalue is undecidable)
        bound = EIG_SAFETY * np.finfo(float).eps * norm * kappa
    near = np.abs(lam.real) < HURWITZ_RTOL * scale
    relative = HURWITZ_RTOL * np.abs(lam)
    ok = (lam.real < -bound) & ~(near & ~(lam.real < -relative))
    return lam, bound, ok


def is_hurwitz(A: Any, margin: float | None = None) -> bool:
    """Whether every eigenvalue of ``A`` has a real part that is negative beyond round-off.

    ``stability(A, margin).stable``: see :func:`stability` for the test and :class:`Stability` for the reason
    when it fails.

    Parameters
    ----------
    A : array_like of shape (n, n)
    margin : float, optional
        Largest real part, when already computed (:func:`hurwitz_margin`).
    """
    return stability(A, margin).stable


def _status(lam: np.ndarray, scale: float) -> str:
    """``"unstable"`` or ``"marginal"`` for eigenvalues that fail the cheap test."""
    tol = HURWITZ_RTOL * max(1.0, float(scale))
    return "unstable" if np.any(lam.real >= tol) else "marginal"


def _balanced(A: np.ndarray) -> np.ndarray:
    """``A`` balanced by a diagonal similarity (rows and columns of like norm), the eigenvalues unchanged."""
    try:
        with np.errstate(invalid="ignore", over="ignore"):  # (scipy casts its scalings; entries near 1e154 warn)
            Ab, _ = scipy.linalg.matrix_balance(A, permute=False)
    except (ValueError, np.linalg.LinAlgError):  # pragma: no cover - a matrix balance cannot handle
        return A
    return Ab if np.all(np.isfinite(Ab)) else A


def is_hurwitz_eigenvalues(eigenvalues: Any) -> tuple[bool, float]:
    """The same test from eigenvalues already computed, scaled by ``max(1, max |lambda|)``.

    Returns
    -------
    stable : bool
    margin : float
        The largest real part (``-inf`` for no eigenvalue).
    """
    lam = np.asarray(eigenvalues)
    if lam.size == 0:
        return True, -np.inf
    margin = float(np.max(lam.real))
    return bool(margin < -HURWITZ_RTOL * max(1.0, float(np.max(np.abs(lam))))), margin


def _fmt_eig(lam: complex) -> str:
    re, im = float(lam.real), float(lam.imag)
    if abs(im) <= 1e-12 * max(1.0, abs(re)):
        return f"{re:.4g}"
    return f"{re:.4g} +- {abs(im):.4g}j" if abs(re) > 1e-12 * abs(im) else f"+-{abs(im):.4g}j"


def unstable_modes(eigenvalues: Any, scale: float | None = None, *, limit: int = 4) -> str:
    """The eigenvalues that fail the Hurwitz test, in words: on the imaginary axis (undamped), or unstable.

    A numerically zero real part (within ``HURWITZ_RTOL * max(1, scale)``, ``scale`` defaulting to the largest
    modulus) is named as such: "2 on the imaginary axis (+-7.193j)", not "largest real part 9.9e-24".

    Parameters
    ----------
    eigenvalues : array_like of shape (k,)
    scale : float, optional
        The matrix's scale (``||A||_1``) for the tolerance.
    limit : int
        At most this many eigenvalues listed per kind (conjugate pairs once).

    Returns
    -------
    str
        E.g. ``"4 eigenvalue(s) on the imaginary axis (+-7.193j, +-7.391j): undamped modes"``; empty when
        every eigenvalue passes.
    """
    lam = np.asarray(eigenvalues, dtype=complex).ravel()
    if lam.size == 0:
        return ""
    if scale is None:
        scale = float(np.max(np.abs(lam)))
    tol = HURWITZ_RTOL * max(1.0, float(scale))
    axis = lam[np.abs(lam.real) < tol]
    bad = lam[lam.real >= tol]

    parts = []
    if axis.size:
        parts.append(f"{axis.size} eigenvalue(s) on the imaginary axis ({_listed(axis, limit)}): undamped or "
                     "integrating modes")
    if bad.size:
        parts.append(f"{bad.size} unstable eigenvalue(s) ({_listed(bad, limit)})")
    return "; ".join(parts)


def _listed(values: np.ndarray, limit: int = 4) -> str:
    """One of each conjugate pair, slowest first, at most ``limit``."""
    values = np.asarray(values, dtype=complex)
    values = np.unique(np.round(values[values.imag >= 0], 12))
    values = values[np.argsort(np.abs(values))]
    text = ", ".join(_fmt_eig(v) for v in values[:limit])
    return text + (", ..." if values.size > limit else "")


def check_length(vector: np.ndarray, n: int, name: str = "x0") -> None:
    """Raise :class:`~sptoolbox.errors.DimensionError` unless ``vector`` has shape ``(n,)`` (e.g. an initial state).

    The message, in python-control's style: ``"Incompatible dimensions of x0; expected (4,) but found (2,)"``.
    """
    if vector.shape != (n,):
        raise DimensionError(f"Incompatible dimensions of {name}; expected ({n},) but found {vector.shape}")


def format_agents(idx: Sequence[int] | np.ndarray, limit: int = 10) -> str:
    """``[5, 9, 11]``, shortened for big clusters so messages stay one readable line."""
    items = [int(i) for i in idx]
    if len(items) <= limit:
        return "[" + ", ".join(map(str, items)) + "]"
    return "[" + ", ".join(map(str, items[:limit])) + f", ... ({len(items)} agents)]"


def check_partition(groups: Sequence[np.ndarray], *, unassigned: str = "are in no cluster") -> np.ndarray:
    """Raise :class:`~sptoolbox.errors.ModelError` unless the clusters ``groups`` partition the agents ``0..n-1``.

    ``n`` is the number of indices given (every agent in exactly one cluster).

    Parameters
    ----------
    groups : sequence of 1-D integer arrays
        The agent indices of every cluster (each non-empty; the caller converts and checks the entries).
    unassigned : str, default "are in no cluster"
        How the message for agents left out ends: ``"... agent(s) [2] are in no cluster"``.

    Returns
    -------
    ndarray of shape (n,), int64, read-only
        ``cluster_of[i]``: the cluster of agent ``i``.
    """
    sizes = np.array([g.size for g in groups])
    n = int(sizes.sum())
    allidx = np.concatenate([np.asarray(g, dtype=np.int64) for g in groups])
    owner = np.repeat(np.arange(len(groups)), sizes)
    neg = np.flatnonzero(allidx < 0)
    if neg.size:
        raise ModelError(f"cluster {owner[neg[0]]} names agent {allidx[neg[0]]}; agent indices start at 0")
    order = np.argsort(allidx, kind="stable")
    srt = allidx[order]
    dup = np.flatnonzero(srt[1:] == srt[:-1])
    if dup.size:
        k = dup[0]
        a1, a2 = owner[order[k]], owner[order[k + 1]]
        where = f"twice in cluster {a1}" if a1 == a2 else f"in cluster {a1} and in cluster {a2}"
        raise ModelError(f"agent {srt[k]} is {where}; clusters must not overlap")
    big = np.flatnonzero(allidx >= n)
    if big.size:
        missing = np.setdiff1d(np.arange(n), allidx)
        raise ModelError(
            f"cluster {owner[big[0]]} names agent {allidx[big[0]]}, but the clusters hold {n} agents, so agents "
            f"are 0..{n - 1}: agent(s) {format_agents(missing)} {unassigned}"
        )
    cluster_of = np.empty(n, dtype=np.int64)
    cluster_of[allidx] = owner
    cluster_of.setflags(write=False)
    return cluster_of


def check_time_grid(t: np.ndarray, *, uniform: bool = False) -> float:
    """Validate the time stamps of a record: 1-D, at least two, finite, strictly increasing.

    Parameters
    ----------
    t : ndarray of shape (N,)
        Time stamps in seconds.
    uniform : bool
        Also require a uniform grid (relative spread of the steps at most ``TIME_GRID_RTOL``); the error then
        names the worst step, so a gap of dropped samples is found at once in the file.

    Returns
    -------
    float
        The mean sample spacing ``(t[-1] - t[0]) / (N - 1)``.

    Raises
    ------
    DataError
        One line naming the first offending sample.
    """
    if t.ndim != 1:
        raise DataError(f"t must be 1-D of shape (n_samples,); got shape {t.shape}")
    if t.shape[0] < 2:
        raise DataError(f"a trajectory needs at least 2 time stamps; got {t.shape[0]}")
    if not np.all(np.isfinite(t)):
        raise DataError(f"t has a non-finite value at row {int(np.flatnonzero(~np.isfinite(t))[0])}")
    steps = np.diff(t)
    if np.any(steps <= 0):
        k = int(np.flatnonzero(steps <= 0)[0])
        raise DataError(
            f"t must be strictly increasing; t[{k + 1}] = {float(t[k + 1])!r} follows t[{k}] = {float(t[k])!r}"
        )
    spacing = float((t[-1] - t[0]) / (t.shape[0] - 1))
    if uniform:
        spread = float(np.max(np.abs(steps - spacing)) / spacing)
        if spread > TIME_GRID_RTOL:
            k = int(np.argmax(np.abs(steps - spacing)))
            raise DataError(
                f"time stamps are unevenly spaced: spacing ranges from {steps.min():.6g} to {steps.max():.6g} s "
                f"(relative spread {spread:.2g} > {TIME_GRID_RTOL:g}; the worst step is {steps[k]:.6g} s from "
                f"t[{k}] = {t[k]:.6g} to t[{k + 1}] = {t[k + 1]:.6g} s, e.g. dropped samples); resample to a "
                "uniform grid"
            )
    return spacing
