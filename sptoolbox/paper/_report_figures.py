"""The figures of the reproduction report: the paper's Figs. 2-14 (all but the architecture diagram), redrawn.

:func:`draw_figures` draws every figure the runs of :func:`~sptoolbox.paper._reproduce.run_section_7` allow into
a folder and returns, per figure, its report section, file name and caption; a figure whose experiment did not
run is returned with no file and a caption saying why, so the report marks it instead of dropping it silently.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["Figure", "draw_figures"]

#: ``(section, file name or None when not drawn, caption)``.
Figure = tuple[str, "str | None", str]


def _dense(M: Any) -> np.ndarray:
    return np.asarray(M.toarray() if hasattr(M, "toarray") else M, dtype=float)


#: Figs. 5 and 7 in one file, as earlier releases wrote them; written beside the report's figures for one more
#: release (CHANGELOG), not shown in it.
LEGACY_FIG5 = "fig5_decentralized.png"


def draw_figures(result: Any, folder: Path) -> list[Figure]:
    """Draw the report's figures into ``folder``.

    Parameters
    ----------
    result : Section7
    folder : Path
        Existing directory.

    Returns
    -------
    list of (section, file name or None, caption)
        In the paper's order; ``None`` marks a figure whose experiment was not run (the caption says why).
    """
    from ..reference import slow_lqr
    from ..report import _paper_figures as pf
    from ..report import _section7_figures as sf
    from ..report._figures import plot_convergence

    runs = result.runs
    numbers = result.numbers
    out: list[Figure] = []

    def add(section: str, name: str, caption: str, draw: Callable[[Path], Any]) -> None:
        draw(folder / name)
        out.append((section, name, caption))

    def missing(section: str, what: str, why: str) -> None:
        out.append((section, None, f"{what}: not drawn, {why}."))

    run71 = runs["7.1"]
    s71, d71 = run71.plant.system, run71.plant.design
    Pbar = slow_lqr(s71, d71.Q, d71.R).P
    add("7.1", "fig2_convergence.png",
        "Fig. 2 of the paper: convergence of P_k and K_k of the slow-state learner (Algorithm 1), eps = 0.01; "
        "dashed: Pbar and Kbar (the slow ARE).",
        lambda p: plot_convergence(run71.learner.history_, p, title="Slow-state ADP, Section 7.1 plant (eps = 0.01)",
                                   reference_K=run71.reference_K, reference_label=r"$\bar K$",
                                   reference_P=Pbar, reference_P_label=r"$\bar P$"))
    add("7.1", "fig3_slow_state.png",
        "Fig. 3: slow state y1 of the full plant under the learned gain for eps = 0.01 and 0.001 against the "
        "reduced system (eps = 0) under Kbar, and their gap: ten times smaller eps, ten times smaller gap.",
        lambda p: pf.figure_slow_state([runs["7.1"], runs["7.1_eps0.001"]], p))
    add("7.1 network", "fig4_network_q.png",
        "Fig. 4: network25 under the learned centralized reduced gain (cluster averages fed back, u = M u_tilde) "
        "with Q = 10 I5 and 1000 I5; thin lines agents, thick lines cluster averages. Initial state: our choice "
        "(the paper's is unpublished).",
        lambda p: pf.figure_network_response([runs["network_Q10"], runs["network_Q1000"]], p,
                                             labels=["centralized reduced design, Q = 10 I$_5$", "Q = 1000 I$_5$"]))
    add("7.2", "fig5_decoupled.png",
        "Fig. 5: the decentralized design (Algorithm 3, 0.2 s of exploration) on the ideal decoupled clusters "
        "(network25 without its inter-cluster links), Q^alpha = 10.",
        lambda p: pf.figure_network_response([runs["7.2_decoupled"]], p,
                                             labels=["decoupled clusters, Q$^\\alpha$ = 10"]))
    structured = numbers["7.2"].get("K_alpha_structured")
    add("7.2", "fig6_cluster_convergence.png",
        "Fig. 6: convergence of P^alpha_k and K^alpha_k per cluster on the actual network; dashed: the decoupled "
        "Kbar^alpha = sqrt(10)" + ("; dotted: the best block-diagonal gain for the full network cost, which "
                                   "Algorithm 3 approaches up to O(eps)." if structured else "."),
        lambda p: pf.figure_cluster_convergence(runs["7.2_actual"], p, reference=math.sqrt(10.0),
                                                structured=structured))
    panels = [runs["7.2_actual"]]
    labels = ["actual network, Q$^\\alpha$ = 10"]
    if "7.2_varying_Q" in runs:
        panels.append(runs["7.2_varying_Q"])
        labels.append("actual network, Q$^\\alpha$ = 1, 10, 100, 1000, 10$^4$ (clusters 1-5)")
    add("7.2", "fig7_decentralized.png",
        "Fig. 7: the decentralized design on the actual network with Q^alpha = 10"
        + (", and with a different Q^alpha per cluster." if len(panels) == 2 else
           " (the varying-Q panel is not run in --quick)."),
        lambda p: pf.figure_network_response(panels, p, labels=labels))
    # Deprecated: the one file of Figs. 5 and 7 of earlier releases, still written (not shown) for one release.
    pf.figure_network_response([runs["7.2_decoupled"], *panels], folder / LEGACY_FIG5,
                               labels=["decoupled clusters, Q$^\\alpha$ = 10", *labels])
    if "table_1_full" in runs:
        add("Table 1", "fig8_full_state.png",
            "Fig. 8: the learned full-state gain (950 unknowns) on network25: agents under u = -K x (dashed: the "
            "open loop's cluster averages) and the convergence of K_k and P_k to the full LQR.",
            lambda p: sf.figure_full_state_network(runs["table_1_full"], p))
    else:
        missing("Table 1", "Fig. 8 (the full-state 25-agent gain)", result.skipped.get("table_1_full", "not run"))
    _output_figures(result, add, missing)
    return out


def _output_figures(result: Any, add: Callable[..., None], missing: Callable[[str, str, str], None]) -> None:
    """Figs. 9-14: Section 7.3 on the SP plant and Table 2's two network designs."""
    import scipy.linalg

    from ..reference import slow_lqr
    from ..report import _section7_figures as sf
    from ..report._figures import plot_convergence

    runs = result.runs
    run = runs.get("7.3")
    if run is None:
        for what in ("Figs. 9-12 (output feedback on the SP plant)",):
            missing("7.3", what, result.skipped.get("7.3", "not run"))
    else:
        s, d = run.plant.system, run.plant.design
        Pbar = slow_lqr(s, d.Q, d.R).P
        est = run.learner
        T = np.asarray(s.T)
        F = scipy.linalg.null_space(T).T if est.fast_map is None else np.asarray(est.fast_map)
        traj = run.trajectory
        add("7.3", "fig9_output_convergence.png",
            "Fig. 9: convergence of P_k and K_k of Algorithm 2 (learning from the observer's estimate y_hat = T "
            "x_hat), eps = 0.01; dashed: Pbar and Kbar.",
            lambda p: plot_convergence(est.history_, p, title="Output-feedback ADP, Section 7.3 (eps = 0.01)",
                                       reference_K=run.reference_K, reference_label=r"$\bar K$",
                                       reference_P=Pbar, reference_P_label=r"$\bar P$"))
        add("7.3", "fig10_slow_estimates.png",
            "Fig. 10: slow states y = T x and their estimates by the neuro-adaptive observer over the first 2 s of "
            "the record (shaded: the transient the learner drops), and the estimation error.",
            lambda p: sf.figure_estimates(traj.t, traj.x, est.x_hat_, p, maps=[(T, "slow states", "y")],
                                          discard=est.transient_discarded_, t_end=2.0,
                                          title="Neuro-adaptive observer: slow states"))
        add("7.3", "fig11_fast_estimates.png",
            "Fig. 11: fast states and their estimates, first 2 s, and the estimation error.",
            lambda p: sf.figure_estimates(traj.t, traj.x, est.x_hat_, p, maps=[(F, "fast states", "z")],
                                          discard=est.transient_discarded_, t_end=2.0,
                                          title="Neuro-adaptive observer: fast states"))
        if run.closed_loop is not None:
            add("7.3", "fig12_observer_loop.png",
                "Fig. 12: the learned gain with the observer in the loop (u = -K T x_hat, observer started from "
                "zero), against the same gain on the true slow state and the ideal reduced system (eps = 0) under "
                "Kbar; the gaps below.",
                lambda p: sf.figure_observer_loop(run, p))
        else:
            missing("7.3", "Fig. 12 (the observer in the loop)", "the run has no closed-loop simulation")
    _table_2_figures(result, add, missing)


