"""Slow coherency: find the clusters of a consensus network from its Laplacian (Chow 1982, 1985).

See docs/theory/networks.md#coherency.

The ``r`` slowest eigenvectors ``V`` (n x r) of ``Lap`` span, up to O(eps), the cluster indicators ``U``: agents of
one cluster have (nearly) equal rows of ``V``. Chow's grouping picks ``r`` reference agents by Gaussian
elimination with complete pivoting on ``V``, forms ``Lg = V V1^-1`` (``V1`` the reference rows) and puts each agent
in the column where its row of ``Lg`` is largest. k-means on the rows of ``V`` (started from Chow's grouping) is the
alternative.

An asymmetric Laplacian-like matrix (lossy or inertia-weighted couplings, a partly one-way graph) is clustered
through the Laplacian of its averaged weights, with a warning, up to ``||Lap - Lap'||_F / ||Lap||_F = 0.5``, and
refused above. A grouping that is not a two-time-scale split (``coherency > 0.5``, ``eps_coupling >= 1`` or
``eps_spectral > 0.5``) is warned. The Notes of :func:`identify_clusters` give the measurements behind the limits.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from .._core._warn import warn
from ..errors import AssumptionError, DimensionError, ModelError, WeakSeparationWarning
from ._network import ClusteredNetwork, smallest_laplacian_eigenpairs

__all__ = ["CoherencyResult", "identify_clusters"]

#: Largest ``||Lap - Lap'||_F / ||Lap||_F`` clustered through the symmetric part (with a warning); above it,
#: refused. See the Notes of :func:`identify_clusters` for the measurements behind it.
ASYMMETRY_LIMIT = 0.5
#: ``coherency`` above this: the rows of the slow eigenvectors do not separate into groups (warned).
COHERENCY_LIMIT = 0.5
#: ``eps_coupling`` at or above this: the grouping is not a two-time-scale split (warned).
EPS_COUPLING_LIMIT = 1.0
#: ``eps_spectral = lambda_r / lambda_(r+1)`` above this: the fast modes are less than twice as fast (warned).
EPS_SPECTRAL_LIMIT = 0.5


@dataclass(frozen=True, eq=False)
class CoherencyResult:
    """Clusters found by slow coherency, with how coherent they are.

    Attributes
    ----------
    clusters : tuple of tuples of int
        The groups, each sorted, ordered by their smallest agent.
    labels : ndarray of shape (n,)
        Group index of every agent (into ``clusters``).
    method : str
        ``"chow"`` or ``"kmeans"``.
    reference_agents : tuple of int
        Chow's pivot agents (one per group, in the order of ``clusters``).
    laplacian_eigenvalues : ndarray of shape (r + 1,)
        The ``r + 1`` smallest eigenvalues of ``Lap``.
    V : ndarray of shape (n, r)
        The slow eigenvectors.
    Lg : ndarray of shape (n, r)
        Chow's grouping matrix ``V V1^-1`` (columns in the order of ``clusters``).
    within_spread : float
        Largest distance of a row of ``V`` from its group's mean row.
    between_spread : float
        Smallest distance between two groups' mean rows.
    coherency : float
        ``within_spread / between_spread``: 0 for exactly coherent groups (decoupled clusters), about eps for a
        clustered network, 1 or more when the grouping is not meaningful (above 0.5 is warned).
    eps_spectral : float
        ``lambda_r / lambda_(r+1)`` of ``Lap``: the time-scale separation the grouping can exploit at best.
    eps_coupling : float
        The coupling-ratio eps of the grouping (``inf`` when a group is not internally connected).
    network : ClusteredNetwork or None
        The network with the found clusters (``None`` when a group is not internally connected).
    asymmetry : float
        ``||Lap - Lap'||_F / ||Lap||_F`` of the given matrix: 0 for a symmetric one; otherwise the eigenvalues,
        eigenvectors, eps and network above are those of its symmetric part (see :func:`identify_clusters`).
    """

    clusters: tuple[tuple[int, ...], ...]
    labels: np.ndarray
    method: str
    reference_agents: tuple[int, ...]
    laplacian_eigenvalues: np.ndarray
    V: np.ndarray
    Lg: np.ndarray
    within_spread: float
    between_spread: float
    coherency: float
    eps_spectral: float
    eps_coupling: float
    network: ClusteredNetwork | None
    asymmetry: float = 0.0

    def same_partition(self, clusters: Any) -> bool:
        """Whether ``clusters`` (lists of agents, any order) is the same partition as the one found."""
        return {frozenset(int(i) for i in c) for c in clusters} == {frozenset(c) for c in self.clusters}


def _complete_pivoting_rows(V: np.ndarray) -> np.ndarray:
    """Rows picked by Gaussian elimination with complete pivoting on ``V`` (n x r): Chow's reference agents."""
    W = np.array(V, dtype=float)
    n, r = W.shape
    free_rows = np.ones(n, dtype=bool)
    free_cols = np.ones(r, dtype=bool)
    refs = []
    for _ in range(r):
        sub = np.abs(W) * free_rows[:, None] * free_cols[None, :]
        i, j = np.unravel_index(int(np.argmax(sub)), sub.shape)
        if sub[i, j] == 0:
            raise ModelError("the slow eigenvectors are rank deficient; cannot pick reference agents")
        refs.append(int(i))
        # Eliminate column j with pivot row i (rank-one update), as in LU with complete pivoting.
        W -= np.outer(W[:, j] / W[i, j], W[i, :])
        free_rows[i] = False
        free_cols[j] = False
    return np.asarray(refs)


