"""The learned output-feedback gain with the observer in the loop (paper Theorem 4), simulated.

After Algorithm 2 has learned ``K`` from the estimate, the controller it stands for is ``u = -K T x_hat``: the
neuro-adaptive observer runs online on the measured ``q = C x`` and the gain acts on its estimate. The plant, the
observer's estimate and its weights then form one nonlinear ODE (the network, the weight laws and the input all
depend on the estimate), simulated here jointly by CasADi's CVODES on the stacked state

    X = [x (n); x_hat, vec W, vec V (n_w); x_sf (n)],   quadratures  [J, J_sf],

    x'    = A x + B u,                  u    = -K T x_hat,     q = C x
    w'    = f(w, q, u)                  (NeuroAdaptiveObserver.ode_function: exactly the ODE of learning)
    x_sf' = (A - B K T) x_sf,           u_sf = -K T x_sf       (the same gain on the true slow state)
    J'    = y' Q y + u' R u,  y = T x;  J_sf' likewise,

both loops from the same ``x0``. The observer's error dynamics are nonlinear (``tanh`` network, adaptive
weights; the origin is an equilibrium for every weight value, a continuum of equilibria, so a linearization
there has zero eigenvalues and certifies nothing): stability is judged from the simulated decay, with the
criterion stated in the result.

This module uses the model (``A``, ``B``): it judges a learned controller, it is not part of a learner.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from .._core._signals import reraise_if_interrupted
from ..learn import NeuroAdaptiveObserver

__all__ = ["ObserverLoop", "simulate_observer_loop", "closed_loop_horizon", "ObserverStart"]

ObserverStart = Literal["initial", "learned"]

# The horizon covers this many time constants of the slowest mode of A - B K T: the state is then ~e^-10 of its
# start and the cost integral (whose integrand decays at twice the rate) within ~e^-20 of its infinite value.
_TIME_CONSTANTS = 10.0
# Horizon when A - B K T is not Hurwitz (nothing converges; long enough to show it), and the clip of the rule.
_UNSTABLE_HORIZON = 20.0
_HORIZON_RANGE = (1.0, 1000.0)
# Stability criterion: max |[x; x_hat]| over the last _TAIL of the horizon at most _DECAY |x0|.
_TAIL = 0.1
_DECAY = 1e-2


def closed_loop_horizon(max_real_pole: float) -> float:
    """Simulation horizon (s) for a closed loop whose slowest state-feedback mode has real part ``max_real_pole``.

    ``10 / |max_real_pole|`` rounded up to 0.1 s and clipped to [1, 1000] s when the loop is Hurwitz (ten time
    constants: the cost has converged to ~e^-20), 20 s otherwise.
    """
    if not (math.isfinite(max_real_pole) and max_real_pole < 0):
        return _UNSTABLE_HORIZON
    h = math.ceil(10.0 * _TIME_CONSTANTS / abs(max_real_pole)) / 10.0
    return float(min(max(h, _HORIZON_RANGE[0]), _HORIZON_RANGE[1]))


@dataclass(frozen=True, eq=False)
class ObserverLoop:
    """Both closed loops of a learned output-feedback gain, simulated from the same ``x0``.

    Attributes
    ----------
    t : ndarray of shape (N,)
        Output grid (uniform, from 0 to ``horizon``).
    x, x_hat, u : ndarray of shape (N, n), (N, n), (N, m)
        The observer-in-the-loop run: plant state, estimate, applied input ``-K T x_hat``.
    x_state_feedback, u_state_feedback : ndarray of shape (N, n), (N, m)
        The same gain on the true slow state, ``u = -K T x``.
    J, J_state_feedback : float
        ``int_0^horizon y' Q y + u' R u dt`` (``y = T x``, the true slow state) of each loop; ``inf`` when the
        observer loop could not be integrated (diverged).
    rms_gap : float
        ``sqrt(mean_t |T x(t) - T x_sf(t)|^2)`` over the grid (``inf`` when diverged).
    decay : float
        ``max |[x; x_hat]|`` over the last 10 % of the horizon divided by ``|x0|``.
    stable : bool
        ``decay <= 1e-2`` (the criterion, :attr:`criterion`); False when the integration failed.
    horizon : float
    start : {"initial", "learned"}
        How the observer started (see :func:`simulate_observer_loop`).
    method : str
        Integrator, tolerances, and where the verdict comes from.
    failure : str or None
        Why the observer loop could not be integrated, if it could not.
    x0_source : str
        Where ``x0`` (``x[0]``) came from: ``"design"`` (the design table's ``x0``), ``"network_initial_state(seed=7)"``
        (a network whose design has none: :func:`sptoolbox.models.network_initial_state`), ``"given"`` (passed
        to :func:`simulate_observer_loop` directly).
    """

    t: np.ndarray
    x: np.ndarray
    x_hat: np.ndarray
    u: np.ndarray
    x_state_feedback: np.ndarray
    u_state_feedback: np.ndarray
    J: float
    J_state_feedback: float
    rms_gap: float
    decay: float
    stable: bool
    horizon: float
    start: str
    method: str
    failure: str | None = None
    x0_source: str = "given"

    @property
    def criterion(self) -> str:
        """The stability criterion in words."""
        return (f"max |[x; x_hat]| over the last {100 * _TAIL:g} % of the horizon <= {_DECAY:g} |x0| (simulated "
                "decay; the observer is nonlinear, so there is no linear certificate of the loop with it)")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary: ``closed_loop`` of ``sptoolbox learn --learner output --json`` (docs/cli.md)."""
        def num(v: float) -> float | str:
            return float(v) if math.isfinite(v) else "inf"

        rel = (self.J / self.J_state_feedback - 1.0) if math.isfinite(self.J) and self.J_state_feedback > 0 \
            else math.inf
        return {
            "stable": bool(self.stable), "criterion": self.criterion, "decay": num(self.decay),
            "J": num(self.J), "J_state_feedback": num(self.J_state_feedback), "J_rel_gap": num(rel),
            "rms_gap": num(self.rms_gap), "horizon": float(self.horizon), "observer_start": self.start,
            "method": self.method, "failure": self.failure, "x0_source": self.x0_source,
            "x0": [float(v) for v in self.x_state_feedback[0]],
        }


def simulate_observer_loop(
    A: np.ndarray, B: np.ndarray, T: np.ndarray, K: np.ndarray, Q: np.ndarray, R: np.ndarray,
    observer: NeuroAdaptiveObserver, x0: np.ndarray, *, horizon: float, step: float = 0.01,
    start: ObserverStart = "initial", rtol: float = 1e-8, atol: float = 1e-10, max_steps: int = 100000,
    x0_source: str = "given",
) -> ObserverLoop:
    """Simulate ``u = -K T x_hat`` with ``observer`` online on ``q = C x``, and ``u = -K T x``, from ``x0``.

    Parameters
    ----------
    A : ndarray of shape (n, n)
    B : ndarray of shape (n, m)
        The true plant (original time); ``C`` is the observer's.
    T : ndarray of shape (r, n)
        Slow-coordinate map: ``y = T x`` is what the gain and the cost ``y' Q y`` act on.
    K : ndarray of shape (m, r)
        The learned gain.
    Q : ndarray of shape (r, r)
    R : ndarray of shape (m, m)
    observer : NeuroAdaptiveObserver
        The learner's observer (fitted or not: only its design and initial state are used).
    x0 : ndarray of shape (n,)
        Initial plant state (the design's ``x0``).
    horizon : float
        Seconds simulated (:func:`closed_loop_horizon`).
    step : float, default 0.01
        Spacing of the output grid (the integrator chooses its own steps in between).
    start : {"initial", "learned"}, default "initial"
        ``"initial"``: the observer starts as it did when learning (:meth:`NeuroAdaptiveObserver.initial_state`:
        ``x_hat(0) = x0_hat``, default 0, ``W(0) = 0``, ``V(0)`` the seeded draw), so the loop also goes through
        the observer's convergence transient while the plant is far from rest. ``"learned"``: the same
        ``x_hat(0)`` with the weights learning ended with (``observer.W_``, ``observer.V_``; needs a fitted one).
    rtol, atol : float
        CVODES tolerances (tight: the cost is compared with its infinite-horizon value in the tests).
    max_steps : int
        CVODES steps allowed between two output points.
    x0_source : str, default "given"
        Where ``x0`` came from, carried to the result (:attr:`ObserverLoop.x0_source`).

    Returns
    -------
    ObserverLoop
    """
    import casadi as ca

    A, B, T, K, Q, R = (np.asarray(M, dtype=float) for M in (A, B, T, K, Q, R))
    x0 = np.asarray(x0, dtype=float).ravel()
    n, m = B.shape
    d = observer.validate(n_inputs=m)
    C = d.C
    w0 = observer.initial_state(m)
    if start == "learned":
        k = int(observer.hidden_units)
        w0 = np.concatenate([w0[:n], observer.W_.ravel(order="F"), observer.V_.ravel(order="F")])
        assert w0.size == n + n * k + k * (n + m)
    elif start != "initial":
        raise ValueError(f"start must be 'initial' or 'learned'; got {start!r}")
    n_w = w0.size
    f = observer.ode_function(m)

    X = ca.MX.sym("X", n + n_w + n)
    x, w, xs = X[:n], X[n : n + n_w], X[n + n_w :]
    x_hat = w[:n]
    KT = ca.DM(K @ T)
    u = -ca.mtimes(KT, x_hat)
    us = -ca.mtimes(KT, xs)
    Am, Bm, Tm, Qm, Rm = (ca.DM(M) for M in (A, B, T, Q, R))

    def stage(state: Any, inp: Any) -> Any:
        y = ca.mtimes(Tm, state)
        return ca.mtimes([y.T, Qm, y]) + ca.mtimes([inp.T, Rm, inp])

    ode = ca.vertcat(ca.mtimes(Am, x) + ca.mtimes(Bm, u), f(w, ca.mtimes(ca.DM(C), x), u),
                     ca.mtimes(Am, xs) + ca.mtimes(Bm, us))
    quad = ca.vertcat(stage(x, u), stage(xs, us))
    n_out = max(1, int(round(horizon / step)))
    grid = np.linspace(0.0, horizon, n_out + 1)
    # BDF/Newton: the observer poles (|A_hat - G C| ~ 1e2 here) and the fast plant modes make the joint ODE stiff
    # over a horizon of tens of seconds; the stacked state is small, so a dense LU is cheap.
    opts = {"abstol": float(atol), "reltol": float(rtol), "max_num_steps": int(max_steps),
            "linear_solver": "lapacklu", "disable_internal_warnings": True}
    method = (f"CasADi CVODES (BDF, rtol {rtol:g}, atol {atol:g}) on the stacked plant + observer (estimate and "
              f"weights) + true-state loop, {n + n_w + n} states, output every {step:g} s; stable: from the "
              "simulated decay")
    integ = ca.integrator("observer_loop", "cvodes", {"x": X, "ode": ode, "quad": quad}, 0.0, grid[1:], opts)
    z0 = np.concatenate([x0, w0, x0])
    failure = None
    try:
        out = integ(x0=z0)
        Z = np.hstack([z0[:, None], np.asarray(out["xf"])]).T  # (N, n + n_w + n)
        J_cum = np.asarray(out["qf"])[:, -1]
    except RuntimeError as exc:
        reraise_if_interrupted(exc)  # (CasADi reports a Ctrl-C / SIGTERM mid-step as a RuntimeError)
        raw = str(exc).strip().splitlines()[-1]
        flag = re.search(r'returned "(\w+)"', raw)
        failure = f"CVODES returned {flag.group(1)}" if flag else f"CVODES failed: {raw[:160]}"
    if failure is None and not np.all(np.isfinite(Z)):
        failure = "non-finite state"
    if failure is not None:
        # The observer loop diverged (the true-state loop alone is linear: simulate it exactly for the record).
        return _diverged(A, B, T, K, Q, R, x0, grid, horizon, start, method, failure, x0_source)
    x_t, xh_t, xs_t = Z[:, :n], Z[:, n : 2 * n], Z[:, n + n_w :]
    gap = (x_t - xs_t) @ T.T
    tail = grid >= (1.0 - _TAIL) * horizon
    decay = float(np.max(np.linalg.norm(np.hstack([x_t, xh_t])[tail], axis=1)) / max(np.linalg.norm(x0), 1e-300))
    return ObserverLoop(
        t=grid, x=x_t, x_hat=xh_t, u=-xh_t @ (K @ T).T, x_state_feedback=xs_t, u_state_feedback=-xs_t @ (K @ T).T,
        J=float(J_cum[0]), J_state_feedback=float(J_cum[1]), rms_gap=float(np.sqrt(np.mean(np.sum(gap**2, axis=1)))),
        decay=decay, stable=decay <= _DECAY, horizon=float(horizon), start=start, method=method, x0_source=x0_source,
    )  # fmt: skip


def _diverged(A: np.ndarray, B: np.ndarray, T: np.ndarray, K: np.ndarray, Q: np.ndarray, R: np.ndarray,
              x0: np.ndarray, grid: np.ndarray, horizon: float, start: str, method: str,
              failure: str, x0_source: str) -> ObserverLoop:
    """The result when the observer loop could not be integrated: the true-state loop by matrix exponentials."""
    import scipy.linalg

    n = A.shape[0]
    Acl = A - B @ K @ T
    W = T.T @ Q @ T + T.T @ K.T @ R @ K @ T
    # Van Loan: expm([[-Acl', W], [0, Acl]] H) = [[F11, F12], [0, F22]] with F22' F12 = int_0^H e^{Acl' t} W e^{Acl t}.
    M = np.block([[-Acl.T, W], [np.zeros((n, n)), Acl]])
    with np.errstate(all="ignore"):  # a loop unstable enough to defeat CVODES overflows here too: then inf
        E = scipy.linalg.expm(M * horizon)
        J_sf = float(x0 @ (E[n:, n:].T @ E[:n, n:]) @ x0)
        xs = np.array([scipy.linalg.expm(Acl * t) @ x0 for t in grid])
    if not math.isfinite(J_sf):
        J_sf = math.inf
    nan = np.full_like(xs, np.nan)
    return ObserverLoop(
        t=grid, x=nan, x_hat=nan, u=np.full((grid.size, B.shape[1]), np.nan), x_state_feedback=xs,
        u_state_feedback=-xs @ (K @ T).T, J=math.inf, J_state_feedback=J_sf, rms_gap=math.inf,
        decay=math.inf, stable=False, horizon=float(horizon), start=start, method=method, failure=failure,
        x0_source=x0_source,
    )  # fmt: skip
