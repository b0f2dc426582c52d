"""Low-rank Lyapunov solves on large sparse closed loops: the network cost above ``COST_LIMIT`` states.

``Acl X + X Acl' + F F' = 0`` with ``F`` of a few columns (``x0``, or the measurement's rows) has a solution of low
numerical rank, ``X ~ sum_j Z_j Z_j'``. The low-rank ADI iteration in its residual form (Benner, Kuerschner & Saak,
"Self-generating and efficient shift parameters in ADI methods for large Lyapunov and Sylvester equations",
ETNA 43, 2014; Li & White, SIAM J. Matrix Anal. Appl. 24, 2002) builds the blocks ``Z_j`` one sparse solve at a
time:

    V_j = (Acl - s_j I)^-1 R_(j-1),    R_j = R_(j-1) + 2 s_j V_j,    Z_j = sqrt(2 s_j) V_j,

with real shifts ``s_j > 0`` and ``R_0 = F``. The residual of the iterate is exactly ``R_j R_j'``, so its norm
``||R_j' R_j||`` (a k x k matrix) says when to stop. The shifts are Wachspress's for a spectrum in ``[a, b]``
(``a`` the slowest decay rate, ``b >= |lambda|`` the 1-norm of ``Acl``): optimal for a symmetric closed loop, still
convergent (checked by the residual) for a non-symmetric one.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import ComputationError
from ..models._sparse_linalg import chunked_solve

__all__ = ["SparseLowRank", "wachspress_shifts", "lowrank_lyapunov"]

# Residual norm, relative to ||F' F||, at which the iteration stops; the cost's relative error is about the same.
ADI_TOL = 1e-13
# Passes over the shift cycle before giving up (a non-symmetric loop may need more than Wachspress's count).
_MAX_CYCLES = 4


@dataclass(frozen=True, eq=False)
class SparseLowRank:
    """A closed loop ``Acl = A - U V`` kept as sparse ``A`` (n x n) plus a rank-r term (``U`` n x r, ``V`` r x n).

    For feedback that couples everything (a full reduced gain: ``U V = B M K T`` has n^2 nonzeros) the shifted
    solves go through the Woodbury identity on one sparse LU of ``A - s I`` and r extra right-hand sides.
    """

    A: Any
    U: np.ndarray
    V: np.ndarray

    @property
    def shape(self) -> tuple[int, int]:
        return self.A.shape

    def norm1_bound(self) -> float:
        """``||A||_1 + ||U||_1 ||V||_1 >= ||Acl||_1``, a bound on the eigenvalues' moduli."""
        low_rank = np.abs(self.U).sum(axis=0).max() * np.abs(self.V).sum(axis=0).max()
        return float(abs(self.A).sum(axis=0).max() + low_rank)


def _shifted_solver(Acl: Any, s: float) -> Callable[[np.ndarray, bool], np.ndarray]:
    """``R -> (Acl - s I)^-1 R`` (or ``(Acl' - s I)^-1 R`` with ``transpose``), from one sparse LU."""
    n = Acl.shape[0]
    eye = sp.eye_array(n, format="csc")
    base = Acl.A if isinstance(Acl, SparseLowRank) else Acl
    try:
        lu = spla.splu(sp.csc_array(base - s * eye))
    except RuntimeError as exc:
        raise ComputationError(f"ADI: the shifted closed loop is singular at shift {s:.3g} ({exc})") from None
    if not isinstance(Acl, SparseLowRank):
        return lambda R, transpose: chunked_solve(lu, R, "T" if transpose else "N")
    U, V = Acl.U, Acl.V
    r = U.shape[1]
    # (A_s - U V)^-1 = A_s^-1 + A_s^-1 U (I - V A_s^-1 U)^-1 V A_s^-1, and the transposed identity.
    Z = chunked_solve(lu, U)
    Zt = chunked_solve(lu, np.ascontiguousarray(V.T), "T")
    cap = np.eye(r) - V @ Z
    cap_t = cap.T  # = I - U' A_s^-T V'

    def solve(R: np.ndarray, transpose: bool) -> np.ndarray:
        if transpose:
            Y = chunked_solve(lu, R, "T")
            return Y + Zt @ np.linalg.solve(cap_t, U.T @ Y)
        Y = chunked_solve(lu, R)
        return Y + Z @ np.linalg.solve(cap, V @ Y)

    return solve


