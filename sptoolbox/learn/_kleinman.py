"""The one off-policy Kleinman iteration (Jiang & Jiang 2012) that every learner runs.

Derivation. Write the data as ``y' = A y + B u`` (A, B unknown) and ``u = -K_k y + (u + K_k y)``. If ``P_k``
solves the Lyapunov equation of ``K_k`` and ``K_(k+1) = R^-1 B' P_k`` (one Kleinman step), then along the data

    d/dt (y' P_k y) = -y'(Q + K_k' R K_k) y + 2 (u + K_k y)' R K_(k+1) y,

so on each learning interval

    y'P_k y |_t^(t+T) - 2 ∫ (u + K_k y)' R K_(k+1) y dτ = -∫ y'(Q + K_k' R K_k) y dτ.

Every quadratic form ``y'My`` equals ``sum_(a<=b) c_ab(M) y_a y_b`` with ``c_aa = M_aa``, ``c_ab = M_ab + M_ba``,
so only the symmetric part of ``K_k' R K_(k+1)`` matters, and the equation is linear in
``theta = [vech P_k, vec K_(k+1)]`` (``r(r+1)/2 + r m`` unknowns) with coefficients that are fixed combinations
of the data columns ``Z = [delta_sym, I_sym, I_yu]``: ``Theta_k = Z W_k`` and ``Phi_k = Z w_k``. The Gram
matrix ``G = Z'Z`` is formed once, and every iteration solves the normal equations
``W_k' G W_k theta = W_k' G w_k`` (equilibrated, Cholesky) whose size depends on the unknowns only, not on the
number of samples. When they are too ill-conditioned to trust (reciprocal condition below 1e-12, i.e.
``cond(Theta_k)`` above about 1e6) the iteration falls back to a least-squares solve on the triangular factor
of ``Z`` (``||Z v|| = ||R_Z v||``), which also decides the numerical rank.

A measured exogenous signal. When the data follow ``y' = F y + G u + H w`` with ``w`` measured (an area's
electrical power output: the other areas act on it through the tie line, and the area measures the result),
the derivative gains ``2 w' H'P_k y``, so the unknowns gain ``vec L_k`` with ``L_k = H'P_k`` (``r p`` more) and
the data the columns ``I_yw = ∫ y ⊗ w`` (``Z = [delta_sym, I_sym, I_yu, I_yw]``). ``P_k`` is then the cost of
``K_k`` on ``(F, G)`` and ``K_(k+1) = R^-1 G'P_k``: the iteration converges to the LQR gain of ``(F, G)``, the
exogenous signal treated as a measured disturbance; ``L`` is solved for and set aside. Without ``w`` there are
no such columns and every number is as before.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.linalg.lapack

from sptoolbox._core._matrices import check_shape
from sptoolbox.errors import ConvergenceError, RankError

from ._data import DataMatrices

__all__ = ["IterationRecord", "KleinmanResult", "kleinman_offpolicy"]

# An iterate whose P has an eigenvalue below -_PSD_RTOL * ||P|| is indefinite: its K_k was not stabilizing. With a
# singular Q (e.g. the full-state weight T'QT of a reduced design) P may be singular, and the regression error alone
# moves its zero eigenvalues by about the relative residual times ||P||: for such a Q only, the bound is widened to
# _PSD_RESIDUAL_FACTOR times that residual (at most _PSD_RTOL_MAX), far below what a destabilizing gain gives
# (a negative eigenvalue of the order of ||P||). With Q positive definite every P_k is too, and the bound stays.
_PSD_RTOL = 1e-8
_PSD_RESIDUAL_FACTOR = 10.0
_PSD_RTOL_MAX = 1e-4
# A relative residual above this is reported as data far from the model the learner assumes (noise-free data of
# the paper plant at eps = 0.01 give about 1e-3: quadrature and the O(eps) mismatch).
_NOISY_RESIDUAL = 0.02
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
        Shape of the linear system solved in this iteration: (unknowns, unknowns).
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
        Shape of the Gram matrix ``Z'Z`` of the data block, formed once: (n_features, n_features).
    L : ndarray of shape (p, r) or None
        With a measured exogenous signal ``w`` (p columns): the last ``L_k = H'P_k``, the coefficient of
        ``2 w' L y`` in the derivative of ``y'P_k y``; None without one.
    """

    K: np.ndarray
    P: np.ndarray
    history: list[IterationRecord] = field(default_factory=list)
    converged: bool = False
    unknowns: int = 0
    factor_shape: tuple[int, int] = (0, 0)
    L: np.ndarray | None = None

    @property
    def n_iter(self) -> int:
        """Number of least-squares solves performed."""
        return len(self.history)


