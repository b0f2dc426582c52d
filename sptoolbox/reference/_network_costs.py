"""Costs on the full network of reduced gains (dense Lyapunov solve, or low-rank ADI on the sparse closed loop)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as sla

from .._core._checks import is_hurwitz_eigenvalues
from .._core._sizes import COST_LIMIT, EIG_GRAMIAN_MIN_STATES, LOWRANK_MIN_STATES
from ..errors import ComputationError, ModelError
from ..models._checks import weight_matrix
from ..models._network import ClusteredNetwork
from ._network_closed_loop import _certified_rightmost, closed_loop_eigenvalues, reduced_closed_loop
from ._network_gains import (
    _cluster_gains,
    _cluster_weights,
    _initial_covariance,
    _initial_state,
    _reduced_gain,
    block_diagonal,
)

__all__ = ["COST_LIMIT", "DecentralCost", "reduced_gain_cost", "decentral_gain_cost"]


@dataclass(frozen=True, eq=False)
class DecentralCost:
    """Cost of a block-diagonal reduced gain on the full network.

    Attributes
    ----------
    J : float
        Total ``sum_alpha J^alpha`` (``inf`` if the closed loop is unstable).
    J_cluster : tuple of r floats
        ``J^alpha = int y^alpha' Q^alpha y^alpha + u_tilde^alpha' R^alpha u_tilde^alpha dt``.
    stable : bool
        Whether the full closed loop is Hurwitz.
    poles : ndarray of shape (n s,) or None
        Eigenvalues of the full closed loop ``A - B M K T`` (from the decomposition the cost needed).
    """

    J: float
    J_cluster: tuple[float, ...]
    stable: bool
    poles: np.ndarray | None = field(default=None, repr=False, compare=False)


_COST_METHODS = ("auto", "dense", "lowrank")


def _cost_method(network: ClusteredNetwork, method: str, what: str, S0: Any) -> str:
    """``"dense"`` or ``"lowrank"`` for a cost on ``network``.

    ``auto``: dense below :data:`LOWRANK_MIN_STATES` states, low-rank from there (with ``x0`` or the default
    ``S0``). Measured on the 20-cluster benchmark family with the same costs to 1e-13: a decentralized gain 0.35 s
    dense vs 0.11 s low-rank at 1,000 agents and 2.3 s vs 0.43 s at 2,000; a learned centralized gain (not exactly
    symmetric) 1.5 s vs 0.46 s and 9.2 s vs 1.2 s.
    """
    if method not in _COST_METHODS:
        raise ModelError(f"unknown method {method!r}; expected one of {', '.join(map(repr, _COST_METHODS))}")
    if method == "auto":
        method = "lowrank" if network.n_states >= LOWRANK_MIN_STATES else "dense"
        if method == "lowrank" and S0 is not None and network.n_states <= COST_LIMIT:
            method = "dense"  # a dense S0 needs the dense solve, which is still allowed here
    if method == "dense" and network.n_states > COST_LIMIT:
        raise ModelError(
            f"{what} with method='dense' needs a dense Lyapunov equation on {network.n_states} states; refused above "
            f"COST_LIMIT = {COST_LIMIT} states (use method='lowrank' or 'auto')"
        )
    if method == "lowrank" and S0 is not None:
        raise ModelError(
            f"{what} with method='lowrank' takes x0 or the default S0 = I, not a dense S0 ({network.n_states} x "
            f"{network.n_states}); give x0, or use method='dense' (up to COST_LIMIT = {COST_LIMIT} states)"
        )
    return method


def _couples_clusters(network: ClusteredNetwork, K_: np.ndarray) -> bool:
    """Whether the reduced gain ``K_`` (r s x r s) has a nonzero outside its s x s diagonal blocks."""
    s = network.state_dim
    off = np.array(K_, dtype=float, copy=True)
    for a in range(network.n_clusters):
        off[a * s : (a + 1) * s, a * s : (a + 1) * s] = 0.0
    return bool(np.any(off != 0))


def _psd_sqrt(W: np.ndarray) -> np.ndarray:
    """Symmetric square root of a PSD weight (round-off negative eigenvalues clipped to 0)."""
    lam, V = np.linalg.eigh(0.5 * (W + W.T))
    return (V * np.sqrt(np.clip(lam, 0.0, None))) @ V.T


def _lowrank_cost(
    network: ClusteredNetwork, K_: np.ndarray, weights: list[tuple[slice, np.ndarray]], x0: np.ndarray | None
) -> tuple[list[float] | None, np.ndarray]:
    """``[trace(W_b (T P T')_bb) for each (rows b, W_b)]`` and the rightmost poles, without dense matrices.

    ``P`` is the Gramian of the cost (``Acl P + P Acl' + S0 = 0``). With ``x0`` (``S0 = x0 x0'``) one low-rank ADI
    run on ``x0`` gives ``T P T' = sum_j (T Z_j)(T Z_j)'``. With ``S0 = I`` the dual run on ``T_b' W_b^(1/2)`` (all
    blocks side by side) gives ``trace(W_b T_b P T_b') = ||Z^(b)||_F^2``, the squared norms of its columns. The
    costs are ``None`` when the closed loop is not Hurwitz (judged on the ``r s + 2`` rightmost poles, ARPACK).
    """
    from ._lowrank import SparseLowRank, lowrank_lyapunov

    T = network.T
    system = network.sparse_system(cluster_inputs=True)
    k = network.n_slow + 2
    Acl: Any
    if _couples_clusters(network, K_):
        # A gain coupling the clusters adds a dense block per pair of clusters (n^2 nonzeros for a full K): keep it
        # as the rank-r s term and solve by Woodbury on A's own LU. Measured at 3,000 agents / 20 clusters: 1.9 s
        # against 78 s on the formed loop. A block-diagonal gain only fills blocks that A's LU fills anyway
        # (10,000 agents / 100 clusters: 3.2 s formed against 14 s by Woodbury), so it is formed.
        Acl = SparseLowRank(system.A, system.B @ K_, np.asarray(T))
        b = Acl.norm1_bound()
        lam = closed_loop_eigenvalues(network, K_, k=k)
    else:
        Acl = system.closed_loop(K_, T)
        b = float(np.abs(Acl).sum(axis=0).max())
        # The formed loop serves the pole certificate too (closed_loop_eigenvalues would form it again).
        certified = _certified_rightmost(Acl, k)
        lam = closed_loop_eigenvalues(network, K_, k=k) if certified is None else certified
        lam = lam[np.argsort(-lam.real, kind="stable")]
    if not _hurwitz_poles(lam):
        return None, lam
    spectrum = (-float(np.max(lam.real)), b)
    if x0 is not None:
        Y = np.zeros((T.shape[0], T.shape[0]))

        def gather(Z: np.ndarray) -> None:
            TZ = T @ Z
            Y[...] += TZ @ TZ.T

        lowrank_lyapunov(Acl, x0[:, None], gather, spectrum=spectrum)
        return [float(np.sum(Wb * Y[b, b])) for b, Wb in weights], lam
    F = np.hstack([T[b].T @ _psd_sqrt(Wb) for b, Wb in weights])
    column = np.zeros(F.shape[1])

    def norms(Z: np.ndarray) -> None:
        column[...] += np.einsum("ij,ij->j", Z, Z)

    lowrank_lyapunov(Acl, F, norms, spectrum=spectrum, transpose=True)
    edges = np.cumsum([0] + [Wb.shape[0] for _, Wb in weights])
    return [float(column[lo:hi].sum()) for lo, hi in zip(edges[:-1], edges[1:], strict=True)], lam


def _quasi_triangular_eigenvalues(S: np.ndarray) -> np.ndarray:
    """Eigenvalues of a real Schur form (1x1 and 2x2 diagonal blocks)."""
    n = S.shape[0]
    out = np.empty(n, dtype=complex)
    i = 0
    while i < n:
        if i + 1 < n and S[i + 1, i] != 0.0:
            out[i : i + 2] = np.linalg.eigvals(S[i : i + 2, i : i + 2])
            i += 2
        else:
            out[i] = S[i, i]
            i += 1
    return out


# Largest 1-norm condition of the eigenvector matrix accepted there; the solution's relative error is about
# cond(V)^2 times the round-off, so 1e3 keeps it near 1e-10. Above it, the Schur path is used.
_EIG_COND_MAX = 1e3


def _hurwitz_poles(lam: np.ndarray) -> bool:
    """The stability test of the network workflow's verdict (a numerically zero pole is not stable), so that a cost
    is finite exactly when the closed loop is reported stable."""
    return is_hurwitz_eigenvalues(lam)[0]


def _slow_gramian_by_eig(T: Any, Acl: np.ndarray, S0: np.ndarray) -> tuple[np.ndarray | None, np.ndarray] | None:
    """:func:`_slow_gramian` through ``Acl = V diag(lam) V^-1``; ``None`` when ``V`` is ill-conditioned.

    ``P = V C V^H`` with ``C_ij = (V^-1 S0 V^-H)_ij / -(lam_i + conj(lam_j))``, so ``T P T' = (T V) C (T V)^H``.
    """
    lam, V = np.linalg.eig(Acl)
    lu, piv = sla.lu_factor(V, check_finite=False)
    (gecon,) = sla.get_lapack_funcs(("gecon",), (lu,))
    rcond, info = gecon(lu, float(np.abs(V).sum(axis=0).max()), norm="1")
    if info != 0 or not rcond * _EIG_COND_MAX >= 1.0:
        return None
    if not _hurwitz_poles(lam):
        return None, lam
    C1 = sla.lu_solve((lu, piv), S0.astype(complex), check_finite=False)  # V^-1 S0
    C = sla.lu_solve((lu, piv), C1.conj().T, check_finite=False)  # V^-1 S0 V^-H (S0 symmetric)
    C /= -(lam[:, None] + lam.conj()[None, :])
    TV = np.asarray(T @ V)
    return (TV @ C @ TV.conj().T).real, lam


def _slow_gramian(network: ClusteredNetwork, Acl: np.ndarray, S0: np.ndarray) -> tuple[np.ndarray | None, np.ndarray]:
    """``(T P T', eig(Acl))`` with ``Acl P + P Acl' + S0 = 0`` (``T P T'`` of shape (r s, r s)).

    ``T P T'`` is ``None`` if ``Acl`` is not Hurwitz. The cost of any reduced feedback is ``trace(W T P T')``: one
    Lyapunov solve serves every weight (all clusters); the eigenvalues come with the decomposition it needs.
    """
    T = network.T
    scale = max(1.0, float(np.abs(Acl).max()))
    if np.abs(Acl - Acl.T).max() <= 1e-12 * scale:
        # Symmetric closed loop (e.g. F = 0, B = I, equal cluster sizes, symmetric K): eigh is several times faster.
        lam, V = np.linalg.eigh(0.5 * (Acl + Acl.T))
        if not _hurwitz_poles(lam):
            return None, lam.astype(complex)
        TV = T @ V
        C = (V.T @ S0 @ V) / -(lam[:, None] + lam[None, :])
        return TV @ C @ TV.T, lam.astype(complex)
    if Acl.shape[0] >= EIG_GRAMIAN_MIN_STATES:
        by_eig = _slow_gramian_by_eig(T, Acl, S0)
        if by_eig is not None:
            return by_eig
    S, Z = sla.schur(Acl, output="real")
    lam = _quasi_triangular_eigenvalues(S)
    if not _hurwitz_poles(lam):
        return None, lam
    C = Z.T @ S0 @ Z
    (trsyl,) = sla.get_lapack_funcs(("trsyl",), (S, C))
    Y, sc, info = trsyl(S, S, -C, tranb="T")
    if info < 0:  # pragma: no cover - argument error
        raise ComputationError(f"LAPACK trsyl failed (info = {info})")
    Y = Y * (1.0 / sc)
    TZ = T @ Z
    return TZ @ Y @ TZ.T, lam


def reduced_gain_cost(
    network: ClusteredNetwork,
    K: Any,
    Q: Any = 1.0,
    R: Any = 1.0,
    *,
    x0: Any = None,
    S0: Any = None,
    return_poles: bool = False,
    method: str = "auto",
) -> float | tuple[float, np.ndarray]:
    """Cost on the full network of the reduced feedback ``u = -M K T x``.

    ``J = int y' Q y + u_tilde' R u_tilde dt`` with ``y = T x``, ``u_tilde = -K y``:
    ``J = x0' X x0`` where ``Acl' X + X Acl + T'(Q + K'RK)T = 0``, ``Acl = A - B M K T``; without ``x0`` the
    expectation over ``x0 ~ N(0, S0)`` (default ``S0 = I``), ``trace(S0 X)``. A dense ``S0`` is refused above
    ``COST_LIMIT`` states.

    Parameters
    ----------
    network : ClusteredNetwork
    K : array_like of shape (r s, r s), or list of r (s, s) blocks
    Q, R : float or array_like of shape (r s, r s)
    x0 : array_like of shape (n s,), optional
    S0 : array_like of shape (n s, n s), optional
    return_poles : bool, default False
        Also return the closed-loop eigenvalues, which come free with the Lyapunov solve.
    method : {"auto", "dense", "lowrank"}, default "auto"
        ``dense``: one dense Lyapunov solve (eigendecomposition or Schur), up to ``COST_LIMIT`` states.
        ``lowrank``: low-rank ADI on the sparse closed loop (:mod:`sptoolbox.reference._lowrank`; relative residual
        1e-13), with ``x0`` or the default ``S0 = I`` only, and the poles the ``r s + 2`` rightmost (certified
        shift-invert Lanczos or ARPACK); a gain coupling the clusters is solved by Woodbury on the sparse ``A``.
        ``auto``: dense below 1,000 states, low-rank from there (dense up to ``COST_LIMIT`` for a dense ``S0``).

    Returns
    -------
    float, or (float, ndarray of shape (n s,) or (r s + 2,))
        ``J`` (``inf`` when the closed loop is not Hurwitz), and with ``return_poles`` the eigenvalues of
        ``A - B M K T`` sorted by decreasing real part (the rightmost ``r s + 2`` with ``lowrank``).
    """
    rs = network.n_slow
    K_ = _reduced_gain(network, K)
    use = _cost_method(network, method, "reduced_gain_cost", S0)
    Q_ = weight_matrix(Q, rs, "Q", definite=False)
    R_ = weight_matrix(R, rs, "R", definite=True)
    if use == "lowrank":
        x0_ = None if x0 is None else _initial_state(network, x0)
        Jb, lam = _lowrank_cost(network, K_, [(slice(0, rs), Q_ + K_.T @ R_ @ K_)], x0_)
        J = float("inf") if Jb is None else Jb[0]
        return (J, lam) if return_poles else J
    W0 = _initial_covariance(network, x0, S0)
    Y, lam = _slow_gramian(network, reduced_closed_loop(network, K_), W0)
    J = float("inf") if Y is None else float(np.sum((Q_ + K_.T @ R_ @ K_) * Y))
    return (J, lam[np.argsort(-lam.real, kind="stable")]) if return_poles else J


def decentral_gain_cost(
    network: ClusteredNetwork,
    K_cluster: Any,
    Q_cluster: Any = 1.0,
    R_cluster: Any = 1.0,
    *,
    x0: Any = None,
    S0: Any = None,
    method: str = "auto",
) -> DecentralCost:
    """Cost on the full network of the block-diagonal feedback ``u^alpha = -M^alpha K^alpha y^alpha``.

    ``J^alpha = int y^alpha' Q^alpha y^alpha + u_tilde^alpha' R^alpha u_tilde^alpha dt`` (paper P3), all clusters
    under the one full closed loop; ``J = sum J^alpha``. Initial state as in :func:`reduced_gain_cost`.

    Parameters
    ----------
    network : ClusteredNetwork
    K_cluster : list of r arrays of shape (s, s) (or scalars for s = 1)
    Q_cluster, R_cluster : float, or list of r floats or (s, s) arrays
    x0 : array_like of shape (n s,), optional
    S0 : array_like of shape (n s, n s), optional
    method : {"auto", "dense", "lowrank"}, default "auto"
        As in :func:`reduced_gain_cost`; ``lowrank`` (the default from 1,000 states) reports the ``r s + 2``
        rightmost poles.

    Returns
    -------
    DecentralCost
    """
    r, s = network.n_clusters, network.state_dim
    use = _cost_method(network, method, "decentral_gain_cost", S0)
    Ks = _cluster_gains(network, K_cluster)
    Qc = _cluster_weights(network, Q_cluster, "Q_cluster", definite=False)
    Rc = _cluster_weights(network, R_cluster, "R_cluster", definite=True)
    if use == "lowrank":
        x0_ = None if x0 is None else _initial_state(network, x0)
        weights = [(slice(a * s, (a + 1) * s), Qc[a] + Ks[a].T @ Rc[a] @ Ks[a]) for a in range(r)]
        Jc_low, lam = _lowrank_cost(network, block_diagonal(Ks), weights, x0_)
        if Jc_low is None:
            return DecentralCost(J=float("inf"), J_cluster=tuple([float("inf")] * r), stable=False, poles=lam)
        return DecentralCost(J=float(sum(Jc_low)), J_cluster=tuple(Jc_low), stable=True, poles=lam)
    W0 = _initial_covariance(network, x0, S0)
    Y, lam = _slow_gramian(network, reduced_closed_loop(network, block_diagonal(Ks)), W0)
    lam = lam[np.argsort(-lam.real, kind="stable")]
    if Y is None:
        return DecentralCost(J=float("inf"), J_cluster=tuple([float("inf")] * r), stable=False, poles=lam)
    Jc = []
    for a in range(r):
        blk = slice(a * s, (a + 1) * s)
        Jc.append(float(np.sum((Qc[a] + Ks[a].T @ Rc[a] @ Ks[a]) * Y[blk, blk])))
    return DecentralCost(J=float(sum(Jc)), J_cluster=tuple(Jc), stable=True, poles=lam)