def _adi_factor(a: float, b: float, shifts: np.ndarray) -> float:
    """``max_(x in [a, b]) prod_j |(x - s_j) / (x + s_j)|`` on a logarithmic grid."""
    x = np.geomspace(a, b, 4000)
    log_ratio = np.zeros_like(x)
    for s in shifts:
        log_ratio += np.log(np.abs((x - s) / (x + s)) + 1e-300)
    return float(np.exp(log_ratio.max()))


def wachspress_shifts(a: float, b: float, tol: float = ADI_TOL) -> np.ndarray:
    """Wachspress's ADI shifts for a spectrum in ``[a, b]``, ``0 < a <= b``, enough for an error factor ``tol``.

    ``s_j = b dn((2j - 1) K / (2J), 1 - (a/b)^2)``, ``j = 1..J`` (``dn`` the Jacobi elliptic function, ``K`` the
    complete elliptic integral of its parameter), with the smallest ``J`` whose squared rational factor
    ``max_x prod_j |(x - s_j) / (x + s_j)|^2`` is below ``tol``.

    Returns
    -------
    ndarray of shape (J,)
        Decreasing from about ``b`` to about ``a``.
    """
    from scipy.special import ellipj, ellipk

    if not (0 < a <= b and np.isfinite(b)):
        raise ComputationError(f"ADI shifts need a spectrum 0 < a <= b; got a = {a:.3g}, b = {b:.3g}")
    if b <= a * (1 + 1e-12):
        return np.array([a])
    m = 1.0 - (a / b) ** 2
    K = ellipk(m)
    for J in range(1, 200):
        u = (2 * np.arange(1, J + 1) - 1) * K / (2 * J)
        shifts = b * ellipj(u, m)[2]
        if _adi_factor(a, b, shifts) ** 2 <= tol:
            return shifts
    return shifts


def lowrank_lyapunov(
    Acl: sp.csc_array | SparseLowRank,
    F: np.ndarray,
    collect: Callable[[np.ndarray], None],
    *,
    spectrum: tuple[float, float],
    transpose: bool = False,
    tol: float = ADI_TOL,
) -> dict[str, Any]:
    """Solve ``Acl X + X Acl' + F F' = 0`` (``Acl' X + X Acl + F F' = 0`` with ``transpose``) in low-rank form.

    Parameters
    ----------
    Acl : sparse array of shape (n, n), or SparseLowRank
        A stable closed loop (sparse plus low rank: solves by the Woodbury identity).
    F : ndarray of shape (n, k)
        Factor of the right-hand side.
    collect : callable
        Called with every block ``Z_j`` (n x k) of ``X = sum_j Z_j Z_j'``, so that the caller keeps only what it
        needs (``T Z_j``, or column norms), never ``X``.
    spectrum : (float, float)
        ``(a, b)``: the slowest decay rate of ``Acl`` and a bound on its eigenvalues' moduli.
    transpose : bool
    tol : float
        Stop when ``||R' R|| <= tol ||F' F||`` (the residual ``R R'``).

    Returns
    -------
    dict
        ``steps``, ``residual`` (relative), ``shifts`` (the count of one cycle).

    Raises
    ------
    ComputationError
        The residual is still above ``tol`` after :data:`_MAX_CYCLES` passes over the shifts.
    """
    shifts = wachspress_shifts(*spectrum, tol=tol)
    R = np.array(F, dtype=float, copy=True)
    size = float(np.linalg.norm(R.T @ R, 2))
    if size == 0.0:
        return {"steps": 0, "residual": 0.0, "shifts": int(shifts.size)}
    steps, residual = 0, 1.0
    for _ in range(_MAX_CYCLES):
        for s in shifts:
            V = _shifted_solver(Acl, s)(R, transpose)  # (Acl - s I)^-1 R, or its transpose
            R += 2.0 * s * V
            collect(np.sqrt(2.0 * s) * V)
            steps += 1
            residual = float(np.linalg.norm(R.T @ R, 2)) / size
            if residual <= tol:
                return {"steps": steps, "residual": residual, "shifts": int(shifts.size)}
    raise ComputationError(
        f"the low-rank Lyapunov solve did not converge: relative residual {residual:.3g} after {steps} ADI steps "
        f"(spectrum estimate [{spectrum[0]:.3g}, {spectrum[1]:.3g}])"
    )