def _kmeans(X: np.ndarray, labels: np.ndarray, r: int, max_iter: int = 100) -> np.ndarray:
    """Lloyd iterations from a given labelling (deterministic; an emptied group keeps its old centre)."""
    centres = np.vstack([X[labels == a].mean(axis=0) for a in range(r)])
    for _ in range(max_iter):
        d = ((X[:, None, :] - centres[None, :, :]) ** 2).sum(axis=2)
        new = np.argmin(d, axis=1)
        if np.array_equal(new, labels):
            break
        labels = new
        for a in range(r):
            if np.any(labels == a):
                centres[a] = X[labels == a].mean(axis=0)
    return labels


def _frobenius(A: sp.csr_array) -> float:
    return float(np.sqrt(np.sum(np.asarray(A.data) ** 2)))


def _as_laplacian(graph: Any) -> tuple[sp.csr_array, ClusteredNetwork | None, float]:
    """The symmetric Laplacian to cluster, the network if one was given, and the asymmetry of the given matrix.

    The asymmetry is ``||Lap - Lap'||_F / ||Lap||_F``, 0 for symmetric input (returned as it is). A Laplacian-like
    matrix with zero row sums and non-negative weights ``w_ij = -Lap[i, j]`` that is asymmetric up to
    ``ASYMMETRY_LIMIT`` is replaced by its symmetric part ``(Lap + Lap') / 2`` with the diagonal reset so rows
    sum to zero: the Laplacian of the averaged weights ``(w_ij + w_ji) / 2``.
    """
    if isinstance(graph, ClusteredNetwork):
        return graph.Lap, graph, 0.0
    Lap = sp.csr_array(graph, dtype=float) if sp.issparse(graph) else sp.csr_array(np.asarray(graph, dtype=float))
    if Lap.ndim != 2 or Lap.shape[0] != Lap.shape[1]:
        raise DimensionError(f"Lap must be a square n x n Laplacian; found shape {Lap.shape}")
    if not np.all(np.isfinite(Lap.data)):
        raise ModelError("Lap has a non-finite entry (NaN or inf)")
    scale = max(1.0, float(np.abs(Lap.data).max(initial=0.0)))
    asym = abs(Lap - Lap.T)
    symmetric = not (asym.nnz and asym.max() > 1e-10 * scale)
    # Positive off-diagonal entries (negative weights): upper triangle first, as for symmetric input.
    for off in (sp.triu(Lap, k=1).tocoo(), *(() if symmetric else (sp.tril(Lap, k=-1).tocoo(),))):
        if np.any(off.data > 1e-12 * scale):
            k = int(np.argmax(off.data))
            raise ModelError(
                f"Lap[{off.row[k]}, {off.col[k]}] = {off.data[k]:g} > 0: not a Laplacian with positive weights "
                "(off-diagonal entries are minus the coupling weights)"
            )
    rowsum = np.abs(np.asarray(Lap.sum(axis=1)).ravel())
    if rowsum.max(initial=0.0) > 1e-9 * scale:
        raise ModelError(
            f"Lap must have zero row sums (Lap 1 = 0); row {int(np.argmax(rowsum))} sums to "
            f"{float(np.asarray(Lap.sum(axis=1)).ravel()[np.argmax(rowsum)]):g}"
        )
    if symmetric:
        return Lap, None, 0.0
    asymmetry = _frobenius(Lap - Lap.T) / _frobenius(Lap)
    if asymmetry > ASYMMETRY_LIMIT:
        raise ModelError(
            f"Lap is too asymmetric for its symmetric part to stand for it (||Lap - Lap'||_F / ||Lap||_F = "
            f"{asymmetry:.3g} > {ASYMMETRY_LIMIT:g}); expected a nearly symmetric Laplacian: for inertia-weighted "
            "swing couplings Lap = M^-1 K, pass the symmetric K = M Lap instead (same coherent groups; the slow "
            "eigenvectors of M^-1 K are M^-1/2 times those of the symmetric M^-1/2 K M^-1/2)"
        )
    half = ((Lap + Lap.T) * 0.5).tocsr()
    weights = half - sp.diags_array(half.diagonal())
    sym = sp.csr_array(weights - sp.diags_array(np.asarray(weights.sum(axis=1)).ravel()))
    sym.eliminate_zeros()
    return sym, None, asymmetry


