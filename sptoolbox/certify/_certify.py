"""``certify``: run every certificate on a gain and collect them in one :class:`Certificate`."""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np

from .._core._checks import stability
from ..errors import ComputationError, ModelError
from ..models import Plant, SingularlyPerturbedSystem
from ..reference import cost_of_gain, full_lqr, slow_lqr
from ._certificate import Certificate
from ._closed_loop import ClosedLoop, closed_loop_of, resolve_system
from ._cost import CostBound, cost_bound_lmi
from ._decay import DecayRate, decay_rate_lmi, decay_rate_lyapunov
from ._eps_bar import EpsBar, eps_bar_lmi
from ._khalil import khalil_bound
from ._lmi_common import MARGIN, MAX_LMI_STATES
from ._pencil import MAX_PENCIL_STATES, compute_eps_star
from ._solver import SOLVER, Deadline
from ._weights import Weights, resolve_weights

__all__ = ["certify"]

LYAPUNOV_SOLVER = "scipy.linalg.solve_continuous_lyapunov"


def _eig_verdict(Acl: np.ndarray) -> tuple[bool | None, str]:
    """The eigenvalue side of the verdict, from the toolbox's one Hurwitz test (the one ``learn``'s "stabilizes"
    and the finite costs come from): True, False (unstable or on the axis), or None when double precision cannot
    decide; and the reason when not True."""
    verdict = stability(Acl)
    if verdict.stable:
        return True, ""
    return (None if verdict.status == "unresolved" else False), verdict.reason


def _verdict(decay: DecayRate, eig_ok: bool | None) -> tuple[bool | None, str, str]:
    """Combine the certificate and the eigenvalues; returns (stable, status, note)."""
    if decay.status in ("optimal", "solved") and decay.value is not None:
        lmi_ok: bool | None = True
    elif decay.status == "infeasible":
        lmi_ok = False
    else:
        return None, decay.status, decay.note or f"no certificate ({decay.status}): no stability verdict"
    if eig_ok is lmi_ok:
        return lmi_ok, decay.status, ""
    return (
        None,
        "inconsistent",
        f"the {decay.method} result ({decay.status}) and the eigenvalues disagree: no verdict",
    )


