"""Shared pieces of the LMI certificates (cvxpy + Clarabel), each re-checked numerically before it is claimed.

All problems use the eps-independent closed loop ``E_eps xi' = A_F xi``
(docs/theory/certificates.md#closed-loop) and the Lyapunov matrix ``E_eps P_eps`` with
``P_eps = [[P1, eps P2'], [P2, P3]]`` (Garcia, Daafouz & Bernussou 1998); every symmetric matrix has this form
for eps > 0, so nothing is lost at a fixed eps, and the blocks stay O(1) however small eps is (the
original-time ``Acl`` has entries of order 1/eps).

Strict inequalities get an explicit margin. The stability problems (decay rate, eps_bar) are solved in
"largest strictness" form: with ``A_F`` scaled to unit norm, maximize ``t <= 1`` subject to
``(scaled P) >= I`` and ``-He(...) >= t I``. The problem is always feasible and bounded, so the solver
answers ``optimal`` either way and the verdict comes from ``t*``: ``t* >= margin`` is a certificate;
``t* <= -margin`` proves the strict LMI infeasible (a strictly feasible P, scaled up to ``>= I``, would give
``t > 0``); ``|t*| < margin`` is reported as ``marginal`` (no verdict). This does not rely on the solver's
infeasibility detection, which on these homogeneous problems is ill-posed (their closure is always
feasible, e.g. at P = 0) and ends in ``infeasible_inaccurate``. The cost problem is a minimization with
margin ``margin * max(1, ||W||)`` on both inequalities. A returned matrix counts only if the solver said
``optimal`` and the inequalities hold when re-evaluated with numpy eigenvalues (``optimal_inaccurate``
never counts).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._closed_loop import ClosedLoop
from ._solver import FAILED, FEASIBLE, INACCURATE, INFEASIBLE, max_eig, min_eig, outcome

__all__ = ["MARGIN", "MAX_LMI_STATES", "MAX_FAILURES"]

# Clarabel on these SDPs (2 cores): 0.02-0.03 s per solve at n = 10, 0.2-0.8 s at n = 20, 1-3 s at n = 30; a
# certificate needs 30-100 solves, so 20 keeps it at 10-40 s. Above it: Lyapunov equations.
MAX_LMI_STATES = 20
# Strictness t* the normalized LMIs must reach (scaled P >= I, ||A_F|| = 1, t <= 1); Clarabel's default
# accuracy is about 1e-8 relative, so 1e-6 leaves a factor 100 between a claim and solver noise.
MARGIN = 1e-6
# A search gives up after this many solver failures in a row (each is "not proven", never "infeasible").
MAX_FAILURES = 3


def sym(M: Any) -> Any:
    return 0.5 * (M + M.T)


def gdb_variables(r: int, nf: int) -> tuple[Any, Any, Any]:
    import cvxpy as cp

    return (
        cp.Variable((r, r), symmetric=True, name="P1"),
        cp.Variable((nf, r), name="P2"),
        cp.Variable((nf, nf), symmetric=True, name="P3"),
    )


def p_eps(P1: Any, P2: Any, P3: Any, e: Any) -> Any:
    import cvxpy as cp

    return cp.bmat([[P1, e * P2.T], [P2, P3]])


def scaled(P1: Any, P2: Any, P3: Any, se: Any) -> Any:
    """``diag(I, e^-1/2) E_e P_e diag(I, e^-1/2)``: positive iff ``E_e P_e`` is, and well scaled."""
    import cvxpy as cp

    return cp.bmat([[P1, se * P2.T], [se * P2, P3]])


def values(P1: Any, P2: Any, P3: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    vals = [v.value for v in (P1, P2, P3)]
    if any(v is None or not np.all(np.isfinite(v)) for v in vals):
        return None
    p1, p2, p3 = (np.asarray(v, dtype=float) for v in vals)
    return 0.5 * (p1 + p1.T), p2, 0.5 * (p3 + p3.T)


def num_p_eps(p1: np.ndarray, p2: np.ndarray, p3: np.ndarray, e: float) -> np.ndarray:
    return np.block([[p1, e * p2.T], [p2, p3]])


def num_scaled(p1: np.ndarray, p2: np.ndarray, p3: np.ndarray, e: float) -> np.ndarray:
    s = np.sqrt(e)
    return np.block([[p1, s * p2.T], [s * p2, p3]])


def lyap_matrix(p1: np.ndarray, p2: np.ndarray, p3: np.ndarray, e: float) -> np.ndarray:
    """``E_e P_e`` in original coordinates: ``V(xi) = xi' (E_e P_e) xi``."""
    return np.block([[p1, e * p2.T], [e * p2, e * p3]])