def identify_clusters(graph: Any, r: int, *, method: str = "chow") -> CoherencyResult:
    """Group the agents of a consensus network into ``r`` slow-coherent clusters.

    Parameters
    ----------
    graph : ClusteredNetwork, or sparse or dense array of shape (n, n)
        A network (its given clusters are ignored; only ``Lap`` is used) or a weighted Laplacian: zero row sums,
        off-diagonal entries ``-w_ij <= 0``. An asymmetric one (losses, a directed graph, inertia weighting
        ``M^-1 K``) is clustered through its symmetric part if ``||Lap - Lap'||_F / ||Lap||_F <= 0.5``.
    r : int
        Number of clusters, ``1 <= r <= n``.
    method : {"chow", "kmeans"}
        Chow's Gaussian-elimination grouping, or k-means on the rows of the slow eigenvectors started from it.

    Returns
    -------
    CoherencyResult

    Raises
    ------
    ModelError
        ``Lap`` is not a Laplacian (a positive off-diagonal entry, a non-zero row sum), is more asymmetric than
        0.5 (``ASYMMETRY_LIMIT``), or ``r`` or ``method`` is invalid.

    Warns
    -----
    WeakSeparationWarning
        ``Lap`` is asymmetric (the warning gives ``||Lap - Lap'||_F / ||Lap||_F``); or the grouping is not a
        two-time-scale split: ``coherency > 0.5`` (``COHERENCY_LIMIT``), ``eps_coupling >= 1``
        (``EPS_COUPLING_LIMIT``; ``inf`` when a group is not internally connected) or ``eps_spectral > 0.5``
        (``EPS_SPECTRAL_LIMIT``), module constants of ``sptoolbox.models._coherency``.

    Notes
    -----
    The thresholds come from ``ClusteredNetwork.random(sizes, seed=s, shuffle=True).with_eps(eps)`` with the five
    size lists of the coherency tests (``[3, 7, 12, 5, 9]``, ``[6, 6, 6, 6]``, ``[2, 15, 4]``, ``[10, 10, 10]``,
    ``[5, 8, 6, 7, 9, 4]``) and seeds 0-19.

    **Weak groupings.** With the right ``r`` and ``eps`` (the planted eps_coupling) from 0.01 to 0.9 (500 networks)
    every planted grouping was found, none warned: ``coherency <= 0.39`` and ``eps_spectral <= 0.46``. From
    ``eps = 1.5`` every run is warned (eps_coupling >= 1), and the planted grouping is found in 97 % (1.5), 81 % (2)
    and 60 % (3). With a wrong ``r`` (one fewer, one or two more; eps 0.1 and 0.3) and on networks without clusters
    (one cluster of 20, 40 or 100 agents, r = 2, 3, 5, seeds 0-29): 858 of 870 warned (``eps_coupling >= 1`` alone
    flags 96 %, ``eps_spectral > 0.5`` 88 %, ``coherency > 0.5`` 51 %, and none that the other two miss). Of the 12
    unwarned, 8 merge two planted clusters (a coarser grouping that is still a two-time-scale split) and 4 split off
    one weakly attached agent. On ``network25``, ``r = 5``: coherency 0.011, eps_coupling 0.048, eps_spectral 0.014;
    ``r = 4``: 0.25, 4.0, 0.74 (warned).

    **Asymmetric input.** ``Lap`` is replaced by the Laplacian of the averaged weights ``(w_ij + w_ji) / 2``, i.e.
    ``(Lap + Lap') / 2`` with its diagonal reset to zero row sums (the plain ``(Lap + Lap') / 2`` has no consensus
    zero, and its slow subspace is further from ``Lap``'s). Measured at eps 0.1, 0.3, 0.7 on the networks above with
    the weights perturbed independently in each direction (by up to 20, 50 or 99 %), inertia weighting ``M^-1 K``
    (inertias uniform in [1, 2], [1, 10], [1, 100]) or 20, 50 or 100 % of the edges made one-way (2,700 matrices):
    the groups of the symmetric part are those of Chow's grouping on ``Lap``'s own slow right eigenvectors in 99 %
    of the cases with asymmetry below 0.2, 93 % at 0.2-0.4, 87 % at 0.4-0.5, and 44 % above 0.6 (mostly one-way
    graphs that are no longer strongly connected); the slow eigenvalues of the symmetric part differ from ``Lap``'s
    (real parts) by a median 8 % below asymmetry 0.1, 16 % at 0.1-0.2, 43-64 % at 0.2-0.4 and over 100 % from 0.4.
    Hence the refusal above 0.5. For ``Lap = M^-1 K`` with a symmetric ``K``, ``K`` itself gave the groups of
    ``M^-1 K``'s exact slow eigenvectors (``M^-1/2`` times those of ``M^-1/2 K M^-1/2``) in 599 of 600 networks
    with inertias spread up to 100x.

    Examples
    --------
    >>> net = ClusteredNetwork.random([4, 5, 6], seed=3, shuffle=True)
    >>> res = identify_clusters(net, 3)
    >>> res.same_partition(net.clusters), res.coherency < 0.1
    (True, True)
    """
    if method not in ("chow", "kmeans"):
        raise ModelError(f"unknown coherency method {method!r}; expected 'chow' or 'kmeans'")
    Lap, net, asymmetry = _as_laplacian(graph)
    n = Lap.shape[0]
    if isinstance(r, bool) or not isinstance(r, int | np.integer) or not 1 <= r <= n:
        raise ModelError(f"r must be an integer between 1 and the number of agents {n}; found {r!r}")
    r = int(r)
    if asymmetry:
        warn(
            f"Lap is not symmetric (||Lap - Lap'||_F / ||Lap||_F = {asymmetry:.3g}, accepted up to "
            f"{ASYMMETRY_LIMIT:g}): clustering its symmetric part, the Laplacian of the averaged weights "
            "(w_ij + w_ji) / 2; the groups are Lap's while this is small, but the eigenvalues and eps reported are "
            "the symmetric part's, not Lap's (for Lap = M^-1 K, pass the symmetric K = M Lap)",
            WeakSeparationWarning,
        )
    lam, V = smallest_laplacian_eigenpairs(Lap, min(r + 1, n))
    V = V[:, :r]
    refs = _complete_pivoting_rows(V)
    Lg = V @ np.linalg.inv(V[refs])
    labels = np.argmax(Lg, axis=1)
    if method == "kmeans":
        labels = _kmeans(V, labels, r)
    used = np.unique(labels)
    if used.size < r:
        raise ModelError(f"the grouping left {r - used.size} of {r} groups empty: r = {r} is too many clusters")
    # Canonical order: groups by their smallest agent; Lg columns and references follow.
    labels, clusters, order, within, between = canonical_groups(V, labels, r)
    refs_sorted = tuple(int(refs[k]) for k in order)
    Lg = Lg[:, order]
    eps_spectral = float(abs(lam[r - 1]) / abs(lam[r])) if r < n else float("nan")
    found = _network_with(Lap, clusters, net)
    eps_coupling = float("inf") if found is None else _safe_eps(found)
    result = CoherencyResult(
        clusters=clusters,
        labels=labels,
        method=method,
        reference_agents=refs_sorted,
        laplacian_eigenvalues=lam,
        V=V,
        Lg=Lg,
        within_spread=within,
        between_spread=between,
        coherency=within / between if between > 0 else float("inf"),
        eps_spectral=eps_spectral,
        eps_coupling=eps_coupling,
        network=found,
        asymmetry=asymmetry,
    )
    weak = _weakness(result)
    if weak:
        warn(
            f"at r = {r} the slow/fast split is not a two-time-scale split ({'; '.join(weak)}): the reduced design "
            "built on these groups has no guarantee; try another r",
            WeakSeparationWarning,
        )
    return result


