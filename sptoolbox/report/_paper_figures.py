"""Figures of the paper's Section 7 and of the teaching examples, drawn from learning runs.

Each ``figure_*`` function takes :class:`~sptoolbox.experiment.LearningRun` objects (or a trajectory / a gain),
computes the closed-loop responses it shows with the toolbox's exact simulator, draws them with labelled axes
(units) and legends, and writes the file atomically. The examples in ``examples/`` and ``sptoolbox reproduce``
call the same functions, so the report shows exactly what the scripts show.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..models import network_initial_state
from ._figures import _pyplot, save_figure

__all__ = [
    "closed_loop_response",
    "network_initial_state",
    "figure_slow_state",
    "figure_network_response",
    "figure_cluster_convergence",
    "figure_eps_stability",
    "figure_recorded_data",
]

# Sample spacing of the closed-loop responses: fine enough to show a boundary layer at eps = 0.001
# (fast time constant about 2 ms on the Section 7.1 plant); the simulator is exact at every sample.
_RESPONSE_DT = 1e-3


def closed_loop_response(system: Any, K: Any, x0: Any, *, t_end: float, measure: Any = "full",
                         dt: float = _RESPONSE_DT) -> Any:
    """Free response of ``system`` under ``u = -K (measured signal)`` from ``x0`` (exact, matrix exponentials).

    Parameters
    ----------
    system : LTISystem or SingularlyPerturbedSystem
    K : array_like of shape (m, p)
        Feedback gain on the measured signal (``measure``).
    x0 : array_like of shape (n,)
    t_end : float
        Seconds simulated.
    measure : {"full", "slow"} or array_like of shape (p, n)
        What the feedback sees (``"slow"``: ``y = T x`` of an SP plant).
    dt : float
        Sample spacing in seconds.

    Returns
    -------
    Trajectory
        ``t`` of shape (N,), ``x`` of shape (N, n), ``y`` (the measured signal) and ``u = -K y``.
    """
    from ..sim import simulate

    n = max(1, int(round(t_end / dt)))
    return simulate(system, None, n_intervals=n, interval=dt, substeps=1, K0=K, x0=x0, measure=measure)


def figure_slow_state(
    runs: Sequence[Any],
    path: str | os.PathLike[str],
    *,
    t_end: float = 6.0,
    state: int = 0,
) -> str:
    """Slow state on the full plant vs the reduced slow system (paper Fig. 3), one panel per eps.

    For each run (a slow-state learner on an SP plant): ``y_i(t)`` of the full eps-plant under the learned
    ``u = -K y`` from the design's ``x0``, against ``y_s,i(t)`` of the reduced model (eps = 0) under Kbar from
    ``T x0``. A last panel shows ``|y_i - y_s,i|`` on a log scale for every eps: the O(eps) gap of Theorem 1.

    Parameters
    ----------
    runs : sequence of LearningRun
        Slow learner runs (``learner_kind == "slow"``), e.g. at eps = 0.01 and 0.001.
    path : str or path
        Output file (written atomically).
    t_end : float
        Seconds shown.
    state : int
        Which slow state (0-based; the paper shows the first).

    Returns
    -------
    str
        The path written.
    """
    from ..reference import slow_lqr

    plt = _pyplot()
    fig, axes = plt.subplots(len(runs) + 1, 1, figsize=(6.4, 2.3 * (len(runs) + 1) + 0.4), sharex=True,
                             constrained_layout=True)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for idx, run in enumerate(runs):
        s, d = run.plant.system, run.plant.design
        x0 = np.zeros(s.n_states) if d.x0 is None else d.x0
        full = closed_loop_response(s, run.learner.K_, x0, t_end=t_end, measure="slow")
        Kbar = slow_lqr(s, d.Q, d.R).K
        red = closed_loop_response(s.slow(), Kbar, s.T @ x0, t_end=t_end)
        ax = axes[idx]
        c = colors[idx % len(colors)]
        ax.plot(full.t, full.y[:, state], color=c, lw=1.8,
                label=rf"$y_{{{state + 1}}}$, full plant, $\varepsilon$ = {s.eps:g}, learned $K$")
        ax.plot(red.t, red.x[:, state], color="k", ls="--", lw=1.2,
                label=rf"$y_{{s,{state + 1}}}$, reduced system ($\varepsilon$ = 0), $\bar K$")
        ax.set_ylabel(rf"$y_{{{state + 1}}}$ (plant units)")
        ax.set_title(rf"$\varepsilon$ = {s.eps:g}: $K$ = {np.array2string(run.learner.K_[0], precision=4)}",
                     fontsize="medium")
        ax.legend(loc="best", fontsize="small")
        ax.grid(True, alpha=0.3)
        gap = np.abs(full.y[:, state] - red.x[:, state])
        axes[-1].semilogy(full.t[1:], np.maximum(gap[1:], 1e-16), color=c, lw=1.4,
                          label=rf"$\varepsilon$ = {s.eps:g}")
    axes[-1].set_ylabel(rf"$|y_{{{state + 1}}} - y_{{s,{state + 1}}}|$")
    axes[-1].set_xlabel("time $t$ (s)")
    axes[-1].set_title("gap to the reduced system (Theorem 1: O(eps))", fontsize="medium")
    axes[-1].legend(loc="best", fontsize="small")
    axes[-1].grid(True, which="both", alpha=0.3)
    return save_figure(fig, path)


def figure_network_response(
    runs: Sequence[Any],
    path: str | os.PathLike[str],
    *,
    labels: Sequence[str] | None = None,
    x0: Any = None,
    t_end: float = 2.5,
) -> str:
    """Agent states of a clustered network under learned reduced gains, one panel per run (paper Figs. 4, 5, 7).

    The control is ``u = -M K T x`` (cluster averages fed back, the reduced input back-projected to the agents)
    with each run's learned ``K`` (centralized ``r s x r s`` or block-diagonal decentralized), simulated on the
    run's own network from ``x0``. Agents are coloured by cluster; the thick line of each colour is the cluster
    average ``y^alpha``.

    Parameters
    ----------
    runs : sequence of LearningRun
        Network runs (``central`` or ``decentral``).
    path : str or path
    labels : sequence of str, optional
        Panel titles (e.g. ``"Q = 10 I"``); default the learner kind and network name.
    x0 : array_like of shape (n s,), optional
        Initial state; default :func:`network_initial_state` of the first run's network.
    t_end : float
        Seconds shown.

    Returns
    -------
    str
        The path written.
    """
    from ..models import LTISystem

    plt = _pyplot()
    fig, axes = plt.subplots(len(runs), 1, figsize=(6.4, 2.6 * len(runs) + 0.4), sharex=True, squeeze=False,
                             constrained_layout=True)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for idx, run in enumerate(runs):
        net = run.plant.network
        start = network_initial_state(net) if x0 is None else np.asarray(x0, dtype=float)
        A, B = net.full().A, net.full().B
        resp = closed_loop_response(LTISystem(A, B @ net.M), run.learner.K_, start, t_end=t_end, measure=net.T)
        ax = axes[idx, 0]
        s = net.state_dim
        for a, members in enumerate(net.clusters):
            c = colors[a % len(colors)]
            for i in members:
                ax.plot(resp.t, resp.x[:, i * s], color=c, lw=0.7, alpha=0.55)
            ax.plot(resp.t, resp.y[:, a * s], color=c, lw=2.2, label=f"cluster {a + 1} average")
        title = labels[idx] if labels is not None else f"{run.learner_kind} design on {run.plant.name}"
        ax.set_title(title, fontsize="medium")
        ax.set_ylabel("agent state $x_i$ (plant units)")
        ax.grid(True, alpha=0.3)
        if idx == 0:  # the colours mean the same in every panel
            ax.legend(loc="upper right", fontsize="x-small", ncol=2)
    axes[-1, 0].set_xlabel("time $t$ (s)")
    return save_figure(fig, path)


def figure_cluster_convergence(
    run: Any,
    path: str | os.PathLike[str],
    *,
    reference: float | None = None,
    title: str = "Cluster-wise decentralized ADP (Algorithm 3)",
    structured: Sequence[float] | None = None,
) -> str:
    """Convergence of ``P^alpha_k`` and ``K^alpha_k`` per cluster (paper Fig. 6), scalar agent states.

    Parameters
    ----------
    run : LearningRun
        A ``decentral`` run (``learner.history_`` is one list of records per cluster).
    path : str or path
    reference : float, optional
        Drawn dashed in the gain panel (e.g. ``sqrt(10)``, the decoupled ``Kbar^alpha``).
    title : str
    structured : sequence of float, optional
        Per cluster, the best block-diagonal gain for the full network cost (what Algorithm 3 approaches up to
        O(eps)), drawn dotted in each cluster's colour.

    Returns
    -------
    str
        The path written.
    """
    plt = _pyplot()
    fig, (ax_p, ax_k) = plt.subplots(2, 1, figsize=(6.4, 5.2), sharex=True, constrained_layout=True)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for a, hist in enumerate(run.learner.history_):
        c = colors[a % len(colors)]
        P = [float(np.asarray(h.P).ravel()[0]) for h in hist]
        K = [float(np.asarray(h.K).ravel()[0]) for h in hist]
        it = np.arange(len(hist))
        ax_p.plot(it, P, marker="o", ms=3, color=c, label=rf"$P^{{{a + 1}}}_k$")
        ax_k.plot(it + 1, K, marker="o", ms=3, color=c, label=rf"$K^{{{a + 1}}}_k$")
        if structured is not None:
            ax_k.axhline(float(structured[a]), color=c, ls=":", lw=1.2)
    if structured is not None:
        ax_k.plot([], [], color="0.4", ls=":", lw=1.2, label="best block-diagonal")
    if reference is not None:
        ax_k.axhline(reference, color="k", ls="--", lw=1, label=rf"$\bar K^\alpha$ = {reference:.4f}")
    ax_p.set_ylabel(r"$P^\alpha_k$ (plant units)")
    ax_k.set_ylabel(r"$K^\alpha_k$ (plant units)")
    ax_k.set_xlabel("iteration $k$")
    ax_p.set_title(title, fontsize="medium")
    for ax in (ax_p, ax_k):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small", ncol=3)
    return save_figure(fig, path)


def figure_eps_stability(
    system: Any,
    K: Any,
    path: str | os.PathLike[str],
    *,
    certificate: Any = None,
    eps_range: tuple[float, float] | None = None,
    points: int = 200,
) -> str:
    """Largest real part of the full closed-loop eigenvalues against eps, with the certified bounds marked.

    ``u = -K y`` (a slow-state gain) on the plant at every eps of a log grid; the plant's eps and, from a
    :class:`~sptoolbox.certify.Certificate`, the exact bound ``eps_star`` (pencil), the LMI bound ``eps_bar``
    (proven for all eps in (0, eps_bar]) and Khalil's conservative bound are drawn as vertical lines.

    Parameters
    ----------
    system : SingularlyPerturbedSystem
    K : array_like of shape (m, r)
    path : str or path
    certificate : Certificate, optional
    eps_range : (float, float), optional
        Default: two decades either side of the plant's eps and of the finite bounds.
    points : int
        Grid points.

    Returns
    -------
    str
        The path written.
    """
    from ..reference import closed_loop, slow_to_full_gain

    plt = _pyplot()
    K = np.atleast_2d(np.asarray(K, dtype=float))
    marks: list[tuple[str, float, str, str]] = [("plant eps", float(system.eps), "k", "-")]
    if certificate is not None:
        for label, value, color, ls in (
            (r"$\varepsilon^*$ (exact, pencil)", certificate.eps_star, "C3", "--"),
            (r"$\bar\varepsilon$ (LMI, proven on (0, $\bar\varepsilon$])", certificate.eps_bar_lmi, "C2", "-."),
            (r"$\varepsilon_d$ (Khalil, conservative)", certificate.eps_khalil, "C1", ":"),
        ):
            if value is not None and np.isfinite(value) and value > 0:
                marks.append((label, float(value), color, ls))
    if eps_range is None:
        vals = [v for _, v, _, _ in marks]
        eps_range = (min(vals) / 100.0, max(vals) * 10.0)
    grid = np.geomspace(eps_range[0], eps_range[1], points)
    K_full = slow_to_full_gain(system, K)
    max_re = np.array([np.max(np.linalg.eigvals(closed_loop(system.with_eps(e), K_full)).real) for e in grid])
    fig, ax = plt.subplots(figsize=(6.4, 4.0), constrained_layout=True)
    ax.semilogx(grid, max_re, color="C0", lw=1.8, label=r"max Re $\lambda$ of the full closed loop")
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.fill_between(grid, max_re, 0.0, where=max_re >= 0, color="C3", alpha=0.15, label="unstable")
    for label, value, color, ls in marks:
        ax.axvline(value, color=color, ls=ls, lw=1.3, label=f"{label} = {value:.3g}")
    ax.set_xlabel(r"singular perturbation parameter $\varepsilon$")
    ax.set_ylabel(r"max Re $\lambda(A_{cl}(\varepsilon))$ (1/s)")
    ax.set_title(f"slow-state gain u = -K y on the full plant, K = {np.array2string(K[0], precision=4)}",
                 fontsize="medium")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize="x-small")
    return save_figure(fig, path)


def figure_recorded_data(
    trajectory: Any,
    path: str | os.PathLike[str],
    *,
    discard: float = 0.0,
    title: str = "recorded data",
    signal: str = "y",
) -> str:
    """A recorded trajectory as a learner sees it: the fed-back signal and the input, the discard window shaded.

    Parameters
    ----------
    trajectory : Trajectory
    path : str or path
    discard : float
        Seconds the learner drops (shaded).
    title : str
    signal : {"y", "x"}
        Which signal to draw.

    Returns
    -------
    str
        The path written.
    """
    plt = _pyplot()
    sig = getattr(trajectory, signal)
    fig, (ax_y, ax_u) = plt.subplots(2, 1, figsize=(6.4, 4.8), sharex=True, constrained_layout=True)
    for j in range(sig.shape[1]):
        ax_y.plot(trajectory.t, sig[:, j], lw=1.2, label=f"${signal}_{{{j + 1}}}$")
    for j in range(trajectory.u.shape[1]):
        ax_u.plot(trajectory.t, trajectory.u[:, j], lw=1.0, label=f"$u_{{{j + 1}}}$")
    for ax in (ax_y, ax_u):
        if discard > 0:
            ax.axvspan(trajectory.t[0], trajectory.t[0] + discard, color="0.6", alpha=0.3, label="discarded")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small", ncol=3)
    ax_y.set_ylabel(f"measured ${signal}$ (plant units)")
    ax_u.set_ylabel("input $u$ (plant units)")
    ax_u.set_xlabel("time $t$ (s)")
    ax_y.set_title(title, fontsize="medium")
    return save_figure(fig, path)