def he(AF: np.ndarray, Pe: np.ndarray) -> np.ndarray:
    M = AF.T @ Pe
    return M + M.T


def floor(M: np.ndarray, scale: float | None = None) -> float:
    """Rounding-error level of an eigenvalue of ``M``: the re-check asks an eigenvalue to clear it."""
    norm = float(np.linalg.norm(M, 2)) if scale is None else scale
    return 100.0 * M.shape[0] * np.finfo(float).eps * max(norm, np.finfo(float).tiny)


def strictness(status: str, t_value: Any, verified: bool, margin: float) -> tuple[str, str]:
    """Status and bisection outcome of a largest-strictness solve (see the module docstring)."""
    if status != "optimal":
        return status, outcome(status, False) if status != "infeasible" else FAILED
    t = float(t_value) if t_value is not None else float("nan")
    if not np.isfinite(t):
        return "solver_failed", FAILED
    if t <= -margin:
        return "infeasible", INFEASIBLE
    if t < margin:
        return "marginal", INACCURATE
    return ("optimal", FEASIBLE) if verified else ("unverified", INACCURATE)


def interval_check(
    loop: ClosedLoop,
    vals: tuple[np.ndarray, np.ndarray, np.ndarray],
    a: float,
    b: float,
    W: np.ndarray | None,
) -> dict[str, Any]:
    """Re-check of an interval certificate on [a, b]: (C1) at b, (C2) at a, (C3) at b, and eigenvalues inside."""
    AF = loop.AF
    Wm = 0.0 if W is None else W
    C1 = num_scaled(*vals, b)
    C2 = he(AF, num_p_eps(*vals, a)) + Wm
    C3 = he(AF, num_p_eps(*vals, b)) + Wm
    grid = np.geomspace(b * 1e-3, b, 7) if a == 0 else np.linspace(a, b, 7)
    spot = max(loop.max_real_eig(x) for x in grid)
    chk = {
        "min_eig_C1": min_eig(C1),
        "max_eig_C2": max_eig(C2),
        "max_eig_C3": max_eig(C3),
        "eig_spot_check": spot,
    }
    chk["verified"] = bool(
        chk["min_eig_C1"] > floor(C1) and chk["max_eig_C2"] < -floor(C2) and chk["max_eig_C3"] < -floor(C3) and spot < 0
    )
    return chk


def balance(AF: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Diagonal similarity ``D^-1 A_F D`` (powers of 2, LAPACK balancing) and the scaling ``d``.

    A diagonal ``D`` commutes with ``E_eps``, so ``E xi' = A_F xi`` becomes ``E xi~' = (D^-1 A_F D) xi~`` with the
    same GDB structure; the LMIs are solved on the balanced matrix, which can be far better conditioned
    (high-gain loops have slow blocks of norm 1e3 that nearly cancel), and mapped back with :func:`unbalance`.
    """
    import scipy.linalg as sla

    with np.errstate(invalid="ignore", over="ignore"):  # (scipy casts its scalings; entries near 1e300 warn)
        AFb, (d, _) = sla.matrix_balance(AF, permute=False, separate=True)
    return AFb, np.asarray(d, dtype=float)


def unbalance(
    vals: tuple[np.ndarray, np.ndarray, np.ndarray], d: np.ndarray, r: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Blocks of ``P_eps = D^-1 P~_eps D^-1`` from the balanced solution (the structure is preserved)."""
    ds, df = d[:r], d[r:]
    p1, p2, p3 = vals
    return p1 / np.outer(ds, ds), p2 / np.outer(df, ds), p3 / np.outer(df, df)