def certify(
    system: SingularlyPerturbedSystem | Plant,
    K: Any,
    *,
    Q: Any = None,
    R: Any = None,
    x0: Any = None,
    Q_full: Any = None,
    eps: float | None = None,
    gain: str = "auto",
    lmi: bool = True,
    rtol: float = 1e-3,
    margin: float = MARGIN,
    max_lmi_states: int = MAX_LMI_STATES,
    max_pencil_states: int = MAX_PENCIL_STATES,
    eps_bar_max: float = 1e3,
    max_pieces: int = 16,
    time_limit: float | None = 120.0,
    in_x: bool = False,
) -> Certificate:
    """Certify a gain on the full eps-plant: stability, eps*, LMI eps_bar, cost bounds, Khalil's bound.

    Parameters
    ----------
    system : SingularlyPerturbedSystem or Plant
        A :class:`~sptoolbox.models.Plant` also supplies ``Q``, ``R``, ``x0``, ``Q_full`` from its design.
    K : array_like of shape (m, r) or (m, n)
        Slow-state gain (``u = -K y``) or full-state gain on ``[y; z]`` (on ``x`` with ``in_x``); see ``gain``.
    Q : array_like of shape (r, r), optional
        Slow weight (Jbar; ``Q_full = T' Q T`` unless given). Default: the plant's, else identity.
    R : array_like of shape (m, m), optional
    x0 : array_like of shape (n,), optional
        Initial state of the costs on ``[y; z]``. Default: the plant's design ``x0``; without one the costs are
        expectations over ``x0 ~ N(0, I)`` in the model file's coordinates (the original ``x`` of a
        ``kind = "lti"`` plant, i.e. ``[y; z]`` with covariance ``Tcal Tcal'``; ``[y; z]`` otherwise).
    Q_full : array_like of shape (n, n), optional
        Weight of the cost on the full plant.
    eps : float, optional
        Certify at this eps instead of the plant's.
    gain : {"auto", "slow", "full"}
        ``"auto"`` decides by the shape of ``K``.
    lmi : bool
        Run the LMIs (``False``: Lyapunov equation and eigenvalues only).
    rtol : float
        Relative accuracy of the bisections (alpha and eps_bar).
    margin : float
        Strictness margin of the LMIs.
    max_lmi_states : int
        Largest n for the LMIs; above it the Lyapunov-equation fallback (no eps_bar, no cost bound).
    max_pencil_states : int
        Largest n for the exact eps* pencil; above it an eigenvalue-sweep estimate.
    eps_bar_max : float
        Cap of the eps_bar search when eps* is infinite.
    max_pieces : int
        Most intervals in the eps_bar cover (1: the single-interval GDB certificate only).
    time_limit : float or None
        Wall-clock budget in seconds for all LMI solves; searches stop early (keeping what is proven).
    in_x : bool
        For a ``kind = "lti"`` plant: a full-state ``K`` is on the model file's original state ``x`` (as
        ``sptoolbox reference`` prints it), and the certificate reports ``K`` and ``K_full`` on ``x``
        (``Certificate.state_coordinates``). What ``sptoolbox certify`` uses; no effect on explicit SP plants.

    Returns
    -------
    Certificate

    Examples
    --------
    >>> from sptoolbox.models import load_model
    >>> from sptoolbox.reference import slow_lqr
    >>> plant = load_model("chow-kokotovic")
    >>> Kbar = slow_lqr(plant.system, plant.design.Q, plant.design.R).K
    >>> cert = certify(plant, Kbar)
    >>> cert.stable, cert.status, round(cert.J_on_full, 4)
    (True, 'optimal', 7.7845)
    """
    t0 = time.perf_counter()
    _check_settings(rtol=rtol, margin=margin, eps_bar_max=eps_bar_max, time_limit=time_limit,
                    max_pieces=max_pieces, max_lmi_states=max_lmi_states, max_pencil_states=max_pencil_states)
    sys_, plant = resolve_system(system)
    if eps is not None:
        sys_ = sys_.with_eps(eps)
    if gain not in ("auto", "slow", "full"):
        raise ModelError(f"gain must be 'auto', 'slow' or 'full'; found {gain!r}")
    loop = closed_loop_of(sys_, K, gain)
    Tcal = plant.transform if in_x and plant is not None and plant.decomposition is not None else None
    if Tcal is not None and loop.kind == "full":
        loop = closed_loop_of(sys_, plant.gain_from_original(loop.K), "full")
    w = resolve_weights(sys_, plant, Q=Q, R=R, x0=x0, Q_full=Q_full)
    notes: list[str] = []
    timings: dict[str, float] = {}
    deadline = Deadline(time_limit)
    n = loop.n

    Acl = loop.acl()
    eigenvalues = np.linalg.eigvals(Acl)
    max_real = float(np.max(eigenvalues.real))
    eig_ok, eig_reason = _eig_verdict(Acl)
    if eig_reason:
        notes.append(f"eigenvalues: {eig_reason}")

    es = compute_eps_star(loop, max_pencil_states=max_pencil_states)
    timings["eps_star"] = es.seconds
    if es.note:
        notes.append(f"eps*: {es.note}")
    if es.check and not es.check.get("consistent", True):
        notes.append("eps*: the eigenvalue cross-check below eps* found an unstable loop; treat eps* with care")

    use_lmi = lmi and n <= max_lmi_states
    if use_lmi:
        decay = decay_rate_lmi(loop, rtol=rtol, margin=margin, deadline=deadline)
        solver = f"{SOLVER} (via cvxpy)"
    else:
        decay = decay_rate_lyapunov(loop, rtol=rtol)
        solver = LYAPUNOV_SOLVER
        why = "lmi=False" if not lmi else f"n = {n} > max_lmi_states = {max_lmi_states}"
        notes.append(f"{why}: stability certified by a Lyapunov equation at this eps only; no eps_bar, no cost bound")
    timings["decay_rate"] = decay.seconds
    stable, status, vnote = _verdict(decay, eig_ok)
    if vnote:
        notes.append(vnote)
    if decay.note and decay.note != vnote:
        notes.append(f"decay rate: {decay.note}")

    eb = cb = cbi = None
    if use_lmi and es.valid:
        upper = es.value if (es.exact and es.value is not None) else None
        eb = eps_bar_lmi(
            loop,
            upper=upper,
            start=sys_.eps,
            rtol=rtol,
            margin=margin,
            eps_bar_max=eps_bar_max,
            max_pieces=max_pieces,
            deadline=deadline,
        )
        timings["eps_bar"] = eb.seconds
        if eb.note:
            notes.append(f"eps_bar: {eb.note}")
        if eb.value is not None and upper is not None and eb.value > upper:
            notes.append("eps_bar exceeds the exact eps*: one of the two is wrong; do not trust either")
        elif (stable is None and eig_ok is True and eb.status == "optimal" and eb.value is not None
              and sys_.eps <= eb.value):
            # The eps_bar cover is itself a re-checked Lyapunov certificate, for every eps in (0, eps_bar]: when it
            # holds the plant's eps and the eigenvalues agree, it decides what the decay-rate LMI at eps could not
            # (on stiff loops at eps = 1e-8 that LMI may fail its re-check while the cover passes).
            stable, status = True, "eps_bar"
            notes.append(f"verdict from the eps_bar certificate, which covers eps = {sys_.eps:g} (the decay-rate "
                         f"certificate at eps: {decay.status})")
        W = w.Q_full + loop.K_full.T @ w.R @ loop.K_full
        piece = next((p for p in eb.pieces if sys_.eps <= p.upper), None)
        if piece is not None:
            # the bound at eps on the piece that contains it (from 0 when that is the first piece)
            lower = 0.0 if piece is eb.pieces[0] else piece.lower
            cb = cost_bound_lmi(loop, W, w.S0, sys_.eps, at=sys_.eps, lower=lower, margin=margin, deadline=deadline)
            cbi = _sup_over_cover(loop, W, w.S0, eb, margin, deadline)
            timings["J_bound"] = cb.seconds + cbi.seconds
        elif eb.value is not None:
            notes.append(f"eps = {sys_.eps:g} lies outside (0, eps_bar_lmi]: no guaranteed-cost bound")
    elif use_lmi:
        notes.append("F0 or F22 is not Hurwitz (or cannot be shown to be): no interval (0, eps_bar] can be proven "
                     "stable, eps_bar LMI skipped")

    J_on_full = cost_of_gain(sys_, loop.K_full, w.Q_full, w.R, S0=w.S0)
    # A bound below the exact cost at eps (which both bounds cover) is no guarantee: the solver's P satisfied the
    # LMIs only to its tolerance (a stiff loop at eps = 1e-9 gave 3.120207 against the exact 3.120212). It is
    # withdrawn, not reported.
    cb = _floor_check(cb, J_on_full, "the guaranteed-cost bound at eps", notes)
    cbi = _floor_check(cbi, J_on_full, "the uniform cost bound on (0, eps_bar]", notes)
    J_slow, J_full = _references(sys_, w, loop, notes)
    if w.defaulted:
        notes.append(f"{' and '.join(w.defaulted)} not given: identity weight(s) used for the costs")
    if plant is not None and plant.decomposition is not None and loop.kind == "full":
        notes.append("the full-state gain was read in the model file's coordinates x ([y; z] = [T; G] x inside)"
                     if Tcal is not None else "the full-state gain acts on the SP coordinates [y; z] = [T; G] x")

    kb = khalil_bound(loop)
    return Certificate(
        eps=sys_.eps,
        n_slow=sys_.n_slow,
        n_fast=sys_.n_fast,
        n_inputs=sys_.n_inputs,
        gain_kind=loop.kind,
        K=loop.K,
        K_full=loop.K_full,
        stable=stable,
        status=status,
        method=decay.method,
        solver=solver,
        eigenvalues=eigenvalues,
        max_real_eig=max_real,
        stable_eigenvalues=eig_ok,
        decay=decay,
        eps_star_result=es,
        eps_bar_result=eb,
        cost_bound_result=cb,
        cost_bound_interval_result=cbi,
        khalil=kb,
        J_on_full=J_on_full,
        J_slow=J_slow,
        J_full=J_full,
        weights=w,
        system_name=None if plant is None else plant.name,
        notes=tuple(notes),
        seconds=time.perf_counter() - t0,
        margin=margin,
        timings=timings,
        transform=Tcal,
    )


