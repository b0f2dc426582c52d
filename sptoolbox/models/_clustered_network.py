"""The :class:`ClusteredNetwork` class (paper Section 5.1); see :mod:`sptoolbox.models._network`."""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
import scipy.sparse.linalg as spla

from .._core._clusters import averaging_map
from .._core._sizes import DENSE_EIG_AGENTS, DENSE_LIMIT
from ..errors import DimensionError, ModelError
from ._checks import as_matrix, check_square
from ._decompose import SPDecomposition, decompose
from ._lti import LTISystem, SparseLTISystem
from ._network_checks import (
    check_B,
    check_clusters,
    check_edges,
    check_internal_connectivity,
    check_marginally_stable,
)
from ._network_random import random_network_parts
from ._network_spectrum import smallest_laplacian_eigenpairs
from ._sp import check_eps

__all__ = ["DENSE_LIMIT", "ClusteredNetwork"]


@dataclass(frozen=True, eq=False)
class ClusteredNetwork:
    """A clustered consensus network ``x' = (I_n ⊗ F - Lap ⊗ I_s) x + B u`` (paper Section 5.1).

    Parameters
    ----------
    clusters : sequence of sequences of int
        A partition of the agents ``0..n-1`` into ``r`` groups, each in any order (not necessarily contiguous).
        The first agent of each group is its reference agent.
    edges : array_like of shape (n_edges, 3)
        Rows ``[i, j, a_ij]``: an undirected coupling of weight ``a_ij > 0`` between agents ``i != j``. Each pair
        at most once (duplicates are refused). Stored with ``i < j``, in the order given.
    F : array_like of shape (s, s), default ``[[0]]``
        Self dynamics of every agent; marginally stable (Assumption 3).
    B : array_like or sparse of shape (n s, n s), optional
        Input matrix; default the identity (each agent actuated on its own state). Stored as CSR.
    eps_override : float, optional
        Use this eps for the split ``Lap = L_I + eps L_E`` and the SP scaling instead of the coupling-ratio
        estimate. The physical network (``Lap``, ``A``) does not depend on it.

    Attributes
    ----------
    eps : float
        ``eps_override`` if given, else :attr:`eps_coupling`.
    eps_coupling : float
        ``||L_ext||_2 / min_alpha lambda_2(L_I^alpha)``: an upper bound of :attr:`eps_spectral` (Courant-Fischer
        and Weyl), computable from the split alone.
    eps_spectral : float
        ``lambda_r / lambda_(r+1)`` of ``Lap`` (eigenvalues ascending; the consensus zero is ``lambda_1``).

    Examples
    --------
    >>> net = ClusteredNetwork([[0, 2], [1, 3]], [[0, 2, 5.0], [1, 3, 5.0], [2, 3, 0.5]])
    >>> net.n_agents, net.n_clusters, net.cluster_sizes
    (4, 2, (2, 2))
    >>> round(net.eps_coupling, 6)
    0.1
    >>> np.round(net.slow_eigenvalues(), 4)
    array([ 0.    , -0.4751])
    """

    clusters: tuple[tuple[int, ...], ...]
    edges: np.ndarray
    F: np.ndarray = field(default_factory=lambda: np.zeros((1, 1)))
    B: Any = None
    eps_override: float | None = None

    def __post_init__(self) -> None:
        clusters, cluster_of = self._check_clusters(self.clusters)
        n = cluster_of.size
        object.__setattr__(self, "clusters", clusters)
        object.__setattr__(self, "_cluster_of", cluster_of)
        edges = self._check_edges(self.edges, n)
        object.__setattr__(self, "edges", edges)
        F = as_matrix(self.F, "F")
        check_square(F, "F")
        if F.shape[0] == 0:
            raise DimensionError("F must be at least 1 x 1 (the agent state dimension s >= 1)")
        check_marginally_stable(F)
        object.__setattr__(self, "F", F)
        s = F.shape[0]
        object.__setattr__(self, "B", self._check_B(self.B, n * s))
        if self.eps_override is not None:
            object.__setattr__(self, "eps_override", check_eps(self.eps_override))
        self._check_internal_connectivity()

    # validation (the checks are in _network_checks) ---------------------------------------------------
    @staticmethod
    def _check_clusters(raw: Any) -> tuple[tuple[tuple[int, ...], ...], np.ndarray]:
        return check_clusters(raw)

    @staticmethod
    def _check_edges(raw: Any, n: int) -> np.ndarray:
        return check_edges(raw, n)

    @staticmethod
    def _check_B(raw: Any, ns: int) -> sp.csr_array:
        return check_B(raw, ns)

    def _check_internal_connectivity(self) -> None:
        check_internal_connectivity(self)

    # sizes ----------------------------------------------------------------------------------------------
    @property
    def n_agents(self) -> int:
        """Number of agents n."""
        return int(self._cluster_of.size)  # type: ignore[attr-defined]

    @property
    def n_clusters(self) -> int:
        """Number of clusters r."""
        return len(self.clusters)

    @property
    def state_dim(self) -> int:
        """Agent state dimension s."""
        return int(self.F.shape[0])

    @property
    def cluster_sizes(self) -> tuple[int, ...]:
        """``(n_1, ..., n_r)``."""
        return tuple(len(c) for c in self.clusters)

    @property
    def n_states(self) -> int:
        """Number of network states n s."""
        return self.n_agents * self.state_dim

    @property
    def n_inputs(self) -> int:
        """Number of agent inputs n s (columns of ``B``)."""
        return int(self.B.shape[1])

    @property
    def n_slow(self) -> int:
        """Number of slow states r s (cluster averages)."""
        return self.n_clusters * self.state_dim

    @property
    def n_reduced_inputs(self) -> int:
        """Dimension r s of the reduced input ``u_tilde`` (``u = M u_tilde``)."""
        return self.n_clusters * self.state_dim

    @property
    def n_edges(self) -> int:
        """Number of edges."""
        return int(self.edges.shape[0])

    @property
    def cluster_of(self) -> np.ndarray:
        """Cluster index of every agent, int array of shape (n,)."""
        return self._cluster_of  # type: ignore[attr-defined]

    @property
    def edge_index(self) -> np.ndarray:
        """Agent pairs ``(i, j)``, ``i < j``, int array of shape (n_edges, 2)."""
        return self.edges[:, :2].astype(np.int64)

    @property
    def edge_weight(self) -> np.ndarray:
        """Coupling weights, shape (n_edges,)."""
        return self.edges[:, 2].copy()

    @functools.cached_property
    def internal_edges(self) -> np.ndarray:
        """Boolean mask of shape (n_edges,): both ends in the same cluster."""
        ij = self.edge_index
        return self.cluster_of[ij[:, 0]] == self.cluster_of[ij[:, 1]]

    # Laplacians -----------------------------------------------------------------------------------------
    def _laplacian(self, mask: np.ndarray | None) -> sp.csr_array:
        n = self.n_agents
        ij, w = self.edge_index, self.edges[:, 2]
        if mask is not None:
            ij, w = ij[mask], w[mask]
        rows = np.concatenate([ij[:, 0], ij[:, 1]])
        cols = np.concatenate([ij[:, 1], ij[:, 0]])
        adj = sp.csr_array((np.concatenate([w, w]), (rows, cols)), shape=(n, n))
        deg = np.asarray(adj.sum(axis=1)).ravel()
        lap = sp.csr_array(sp.diags_array(deg, format="csr") - adj)
        lap.sort_indices()
        return lap

    @functools.cached_property
    def Lap(self) -> sp.csr_array:
        """Weighted Laplacian ``Lap = D - Adj`` (n, n), CSR; ``Lap 1 = 0``. (The paper's ``L`` is ``-Lap``.)"""
        return self._laplacian(None)

    @functools.cached_property
    def L_I(self) -> sp.csr_array:
        """Intra-cluster Laplacian (n, n), CSR: block-diagonal after sorting agents by cluster."""
        return self._laplacian(self.internal_edges)

    @functools.cached_property
    def L_ext(self) -> sp.csr_array:
        """Inter-cluster Laplacian with the actual (absolute) weights (n, n), CSR; ``Lap = L_I + L_ext``."""
        return self._laplacian(~self.internal_edges)

    @property
    def L_E(self) -> sp.csr_array:
        """Scaled external Laplacian ``L_ext / eps`` (n, n), CSR, so that ``Lap = L_I + eps L_E``."""
        return sp.csr_array(self.L_ext / self.eps)

    # eps estimates --------------------------------------------------------------------------------------
    @functools.cached_property
    def internal_lambda2(self) -> np.ndarray:
        """``lambda_2(L_I^alpha)`` of every cluster, shape (r,); ``nan`` for one-agent clusters."""
        out = np.full(self.n_clusters, np.nan)
        L_I = sp.csr_array(self.L_I)
        for a, members in enumerate(self.clusters):
            if len(members) < 2:
                continue
            idx = np.asarray(members)
            sub = L_I[idx][:, idx]
            lam, _ = smallest_laplacian_eigenpairs(sub, 2, vectors=False)
            out[a] = lam[1]
        return out

    @functools.cached_property
    def external_norm(self) -> float:
        """``||L_ext||_2`` (its largest eigenvalue, as it is PSD)."""
        L = self.L_ext
        if L.nnz == 0:
            return 0.0
        if self.n_agents <= DENSE_EIG_AGENTS:
            return float(sla.eigh(L.toarray(), eigvals_only=True)[-1])
        return float(spla.eigsh(sp.csc_array(L), k=1, which="LA", return_eigenvectors=False)[0])

    @functools.cached_property
    def eps_coupling(self) -> float:
        """Coupling-ratio estimate ``||L_ext||_2 / min_alpha lambda_2(L_I^alpha)`` (0 without external edges)."""
        lam2 = self.internal_lambda2
        if np.all(np.isnan(lam2)):
            raise ModelError("every cluster has one agent: there are no fast states and no eps")
        return self.external_norm / float(np.nanmin(lam2))

    @functools.cached_property
    def eps_spectral(self) -> float:
        """Spectral estimate ``lambda_r / lambda_(r+1)`` of ``Lap`` (ascending eigenvalues, zero first)."""
        r = self.n_clusters
        if r >= self.n_agents:
            raise ModelError("every cluster has one agent: there are no fast states and no eps")
        lam = self.laplacian_eigenvalues
        return float(abs(lam[r - 1]) / abs(lam[r]))

    @functools.cached_property
    def laplacian_eigenvalues(self) -> np.ndarray:
        """The ``r + 1`` smallest eigenvalues of ``Lap`` (ascending, the consensus zero first), shape (r + 1,).

        Only ``r`` when every agent is its own cluster (``r = n``).
        """
        k = min(self.n_clusters + 1, self.n_agents)
        lam, _ = smallest_laplacian_eigenpairs(self.Lap, k, vectors=False)
        lam.setflags(write=False)
        return lam

    @property
    def eps(self) -> float:
        """The eps of the split ``Lap = L_I + eps L_E``: ``eps_override`` if given, else :attr:`eps_coupling`.

        The coupling ratio is used (not the spectral ratio) because it bounds the spectral ratio from above, so it
        is the conservative choice, and it needs no global eigenvalue problem (only per-cluster ones).
        """
        if self.eps_override is not None:
            return self.eps_override
        eps = self.eps_coupling
        if eps == 0:
            raise ModelError(
                "the network has no inter-cluster edges: the clusters are decoupled and eps = 0; "
                "choose a scaling with eps_override (eps = ... in a model file)"
            )
        return eps

    # coordinates ----------------------------------------------------------------------------------------
    @functools.cached_property
    def U1(self) -> np.ndarray:
        """Cluster indicator ``U`` (n, r): ``U[i, alpha] = 1`` if agent i is in cluster alpha (dense)."""
        U = np.zeros((self.n_agents, self.n_clusters))
        U[np.arange(self.n_agents), self.cluster_of] = 1.0
        U.setflags(write=False)
        return U

    @property
    def U(self) -> np.ndarray:
        """Alias of :attr:`U1`: the n x r indicator (``U ⊗ I_s`` is :attr:`M`)."""
        return self.U1

    @functools.cached_property
    def T1(self) -> np.ndarray:
        """Cluster averaging ``T1 = (U'U)^-1 U'`` (r, n), dense."""
        T1 = averaging_map(self.clusters, self.n_agents)
        T1.setflags(write=False)
        return T1

    @functools.cached_property
    def G1(self) -> sp.csr_array:
        """Fast-variable map (n - r, n), CSR: rows ``e_i' - e_ref(alpha)'`` per non-reference agent, so ``G1 U = 0``.

        Rows go cluster by cluster, agents in the order listed; the reference agent is the first one listed.
        """
        rows, cols, vals = [], [], []
        k = 0
        for members in self.clusters:
            ref = members[0]
            for i in members[1:]:
                rows += [k, k]
                cols += [i, ref]
                vals += [1.0, -1.0]
                k += 1
        return sp.csr_array((vals, (rows, cols)), shape=(self.n_agents - self.n_clusters, self.n_agents))

    @functools.cached_property
    def T(self) -> np.ndarray:
        """Slow-state map ``T = T1 ⊗ I_s`` (r s, n s), dense: ``y = T x`` are the cluster averages."""
        T = np.kron(self.T1, np.eye(self.state_dim))
        T.setflags(write=False)
        return T

    @functools.cached_property
    def G(self) -> sp.csr_array:
        """Fast-state map ``G = G1 ⊗ I_s`` ((n - r) s, n s), CSR."""
        return sp.csr_array(sp.kron(self.G1, sp.eye_array(self.state_dim), format="csr"))

    @functools.cached_property
    def M(self) -> np.ndarray:
        """Projection ``M = blkdiag(1_{n_1}, ..., 1_{n_r}) ⊗ I_s`` in the agents' order (n s, r s), dense.

        ``u = M u_tilde`` gives every agent of cluster alpha the reduced input ``u_tilde^alpha``.
        """
        M = np.kron(self.U1, np.eye(self.state_dim))
        M.setflags(write=False)
        return M

    def cluster_state_indices(self, alpha: int) -> np.ndarray:
        """Indices into the network state ``x`` (length n s) of the agents of cluster ``alpha``."""
        s = self.state_dim
        idx = np.asarray(self.clusters[alpha])
        return (idx[:, None] * s + np.arange(s)).ravel()

    # dynamics -------------------------------------------------------------------------------------------
    @functools.cached_property
    def A(self) -> sp.csr_array:
        """State matrix ``A = I_n ⊗ F - Lap ⊗ I_s`` (n s, n s), CSR (``full().A`` is the dense form)."""
        n, s = self.n_agents, self.state_dim
        A = sp.kron(sp.eye_array(n), sp.csr_array(self.F)) - sp.kron(self.Lap, sp.eye_array(s))
        A = sp.csr_array(A)
        A.eliminate_zeros()
        A.sort_indices()
        return A

    def _require_dense(self, what: str) -> None:
        if self.n_states > DENSE_LIMIT:
            raise ModelError(
                f"{what} forms dense {self.n_states} x {self.n_states} matrices; refused above DENSE_LIMIT = "
                f"{DENSE_LIMIT} states (use the sparse A, B, Lap attributes instead)"
            )

    def full(self) -> LTISystem:
        """The network as a dense :class:`LTISystem` ``(A, B)`` of n s states (refused above DENSE_LIMIT)."""
        self._require_dense("full()")
        return LTISystem(self.A.toarray(), self.B.toarray())

    def sparse_system(self, *, cluster_inputs: bool = False) -> SparseLTISystem:
        """The network as a :class:`SparseLTISystem` (any size; no dense ``n s x n s`` matrix).

        Parameters
        ----------
        cluster_inputs : bool, default False
            Use the input matrix ``B M`` (the reduced input ``u_tilde``, r s columns, as the reduced designs explore)
            instead of ``B`` (n s columns).
        """
        B = self.B @ self.M if cluster_inputs else self.B
        return SparseLTISystem(self.A, B.toarray() if sp.issparse(B) else np.asarray(B))

    def to_sp(self, *, projected: bool = False, eps: float | None = None) -> SPDecomposition:
        """SP form in the coordinates ``[y; z] = [T; G] x`` (paper Section 5.1 and Appendix C), via :func:`decompose`.

        Parameters
        ----------
        projected : bool
            Use the input matrix ``B M`` (reduced input ``u_tilde``, r s columns) instead of ``B`` (n s columns).
        eps : float, optional
            Scaling of the fast block; default :attr:`eps`.

        Returns
        -------
        SPDecomposition
            ``A22`` is Hurwitz because every cluster is internally connected (and eps small enough for the
            inter-cluster part of ``A22`` not to spoil it; if it does, :class:`AssumptionError` says so).
        """
        self._require_dense("to_sp()")
        B = self.B.toarray()
        if projected:
            B = B @ self.M
        return decompose(self.A.toarray(), B, T=self.T, G=self.G.toarray(), eps=self.eps if eps is None else eps)

    def slow_eigenvalues(self) -> np.ndarray:
        """The r slowest eigenvalues of ``A`` (the zero/consensus mode included, as the paper counts them).

        ``A = I ⊗ F - Lap ⊗ I`` has eigenvalues ``eig(F) - mu_k`` over the Laplacian eigenvalues ``mu_k``; the slow
        ones are those of the r smallest ``mu_k`` (sparse shift-invert Lanczos for large n).

        Returns
        -------
        ndarray of shape (r s,)
            For each of the r slowest Laplacian modes (zero first), the s values ``eig(F) - mu_k``; real when
            ``F`` has real eigenvalues (e.g. ``F = 0``: ``0, -mu_2, ..., -mu_r``).
        """
        mu = self.laplacian_eigenvalues[: self.n_clusters]
        lamF = np.linalg.eigvals(self.F)
        lamF = lamF[np.lexsort((lamF.imag, -lamF.real))]
        out = (lamF[None, :] - mu[:, None]).ravel()
        if np.all(np.abs(out.imag) <= 1e-12 * max(1.0, float(np.abs(out).max()))):
            out = out.real
        return out

    @functools.cached_property
    def fast_bandwidth(self) -> float:
        """Slowest fast rate in rad/s: ``min |eig(F) - mu_(r+1)|`` over the fast Laplacian modes.

        The fast eigenvalues of ``A = I ⊗ F - Lap ⊗ I`` are ``eig(F) - mu_k``, ``k > r``; with ``F`` marginally
        stable their modulus grows with ``mu_k``, so the slowest is at ``mu_(r+1)``. It agrees with
        ``to_sp().system.fast_bandwidth`` (``min |eig(A22)| / eps``) up to O(eps^2) (network25: 18.2217 vs
        18.2206), and needs only the sparse eigenvalues of :attr:`laplacian_eigenvalues`, so it serves
        networks too large for the dense SP form.
        """
        r = self.n_clusters
        if r >= self.n_agents:
            raise ModelError("every cluster has one agent: there are no fast states and no fast bandwidth")
        mu = float(self.laplacian_eigenvalues[r])
        return float(np.min(np.abs(np.linalg.eigvals(self.F) - mu)))

    @functools.cached_property
    def fast_decay_rate(self) -> float:
        """Slowest decay of the fast modes in 1/s: ``min |Re(eig(F) - mu_(r+1))|``.

        As :attr:`fast_bandwidth`, but the real part: the two differ when ``F`` oscillates (``F = rot(w)``
        gives fast modes ``-mu_k +- j w``, decaying at ``mu_k`` whatever ``w``). The boundary layer lasts as long
        as this decay.
        """
        r = self.n_clusters
        if r >= self.n_agents:
            raise ModelError("every cluster has one agent: there are no fast states and no fast decay rate")
        mu = float(self.laplacian_eigenvalues[r])
        return float(np.min(np.abs((np.linalg.eigvals(self.F) - mu).real)))

    @property
    def is_connected(self) -> bool:
        """Whether the whole graph is connected (the paper assumes so; not required here)."""
        return csgraph.connected_components(self.Lap, directed=False)[0] == 1

    # derived networks -----------------------------------------------------------------------------------
    def with_eps(self, eps: float) -> ClusteredNetwork:
        """The network with the inter-cluster weights rescaled so that its eps is ``eps`` (``L_I``, ``L_E`` kept).

        This is the physical eps sweep of the theory (``Lap = L_I + eps L_E`` with fixed ``L_I``, ``L_E``); an
        ``eps_override`` moves along with it.
        """
        eps = check_eps(eps)
        factor = eps / self.eps
        edges = np.array(self.edges)
        edges[~self.internal_edges, 2] *= factor
        return dataclasses.replace(self, edges=edges, eps_override=None if self.eps_override is None else eps)

    def __repr__(self) -> str:
        return (
            f"ClusteredNetwork(n_agents={self.n_agents}, n_clusters={self.n_clusters}, state_dim={self.state_dim}, "
            f"n_edges={self.n_edges})"
        )

    # generators -----------------------------------------------------------------------------------------
    @classmethod
    def random(
        cls,
        cluster_sizes: Sequence[int],
        *,
        internal: tuple[float, float] = (5.0, 10.0),
        external: tuple[float, float] = (0.1, 0.5),
        p_internal: float | None = None,
        p_external: float | None = None,
        seed: int | np.random.Generator | None = None,
        shuffle: bool = False,
        state_dim: int = 1,
        F: Any = None,
        B: Any = None,
    ) -> ClusteredNetwork:
        """A random clustered network with internally connected clusters.

        Each cluster gets a random spanning tree (each agent, in random order, attaches to a uniformly chosen
        earlier one) plus every other intra-cluster pair with probability ``p_internal``; the clusters are joined
        by a random spanning tree over clusters (one agent pair per tree edge, so the graph is connected) plus
        every other inter-cluster pair with probability ``p_external``. Weights are uniform in the given ranges.

        Parameters
        ----------
        cluster_sizes : sequence of int
            ``(n_1, ..., n_r)``, each >= 1.
        internal, external : (float, float)
            Ranges ``(lo, hi)``, ``0 < lo <= hi``, of intra- and inter-cluster weights.
        p_internal : float, optional
            Probability of each extra intra-cluster pair; default ``min(0.3, 4 / (n_alpha - 1))`` per cluster
            (about 4 extra neighbours per agent at most, so big clusters stay sparse).
        p_external : float, optional
            Probability of each extra inter-cluster pair; default: one extra edge per cluster on average.
        seed : int or numpy Generator, optional
        shuffle : bool
            Permute the agent indices, so clusters are scattered over ``0..n-1``.
        state_dim : int
            Agent state dimension s (ignored when ``F`` is given).
        F : array_like of shape (s, s), optional
            Default zeros.
        B : optional
            As in the constructor.

        Returns
        -------
        ClusteredNetwork

        Examples
        --------
        >>> net = ClusteredNetwork.random([3, 4, 5], seed=1, shuffle=True)
        >>> net.n_agents, net.cluster_sizes
        (12, (3, 4, 5))
        """
        clusters, edges, F = random_network_parts(
            cluster_sizes,
            internal=internal,
            external=external,
            p_internal=p_internal,
            p_external=p_external,
            seed=seed,
            shuffle=shuffle,
            state_dim=state_dim,
            F=F,
        )
        return cls(clusters=clusters, edges=edges, F=F, B=B)