def canonical_groups(
    V: np.ndarray, labels: np.ndarray, r: int
) -> tuple[np.ndarray, tuple[tuple[int, ...], ...], np.ndarray, float, float]:
    """Groups ordered by their first member, and how well the rows of ``V`` separate them.

    Parameters
    ----------
    V : ndarray of shape (n, r)
        The slow eigenvectors, one row per agent (machine).
    labels : ndarray of shape (n,)
        A group index in ``0 .. r - 1`` for every row, each group non-empty.
    r : int

    Returns
    -------
    labels : ndarray of shape (n,)
        Relabelled so that group ``a`` is the one whose first member comes ``a``-th.
    groups : tuple of tuples of int
    order : ndarray of shape (r,)
        ``order[a]`` is the old label of new group ``a`` (to reorder per-group columns).
    within, between : float
        Largest distance of a row from its group's mean row; smallest distance between two groups' means
        (``inf`` for one group).
    """
    first = np.array([np.flatnonzero(labels == a)[0] for a in range(r)])
    order = np.argsort(first)
    relabel = np.empty(r, dtype=np.int64)
    relabel[order] = np.arange(r)
    labels = relabel[labels]
    groups = tuple(tuple(int(i) for i in np.flatnonzero(labels == a)) for a in range(r))
    centres = np.vstack([V[labels == a].mean(axis=0) for a in range(r)])
    within = float(max(np.linalg.norm(V[labels == a] - centres[a], axis=1).max() for a in range(r)))
    if r > 1:
        d = np.linalg.norm(centres[:, None, :] - centres[None, :, :], axis=2)
        between = float(d[~np.eye(r, dtype=bool)].min())
    else:
        between = float("inf")
    return labels, groups, order, within, between


