"""The one off-policy Kleinman iteration (Jiang & Jiang 2012) that every learner runs.

Derivation. Write the data as ``y' = A y + B u`` (A, B unknown) and ``u = -K_k y + (u + K_k y)``. If ``P_k``
solves the Lyapunov equation of ``K_k`` and ``K_(k+1) = R^-1 B' P_k`` (one Kleinman step), then along the data

    d/dt (y' P_k y) = -y'(Q + K_k' R K_k) y + 2 (u + K_k y)' R K_(k+1) y,

so on each learning interval

    y'P_k y |_t^(t+T) - 2 ∫ (u + K_k y)' R K_(k+1) y dτ = -∫ y'(Q + K_k' R K_k) y dτ.

Every quadratic form ``y'My`` equals ``sum_(a<=b) c_ab(M) y_a y_b`` with ``c_aa = M_aa``, ``c_ab = M_ab + M_ba``,
so only the symmetric part of ``K_k' R K_(k+1)`` matters, and the equation is linear in
``theta = [vech P_k, vec K_(k+1)]`` (``r(r+1)/2 + r m`` unknowns) with coefficients that are fixed combinations
of the data columns ``Z = [delta_sym, I_sym, I_yu]``: ``Theta_k = Z W_k`` and ``Phi_k = Z w_k``. ``Z`` is
factored once, ``Z = Q_Z R_Z``, and since ``||Z v|| = ||R_Z v||`` every iteration solves the small problem
``min ||R_Z (W_k theta - w_k)||`` whose size depends on the unknowns only, not on the number of samples.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from sptoolbox.errors import ConvergenceError, DimensionError, RankError

from ._data import DataMatrices

__all__ = ["IterationRecord", "KleinmanResult", "kleinman_offpolicy"]

# An iterate whose P has an eigenvalue below -_PSD_RTOL * ||P|| is indefinite: its K_k was not stabilizing.
_PSD_RTOL = 1e-8
# On exact data Kleinman's P_k is non-increasing; growth by this factor over P_0 can only be divergence.
_BLOWUP = 1e8


@dataclass(frozen=True, eq=False)
class IterationRecord:
    """One Kleinman iteration ``k``.

    Attributes
    ----------
    k : int
        Iteration index (0 for the step that evaluates the initial gain ``K_0``).
    P : ndarray of shape (r, r)
        ``P_k``, the cost matrix of the gain ``K_k``.
    K : ndarray of shape (m, r)
        ``K_(k+1)``, the improved gain computed from ``P_k``.
    residual : float
        Least-squares residual ``||Theta_k theta - Phi_k||`` over all intervals.
    relative_residual : float
        ``residual / ||Phi_k||``.
    dP : float
        ``||P_k - P_(k-1)||_F`` (``nan`` for ``k = 0``).
    dK : float
        ``||K_(k+1) - K_k||_F``.
    min_eig_P : float
        Smallest eigenvalue of ``P_k``.
    system_shape : tuple of int
        Shape of the least-squares matrix solved in this iteration: (min(n_intervals, n_features), unknowns).
    """

    k: int
    P: np.ndarray
    K: np.ndarray
    residual: float
    relative_residual: float
    dP: float
    dK: float
    min_eig_P: float
    system_shape: tuple[int, int]


@dataclass(frozen=True, eq=False)
class KleinmanResult:
    """Outcome of :func:`kleinman_offpolicy`.

    Attributes
    ----------
    K : ndarray of shape (m, r)
        Last gain ``K_(k+1)``.
    P : ndarray of shape (r, r)
        Last cost matrix ``P_k``.
    history : list of IterationRecord
        Every iteration, in order.
    converged : bool
        Whether the stopping rule was met (otherwise ``max_iter`` was reached).
    unknowns : int
        ``r(r+1)/2 + r m``.
    factor_shape : tuple of int
        Shape of the triangular factor ``R_Z`` of the data block, formed once.
    """

    K: np.ndarray
    P: np.ndarray
    history: list[IterationRecord] = field(default_factory=list)
    converged: bool = False
    unknowns: int = 0
    factor_shape: tuple[int, int] = (0, 0)

    @property
    def n_iter(self) -> int:
        """Number of least-squares solves performed."""
        return len(self.history)


def _sym_coefficients(M: np.ndarray, iu: np.ndarray, ju: np.ndarray) -> np.ndarray:
    """``c(M)``: coefficients of the monomials ``y_a y_b`` (a <= b) in ``y' M y``."""
    c = M[iu, ju] + M[ju, iu]
    c[iu == ju] *= 0.5
    return c


