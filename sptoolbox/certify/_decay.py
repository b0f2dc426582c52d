"""Decay-rate certificate at one eps: LMI with bisection on alpha, or a Lyapunov equation for big systems.

``E P_eps > 0`` and ``He(A_F' P_eps) + 2 alpha E P_eps < 0`` (see :mod:`._lmi_common` for the form and the
margins) prove ``V' <= -2 alpha V`` for ``V = xi' E P_eps xi``; alpha is bisected up to ``-max Re eig``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as sla

from ._closed_loop import ClosedLoop
from ._lmi_common import (
    MARGIN,
    balance,
    floor,
    gdb_variables,
    lyap_matrix,
    num_scaled,
    p_eps,
    scaled,
    strictness,
    sym,
    unbalance,
    values,
)
from ._solver import FAILED, FEASIBLE, INFEASIBLE, Deadline, max_eig, min_eig, solve

__all__ = ["DecayRate", "decay_rate_lmi", "decay_rate_lyapunov"]


@dataclass(frozen=True, eq=False)
class DecayRate:
    """Decay-rate certificate ``V' <= -2 alpha V`` at one eps.

    Attributes
    ----------
    value : float or None
        Certified decay rate alpha (>= 0); ``None`` when nothing was certified.
    status : str
        ``"optimal"`` (certificate found and re-checked), ``"solved"`` (Lyapunov-equation method,
        re-checked), ``"infeasible"``, ``"optimal_inaccurate"``, ``"infeasible_inaccurate"``,
        ``"unverified"`` (solver said optimal, the re-check failed), ``"time_limit"``, ``"solver_failed"``.
    method : str
        ``"lmi"`` or ``"lyapunov-equation"``.
    eps : float
    alpha_eig : float
        ``-max Re eig(Acl)``, the supremum any certificate can reach.
    P : ndarray of shape (n, n) or None
        ``V(x) = x' P x`` in original coordinates ``[y; z]``.
    check : dict
        Re-check of ``P``: ``min_eig_P``, ``min_eig_P_scaled`` (``diag(I, eps^-1/2)`` congruence),
        ``max_eig_residual`` (of ``Acl' P + P Acl + 2 alpha P``), ``strictness`` (the solver's t*), ``verified``.
    steps : list of (float, str)
        The alphas tested and their outcomes.
    seconds : float
    note : str
    """

    value: float | None
    status: str
    method: str
    eps: float
    alpha_eig: float
    P: np.ndarray | None = None
    check: dict[str, Any] = field(default_factory=dict)
    steps: list[tuple[float, str]] = field(default_factory=list)
    seconds: float = 0.0
    note: str = ""


def _decay_check(Acl: np.ndarray, P: np.ndarray, scaled: np.ndarray, alpha: float) -> dict[str, Any]:
    res = Acl.T @ P + P @ Acl + 2.0 * alpha * P
    chk = {
        "min_eig_P": min_eig(P),
        "min_eig_P_scaled": min_eig(scaled),
        "max_eig_residual": max_eig(res),
    }
    chk["verified"] = bool(
        chk["min_eig_P"] > 0
        and chk["min_eig_P_scaled"] > floor(scaled)
        and chk["max_eig_residual"] < -floor(res, float(np.linalg.norm(Acl, 2) * np.linalg.norm(P, 2)))
    )
    return chk


def decay_rate_lmi(
    loop: ClosedLoop,
    eps: float | None = None,
    *,
    rtol: float = 1e-3,
    max_steps: int = 25,
    margin: float = MARGIN,
    deadline: Deadline | None = None,
) -> DecayRate:
    """Largest decay rate alpha certified by an LMI at ``eps``, by bisection on ``[0, -max Re eig]``.

    Parameters
    ----------
    loop : ClosedLoop
    eps : float, optional
        Default: the plant's eps.
    rtol : float
        Stop when the bracket is below ``rtol`` times the eigenvalue bound.
    max_steps : int
        Most LMI solves.
    margin : float
        Strictness the normalized LMI must reach: ``(scaled P) >= I``, ``-(He(A_F' P_eps) + 2 alpha E P_eps)
        >= t I`` with ``||A_F|| = 1`` and ``t >= margin``.
    deadline : Deadline, optional
        Shared time budget; the bisection stops (keeping what is proven) when it runs out.

    Returns
    -------
    DecayRate
        ``status`` of the alpha = 0 test decides the verdict: ``"optimal"`` is a stability certificate,
        ``"infeasible"`` says no quadratic Lyapunov function exists (the loop is not Hurwitz).
    """
    import cvxpy as cp

    t0 = time.perf_counter()
    deadline = deadline or Deadline(None)
    e = loop.system.eps if eps is None else float(eps)
    r, n = loop.r, loop.n
    AF, Acl = loop.AF, loop.acl(e)
    alpha_eig = -float(np.max(np.linalg.eigvals(Acl).real))
    AFb, dscale = balance(AF)
    sc = max(float(np.linalg.norm(AFb, 2)), np.finfo(float).tiny)  # the balanced A_F / sc has unit norm
    P1, P2, P3 = gdb_variables(r, n - r)
    t = cp.Variable(name="t")
    a = cp.Parameter(nonneg=True, name="alpha_scaled")
    Pe = p_eps(P1, P2, P3, e)
    EPe = cp.bmat([[P1, e * P2.T], [e * P2, e * P3]])
    H = (AFb / sc).T @ Pe
    I = np.eye(n)
    cons = [
        sym(scaled(P1, P2, P3, np.sqrt(e))) >> I,
        sym(H + H.T + 2 * a * EPe) << -t * I,
        t <= 1,
    ]
    prob = cp.Problem(cp.Maximize(t), cons)

    def test(alpha: float) -> tuple[str, str, np.ndarray | None, dict[str, Any]]:
        a.value = alpha / sc
        status = solve(prob, time_limit=deadline.remaining())
        vals = values(P1, P2, P3) if status == "optimal" else None
        vals = None if vals is None else unbalance(vals, dscale, r)
        chk: dict[str, Any] = {}
        P = None
        if vals is not None:
            P = lyap_matrix(*vals, e)
            chk = _decay_check(Acl, P, num_scaled(*vals, e), alpha)
            chk["strictness"] = None if t.value is None else float(t.value)
        st, out = strictness(status, t.value, bool(chk.get("verified")), margin)
        return st, out, P, chk

    status0, out0, P, chk = test(0.0)
    steps = [(0.0, out0)]
    common = {"method": "lmi", "eps": e, "alpha_eig": alpha_eig}
    if out0 != FEASIBLE:
        status = status0
        note = {
            INFEASIBLE: "no quadratic Lyapunov function exists at this eps: the closed loop is not Hurwitz",
            FAILED: "the LMI solver failed: no verdict from the LMI",
        }.get(out0, f"the solver returned {status}: not a certificate")
        return DecayRate(
            value=None, status=status, check=chk, steps=steps, seconds=time.perf_counter() - t0, note=note, **common
        )
    lo, hi, best = 0.0, alpha_eig, (P, chk)
    notes = []
    while hi - lo > rtol * hi and len(steps) < max_steps:
        if deadline.expired:
            notes.append("time budget used up: bisection stopped early (the value is still certified)")
            break
        mid = 0.5 * (lo + hi)
        status, out, P, chk = test(mid)
        steps.append((mid, out))
        if out == FEASIBLE:
            lo, best = mid, (P, chk)
        else:
            hi = mid
            if out == FAILED:
                notes.append(f"the solver failed ({status}) at alpha = {mid:.4g}: treated as not proven")
    return DecayRate(
        value=lo,
        status="optimal",
        P=best[0],
        check=best[1],
        steps=steps,
        seconds=time.perf_counter() - t0,
        note="; ".join(notes),
        **common,
    )


def decay_rate_lyapunov(loop: ClosedLoop, eps: float | None = None, *, rtol: float = 1e-3) -> DecayRate:
    """Decay-rate certificate from a Lyapunov equation (the fallback for systems too big for the LMI).

    ``(Acl + alpha I)' P + P (Acl + alpha I) = -I`` for ``alpha = (1 - rtol) alpha_eig`` (then half of it,
    then 0 if the re-check fails). Exact for a fixed eps, O(n^3), but says nothing about other eps.

    Parameters
    ----------
    loop : ClosedLoop
    eps : float, optional
    rtol : float

    Returns
    -------
    DecayRate
    """
    t0 = time.perf_counter()
    e = loop.system.eps if eps is None else float(eps)
    Acl = loop.acl(e)
    n = loop.n
    alpha_eig = -float(np.max(np.linalg.eigvals(Acl).real))
    common = {"method": "lyapunov-equation", "eps": e, "alpha_eig": alpha_eig}
    if not alpha_eig > 0:
        return DecayRate(
            value=None,
            status="infeasible",
            seconds=time.perf_counter() - t0,
            note="an eigenvalue has Re >= 0: no Lyapunov function exists",
            **common,
        )
    steps = []
    scale = np.ones(n)
    scale[loop.r :] = 1.0 / np.sqrt(e)
    for alpha in ((1 - rtol) * alpha_eig, 0.5 * alpha_eig, 0.0):
        try:
            P = sla.solve_continuous_lyapunov((Acl + alpha * np.eye(n)).T, -np.eye(n))
        except (np.linalg.LinAlgError, ValueError):
            steps.append((alpha, FAILED))
            continue
        P = 0.5 * (P + P.T)
        chk = _decay_check(Acl, P, P * np.outer(scale, scale), alpha)
        steps.append((alpha, FEASIBLE if chk["verified"] else INFEASIBLE))
        if chk["verified"]:
            return DecayRate(
                value=float(alpha),
                status="solved",
                P=P,
                check=chk,
                steps=steps,
                seconds=time.perf_counter() - t0,
                **common,
            )
    return DecayRate(
        value=None,
        status="unverified",
        steps=steps,
        seconds=time.perf_counter() - t0,
        note="the Lyapunov solutions did not pass the re-check (ill-conditioned closed loop)",
        **common,
    )
