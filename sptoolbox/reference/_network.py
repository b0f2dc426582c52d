"""Model-based references for clustered networks (paper Sections 5-6, docs/theory/networks.md#central and
docs/theory/networks.md#algorithm-3).

- Centralized: the aggregate slow model ``(As, Bs)`` of the cluster averages ``y = T x`` under ``u = M u_tilde``
  (residualization of the SP form of ``(A, B M)``) and its LQR gain ``Kbar`` (r s x r s).
- Decentralized: the decoupled cluster models ``y_d^alpha' = F y_d^alpha + (T B M)_(alpha alpha) u_tilde^alpha``
  (paper Section 6.1) and their gains ``Kbar^alpha``.
- The cost on the full network of a reduced gain ``u = -M K T x`` (centralized or block-diagonal), and the
  closed-loop eigenvalues.

Costs are a dense Lyapunov solve on n s states below 1,000 states and a low-rank ADI solve on the sparse closed
loop from there (:mod:`sptoolbox.reference._lowrank`); the dense solve is refused above :data:`COST_LIMIT`.

The code is in private modules by topic, its names re-exported here: :mod:`._network_gains` (checks of gains,
weights and initial states), :mod:`._network_closed_loop` (the closed loop and its eigenvalues) and
:mod:`._network_costs` (the costs); this module holds the references themselves.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .._core._checks import check_length
from .._core._sizes import DECOMPOSE_STATES
from ..errors import ComputationError, ModelError
from ..models._checks import as_vector, weight_matrix
from ..models._network import ClusteredNetwork
from ._lqr import LQRSolution, lqr
from ._network_closed_loop import closed_loop_eigenvalues, reduced_closed_loop
from ._network_costs import COST_LIMIT, DecentralCost, decentral_gain_cost, reduced_gain_cost
from ._network_gains import _cluster_gains as _cluster_gains
from ._network_gains import _cluster_weights as _cluster_weights
from ._network_gains import _initial_covariance as _initial_covariance
from ._network_gains import _reduced_gain as _reduced_gain
from ._network_gains import block_diagonal

__all__ = [
    "COST_LIMIT",
    "CentralReference",
    "DecentralReference",
    "DecentralCost",
    "aggregate_slow_model",
    "central_reference",
    "decentral_reference",
    "block_diagonal",
    "reduced_closed_loop",
    "closed_loop_eigenvalues",
    "reduced_gain_cost",
    "decentral_gain_cost",
]


@dataclass(frozen=True, eq=False)
class CentralReference:
    """Centralized reduced design: aggregate slow model and its LQR.

    Attributes
    ----------
    As : ndarray of shape (r s, r s)
        Slow model ``y' = As y + Bs u_tilde`` (eps -> 0 residualization, original time).
    Bs : ndarray of shape (r s, r s)
    K : ndarray of shape (r s, r s)
        ``Kbar``: ``u_tilde = -Kbar y``, so ``u = -M Kbar T x``.
    P : ndarray of shape (r s, r s)
        ``Pbar``.
    poles : ndarray of shape (r s,)
        Eigenvalues of ``As - Bs Kbar`` (the paper's closed-loop slow poles).
    J : float
        ``Jbar = y0' Pbar y0``, or ``trace(Pbar)`` without ``y0``.
    method : str
        ``"decompose"`` (SP form) or ``"sparse"`` (saddle-point solve).
    """

    As: np.ndarray
    Bs: np.ndarray
    K: np.ndarray
    P: np.ndarray
    poles: np.ndarray
    J: float
    method: str


@dataclass(frozen=True, eq=False)
class DecentralReference:
    """Decentralized reduced design on the decoupled clusters (paper Section 6.1, Section 7.2).

    Attributes
    ----------
    A, B : tuple of r ndarrays of shape (s, s)
        ``F`` and ``(T B M)_(alpha alpha)`` of every cluster.
    K, P : tuple of r ndarrays of shape (s, s)
        ``Kbar^alpha``, ``Pbar^alpha``.
    poles : tuple of r ndarrays of shape (s,)
    J : tuple of r floats
        ``Jbar^alpha = y0^alpha' Pbar^alpha y0^alpha`` (or ``trace(Pbar^alpha)`` without ``y0``).
    """

    A: tuple[np.ndarray, ...]
    B: tuple[np.ndarray, ...]
    K: tuple[np.ndarray, ...]
    P: tuple[np.ndarray, ...]
    poles: tuple[np.ndarray, ...]
    J: tuple[float, ...]

    @property
    def K_block(self) -> np.ndarray:
        """``blkdiag(Kbar^1, ..., Kbar^r)``, shape (r s, r s)."""
        return block_diagonal(self.K)


# ------------------------------------------------------------------------------------------------------------
# references


def aggregate_slow_model(network: ClusteredNetwork, *, method: str = "auto") -> tuple[np.ndarray, np.ndarray, str]:
    """The aggregate slow model ``(As, Bs)`` of ``y = T x`` under ``u = M u_tilde``.

    ``As = A11 - A12 A22^-1 A21``, ``Bs = B1 - A12 A22^-1 B2`` of the SP form of ``(A, B M)`` (original time).
    The ``"sparse"`` method gets the same matrices without the SP form: on the quasi-steady manifold
    ``G (A x + B u) = 0``, i.e. ``A x + B u = M c`` with ``x = M y + w``, ``T w = 0``, and then ``y' = c``; so one
    sparse LU of the saddle-point matrix ``[[A, -M], [T, 0]]`` gives ``As`` (right-hand side ``-A M``) and ``Bs``
    (``-B M``). The result is unique because ``G U = 0`` fixes the row space of ``G``.

    Parameters
    ----------
    network : ClusteredNetwork
    method : {"auto", "decompose", "sparse"}
        ``"auto"``: ``decompose`` up to 500 states, ``sparse`` above.

    Returns
    -------
    As : ndarray of shape (r s, r s)
    Bs : ndarray of shape (r s, r s)
    method : str
        The method used.
    """
    if method not in ("auto", "decompose", "sparse"):
        raise ModelError(f"unknown method {method!r}; expected 'auto', 'decompose' or 'sparse'")
    if method == "auto":
        method = "decompose" if network.n_states <= DECOMPOSE_STATES else "sparse"
    if method == "decompose":
        slow = network.to_sp(projected=True).system.slow()
        return slow.A, slow.B, method
    ns, rs = network.n_states, network.n_slow
    M = sp.csr_array(network.M)
    T = sp.csr_array(network.T)
    K = sp.block_array([[network.A, -M], [T, None]], format="csc")
    rhs = np.vstack([np.hstack([-(network.A @ network.M), -(network.B @ network.M)]), np.zeros((rs, 2 * rs))])
    try:
        sol = spla.splu(K).solve(rhs)
    except RuntimeError as exc:  # singular: A22 is singular
        raise ComputationError(f"the fast subsystem is singular, so there is no slow model ({exc})") from None
    c = sol[ns:]
    if not np.all(np.isfinite(c)):
        raise ComputationError("the aggregate slow model is not finite (A22 singular or ill-conditioned)")
    return c[:, :rs], c[:, rs:], method


def central_reference(
    network: ClusteredNetwork, Q: Any = 1.0, R: Any = 1.0, *, y0: Any = None, method: str = "auto"
) -> CentralReference:
    """Ideal centralized reduced design: LQR on the aggregate slow model (paper Section 5, 7.1).

    Parameters
    ----------
    network : ClusteredNetwork
    Q : float or array_like of shape (r s, r s)
    R : float or array_like of shape (r s, r s)
    y0 : array_like of shape (r s,), optional
        For ``Jbar = y0' Pbar y0``.
    method : {"auto", "decompose", "sparse"}
        See :func:`aggregate_slow_model`.

    Returns
    -------
    CentralReference

    Examples
    --------
    >>> from sptoolbox.models._network import network25
    >>> ref = central_reference(network25(), 10.0, 1.0)
    >>> np.round(np.sort(ref.poles.real), 2)
    array([-3.17, -3.17, -3.17, -3.16, -3.16])
    """
    rs = network.n_slow
    Q_ = weight_matrix(Q, rs, "Q", definite=False)
    R_ = weight_matrix(R, rs, "R", definite=True)
    As, Bs, used = aggregate_slow_model(network, method=method)
    y0_ = None
    if y0 is not None:
        y0_ = as_vector(y0, "y0")
        check_length(y0_, rs, "y0")
    sol = lqr(As, Bs, Q_, R_, x0=y0_, name="the aggregate slow model (As, Bs)")
    return CentralReference(As=As, Bs=Bs, K=sol.K, P=sol.P, poles=sol.poles, J=sol.J, method=used)


def decentral_reference(
    network: ClusteredNetwork, Q_cluster: Any = 1.0, R_cluster: Any = 1.0, *, y0: Any = None
) -> DecentralReference:
    """Ideal decentralized design: LQR on every decoupled cluster model (paper Section 6.1, Algorithm 3 reference).

    ``y_d^alpha' = F y_d^alpha + (T B M)_(alpha alpha) u_tilde^alpha``. With ``F = 0``, ``B = I``, ``Q^alpha = 10``,
    ``R^alpha = 1`` every ``Kbar^alpha = sqrt(10) = 3.1623`` (paper Section 7.2).

    Parameters
    ----------
    network : ClusteredNetwork
    Q_cluster, R_cluster : float, or list of r floats or (s, s) arrays
        ``Q^alpha``, ``R^alpha``; a scalar applies to every cluster.
    y0 : array_like of shape (r s,), optional
        Initial cluster averages, for ``Jbar^alpha``.

    Returns
    -------
    DecentralReference

    Examples
    --------
    >>> from sptoolbox.models._network import network25
    >>> ref = decentral_reference(network25(), 10.0, 1.0)
    >>> [round(float(k[0, 0]), 4) for k in ref.K]
    [3.1623, 3.1623, 3.1623, 3.1623, 3.1623]
    """
    r, s = network.n_clusters, network.state_dim
    Qc = _cluster_weights(network, Q_cluster, "Q_cluster", definite=False)
    Rc = _cluster_weights(network, R_cluster, "R_cluster", definite=True)
    y0_ = None
    if y0 is not None:
        y0_ = as_vector(y0, "y0")
        check_length(y0_, r * s, "y0")
    TBM = network.T @ (network.B @ network.M)
    A, B, K, P, poles, J = [], [], [], [], [], []
    for a in range(r):
        blk = slice(a * s, (a + 1) * s)
        Ba = np.array(TBM[blk, blk])
        sol: LQRSolution = lqr(
            network.F,
            Ba,
            Qc[a],
            Rc[a],
            x0=None if y0_ is None else y0_[blk],
            name=f"the decoupled model of cluster {a} (F, (T B M)_{a}{a})",
        )
        A.append(network.F)
        B.append(Ba)
        K.append(sol.K)
        P.append(sol.P)
        poles.append(sol.poles)
        J.append(sol.J)
    return DecentralReference(A=tuple(A), B=tuple(B), K=tuple(K), P=tuple(P), poles=tuple(poles), J=tuple(J))