def _check_weights(Q: np.ndarray, R: np.ndarray, K0: np.ndarray, r: int, m: int) -> None:
    for name, mat, shape in (("Q", Q, (r, r)), ("R", R, (m, m)), ("K0", K0, (m, r))):
        if mat.shape != shape:
            raise DimensionError(
                f"{name} has shape {mat.shape}; expected {shape} for a signal of {r} and an input of {m} column(s)"
            )


def kleinman_offpolicy(
    data: DataMatrices,
    Q: np.ndarray,
    R: np.ndarray,
    K0: np.ndarray,
    *,
    tol: float = 1e-8,
    max_iter: int = 50,
    raise_on_max_iter: bool = True,
) -> KleinmanResult:
    """Run the off-policy Kleinman iteration on precomputed interval data.

    Iteration ``k`` solves, in the least-squares sense over all intervals,
    ``delta·vech-coeffs(P_k) - 2 ∫ (u + K_k y)' R K_(k+1) y = -∫ y'(Q + K_k' R K_k) y`` for the symmetric
    ``P_k`` and the gain ``K_(k+1)``. The data block ``Z = [delta_sym, I_sym, I_yu]`` is QR-factored once; each
    iteration then costs a least-squares solve of shape (min(n_intervals, n_features), unknowns), independent of
    the number of samples.

    Parameters
    ----------
    data : DataMatrices
        Output of :func:`build_data_matrices`.
    Q : ndarray of shape (r, r)
        Symmetric positive semidefinite state weight.
    R : ndarray of shape (m, m)
        Symmetric positive definite input weight.
    K0 : ndarray of shape (m, r)
        Initial gain; must stabilize the plant that produced the data (Kleinman's requirement).
    tol : float, default 1e-8
        Stop when ``||P_k - P_(k-1)||_F < tol`` or ``||K_(k+1) - K_k||_F < tol`` (a gain that no longer changes
        reproduces the same ``P`` at the next step).
    max_iter : int, default 50
        Maximum number of iterations.
    raise_on_max_iter : bool, default True
        Raise :class:`ConvergenceError` when ``max_iter`` is reached without meeting the stopping rule; with
        False, return the last iterate with ``converged=False``.

    Returns
    -------
    KleinmanResult
        Final ``K``, ``P``, the per-iteration history and the convergence flag.

    Raises
    ------
    ConvergenceError
        The iterates diverge (non-finite values, an indefinite ``P_k``, which means ``K_k`` was not
        stabilizing, or ``||P_k||`` growing by 1e8 over ``||P_0||``), or ``max_iter`` is reached and
        ``raise_on_max_iter`` is true. ``.history`` holds the iterations computed so far.
    RankError
        ``Theta_k`` is numerically rank-deficient at some iteration.
    """
    r, m = data.n_signal, data.n_inputs
    Q = np.asarray(Q, dtype=float)
    R = np.asarray(R, dtype=float)
    K = np.array(K0, dtype=float)  # a private copy: the caller's K0 is never touched
    _check_weights(Q, R, K, r, m)
    if tol <= 0 or max_iter < 1:
        raise ValueError(f"need tol > 0 and max_iter >= 1; got tol={tol!r}, max_iter={max_iter!r}")

    s, rm = data.n_sym, r * m
    unknowns = s + rm
    iu, ju = np.triu_indices(r)
    offdiag = iu != ju
    # Row (a, b) of c(K_k' R X) is made of rows a + b r and b + a r of kron(I_r, K_k' R) (column-major vec).
    rows_ab = iu + ju * r
    rows_ba = ju + iu * r

    # The only pass over the data: Householder QR of Z. Z may be rank-deficient (on exact data delta_sym is a
    # combination of I_sym and I_yu); ||Z v|| = ||R_Z v|| holds regardless.
    Z = data.Z
    if Z.shape[0] > Z.shape[1]:
        R_Z = scipy.linalg.qr(Z, mode="r", check_finite=False)[0][: Z.shape[1]]
    else:
        R_Z = Z  # already no taller than wide: nothing to compress
    R_P = R_Z[:, :s] * np.where(offdiag, 2.0, 1.0)  # P-block of R_Z W_k: fixed across iterations
    R_I, R_U = R_Z[:, s : 2 * s], R_Z[:, 2 * s :]
    RU_E = R_U @ np.kron(np.eye(r), R)  # input block: vec(R K) = (I_r ⊗ R) vec K, fixed too
    system_shape = (R_Z.shape[0], unknowns)

    history: list[IterationRecord] = []
    P_prev: np.ndarray | None = None
    P0_norm = 0.0
    converged = False
    for k in range(max_iter):
        L = np.kron(np.eye(r), K.T @ R)
        C_K = L[rows_ab] + L[rows_ba] * offdiag[:, None]  # c(K_k' R X) as a matrix acting on vec X
        A = np.hstack([R_P, -2.0 * (R_I @ C_K + RU_E)])  # = R_Z W_k
        b = -(R_I @ _sym_coefficients(Q + K.T @ R @ K, iu, ju))  # = R_Z w_k
        if not (np.all(np.isfinite(A)) and np.all(np.isfinite(b))):
            raise ConvergenceError(f"iteration {k}: the gain K_{k} is not finite; the iteration diverged", history)

        # Column equilibration keeps the rank decision independent of the units of P and K.
        scale = np.linalg.norm(A, axis=0)
        scale[scale == 0] = 1.0
        theta_s, _, rank, _ = scipy.linalg.lstsq(A / scale, b, lapack_driver="gelsy", check_finite=False)
        if rank < unknowns:
            raise RankError(
                f"iteration {k}: Theta_{k} has numerical rank {rank} of the {unknowns} needed; the data do not "
                "determine P_k and K_(k+1) (check the rank condition and the initial gain)"
            )
        theta = theta_s / scale
        residual = float(np.linalg.norm(A @ theta - b))
        b_norm = float(np.linalg.norm(b))

        P = np.zeros((r, r))
        P[iu, ju] = theta[:s]
        P[ju, iu] = theta[:s]
        K_next = theta[s:].reshape((m, r), order="F")
        if not (np.all(np.isfinite(P)) and np.all(np.isfinite(K_next))):
            raise ConvergenceError(f"iteration {k}: non-finite P_{k} or K_{k + 1}; the iteration diverged", history)

        P_norm = float(np.linalg.norm(P))
        min_eig = float(np.linalg.eigvalsh(P)[0])
        dP = float(np.linalg.norm(P - P_prev)) if P_prev is not None else float("nan")
        dK = float(np.linalg.norm(K_next - K))
        history.append(
            IterationRecord(
                k=k,
                P=P,
                K=K_next,
                residual=residual,
                relative_residual=residual / b_norm if b_norm > 0 else float("nan"),
                dP=dP,
                dK=dK,
                min_eig_P=min_eig,
                system_shape=system_shape,
            )
        )

        if min_eig < -_PSD_RTOL * P_norm:
            who = "the initial gain K0" if k == 0 else f"the iterate K_{k}"
            raise ConvergenceError(
                f"iteration {k}: P_{k} is indefinite (smallest eigenvalue {min_eig:.3g}), so {who} does not "
                "stabilize the plant that produced the data; the iteration diverged",
                history,
            )
        if k == 0:
            P0_norm = P_norm
        elif P_norm > _BLOWUP * max(P0_norm, np.finfo(float).tiny):
            raise ConvergenceError(
                f"iteration {k}: ||P_{k}|| = {P_norm:.3g} grew by more than {_BLOWUP:g} over ||P_0|| = "
                f"{P0_norm:.3g}; the iteration diverged",
                history,
            )

        K = K_next
        if (P_prev is not None and dP < tol) or dK < tol:
            converged = True
            break
        P_prev = P

    if not converged and raise_on_max_iter:
        last = history[-1]
        raise ConvergenceError(
            f"no convergence in {max_iter} iteration(s): ||P_k - P_(k-1)|| = {last.dP:.3g} and "
            f"||K_(k+1) - K_k|| = {last.dK:.3g}, tol = {tol:g}",
            history,
        )
    return KleinmanResult(
        K=K,
        P=history[-1].P,
        history=history,
        converged=converged,
        unknowns=unknowns,
        factor_shape=R_Z.shape,
    )