def _check_settings(*, rtol: Any, margin: Any, eps_bar_max: Any, time_limit: Any, **counts: Any) -> None:
    """Refuse settings no search can use (a NaN margin turned correct "unstable" verdicts into "no verdict")."""
    def positive(name: str, value: Any, *, below_one: bool = False) -> None:
        ok = isinstance(value, int | float | np.floating | np.integer) and not isinstance(value, bool)
        if not (ok and math.isfinite(value) and value > 0 and (not below_one or value < 1)):
            bound = " and < 1" if below_one else ""
            raise ModelError(f"{name} must be a finite number > 0{bound}; found {value!r}")

    positive("rtol", rtol, below_one=True)
    positive("margin", margin)
    positive("eps_bar_max", eps_bar_max)
    if time_limit is not None:
        positive("time_limit", time_limit)
    for name, value in counts.items():
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
            raise ModelError(f"{name} must be an integer >= 1; found {value!r}")


def _floor_check(bound: CostBound | None, J_exact: float, what: str, notes: list[str]) -> CostBound | None:
    """``bound``, or the same with ``value = None`` and status ``"below_exact_cost"`` when its value is below the
    exact cost it must bound (relative 1e-8)."""
    if bound is None or bound.value is None or not np.isfinite(J_exact) or bound.value >= J_exact * (1 - 1e-8):
        return bound
    why = (f"{what} ({bound.value:.7g}) is below the exact cost {J_exact:.7g}: the LMI solution is not accurate "
           "enough at this eps to be a guarantee; withdrawn")
    notes.append(why)
    return dataclasses.replace(bound, value=None, status="below_exact_cost", note=why)


