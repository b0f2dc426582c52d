"""LQR by the algebraic Riccati equation, with the assumptions checked first."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ..errors import AssumptionError, DimensionError, SolverError

__all__ = ["LQRSolution", "lqr", "check_stabilizable", "check_detectable"]


@dataclass(frozen=True)
class LQRSolution:
    """Solution of an infinite-horizon LQR problem.

    Attributes
    ----------
    K : ndarray of shape (m, n)
        Optimal gain, ``u = -K x``.
    P : ndarray of shape (n, n)
        Stabilizing ARE solution.
    poles : ndarray of shape (n,)
        Closed-loop eigenvalues of ``A - B K``.
    J : float
        Optimal cost ``x0' P x0`` (or ``trace(S0 P)`` for random ``x0``), ``nan`` if not asked.
    """

    K: np.ndarray
    P: np.ndarray
    poles: np.ndarray
    J: float = float("nan")


def _uncontrollable_mode(A: np.ndarray, B: np.ndarray, *, closed: bool) -> complex | None:
    """First eigenvalue with Re >= 0 (or > 0 when not ``closed``) failing the PBH rank test."""
    n = A.shape[0]
    # The tolerances below are relative to each mode and each row, not to ||A||, which grows as 1/eps.
    # Balance first (D^-1 A D, D^-1 B: the same modes, the same rank test), so that a stiff plant's 1/eps rows and
    # columns are brought to the size of the others.
    try:
        with np.errstate(invalid="ignore", over="ignore"):  # (scipy casts its scalings; huge entries warn)
            _, (d, _) = sla.matrix_balance(A, permute=False, separate=True)
        A, B = A * (d[None, :] / d[:, None]), B / d[:, None]
    except (ValueError, np.linalg.LinAlgError):  # pragma: no cover
        pass
    for lam in np.linalg.eigvals(A):
        tol_re = 1e-9 * max(1.0, abs(lam))
        if (lam.real >= -tol_re) if closed else (lam.real > tol_re):
            M = np.hstack([A - lam * np.eye(n), B])
            # Rows scaled to unit norm (the rank is unchanged): a stiff plant's fast rows, of size 1/eps, must not
            # set the tolerance for its slow ones (at eps = 1e-9 every slow mode looked uncontrollable).
            norms = np.linalg.norm(M, axis=1)
            M = M / np.where(norms > 0, norms, 1.0)[:, None]
            sv = np.linalg.svd(M, compute_uv=False)
            if sv[-1] <= 1e-9 * np.sqrt(n):
                return complex(lam)
    return None


def check_stabilizable(A: np.ndarray, B: np.ndarray, name: str = "(A, B)") -> None:
    """Raise :class:`AssumptionError` if ``(A, B)`` is not stabilizable (PBH test)."""
    lam = _uncontrollable_mode(A, B, closed=True)
    if lam is not None:
        raise AssumptionError(
            f"{name} is not stabilizable: the mode {lam:.6g} cannot be moved by the input, so no LQR gain exists"
        )


def check_detectable(A: np.ndarray, Q: np.ndarray, name: str = "(Q, A)") -> None:
    """Raise :class:`AssumptionError` if ``(Q^(1/2), A)`` is not detectable (PBH test)."""
    lam = _uncontrollable_mode(A.T, Q, closed=True)
    if lam is not None:
        raise AssumptionError(
            f"{name} is not detectable: the mode {lam:.6g} carries no weight in Q, so the Riccati equation "
            "has no stabilizing solution; add weight on it"
        )


def lqr(
    A: np.ndarray,
    B: np.ndarray,
    Q: np.ndarray,
    R: np.ndarray,
    N: np.ndarray | None = None,
    *,
    x0: np.ndarray | None = None,
    S0: np.ndarray | None = None,
    name: str = "(A, B)",
) -> LQRSolution:
    """Continuous-time LQR: minimize the integral of ``x'Qx + 2x'Nu + u'Ru``.

    Parameters
    ----------
    A : ndarray of shape (n, n)
    B : ndarray of shape (n, m)
    Q : ndarray of shape (n, n)
    R : ndarray of shape (m, m)
    N : ndarray of shape (n, m), optional
        Cross weight.
    x0 : ndarray of shape (n,), optional
        Initial state for ``J = x0' P x0``; without it (and without ``S0``) ``J = trace(P)`` (expected cost
        for ``x0 ~ N(0, I)``).
    S0 : ndarray of shape (n, n), optional
        Covariance of a random initial state: ``J = trace(S0 P)``. Not together with ``x0``.
    name : str
        How the pair is named in error messages (e.g. ``"(As, Bs)"``).

    Returns
    -------
    LQRSolution

    Raises
    ------
    AssumptionError
        ``(A, B)`` not stabilizable or ``(Q, A)`` not detectable.
    SolverError
        The Riccati solver failed or returned a non-stabilizing solution.

    Examples
    --------
    >>> sol = lqr(np.array([[0.0]]), np.array([[1.0]]), np.array([[1.0]]), np.array([[1.0]]))
    >>> float(sol.K[0, 0])
    1.0
    """
    A, B, Q, R = (np.asarray(M, dtype=float) for M in (A, B, Q, R))
    if x0 is not None and S0 is not None:
        raise DimensionError("give x0 or S0, not both")
    if S0 is not None:
        S0 = np.asarray(S0, dtype=float)
        if S0.shape != A.shape:
            raise DimensionError(f"Incompatible dimensions of S0; expected {A.shape} but found {S0.shape}")
    check_stabilizable(A, B, name)
    N_ = np.zeros((A.shape[0], B.shape[1])) if N is None else np.asarray(N, dtype=float)
    # Detectability of the cost with the cross term removed (standard reduction).
    Rinv_Nt = np.linalg.solve(R, N_.T)
    check_detectable(A - B @ Rinv_Nt, Q - N_ @ Rinv_Nt, f"the cost on {name}")
    try:
        P = sla.solve_continuous_are(A, B, Q, R, s=None if N is None else N_)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise SolverError(f"the Riccati equation for {name} could not be solved ({exc})") from None
    P = 0.5 * (P + P.T)
    K = np.linalg.solve(R, B.T @ P + N_.T)
    poles = np.linalg.eigvals(A - B @ K)
    if not np.all(np.isfinite(P)) or poles.real.max(initial=-np.inf) >= 0:
        raise SolverError(
            f"the Riccati solution for {name} is not stabilizing (max Re pole {poles.real.max():.3g})"
        )
    if S0 is not None:
        J = float(np.sum(S0 * P))
    elif x0 is None:
        J = float(np.trace(P))
    else:
        x0 = np.asarray(x0, dtype=float)
        J = float(x0 @ P @ x0)
    return LQRSolution(K=K, P=P, poles=poles, J=J)