def _sym_coefficients(M: np.ndarray, iu: np.ndarray, ju: np.ndarray) -> np.ndarray:
    """``c(M)``: coefficients of the monomials ``y_a y_b`` (a <= b) in ``y' M y``."""
    c = M[iu, ju] + M[ju, iu]
    c[iu == ju] *= 0.5
    return c


def _vech_index(r: int) -> np.ndarray:
    """``idx[a, b]``: position of the monomial ``y_min(a,b) y_max(a,b)`` in the vech order of ``np.triu_indices``."""
    iu, ju = np.triu_indices(r)
    idx = np.empty((r, r), dtype=np.intp)
    idx[iu, ju] = np.arange(iu.size)
    idx[ju, iu] = idx[iu, ju]
    return idx


def _coupling_adjoint(M: np.ndarray, V: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """``C' V`` for the coupling ``C vec(X) = c(M X)`` with ``M = K_k' R`` (r, m), ``X`` (m, r), vec column-major.

    ``c(M X)_ab = (M X)_ab + (M X)_ba`` (once on the diagonal), so ``<C vec X, w> = <M' W, X>`` with ``W`` the
    symmetric matrix holding ``w_ab`` in both ``(a, b)`` and ``(b, a)``: ``C' w = vec(M' W)``. For every column
    of ``V`` (s, p) at once: one gather builds the stack ``W[a, :, :]`` (r, r, p) and one batched product
    ``M' W[a]`` gives row block ``a`` of the result. O(p m r^2), ``C`` (s, r m) is never formed.

    Parameters
    ----------
    M : ndarray of shape (r, m)
    V : ndarray of shape (s, p)
    idx : ndarray of shape (r, r)
        :func:`_vech_index` of ``r``.

    Returns
    -------
    ndarray of shape (r m, p)
        Row ``a m + j``: the column-major vec of each (m, r) block ``M' W_b``.
    """
    r, m = M.shape
    return (M.T @ np.take(V, idx, axis=0)).reshape(r * m, V.shape[1])


def _times_kron_R(X: np.ndarray, R: np.ndarray) -> np.ndarray:
    """``X (I_r ⊗ R)`` for ``X`` of shape (p, r m), without forming the Kronecker product.

    Column ``a m + j`` of the input block pairs ``y_a`` with input ``j`` (the order of ``y ⊗ u``), which is also
    the index of ``(R K)_(j a)`` in the column-major ``vec(R K) = (I_r ⊗ R) vec K``.
    """
    p, rm = X.shape
    m = R.shape[0]
    return (X.reshape(p, rm // m, m) @ R).reshape(p, rm)


def _psd_tolerance(q_singular: bool, relative_residual: float) -> float:
    """Relative bound below which the smallest eigenvalue of ``P_k`` counts as indefinite (see ``_PSD_RTOL``)."""
    if not q_singular or not np.isfinite(relative_residual):
        return _PSD_RTOL
    return min(_PSD_RTOL_MAX, max(_PSD_RTOL, _PSD_RESIDUAL_FACTOR * relative_residual))


def _check_weights(Q: np.ndarray, R: np.ndarray, K0: np.ndarray, r: int, m: int) -> None:
    why = f"a signal of {r} and an input of {m} column(s)"
    for name, mat, shape in (("Q", Q, (r, r)), ("R", R, (m, m)), ("K0", K0, (m, r))):
        check_shape(mat, shape, name, why)


def kleinman_offpolicy(
    data: DataMatrices,
    Q: np.ndarray,
    R: np.ndarray,
    K0: np.ndarray,
    *,
    tol: float = 1e-8,
    max_iter: int = 50,
    raise_on_max_iter: bool = True,
    psd_rtol: float | None = None,
) -> KleinmanResult:
    """Run the off-policy Kleinman iteration on precomputed interval data.

    Iteration ``k`` solves, in the least-squares sense over all intervals,
    ``delta·vech-coeffs(P_k) - 2 ∫ (u + K_k y)' R K_(k+1) y = -∫ y'(Q + K_k' R K_k) y`` for the symmetric
    ``P_k`` and the gain ``K_(k+1)``. The Gram matrix of the data block ``Z = [delta_sym, I_sym, I_yu]`` is formed
    once; each iteration then solves normal equations of size (unknowns, unknowns), independent of the number of
    samples (with a QR least-squares fallback for ill-conditioned iterations). Data built with a measured
    exogenous signal ``w`` (``data.n_exogenous = p > 0``) add ``- 2 ∫ w' L_k y`` to the left side and
    ``L_k = H'P_k`` (p, r) to the unknowns (module docstring): the gain is then the LQR gain of ``(F, G)`` in
    ``y' = F y + G u + H w``.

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
        Relative stopping rule: stop when ``||P_k - P_(k-1)||_F < tol max(1, ||P_k||_F)`` or
        ``||K_(k+1) - K_k||_F < tol max(1, ||K_(k+1)||_F)`` (a gain that no longer changes reproduces the same
        ``P`` at the next step). Relative, because round-off in ``P_k`` scales with ``||P_k||``. Also stop, as
        converged, at the round-off floor: when a step below ``sqrt(tol)`` (relative) is no smaller than the one
        before it (Kleinman's steps shrink quadratically until the floor of the data and the arithmetic).
    max_iter : int, default 50
        Maximum number of iterations.
    raise_on_max_iter : bool, default True
        Raise :class:`ConvergenceError` when ``max_iter`` is reached without meeting the stopping rule; with
        False, return the last iterate with ``converged=False``.
    psd_rtol : float, optional
        Relative bound (times ``||P_k||``) below which the smallest eigenvalue of ``P_k`` counts as indefinite;
        default the adaptive rule (1e-8, looser with a singular ``Q`` and a large residual). The jackknife's
        refits, which measure the spread of ``K`` rather than certify ``P``, pass a looser one.

    Returns
    -------
    KleinmanResult
        Final ``K``, ``P``, the per-iteration history and the convergence flag (and ``L`` with an exogenous
        signal).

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
    rp = r * data.n_exogenous  # 0 without a measured exogenous signal: then no block below has its columns
    unknowns = s + rm + rp
    iu, ju = np.triu_indices(r)
    idx = _vech_index(r)
    offdiag = iu != ju
    c_off = np.where(offdiag, 2.0, 1.0)  # vech coefficients of P in y'P y
    q_eigs = np.linalg.eigvalsh(0.5 * (Q + Q.T))
    q_singular = bool(q_eigs[0] <= 1e-12 * max(1.0, float(np.abs(q_eigs).max())))

    # The only pass over the data: the Gram matrix G = Z'Z of Z = [delta_sym, I_sym, I_yu], formed once by
    # build_data_matrices. Theta_k = Z W_k, so the normal equations W_k' G W_k theta = W_k' G w_k involve only
    # fixed blocks of G and the small matrices built from K_k: each iteration costs O(unknowns^3), whatever
    # the number of intervals. Ill-conditioned iterations fall back to a QR least-squares solve.
    G = data.gram
    # Signals beyond about 1e75 have Gram entries (fourth powers) that overflow: then only the QR path can work.
    normal_ok = bool(np.all(np.isfinite(G)))
    if not normal_ok:
        G = np.zeros_like(G)  # never used for a solve, only keeps the block arithmetic below free of inf
    sl_D, sl_S, sl_U = slice(0, s), slice(s, 2 * s), slice(2 * s, 2 * s + rm)
    sl_W = slice(2 * s + rm, 2 * s + rm + rp)
    th_K, th_L = slice(s, s + rm), slice(s + rm, unknowns)  # K_(k+1) and L_k in theta
    G_DD = G[sl_D, sl_D] * np.outer(c_off, c_off)
    G_DS = G[sl_D, sl_S] * c_off[:, None]
    G_DE = _times_kron_R(G[sl_D, sl_U], R) * c_off[:, None]
    G_SS = G[sl_S, sl_S]
    G_SE = _times_kron_R(G[sl_S, sl_U], R)
    G_EE = _times_kron_R(_times_kron_R(G[sl_U, sl_U], R).T, R)  # (I ⊗ R)' G_UU (I ⊗ R), R symmetric
    if rp:
        # The L columns of Theta_k are -2 I_yw whatever K_k: their blocks of the normal matrix, except the one
        # with K_(k+1) (through C_K), are fixed.
        G_SW = G[sl_S, sl_W]
        N13 = -2.0 * G[sl_D, sl_W] * c_off[:, None]
        G_EW = _times_kron_R(G[sl_U, sl_W].T, R).T  # (I ⊗ R)' G_UW, (rm, rp)
        N33 = 4.0 * G[sl_W, sl_W]
    system_shape = (unknowns, unknowns)
    fallback: dict[str, np.ndarray] = {}

    history: list[IterationRecord] = []
    P_prev: np.ndarray | None = None
    P0_norm = 0.0
    converged = False
    for k in range(max_iter):
        KR = K.T @ R
        q = _sym_coefficients(Q + KR @ K, iu, ju)
        if not (np.all(np.isfinite(KR)) and np.all(np.isfinite(q))):
            raise ConvergenceError(f"iteration {k}: the gain K_{k} is not finite; the iteration diverged", history)
        # C_K = c(K_k' R X) as a matrix acting on vec X is only ever applied through its adjoint.
        GSS_C = _coupling_adjoint(KR, G_SS, idx).T  # G_SS C_K, (s, rm)
        N12 = -2.0 * (_coupling_adjoint(KR, G_DS.T, idx).T + G_DE)
        CtGSE = _coupling_adjoint(KR, G_SE, idx)
        # The normal matrix is assembled in one buffer (the solve overwrites it with its factor).
        N = np.empty(system_shape)
        N[:s, :s] = G_DD
        N[:s, th_K] = N12
        N[th_K, :s] = N12.T
        N22 = N[th_K, th_K]
        np.add(_coupling_adjoint(KR, GSS_C, idx), G_EE, out=N22)
        N22 += CtGSE
        N22 += CtGSE.T
        N22 *= 4.0
        GSS_q = G_SS @ q
        rhs = np.concatenate([-(G_DS @ q), 2.0 * (_coupling_adjoint(KR, GSS_q[:, None], idx)[:, 0] + G_SE.T @ q)])
        if rp:
            N23 = 4.0 * (_coupling_adjoint(KR, G_SW, idx) + G_EW)
            N[:s, th_L], N[th_L, :s] = N13, N13.T
            N[th_K, th_L], N[th_L, th_K] = N23, N23.T
            N[th_L, th_L] = N33
            rhs = np.concatenate([rhs, 2.0 * (G_SW.T @ q)])

        theta = _solve_normal(N, rhs) if normal_ok else None
        if theta is None:
            C_K = _coupling_adjoint(KR, np.eye(s), idx).T  # dense (s, rm), only on this slow path
            theta = _solve_qr(data, fallback, C_K, np.kron(np.eye(r), R), q, c_off, k, unknowns)
        # The residual from the data themselves (three matrix-vector products): through the Gram blocks it
        # would cancel to round-off exactly when it is small, which is when it is worth reporting.
        X = theta[th_K].reshape((m, r), order="F")
        res_vec = (
            data.delta_sym @ (c_off * theta[:s])
            + data.I_sym @ (q - 2.0 * _sym_coefficients(KR @ X, iu, ju))
            - 2.0 * data.I_yu @ (R @ X).ravel(order="F")
        )
        if rp:
            res_vec -= 2.0 * (data.I_yw @ theta[th_L])
        residual = _norm(res_vec)
        # ||Phi_k|| from the data too, not as sqrt(q' G_SS q): the Gram entries (squares of squares of the signal)
        # underflow to 0 or overflow to inf long before the data do, and the relative residual would be NaN.
        b_norm = _norm(data.I_sym @ q)

        P = np.zeros((r, r))
        P[iu, ju] = theta[:s]
        P[ju, iu] = theta[:s]
        K_next = theta[th_K].reshape((m, r), order="F")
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

        tol_psd = _psd_tolerance(q_singular, history[-1].relative_residual) if psd_rtol is None else psd_rtol
        if min_eig < -tol_psd * P_norm:
            who = "the initial gain K0" if k == 0 else f"the iterate K_{k}"
            rel = history[-1].relative_residual
            # A large residual says the regression, not the gain, is at fault; with measurement noise the endpoint
            # increments y'Py |_t^(t+T) are what suffers, and they grow with T while the noise does not.
            hint = (
                f"; a residual this large says the data are far from an LTI model in this signal: if it is "
                f"measurement noise, longer learning intervals (now {data.interval:g} s) average it down"
                if rel > _NOISY_RESIDUAL else ""
            )
            raise ConvergenceError(
                f"iteration {k}: P_{k} is indefinite (smallest eigenvalue {min_eig:.3g}): either {who} does not "
                "stabilize the plant that produced the data, or the data do not follow an LTI model in this "
                f"signal (noise, a boundary-layer transient left in, O(eps) bias; relative residual {rel:.3g}{hint})",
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
        # Relative stopping rule: ||P|| carries the units of the cost, and round-off in P_k scales with it.
        if (P_prev is not None and dP < tol * max(1.0, P_norm)) or dK < tol * max(1.0, float(np.linalg.norm(K))):
            converged = True
            break
        # Round-off floor: Kleinman's steps shrink quadratically, so a step that no longer shrinks once it is
        # below sqrt(tol) (relative) means the iterates sit at the accuracy the data and arithmetic allow.
        if k >= 2 and dP >= history[-2].dP and dP < np.sqrt(tol) * max(1.0, P_norm):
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
        factor_shape=G.shape,
        L=theta[th_L].reshape((data.n_exogenous, r), order="F") if rp else None,
    )


def _norm(v: np.ndarray) -> float:
    """Euclidean norm that neither underflows to 0 nor overflows to inf for entries far from 1 (the data's scale
    is the user's: signals of 1e-100 have squares of 1e-200, whose sum of squares underflows)."""
    m = float(np.max(np.abs(v), initial=0.0))
    if not (0.0 < m < np.inf):
        return m
    return m * float(np.linalg.norm(v / m))


# Reciprocal condition (LAPACK pocon, 1-norm) below which the equilibrated normal equations are not trusted:
# cond(N) = cond(Theta)^2, so this accepts Theta up to a condition of about 1e6.
_RCOND_MIN = 1e-12


def _solve_normal(N: np.ndarray, rhs: np.ndarray) -> np.ndarray | None:
    """Solve the normal equations by Cholesky after symmetric equilibration; None if ill-conditioned.

    ``N`` (symmetric, C-ordered) is overwritten. LAPACK is called on ``N.T``, the same symmetric matrix in
    Fortran order, so no copy is made (scipy's ``cho_factor`` copies a C-ordered array and cleans the other
    triangle: about 1.7x the time of the factorization itself at 950 unknowns).
    """
    d = np.sqrt(np.diag(N))
    if not np.all(np.isfinite(d)) or np.any(d <= 0):
        return None
    inv_d = 1.0 / d
    N *= inv_d[:, None]
    N *= inv_d[None, :]
    anorm = float(np.abs(N).sum(axis=0).max())  # 1-norm, before the factorization overwrites N
    c, info = scipy.linalg.lapack.dpotrf(N.T, lower=1, clean=0, overwrite_a=1)
    if info != 0:
        return None
    rcond, info = scipy.linalg.lapack.dpocon(c, anorm, uplo="L")
    if info != 0 or not rcond >= _RCOND_MIN:
        return None
    x, info = scipy.linalg.lapack.dpotrs(c, rhs * inv_d, lower=1)
    if info != 0:
        return None
    return x * inv_d


def _solve_qr(
    data: DataMatrices,
    cache: dict[str, np.ndarray],
    C_K: np.ndarray,
    E: np.ndarray,
    q: np.ndarray,
    c_off: np.ndarray,
    k: int,
    unknowns: int,
) -> np.ndarray:
    """Least squares through the triangular factor of Z (formed once, on first need); reports the rank."""
    if "R_Z" not in cache:
        Z = data.Z
        cache["R_Z"] = scipy.linalg.qr(Z, mode="r", check_finite=False)[0][: min(Z.shape)] if Z.shape[0] > Z.shape[
            1] else Z
    R_Z = cache["R_Z"]
    s = c_off.size
    rm = E.shape[0]
    R_D, R_S, R_U = R_Z[:, :s] * c_off, R_Z[:, s : 2 * s], R_Z[:, 2 * s : 2 * s + rm]
    A = np.hstack([R_D, -2.0 * (R_S @ C_K + R_U @ E), -2.0 * R_Z[:, 2 * s + rm :]])  # L_k's columns: -2 I_yw
    b = -(R_S @ q)
    peak = np.max(np.abs(A), axis=0, initial=0.0)
    peak[peak == 0] = 1.0
    scale = peak * np.linalg.norm(A / peak, axis=0)  # column norms that do not overflow for data of size 1e100
    scale[scale == 0] = 1.0
    theta_s, _, rank, _ = scipy.linalg.lstsq(A / scale, b, lapack_driver="gelsy", check_finite=False)
    if rank < unknowns:
        raise RankError(
            f"iteration {k}: Theta_{k} has numerical rank {rank} of the {unknowns} needed; the data do not "
            "determine P_k and K_(k+1) (check the rank condition and the initial gain)"
        )
    return theta_s / scale
