"""Coherent areas of a swing network, their centre-of-inertia coordinates and the back-projection of area inputs.

See docs/power.md#coherent-areas. Slow coherency the power way (Chow 1982): the ``r`` slowest modes of the
inertia-weighted coupling ``M^-1 K``, their eigenvectors ``V`` (n x r, one row per machine), machines of one
area having (nearly) equal rows. Chow's grouping picks ``r`` reference machines by Gaussian elimination with
complete pivoting on ``V`` and puts every machine with the reference it follows most (``Lg = V V1^-1``); the
k-means variant clusters the rows of ``V`` scaled to unit length, from Chow's grouping and from ten seeded
k-means++ starts, and keeps the tightest.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._core._warn import warn
from ..errors import ModelError, WeakSeparationWarning
from ..models._coherency import (
    COHERENCY_LIMIT,
    EPS_SPECTRAL_LIMIT,
    _complete_pivoting_rows,
    _kmeans,
    canonical_groups,
)
from ._swing import SwingNetwork

__all__ = ["PowerAreas", "back_projection", "coherent_areas", "coi_map", "coi_names"]

#: k-means++ starts of the k-means variant, besides Chow's grouping (seeded: the result is reproducible).
KMEANS_STARTS = 10


@dataclass(frozen=True, eq=False)
class PowerAreas:
    """Coherent areas found by slow coherency of ``M^-1 K``.

    Attributes
    ----------
    areas : tuple of tuples of int
        Machine indices of each area, each sorted, areas ordered by their first machine.
    names : tuple of tuples of str
        The same, as machine names.
    labels : ndarray of shape (n,)
        Area of every machine.
    method : str
        ``"chow"`` or ``"kmeans"``.
    reference_machines : tuple of int
        Chow's pivot machines, one per area.
    eigenvalues : ndarray of shape (r + 1,)
        The ``r + 1`` smallest (in modulus) eigenvalues of ``M^-1 K`` (real parts): the squares of the modes'
        frequencies over ``omega_s``.
    V : ndarray of shape (n, r)
        The slow eigenvectors (right eigenvectors of ``M^-1 K``).
    coherency : float
        Largest distance of a machine's row of ``V`` from its area's mean over the smallest distance between two
        areas' means: 0 for exactly coherent areas; above 0.5 is warned.
    eps_spectral : float
        ``lambda_r / lambda_(r+1)`` of ``M^-1 K``: the separation of the slowest ``r`` swing modes from the
        rest, squared (mode frequencies go as the square roots); above 0.5 is warned.
    asymmetry : float
        ``||K - K'||_F / ||K||_F`` (0 for lossless lines).
    """

    areas: tuple[tuple[int, ...], ...]
    names: tuple[tuple[str, ...], ...]
    labels: np.ndarray
    method: str
    reference_machines: tuple[int, ...]
    eigenvalues: np.ndarray
    V: np.ndarray
    coherency: float
    eps_spectral: float
    asymmetry: float

    @property
    def n_areas(self) -> int:
        """Number of areas r."""
        return len(self.areas)

    def same_partition(self, groups: Any) -> bool:
        """Whether ``groups`` (lists of machine indices or names, any order) is the partition found."""
        found = {frozenset(a) for a in self.areas} | {frozenset(a) for a in self.names}
        given = [frozenset(g) for g in groups]
        return len(given) == self.n_areas and all(g in found for g in given)


def _slow_eigenpairs(M: np.ndarray, K: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray, float]:
    """The ``k`` smallest eigenvalues of ``M^-1 K`` (real parts, ascending modulus), eigenvectors, asymmetry."""
    scale = float(np.linalg.norm(K))
    if scale == 0:
        raise ModelError("the synchronizing matrix K is zero: the machines are not coupled")
    asymmetry = float(np.linalg.norm(K - K.T)) / scale
    if asymmetry < 1e-12:
        # Symmetric K: M^-1 K is similar to M^-1/2 K M^-1/2, whose eigenvectors are orthonormal; V = M^-1/2 U.
        s = 1.0 / np.sqrt(M)
        lam, U = np.linalg.eigh(s[:, None] * K * s[None, :])
        order = np.argsort(np.abs(lam), kind="stable")[:k]
        return lam[order], s[:, None] * U[:, order], 0.0
    lam, W = np.linalg.eig(K / M[:, None])
    order = np.argsort(np.abs(lam), kind="stable")[:k]
    lam, W = lam[order], W[:, order]
    # Losses make the pairs slightly complex at most; the real parts of the eigenvectors carry the grouping.
    V = np.real(W * np.exp(-1j * np.angle(W[np.argmax(np.abs(W), axis=0), np.arange(k)])))
    return np.real(lam), V, asymmetry


def default_area_count(lam: np.ndarray) -> int:
    """The ``r`` (2 .. n/2) at the largest gap ``lambda_(r+1) / lambda_r`` of the spectrum ``lam`` of ``M^-1 K``
    (all ``n`` eigenvalues, ascending modulus)."""
    n = lam.size
    if n < 4:
        return min(2, n)
    mods = np.abs(lam)
    rs = np.arange(2, n // 2 + 1)
    ratios = mods[rs] / np.maximum(mods[rs - 1], 1e-300)
    return int(rs[int(np.argmax(ratios))])


def _kmeanspp(X: np.ndarray, r: int, rng: np.random.Generator) -> np.ndarray:
    centres = [X[rng.integers(X.shape[0])]]
    for _ in range(1, r):
        d = np.min(((X[:, None, :] - np.asarray(centres)[None]) ** 2).sum(axis=2), axis=1)
        total = d.sum()
        centres.append(X[rng.choice(X.shape[0], p=d / total)] if total > 0 else X[rng.integers(X.shape[0])])
    return np.argmin(((X[:, None, :] - np.asarray(centres)[None]) ** 2).sum(axis=2), axis=1)


def _within(X: np.ndarray, labels: np.ndarray, r: int) -> float:
    return float(sum(((X[labels == a] - X[labels == a].mean(axis=0)) ** 2).sum() for a in range(r)
                     if np.any(labels == a)))


def coherent_areas(
    network: SwingNetwork, r: int | None = None, *, method: str = "chow"
) -> PowerAreas:
    """Group the machines of ``network`` into ``r`` slow-coherent areas.

    Parameters
    ----------
    network : SwingNetwork
        Its ``M`` and ``K`` are used.
    r : int, optional
        Number of areas, ``2 <= r <= n``. Default: where the spectrum of ``M^-1 K`` has its largest gap
        (``r`` from 2 to ``n / 2``).
    method : {"chow", "kmeans"}
        Chow's Gaussian-elimination grouping, or the robust k-means variant (module docstring).

    Returns
    -------
    PowerAreas

    Raises
    ------
    ModelError
        ``r`` is not an integer from 2 to the number of machines, ``method`` is unknown, ``K`` is zero, or the
        grouping leaves an area empty.

    Warns
    -----
    WeakSeparationWarning
        ``coherency > 0.5`` or ``eps_spectral > 0.5``: the areas are not a two-time-scale split.

    Examples
    --------
    >>> K = np.array([[11., -10, -1, 0], [-10, 10.5, -.5, 0], [-1, -.5, 11.5, -10], [0, 0, -10, 10]])
    >>> coherent_areas(SwingNetwork(M=[1, 1, 2, 2], D=[0] * 4, K=K), 2).areas
    ((0, 1), (2, 3))
    """
    if method not in ("chow", "kmeans"):
        raise ModelError(f"unknown coherency method {method!r}; expected 'chow' or 'kmeans'")
    M, K = network.M, network.K
    n = M.size
    if r is not None and (isinstance(r, bool) or not isinstance(r, int | np.integer) or not 2 <= r <= n):
        raise ModelError(f"the number of areas must be an integer from 2 to the number of machines {n}; found {r!r}")
    # One eigendecomposition serves both the default r and the grouping (eig computes every pair anyway).
    lam_all, V_all, asymmetry = _slow_eigenpairs(M, K, n)
    r = default_area_count(lam_all) if r is None else int(r)
    if not 2 <= r <= n:  # a network of one machine has no second area to default to
        raise ModelError(f"the number of areas must be an integer from 2 to the number of machines {n}; found {r}")
    lam, V = lam_all[: min(r + 1, n)], V_all[:, :r]
    refs = _complete_pivoting_rows(V)
    Lg = V @ np.linalg.inv(V[refs])
    labels = np.argmax(Lg, axis=1)
    if method == "kmeans":
        X = V / np.maximum(np.linalg.norm(V, axis=1, keepdims=True), 1e-300)
        rng = np.random.default_rng(0)
        starts = [labels] + [_kmeanspp(X, r, rng) for _ in range(KMEANS_STARTS)]
        runs = [_kmeans(X, s.copy(), r) for s in starts]
        runs = [lab for lab in runs if np.unique(lab).size == r] or runs
        labels = min(runs, key=lambda lab: _within(X, lab, r))
    if np.unique(labels).size < r:
        raise ModelError(f"the grouping left an area empty: {r} areas are too many for these {n} machines")
    labels, areas, _, within, between = canonical_groups(V, labels, r)
    # Chow's references, one per area (by the area each pivot landed in).
    refs_by_area = {int(labels[i]): int(i) for i in refs}
    references = tuple(refs_by_area.get(a, areas[a][0]) for a in range(r))
    mods = np.abs(lam)
    eps_spectral = float(mods[r - 1] / mods[r]) if r < n and mods[r] > 0 else float("nan")
    result = PowerAreas(
        areas=areas,
        names=tuple(tuple(network.names[i] for i in a) for a in areas),
        labels=labels,
        method=method,
        reference_machines=references,
        eigenvalues=lam,
        V=V,
        coherency=within / between if between > 0 else float("inf"),
        eps_spectral=eps_spectral,
        asymmetry=asymmetry,
    )
    weak = []
    if result.coherency > COHERENCY_LIMIT:
        weak.append(f"coherency {result.coherency:.3g} > {COHERENCY_LIMIT:g}: the slow modes do not separate these "
                    "areas")
    if eps_spectral > EPS_SPECTRAL_LIMIT:
        weak.append(f"eps_spectral {eps_spectral:.3g} > {EPS_SPECTRAL_LIMIT:g}: the {r} slowest swing modes are not "
                    "well separated from the next")
    if weak:
        warn(f"{r} areas are not a two-time-scale split ({'; '.join(weak)}): the reduced design on them has no "
             "guarantee; try another number of areas", WeakSeparationWarning)
    return result


def _areas(areas: Any, n: int) -> tuple[tuple[int, ...], ...]:
    groups = areas.areas if isinstance(areas, PowerAreas) else areas
    out = tuple(tuple(int(i) for i in g) for g in groups)
    flat = sorted(i for g in out for i in g)
    if flat != list(range(n)) or any(not g for g in out):
        missing = sorted(set(range(n)) - set(flat))
        twice = sorted({i for i in flat if flat.count(i) > 1})
        what = "; ".join(x for x in (f"machines in no area: {missing}" if missing else "",
                                     f"in two areas: {twice}" if twice else "",
                                     "an empty area" if any(not g for g in out) else "") if x)
        raise ModelError(f"the areas must partition the {n} machines (every machine in exactly one non-empty area); "
                         f"{what} (0-based machine indices)")
    return out


def coi_map(
    M: Any,
    areas: Any,
    *,
    delta_index: Sequence[int],
    omega_index: Sequence[int],
    n_states: int,
) -> np.ndarray:
    """Centre-of-inertia angle and speed of every area as rows of ``T``: ``y = T x``.

    Parameters
    ----------
    M : array_like of shape (n,)
        Inertias.
    areas : PowerAreas or sequence of sequences of int
    delta_index, omega_index : sequence of int, length n
        Positions of the machines' angles and speeds in the state.
    n_states : int
        Length of the state.

    Returns
    -------
    ndarray of shape (2 r, n_states)
        Area-major rows ``[delta_1, omega_1, delta_2, omega_2, ...]``, ``delta_a = sum_(i in a) M_i delta_i /
        sum_(i in a) M_i`` and the same weights for the speed.
    """
    M = np.asarray(M, dtype=float)
    groups = _areas(areas, M.size)
    d = np.asarray(delta_index, dtype=int)
    w = np.asarray(omega_index, dtype=int)
    T = np.zeros((2 * len(groups), n_states))
    for a, members in enumerate(groups):
        idx = np.asarray(members)
        weights = M[idx] / M[idx].sum()
        T[2 * a, d[idx]] = weights
        T[2 * a + 1, w[idx]] = weights
    return T


def coi_names(n_areas: int) -> tuple[str, ...]:
    """Names of the rows of :func:`coi_map`: ``delta_coi area1``, ``omega_coi area1``, ..."""
    return tuple(f"{q}_coi area{a + 1}" for a in range(n_areas) for q in ("delta", "omega"))


def back_projection(M: Any, areas: Any) -> np.ndarray:
    """Share of each area's input that goes to each of its machines, in proportion to inertia.

    Parameters
    ----------
    M : array_like of shape (n,)
        Inertias (or ratings: any positive per-machine weights).
    areas : PowerAreas or sequence of sequences of int

    Returns
    -------
    ndarray of shape (n, r)
        Column ``a`` is ``M_i / sum_(j in a) M_j`` on the machines of area ``a``, 0 elsewhere; machine inputs are
        ``u = P u_area``. Each column sums to 1, so the area's centre-of-inertia speed sees ``u_area / M_a``.
    """
    M = np.asarray(M, dtype=float)
    if M.ndim != 1 or not np.all(M > 0):
        raise ModelError("the back-projection weights (inertias or ratings) must be a vector of positive numbers")
    groups = _areas(areas, M.size)
    P = np.zeros((M.size, len(groups)))
    for a, members in enumerate(groups):
        idx = np.asarray(members)
        P[idx, a] = M[idx] / M[idx].sum()
    return P
