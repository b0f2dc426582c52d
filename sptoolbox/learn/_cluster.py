"""Learners for clustered consensus networks (paper Sections 5-6, Algorithm 3) on the one Kleinman core.

They receive cluster membership as a design input (which agent a local aggregator averages), never the model:

- :class:`ClusterADP` (centralized reduced design): the cluster averages ``y = T x`` from local aggregators are
  the signal, the reduced input ``u_tilde`` (back-projected to the agents by ``u = M u_tilde``) is the input.
- :class:`DecentralizedClusterADP` (Algorithm 3): one small iteration per cluster on its own average
  ``y^alpha`` and its own input ``u_tilde^alpha``, with per-cluster weights ``Q^alpha``, ``R^alpha``.
"""

from __future__ import annotations

import numbers
import time
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
import scipy.linalg

from sptoolbox._core._checks import check_partition
from sptoolbox._core._clusters import averaging_map
from sptoolbox._core._warn import warn
from sptoolbox.errors import ConvergenceError, ConvergenceWarning, DataError, DimensionError, ModelError

from ._adp import OffPolicyADP
from ._base import Check, Interval, Options, optional
from ._data import as_signal, build_data_matrices
from ._kleinman import IterationRecord, kleinman_offpolicy
from ._uncertainty import GainUncertainty, jackknife_gain
from ._weights import validate_weights

__all__ = ["ClusterADP", "DecentralizedClusterADP", "cluster_averages"]


def _check_clusters(clusters: Any) -> list[np.ndarray]:
    """Clusters as lists of 0-based agent indices that partition ``range(n)``."""
    if isinstance(clusters, str | bytes) or not isinstance(clusters, Sequence) or len(clusters) == 0:
        raise ModelError("clusters must be a non-empty list of lists of agent indices")
    out = []
    for a, members in enumerate(clusters):
        idx = np.asarray(members)
        if idx.ndim != 1 or idx.size == 0 or not np.issubdtype(idx.dtype, np.integer):
            raise ModelError(f"cluster {a} must be a non-empty list of integer agent indices; found {members!r}")
        out.append(idx.astype(int))
    check_partition(out, unassigned="are missing")
    return out


def cluster_averages(x: np.ndarray, clusters: Sequence[np.ndarray], state_dim: int) -> np.ndarray:
    """Cluster averages ``y = (T1 ⊗ I_s) x`` of agent states, computed from membership alone.

    Parameters
    ----------
    x : ndarray of shape (N, n s)
        Agent states, agent ``i`` occupying columns ``i s .. i s + s - 1``.
    clusters : list of index arrays
    state_dim : int
        ``s``.

    Returns
    -------
    ndarray of shape (N, r s)
        Cluster ``alpha`` occupies columns ``alpha s .. alpha s + s - 1``.
    """
    N, s = x.shape[0], state_dim
    n = x.shape[1] // s
    T1 = averaging_map(clusters, n, sparse=True)
    # Agents as rows: (n, N s) -> (r, N s) -> (N, r s).
    y = T1 @ x.reshape(N, n, s).transpose(1, 0, 2).reshape(n, N * s)
    return np.ascontiguousarray(y.reshape(len(clusters), N, s).transpose(1, 0, 2).reshape(N, len(clusters) * s))


def _reduced_input(u: np.ndarray, clusters: Sequence[np.ndarray], state_dim: int) -> np.ndarray:
    """The reduced input: ``u`` itself when it has r s columns, else agent inputs averaged per cluster.

    Agent-level inputs must be back-projected (``u = M u_tilde``: equal for all agents of a cluster), otherwise
    there is no reduced input to learn a gain for.
    """
    r, n = len(clusters), sum(idx.size for idx in clusters)
    if u.shape[1] == r * state_dim:
        return u
    if u.shape[1] != n * state_dim:
        raise DataError(
            f"u has {u.shape[1]} columns; expected {r * state_dim} (the reduced input u_tilde) or {n * state_dim} "
            f"(agent inputs u = M u_tilde) for {r} clusters of {n} agents with state dimension {state_dim}"
        )
    us = u.reshape(u.shape[0], n, state_dim)
    out = []
    for a, idx in enumerate(clusters):
        block = us[:, idx, :]
        mean = block.mean(axis=1)
        spread = float(np.max(np.abs(block - mean[:, None, :]), initial=0.0))
        if spread > 1e-9 * max(1.0, float(np.max(np.abs(block), initial=0.0))):
            raise DataError(
                f"agent inputs of cluster {a} differ (by up to {spread:.3g}): the data were not generated with "
                "u = M u_tilde, so there is no reduced input; record u_tilde instead"
            )
        out.append(mean)
    return np.concatenate(out, axis=1)