def _weakness(res: CoherencyResult) -> list[str]:
    """What says the grouping is not a two-time-scale split, then the other two numbers (empty when nothing does)."""
    c, ec, es = res.coherency, res.eps_coupling, res.eps_spectral
    weak, fine = [], []
    if c > COHERENCY_LIMIT:
        weak.append(f"coherency = {c:.3g} > {COHERENCY_LIMIT:g}: the slow eigenvectors do not separate these groups")
    else:
        fine.append(f"coherency = {c:.3g}")
    if np.isinf(ec):
        weak.append("eps_coupling = inf: a group is not internally connected")
    elif ec >= EPS_COUPLING_LIMIT:
        weak.append(
            f"eps_coupling = {ec:.3g} >= {EPS_COUPLING_LIMIT:g}: the coupling between the groups is as strong as "
            "within the weakest"
        )
    else:
        fine.append(f"eps_coupling = {ec:.3g}")
    if es > EPS_SPECTRAL_LIMIT:
        weak.append(
            f"eps_spectral = {es:.3g} > {EPS_SPECTRAL_LIMIT:g}: the fast modes are not twice as fast as the slow ones"
        )
    else:
        fine.append(f"eps_spectral = {es:.3g}")
    return weak + fine if weak else []


def _network_with(Lap: sp.csr_array, clusters: tuple, net: ClusteredNetwork | None) -> ClusteredNetwork | None:
    """The network re-clustered (``None`` if a group is not internally connected)."""
    if net is not None:
        edges, F, B = net.edges, net.F, net.B
    else:
        off = sp.triu(Lap, k=1).tocoo()
        keep = off.data < 0
        edges = np.column_stack([off.row[keep], off.col[keep], -off.data[keep]])
        F, B = np.zeros((1, 1)), None
    try:
        return ClusteredNetwork(clusters=[list(c) for c in clusters], edges=edges, F=F, B=B)
    except AssumptionError:
        return None


def _safe_eps(net: ClusteredNetwork) -> float:
    try:
        return float(net.eps_coupling)
    except ModelError:
        return float("nan")