def _table_2_figures(result: Any, add: Callable[..., None], missing: Callable[[str, str, str], None]) -> None:
    """Figs. 13-14: the network's full and reduced observer-based designs (a failed design is marked)."""
    from ..models import load_model
    from ..report import _section7_figures as sf

    runs = result.runs
    if "table_2_full" not in runs and "table_2_reduced" not in runs:
        missing("Table 2", "Figs. 13-14 (network output feedback)", result.skipped.get("table_2", "not run"))
        return
    net = load_model("network25").network
    T = _dense(net.T)
    agents = np.eye(net.n_states)[[members[-1] * net.state_dim for members in net.clusters]]  # unmeasured agents
    full = runs.get("table_2_full")
    if full is None:
        missing("Table 2", "Fig. 13 (the full-dimensional design)", "not run")
    else:
        failed = isinstance(full, dict)
        traj = full["trajectory"] if failed else full.trajectory
        obs = full["observer"] if failed else full.learner.observer_
        discard = full["discard"] if failed else full.learner.transient_discarded_
        status = result.numbers.get("table_2", {}).get("full", {})
        diag = status.get("diagnosis") or {}
        failure = None
        if failed:
            failure = "Learning FAILED"
            if diag.get("P0_min_eig_estimate") is not None:
                failure += f" (P_0 indefinite, smallest eigenvalue {diag['P0_min_eig_estimate']:.3g})"
            if diag.get("tolerated_error_relative") is not None:
                failure += (f": the estimate is {100 * diag['error_relative']:.2g} % off (RMS), this design "
                            f"tolerates {100 * diag['tolerated_error_relative']:.2g} %")
        add("Table 2", "fig13_network_full.png",
            "Fig. 13: the full-dimensional observer-based design on network25: one unmeasured agent per cluster and "
            "its estimate (the whole estimate is what this design learns from), and the error"
            + (". The design FAILED to learn (marked): see the table's status and diagnosis rows." if failed else
               "."),
            lambda p: sf.figure_estimates(traj.t, traj.x, obs.x_hat_, p, maps=[(agents, "unmeasured agents", "x")],
                                          discard=discard, t_end=10.0, failure=failure,
                                          title="Full-dimensional output feedback: agent estimates"))
    shaped = runs.get("table_2_full_shaped")
    if shaped is not None and not isinstance(shaped, dict):
        add("Table 2", "fig13b_network_full_shaped.png",
            "The full-dimensional design with shaped exploration (within-cluster directions excited more strongly; "
            "not in the paper), which learns: unmeasured agents, their estimates and the error.",
            lambda p: sf.figure_estimates(shaped.trajectory.t, shaped.trajectory.x, shaped.learner.x_hat_, p,
                                          maps=[(agents, "unmeasured agents", "x")],
                                          discard=shaped.learner.transient_discarded_, t_end=10.0,
                                          title="Full-dimensional output feedback, shaped exploration"))
        if getattr(shaped, "closed_loop", None) is not None:
            add("Table 2", "fig13c_network_full_loop.png",
                "The shaped full design's learned gain with the observer in the loop, u = -K x_hat, against the "
                "same gain on the true state (cluster averages shown; not a figure of the paper).",
                lambda p: sf.figure_network_observer_loop(shaped, p))
    elif shaped is not None:
        missing("Table 2", "the shaped full design's figures", "its learning failed")
    else:
        row = (result.numbers.get("table_2") or {}).get("full_shaped") or {}
        if row.get("status") == "not run":
            missing("Table 2", "the shaped full design's figures", row.get("error") or "not run")
    red = runs.get("table_2_reduced")
    if red is None or isinstance(red, dict):
        missing("Table 2", "Fig. 14 (the reduced design)", "its learning failed" if red is not None else "not run")
        return
    add("Table 2", "fig14_network_reduced.png",
        "Fig. 14: the reduced observer-based design on network25: the cluster averages y = T x and their "
        "estimates T x_hat (what this design learns from), and the error.",
        lambda p: sf.figure_estimates(red.trajectory.t, red.trajectory.x, red.learner.x_hat_, p,
                                      maps=[(T, "cluster averages", "y")], discard=red.learner.transient_discarded_,
                                      t_end=10.0, title="Reduced output feedback: cluster-average estimates"))
    if getattr(red, "closed_loop", None) is not None:
        add("Table 2", "fig14b_network_loop.png",
            "The reduced network design's learned gain with the observer in the loop, against the same gain on "
            "the true cluster averages (not a figure of the paper; Theorem 4's claim measured on the network).",
            lambda p: sf.figure_network_observer_loop(red, p))
