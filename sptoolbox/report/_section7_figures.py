"""Figures of the paper's Figs. 8-14: the full-state network gain and the output-feedback (observer) designs.

Each function draws from runs the experiments already made (no learning here): what the report of
``sptoolbox reproduce`` shows beside Table 1, Section 7.3 and Table 2. Estimates are always drawn with an error
panel (log scale), reference lines are dashed, and a design that failed is marked in the figure itself.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from ._figures import _pyplot, save_figure

__all__ = [
    "figure_full_state_network",
    "figure_estimates",
    "figure_observer_loop",
    "figure_network_observer_loop",
]

# An error below this is drawn at it on the log axes (an exact estimate would otherwise vanish from the plot).
_LOG_FLOOR = 1e-12


def _cluster_colors(plt: Any) -> list[str]:
    return list(plt.rcParams["axes.prop_cycle"].by_key()["color"])


def _mark_failure(fig: Any, text: str) -> None:
    """A red line above the panels saying why the design failed (a figure-level title: it never hides data)."""
    import textwrap

    fig.suptitle("\n".join(textwrap.wrap(text, 80)), color="#b00020", fontsize="medium", fontweight="bold")


def _log_bottom(ax: Any, *series: Any) -> None:
    """Start a log axis one decade below the 1st percentile of the positive values (not at an exact zero's floor)."""
    values = np.concatenate([np.ravel(v) for v in series])
    positive = values[np.isfinite(values) & (values > _LOG_FLOOR)]
    if positive.size:
        bottom = float(np.percentile(positive, 1)) / 10
        # The top from every line drawn (the shaded transient's larger errors included), without autoscaling.
        drawn = [np.max(np.asarray(ln.get_ydata(), dtype=float), initial=0.0) for ln in ax.get_lines()]
        ax.set_ylim(bottom, 2 * max([10 * bottom, *drawn]))


def figure_full_state_network(run: Any, path: str | os.PathLike[str], *, x0: Any = None,
                              t_end: float = 2.5) -> str:
    """The learned full-state gain on a clustered network (paper Fig. 8): response and convergence.

    Top: every agent under ``u = -K x`` with the learned ``25 x 25``-style gain (thin lines, coloured by cluster;
    thick: cluster averages), the open loop's cluster averages dashed. Bottom: ``||K_k - K*|| / ||K*||`` and
    ``||P_k - P*|| / ||P*||`` per iteration against the full LQR ``(K*, P*)`` (log scale).

    Parameters
    ----------
    run : LearningRun
        A network ``full`` run (``plant.network``, ``learner.history_``).
    path : str or path
    x0 : array_like of shape (n s,), optional
        Default :func:`~sptoolbox.report._paper_figures.network_initial_state`.
    t_end : float
        Seconds shown.

    Returns
    -------
    str
        The path written.
    """
    from ..models import LTISystem
    from ..reference import lqr
    from ._paper_figures import closed_loop_response, network_initial_state

    plt = _pyplot()
    net = run.plant.network
    A, B = net.full().A, net.full().B
    start = network_initial_state(net) if x0 is None else np.asarray(x0, dtype=float)
    K = np.asarray(run.learner.K_)
    closed = closed_loop_response(LTISystem(A, B), K, start, t_end=t_end)
    opened = closed_loop_response(LTISystem(A, B), np.zeros_like(K), start, t_end=t_end)
    T = np.asarray(net.T.toarray() if hasattr(net.T, "toarray") else net.T)
    Q, R = run.plant.full_weights()
    ref = lqr(A, B, Q, R)
    fig, (ax, ax_c) = plt.subplots(2, 1, figsize=(6.4, 6.0), constrained_layout=True)
    colors = _cluster_colors(plt)
    s = net.state_dim
    avg_closed, avg_open = closed.x @ T.T, opened.x @ T.T
    for a, members in enumerate(net.clusters):
        c = colors[a % len(colors)]
        for i in members:
            ax.plot(closed.t, closed.x[:, i * s], color=c, lw=0.7, alpha=0.5)
        ax.plot(closed.t, avg_closed[:, a * s], color=c, lw=2.2, label=f"cluster {a + 1} average")
        ax.plot(opened.t, avg_open[:, a * s], color=c, lw=1.2, ls="--")
    ax.plot([], [], color="0.4", ls="--", lw=1.2, label="open loop (averages)")
    ax.set_title(f"Full-state ADP on {run.plant.name}: learned K ({K.shape[0]} x {K.shape[1]}), "
                 f"{100 * run.K_rel_gap:.2g} % from the full LQR", fontsize="medium")
    ax.set_xlabel("time $t$ (s)")
    ax.set_ylabel("agent state $x_i$ (plant units)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize="x-small", ncol=2)
    hist = run.learner.history_
    it = np.arange(1, len(hist) + 1)
    dK = [np.linalg.norm(np.asarray(h.K) - ref.K) / np.linalg.norm(ref.K) for h in hist]
    dP = [np.linalg.norm(np.asarray(h.P) - ref.P) / np.linalg.norm(ref.P) for h in hist]
    ax_c.semilogy(it, np.maximum(dK, _LOG_FLOOR), marker="o", ms=3, label=r"$\|K_k - K^*\| / \|K^*\|$")
    ax_c.semilogy(it - 1, np.maximum(dP, _LOG_FLOOR), marker="s", ms=3, label=r"$\|P_k - P^*\| / \|P^*\|$")
    ax_c.set_xlabel("iteration $k$")
    ax_c.set_ylabel("relative gap to the full LQR")
    ax_c.set_title(f"Kleinman iteration on the full state ({run.learner.unknowns_} unknowns)", fontsize="medium")
    ax_c.grid(True, which="both", alpha=0.3)
    ax_c.legend(loc="best", fontsize="small")
    return save_figure(fig, path)


def figure_estimates(
    t: Any,
    x: Any,
    x_hat: Any,
    path: str | os.PathLike[str],
    *,
    maps: Sequence[tuple[Any, str, str]],
    discard: float | None = None,
    title: str = "Neuro-adaptive observer",
    failure: str | None = None,
    max_lines: int = 5,
    t_end: float | None = None,
) -> str:
    """Actual (solid) vs estimated (dashed) coordinates and their error, one pair of panels per coordinate map.

    Parameters
    ----------
    t : array_like of shape (N,)
    x, x_hat : array_like of shape (N, n)
        True state and estimate.
    path : str or path
    maps : sequence of (M, name, symbol)
        ``M`` of shape (k, n): the coordinates ``M x`` drawn (e.g. ``T`` for the slow states, a fast basis, rows
        of the identity for chosen agents); ``name`` titles the panel, ``symbol`` labels the lines (``"y"`` gives
        ``y_1``, ``\\hat y_1``).
    discard : float, optional
        Seconds of observer transient the learner dropped, shaded.
    title : str
    failure : str, optional
        The design failed: this text is drawn in a red box on the first panel.
    max_lines : int
        At most this many coordinates per panel.
    t_end : float, optional
        Last time shown (default the whole record).

    Returns
    -------
    str
        The path written.
    """
    plt = _pyplot()
    t = np.asarray(t, dtype=float)
    x, x_hat = np.asarray(x, dtype=float), np.asarray(x_hat, dtype=float)
    if t_end is not None:
        keep = t <= t[0] + t_end
        t, x, x_hat = t[keep], x[keep], x_hat[keep]
    fig, axes = plt.subplots(2 * len(maps), 1, figsize=(6.4, 2.5 * 2 * len(maps) + 0.4), sharex=True,
                             squeeze=False, constrained_layout=True)
    colors = _cluster_colors(plt)
    for k, (M, name, sym) in enumerate(maps):
        M = np.atleast_2d(np.asarray(M, dtype=float))
        actual, est = x @ M.T, x_hat @ M.T
        ax, ax_e = axes[2 * k, 0], axes[2 * k + 1, 0]
        for j in range(min(M.shape[0], max_lines)):
            c = colors[j % len(colors)]
            ax.plot(t, actual[:, j], color=c, lw=1.3, label=f"${sym}_{{{j + 1}}}$")
            ax.plot(t, est[:, j], color=c, lw=1.3, ls="--", label=f"$\\hat {sym}_{{{j + 1}}}$")
            ax_e.semilogy(t, np.maximum(np.abs(actual[:, j] - est[:, j]), _LOG_FLOOR), color=c, lw=1.0,
                          label=f"$|{sym}_{{{j + 1}}} - \\hat {sym}_{{{j + 1}}}|$")
        for a in (ax, ax_e):
            if discard:
                a.axvspan(t[0], t[0] + discard, color="0.88", zorder=0)
            a.grid(True, which="both", alpha=0.3)
        _log_bottom(ax_e, np.abs(actual - est)[t > t[0] + (discard or 0.0)])
        ax.set_ylabel(f"{name}\n(dashed: estimate)")
        ax_e.set_ylabel("estimation error")
        ax.legend(loc="upper right", fontsize="x-small", ncol=min(2 * max_lines, 6))
        if discard:
            ax_e.plot([], [], color="0.8", lw=6, label="discarded transient")
        ax_e.legend(loc="upper right", fontsize="x-small", ncol=3)
    axes[0, 0].set_title(title, fontsize="medium")
    if failure:
        _mark_failure(fig, failure)
    axes[-1, 0].set_xlabel("time $t$ (s)")
    return save_figure(fig, path)


def figure_observer_loop(run: Any, path: str | os.PathLike[str]) -> str:
    """The output-feedback controller in its own loop against state feedback (paper Fig. 12), an SP plant.

    Top: the slow states ``y = T x`` with the learned gain on the observer's estimate (``u = -K T x_hat``,
    observer online, solid), on the true slow state (dotted), and the ideal reduced system (eps = 0) under Kbar
    from ``T x0`` (dashed). Bottom: ``|T x - T x_sf|`` (the estimate's effect) and ``|T x - y_s|`` (estimate and
    O(eps) together), log scale.

    Parameters
    ----------
    run : OutputLearningRun
        An SP ``output`` run with ``closed_loop`` (:class:`~sptoolbox.experiment.ObserverLoop`).
    path : str or path

    Returns
    -------
    str
        The path written.
    """
    from ..reference import slow_lqr
    from ._paper_figures import closed_loop_response

    plt = _pyplot()
    loop = run.closed_loop
    s, d = run.plant.system, run.plant.design
    T = np.asarray(s.T)
    Kbar = slow_lqr(s, d.Q, d.R).K
    dt = float(loop.t[1] - loop.t[0])
    ideal = closed_loop_response(s.slow(), Kbar, T @ loop.x[0], t_end=float(loop.t[-1]), dt=dt)
    n = min(ideal.t.size, loop.t.size)
    y, y_sf, y_s = loop.x[:n] @ T.T, loop.x_state_feedback[:n] @ T.T, ideal.x[:n]
    t = loop.t[:n]
    fig, (ax, ax_e) = plt.subplots(2, 1, figsize=(6.4, 5.6), sharex=True, constrained_layout=True)
    colors = _cluster_colors(plt)
    for j in range(y.shape[1]):
        c = colors[j % len(colors)]
        ax.plot(t, y[:, j], color=c, lw=1.8, label=rf"$y_{{{j + 1}}}$, $u = -K T \hat x$ (observer in the loop)")
        ax.plot(t, y_sf[:, j], color=c, lw=1.2, ls=":", label=rf"$y_{{{j + 1}}}$, $u = -K T x$")
        ax.plot(t, y_s[:, j], color="k", lw=1.0, ls="--",
                label=r"ideal: reduced system ($\varepsilon$ = 0), $\bar K$" if j == 0 else None)
    verdict = "stable" if loop.stable else "NOT stable"
    ax.set_title(f"Output feedback in its own loop ({verdict}): J = {loop.J:.4g} vs {loop.J_state_feedback:.4g} "
                 "with the true state", fontsize="medium")
    ax.set_ylabel("slow states $y$ (plant units)")
    ax.legend(loc="best", fontsize="x-small")
    ax.grid(True, alpha=0.3)
    gap_sf = np.linalg.norm(y - y_sf, axis=1)
    gap_s = np.linalg.norm(y - y_s, axis=1)
    ax_e.semilogy(t, np.maximum(gap_sf, _LOG_FLOOR), lw=1.2, label=r"$|y - y_{sf}|$: the estimate's effect")
    ax_e.semilogy(t, np.maximum(gap_s, _LOG_FLOOR), lw=1.2, label=r"$|y - y_s|$: estimate and O($\varepsilon$)")
    ax_e.set_xlabel("time $t$ (s)")
    ax_e.set_ylabel("gap")
    ax_e.grid(True, which="both", alpha=0.3)
    ax_e.legend(loc="best", fontsize="small")
    _log_bottom(ax_e, gap_sf[1:], gap_s[1:])
    if not loop.stable:
        _mark_failure(fig, "the observer-in-the-loop run did not decay" + (f": {loop.failure}" if loop.failure else ""))
    return save_figure(fig, path)


def figure_network_observer_loop(run: Any, path: str | os.PathLike[str]) -> str:
    """A network output-feedback controller in its own loop: cluster averages with the observer and without.

    Parameters
    ----------
    run : OutputLearningRun
        A network ``output-central`` or ``output-full`` run with ``closed_loop``: the cluster averages of both
        loops are drawn either way.
    path : str or path

    Returns
    -------
    str
        The path written.
    """
    plt = _pyplot()
    loop = run.closed_loop
    net = run.plant.network
    T = np.asarray(net.T.toarray() if hasattr(net.T, "toarray") else net.T)
    y, y_sf = loop.x @ T.T, loop.x_state_feedback @ T.T
    fig, (ax, ax_e) = plt.subplots(2, 1, figsize=(6.4, 5.4), sharex=True, constrained_layout=True)
    colors = _cluster_colors(plt)
    for a in range(y.shape[1]):
        c = colors[a % len(colors)]
        ax.plot(loop.t, y[:, a], color=c, lw=1.8, label=f"cluster {a + 1}")
        ax.plot(loop.t, y_sf[:, a], color=c, lw=1.1, ls=":")
    full = getattr(run, "learner_kind", "") == "output-full"
    truth = r"$u = -K x$ (true state)" if full else r"$u = -M K T x$ (true averages)"
    ax.plot([], [], color="0.4", ls=":", label=truth)
    verdict = "stable" if loop.stable else "NOT stable"
    ax.set_title(f"{'Full-order' if full else 'Reduced'} output feedback in its own loop ({verdict}): "
                 f"J = {loop.J:.4g} vs {loop.J_state_feedback:.4g}", fontsize="medium")
    ax.set_ylabel("cluster averages $y^\\alpha$")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize="x-small", ncol=2)
    ax_e.semilogy(loop.t, np.maximum(np.linalg.norm(y - y_sf, axis=1), _LOG_FLOOR), lw=1.2,
                  label=r"$|y - y_{sf}|$: the estimate's effect")
    ax_e.set_xlabel("time $t$ (s)")
    ax_e.set_ylabel("gap")
    ax_e.grid(True, which="both", alpha=0.3)
    ax_e.legend(loc="best", fontsize="small")
    _log_bottom(ax_e, np.linalg.norm(y - y_sf, axis=1)[1:])
    if not loop.stable:
        _mark_failure(fig, "the observer-in-the-loop run did not decay")
    return save_figure(fig, path)