def _state_dim(x: np.ndarray, n_agents: int, given: int | None) -> int:
    if given is not None:  # a positive integer (checked by the estimator's constraints)
        s = int(given)
    else:
        if x.shape[1] % n_agents:
            raise DataError(f"x has {x.shape[1]} columns, not a multiple of the {n_agents} agents in clusters")
        s = x.shape[1] // n_agents
    if x.shape[1] != n_agents * s:
        raise DataError(f"x has {x.shape[1]} columns; expected {n_agents * s} ({n_agents} agents x state_dim {s})")
    return s


def _per_cluster_ok(value: Any) -> bool:
    """A number or a matrix, or a list or tuple of those (None allowed in a list: a default per-cluster K0)."""
    def numeric(v: Any) -> bool:
        if isinstance(v, str | bytes):
            return False
        try:
            np.array(v, dtype=float)
        except (TypeError, ValueError):
            return False
        return True

    if numeric(value):
        return True
    return isinstance(value, list | tuple) and all(v is None or numeric(v) for v in value)


class ClusterADP(OffPolicyADP):
    """Centralized reduced-dimensional ADP for a clustered network (paper Section 5).

    Local aggregators average the states of their cluster; the central learner feeds these averages
    ``y = T x`` (r s columns) and the reduced input ``u_tilde`` (back-projected to the agents by
    ``u = M u_tilde``) to the Kleinman core. By the SP analysis of Section 5 the learned gain is the aggregate
    slow-model LQR gain ``Kbar`` up to O(eps).

    Parameters
    ----------
    clusters : list of lists of int
        Agent indices (0-based) of each cluster; any order, must partition the agents.
    state_dim : int, optional
        Agent state dimension ``s`` (default: ``x`` columns / number of agents).

    Other Parameters
    ----------------
    Q, R : float or array_like of shape (r s, r s)
        Keyword arguments of :class:`OffPolicyADP` (as are the ones below), for the reduced signal (r s) and
        the reduced input (r s).
    K0 : array_like of shape (r s, r s), optional
    tol : float
    max_iter : int
    discard : float
    interval : float, optional
    raise_on_max_iter : bool

    Notes
    -----
    ``fit`` reads ``trajectory.x`` (agent states, N x n s) and ``trajectory.u``: either the reduced input
    (N x r s) or the agent inputs (N x n s), which must then equal ``M u_tilde``. Data without ``x`` are read as
    already aggregated: ``trajectory.y`` (N x r s) holds the cluster averages ``T x``, in the cluster order.
    Fitted attributes as in :class:`OffPolicyADP`; ``K_`` has shape (r s, r s) and the control is ``u = -M K_ T x``.
    """

    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "clusters": [Check(lambda v: isinstance(v, Sequence) and not isinstance(v, str | bytes) and len(v) > 0,
                           "a non-empty list of lists of agent indices")],
        "state_dim": [optional(Interval(numbers.Integral, 1, None, closed="left", desc="a positive integer"))],
        **OffPolicyADP._parameter_constraints,
    }

    def __init__(
        self,
        *,
        clusters: Any,
        state_dim: int | None = None,
        Q: Any,
        R: Any,
        K0: Any = None,
        tol: float = 1e-8,
        max_iter: int = 50,
        discard: float = 0.0,
        interval: float | None = None,
        raise_on_max_iter: bool = True,
    ) -> None:
        super().__init__(Q=Q, R=R, K0=K0, tol=tol, max_iter=max_iter, discard=discard, interval=interval,
                         raise_on_max_iter=raise_on_max_iter)
        self.clusters = clusters
        self.state_dim = state_dim

    def _cluster_data(self, trajectory: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[np.ndarray], int]:
        """``(t, y, u_tilde, clusters, s)``: cluster averages and reduced input from agent-level data.

        Without agent states ``x``, the trajectory's ``y`` (r s columns) is taken as the averages the local
        aggregators already formed.
        """
        for attr in ("t", "u"):
            if getattr(trajectory, attr, None) is None:
                raise DataError(f"{type(self).__name__} needs trajectory.{attr}, which is missing")
        clusters = _check_clusters(self.clusters)
        n = sum(idx.size for idx in clusters)
        t = np.asarray(trajectory.t, dtype=float)
        if getattr(trajectory, "x", None) is None:
            if getattr(trajectory, "y", None) is None:
                raise DataError(
                    f"{type(self).__name__} needs trajectory.x (agent states) or trajectory.y (the cluster averages "
                    "of the local aggregators); the data have neither"
                )
            y = as_signal(trajectory.y, "y", t.shape[0] if t.ndim == 1 else None)
            r = len(clusters)
            s = self.state_dim if self.state_dim is not None else max(1, y.shape[1] // r)
            if y.shape[1] != r * s:
                raise DataError(
                    f"y has {y.shape[1]} columns; expected {r * s} cluster averages ({r} clusters x state_dim {s})"
                )
            u = as_signal(trajectory.u, "u", y.shape[0])
            return t, y, _reduced_input(u, clusters, int(s)), clusters, int(s)
        x = as_signal(trajectory.x, "x", t.shape[0] if t.ndim == 1 else None)
        s = _state_dim(x, n, self.state_dim)
        u = as_signal(trajectory.u, "u", x.shape[0])
        return t, cluster_averages(x, clusters, s), _reduced_input(u, clusters, s), clusters, s

    def _select_signal(self, trajectory: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, str]:
        t, y, u, _, _ = self._cluster_data(trajectory)
        return t, y, u, "y"


class DecentralizedClusterADP(ClusterADP):
    """Cluster-wise decentralized ADP (paper Algorithm 3): one small Kleinman iteration per cluster.

    Cluster ``alpha`` learns ``K^alpha`` (s x s) from its own average ``y^alpha`` (s columns) and its own input
    ``u_tilde^alpha`` only, with its own weights; the result is the block-diagonal gain
    ``K = blkdiag(K^1, ..., K^r)`` applied as ``u = -M K T x``. Each cluster's work is independent of the others.

    Parameters
    ----------
    clusters : list of lists of int
        Agent indices of each cluster (0-based, any order, a partition).
    state_dim : int, optional
        Agent state dimension ``s``.
    n_jobs : int, optional
        Threads for the per-cluster iterations (``None`` or 1: serial; -1: one per CPU). The clusters are
        independent, so the result is the same for any value (bit for bit); see docs/benchmarks.md for when
        threads pay (numpy releases the GIL only inside its array loops).

    Other Parameters
    ----------------
    Q, R : float, array_like (s, s), or a list of those (one per cluster)
        Per-cluster weights ``Q^alpha``, ``R^alpha``; a single value applies to every cluster. Like the ones
        below, keyword arguments of :class:`OffPolicyADP`.
    K0 : None, array_like (s, s), or list of those
        Per-cluster initial gains (default zeros: each cluster's decoupled model must then be stable).
    tol : float
        As in :class:`OffPolicyADP` (as are the ones below), shared by all clusters.
    max_iter : int
    discard : float
    interval : float, optional
    raise_on_max_iter : bool

    Attributes
    ----------
    K_ : ndarray of shape (r s, r s)
        Block-diagonal gain.
    gains_ : list of ndarray of shape (s, s)
        ``K^alpha`` per cluster.
    P_ : ndarray of shape (r s, r s)
        Block-diagonal cost matrices.
    history_ : list of list of IterationRecord
        Per-cluster iteration histories.
    n_iter_ : int
        Largest iteration count over the clusters (``n_iter_per_cluster_`` has each).
    converged_ : bool
        All clusters converged.
    n_samples_, unknowns_ : int
        Intervals used and unknowns per cluster (``s(s+1)/2 + s^2``).
    rank_, condition_ : int, float
        Smallest rank and largest condition number over the clusters.
    exploration_time_, interval_, learn_time_ : float
    residual_ : float
        Largest final relative residual over the clusters.
    """

    _fitted_attrs = OffPolicyADP._fitted_attrs | {"gains_", "n_iter_per_cluster_"}
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        **ClusterADP._parameter_constraints,
        "Q": [Check(_per_cluster_ok, "a number, a matrix or a list of one per cluster")],
        "R": [Check(_per_cluster_ok, "a number, a matrix or a list of one per cluster")],
        "K0": [optional(Check(_per_cluster_ok, "a number, a matrix or a list of one per cluster"))],
        "n_jobs": [Interval(numbers.Integral, 1, None, closed="left", desc="a positive integer"),
                   Options((-1,), desc="-1 (one per CPU)"), None],
    }

    def __init__(
        self,
        *,
        clusters: Any,
        state_dim: int | None = None,
        n_jobs: int | None = None,
        Q: Any,
        R: Any,
        K0: Any = None,
        tol: float = 1e-8,
        max_iter: int = 50,
        discard: float = 0.0,
        interval: float | None = None,
        raise_on_max_iter: bool = True,
    ) -> None:
        super().__init__(clusters=clusters, state_dim=state_dim, Q=Q, R=R, K0=K0, tol=tol, max_iter=max_iter,
                         discard=discard, interval=interval, raise_on_max_iter=raise_on_max_iter)
        self.n_jobs = n_jobs

    def _threads(self, r: int) -> int:
        """Worker threads for ``r`` clusters from ``n_jobs``."""
        import os

        n_jobs = self.n_jobs  # None, -1 or a positive integer (checked by the constraints)
        if n_jobs is None:
            return 1
        n = (os.cpu_count() or 1) if n_jobs == -1 else int(n_jobs)
        return max(1, min(n, r))

    @property
    def condition_(self) -> float:
        """Largest condition number over the clusters (computed on first access)."""
        return max(d.condition for d in self._datas)

    @staticmethod
    def _per_cluster(value: Any, r: int, name: str) -> list[Any]:
        """A single weight (scalar or 2-D) for every cluster, or a list of r of them (1-D or 3-D overall)."""
        try:
            ndim = np.ndim(value)
        except ValueError:  # a ragged list mixing scalars and matrices: per-cluster values of mixed kinds
            ndim = -1
        if ndim in (0, 2):
            return [value] * r
        if isinstance(value, list | tuple):
            if len(value) != r:
                raise DimensionError(f"{name} lists {len(value)} per-cluster values; expected one per cluster ({r})")
            return list(value)
        raise DimensionError(f"{name} must be a scalar, an (s, s) matrix, or a list of one per cluster")

    def uncertainty(self, n_blocks: int = 8) -> GainUncertainty:
        """The block-jackknife uncertainty of the block-diagonal gain: each cluster's, combined.

        Each cluster's gain is refitted from its own data (:meth:`OffPolicyADP.uncertainty`); the standard
        errors add in quadrature, ``K_rel = sqrt(sum_a se_a^2) / ||K||``, and the per-block values are the worst
        cluster's.
        """
        if isinstance(n_blocks, bool) or not isinstance(n_blocks, int | np.integer) or n_blocks < 2:
            raise ModelError(f"n_blocks must be an integer >= 2; got {n_blocks!r}")
        gains = self.gains_  # NotFittedError before fit
        parts = [jackknife_gain(data, Q, R, K, n_blocks=int(n_blocks), tol=float(self.tol),
                                max_iter=int(self.max_iter))
                 for data, (Q, R), K in zip(self._datas, self._cluster_weights, gains, strict=True)]
        norm_K = float(np.linalg.norm(self.K_)) or 1.0
        se = [p.K_rel * (float(np.linalg.norm(K)) or 1.0) for p, K in zip(parts, self.gains_, strict=True)]
        failed = tuple(f"cluster {a} {msg}" for a, p in enumerate(parts) for msg in p.failed)
        B = min(p.n_blocks for p in parts)
        n_done = min(len(p.block_K_rel) for p in parts)  # a cluster's jackknife stops at its first failed refit
        blocks = tuple(max(p.block_K_rel[b] for p in parts) for b in range(n_done))
        return GainUncertainty(K_rel=float(np.sqrt(np.sum(np.square(se)))) / norm_K,
                               block_K_rel_max=max(p.block_K_rel_max for p in parts), n_blocks=B, block_K_rel=blocks,
                               failed=failed)

    def fit(self, trajectory: Any) -> DecentralizedClusterADP:
        """Learn ``K^alpha`` for every cluster from one trajectory (agent states ``x``, input ``u``).

        Returns
        -------
        self
        """
        start = time.perf_counter()
        self._validate_params()
        t, y, u, clusters, s = self._cluster_data(trajectory)
        r = len(clusters)
        Qs = self._per_cluster(self.Q, r, "Q")
        Rs = self._per_cluster(self.R, r, "R")
        K0s = self._per_cluster(self.K0, r, "K0") if self.K0 is not None else [None] * r
        interval = self.interval if self.interval is not None else getattr(trajectory, "interval", None)

        threads = self._threads(r)

        def fit_cluster(a: int) -> tuple[Any, Any, Any]:
            # Cluster a sees its own columns of y and u_tilde and its own weights only.
            cols = slice(a * s, (a + 1) * s)
            try:
                Q, R, K0 = validate_weights(Qs[a], Rs[a], K0s[a], s, s, f"y^{a}")
            except (DimensionError, ModelError) as exc:
                raise type(exc)(f"cluster {a}: {exc}") from None
            data = build_data_matrices(t, y[:, cols], u[:, cols], interval=interval, discard=self.discard,
                                       signal_name=f"y^{a} (average of cluster {a})")
            try:
                res = kleinman_offpolicy(data, Q, R, K0, tol=float(self.tol), max_iter=int(self.max_iter),
                                         raise_on_max_iter=bool(self.raise_on_max_iter))
            except ConvergenceError as exc:
                raise ConvergenceError(f"cluster {a}: {exc}", exc.history) from None
            return data, res, (Q, R)

        if threads == 1:
            results = [fit_cluster(a) for a in range(r)]
        else:
            from concurrent.futures import ThreadPoolExecutor

            # map returns in cluster order, so the first failing cluster (in order) is the one reported.
            with ThreadPoolExecutor(max_workers=threads) as pool:
                results = list(pool.map(fit_cluster, range(r)))
        gains, Ps, histories, iters, datas, conv, weights = [], [], [], [], [], [], []
        for a, (data, res, QR) in enumerate(results):
            if not res.converged:
                warn(f"{type(self).__name__}: cluster {a} did not converge in {res.n_iter} iteration(s); "
                     "keeping its last iterate", ConvergenceWarning)
            gains.append(res.K)
            Ps.append(res.P)
            histories.append(res.history)
            iters.append(res.n_iter)
            datas.append(data)
            conv.append(res.converged)
            weights.append(QR)
        self.gains_ = gains
        self.K_ = scipy.linalg.block_diag(*gains)
        self.P_ = scipy.linalg.block_diag(*Ps)
        self.history_: list[list[IterationRecord]] = histories
        self.n_iter_per_cluster_ = iters
        self.n_iter_ = max(iters)
        self.converged_ = all(conv)
        self.n_samples_ = datas[0].n_intervals
        self.unknowns_ = datas[0].unknowns
        self.rank_ = min(d.rank for d in datas)
        self._datas = datas
        self._cluster_weights = weights
        self.exploration_time_ = datas[0].exploration_time
        self.interval_ = datas[0].interval
        # The worst cluster's final relative residual (each cluster's is in its history_).
        self.residual_ = float(max(h[-1].relative_residual for h in histories))
        self.learn_time_ = time.perf_counter() - start
        return self