def _sup_over_cover(
    loop: ClosedLoop, W: np.ndarray, S0: np.ndarray, eb: EpsBar, margin: float, deadline: Deadline
) -> CostBound:
    """Sup of the guaranteed cost over the whole cover (one minimized sup per piece, then the max)."""
    parts = [cost_bound_lmi(loop, W, S0, p.upper, lower=p.lower, margin=margin, deadline=deadline) for p in eb.pieces]
    bad = next((c for c in parts if c.value is None), None)
    seconds = sum(c.seconds for c in parts)
    if bad is not None:
        return CostBound(
            value=None, status=bad.status, objective="sup", eps=None, interval=eb.value, seconds=seconds, note=bad.note
        )
    return CostBound(
        value=max(c.value for c in parts),
        status="optimal",
        objective="sup",
        eps=None,
        interval=eb.value,
        check={"verified": all(c.check.get("verified") for c in parts)},
        seconds=seconds,
    )


def _references(
    sys_: SingularlyPerturbedSystem, w: Weights, loop: ClosedLoop, notes: list[str]
) -> tuple[float | None, float | None]:
    """Jbar and the full optimum; ``None`` (with a note) when the ARE assumptions fail."""
    T = sys_.T
    out: list[float | None] = []
    for label, fn in (
        ("Jbar", lambda: slow_lqr(sys_, w.Q, w.R, S0=T @ w.S0 @ T.T).J),
        ("full optimum", lambda: full_lqr(sys_, w.Q_full, w.R, S0=w.S0).J),
    ):
        try:
            out.append(float(fn()))
        except (ModelError, ComputationError) as exc:
            notes.append(f"{label} not available: {str(exc).splitlines()[0]}")
            out.append(None)
    return out[0], out[1]
