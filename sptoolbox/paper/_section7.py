"""The paper's Section 7 experiments, each a function returning its numbers beside the published ones.

The published numbers come from :mod:`._constants`. Where the paper's inputs are unpublished (exploration
signals, network weights, K0) the functions say what they use instead.
"""

from __future__ import annotations

import time
import warnings
from typing import Any

import numpy as np

from ._constants import PAPER, PAPER_7_2_COSTS

__all__ = ["section_7_1", "table_1", "section_7_2", "section_7_3", "table_2"]


def section_7_1(
    *, eps: float = 0.01, seed: int = 0, n_intervals: int = 2000, return_runs: bool = False
) -> dict[str, Any] | tuple[dict[str, Any], dict[str, Any]]:
    """Section 7.1, the Chow-Kokotovic plant: Kbar, Jbar, the learned slow gain and its cost on the full plant.

    Parameters
    ----------
    eps : float, default 0.01
        The plant's eps (the paper's Fig. 3 also uses 0.001).
    seed : int, default 0
        Seed of the exploration design.
    n_intervals : int, default 2000
        Learning intervals of 0.01 s (the toolbox default; the paper does not publish its data length).
    return_runs : bool, default False
        Also return the :class:`~sptoolbox.experiment.LearningRun` (key ``"slow"``), for figures.

    Returns
    -------
    dict
        ``Kbar``, ``Jbar``, ``J_Kbar_on_full``, ``K_learned``, ``K_rel_gap``, ``J_learned_on_full``,
        ``J_paper_K_on_full`` (the paper's K on the exact full plant), ``paper``; with ``return_runs`` a pair
        ``(numbers, runs)``.
    """
    from ..experiment import LearningSettings, run_learning
    from ..models import load_model
    from ..reference import slow_gain_cost, slow_lqr

    plant = load_model("chow-kokotovic", eps=eps)
    s, d = plant.system, plant.design
    ideal = slow_lqr(s, d.Q, d.R, y0=s.T @ d.x0)
    run = run_learning(plant, "slow", LearningSettings(seed=seed, n_intervals=n_intervals))
    out = {
        "eps": eps,
        "Kbar": ideal.K.tolist(),
        "Jbar": ideal.J,
        "J_Kbar_on_full": slow_gain_cost(s, ideal.K, d.Q, d.R, x0=d.x0),
        "K_learned": run.learner.K_.tolist(),
        "K_rel_gap": run.K_rel_gap,
        "J_learned_on_full": run.J_on_full,
        "J_paper_K_on_full": slow_gain_cost(s, PAPER["7.1"]["K"], d.Q, d.R, x0=d.x0),
        "paper": PAPER["7.1"],
    }
    return (out, {"slow": run}) if return_runs else out


def table_1(
    *, seed: int = 0, n_intervals: int = 1900, designs: tuple[str, ...] = ("full", "reduced"),
    return_runs: bool = False,
) -> dict[str, Any] | tuple[dict[str, Any], dict[str, Any]]:
    """Table 1 on ``network25``: full-state vs reduced (centralized) design, learning time and CPU time.

    "Minimum learning time" is the fewest intervals the rank condition allows times ``T = 0.01 s``: our
    parametrization needs ``n(n+1)/2 + n m`` intervals (950 full, 40 reduced) where the paper counts ``3 n^2``
    (1,875 and 75). CPU times are this toolbox's (simulate and learn, one run each, same number of intervals and
    the same exploration design rule for both), not the paper's MATLAB.

    Parameters
    ----------
    seed : int, default 0
    n_intervals : int, default 1900
        Intervals of 0.01 s recorded for both designs.
    designs : tuple of {"full", "reduced"}, default both
        Which designs to run (the full-state one costs about 10 s; ``sptoolbox reproduce --quick`` skips it).
    return_runs : bool, default False
        Also return the :class:`~sptoolbox.experiment.LearningRun` of each design, keyed like the numbers.

    Returns
    -------
    dict
        Per design run (``full``, ``reduced``): ``unknowns``, ``min_learning_time_s``, ``cpu_s`` (simulate +
        learn), ``learn_s``, ``K_rel_gap``, ``stable``; ``slow_poles_Q10``; the published numbers under
        ``paper``. With ``return_runs`` a pair ``(numbers, runs)``.
    """
    from ..experiment import LearningSettings, run_network_learning
    from ..models import load_model

    plant = load_model("network25")
    T = PAPER["table_1"]["interval_s"]
    out: dict[str, Any] = {"paper": PAPER["table_1"], "n_intervals": n_intervals}
    runs: dict[str, Any] = {}
    for name, learner in (("full", "full"), ("reduced", "central")):
        if name not in designs:
            continue
        c0 = time.process_time()
        run = run_network_learning(plant, learner, LearningSettings(n_intervals=n_intervals, seed=seed))
        cpu = time.process_time() - c0
        runs[name] = run
        out[name] = {
            "unknowns": int(run.learner.unknowns_),
            "min_learning_time_s": run.learner.unknowns_ * T,
            "cpu_s": cpu,
            "learn_s": run.timings["learn_s"],
            "K_rel_gap": run.K_rel_gap,
            "stable": run.stable,
        }
    out["slow_poles_Q10"] = _central_slow_poles(plant)
    return (out, runs) if return_runs else out


def _central_slow_poles(plant: Any) -> list[float]:
    from ..reference import central_reference

    poles = central_reference(plant.network, plant.design.Q, plant.design.R).poles
    return sorted(float(p.real) for p in poles)


def section_7_2(
    *, seed: int = 0, n_intervals: int = 2000, return_runs: bool = False
) -> dict[str, Any] | tuple[dict[str, Any], dict[str, Any]]:
    """Section 7.2, the cluster-wise decentralized design (Algorithm 3) on ``network25``.

    The paper's initial state is not published, but its decoupled costs are: with ``F = 0``, ``B = I`` each
    decoupled cluster average obeys ``y' = u_tilde``, so ``Pbar^alpha = sqrt(10)`` and ``Jbar^alpha = sqrt(10)
    (y0^alpha)^2`` gives the initial cluster averages ``y0^alpha = sqrt(Jbar^alpha / sqrt(10))`` (their signs are
    unknown: taken positive, every agent starting at its cluster's average). ``J_alpha_inferred_x0`` are the
    per-cluster costs of the learned gains on the actual network from that state, to set beside the paper's
    ``J^alpha``.

    Parameters
    ----------
    seed : int, default 0
    n_intervals : int, default 2000
        Learning intervals of 0.01 s (the paper explores for 0.2 s, i.e. 20 intervals).
    return_runs : bool, default False
        Also return the :class:`~sptoolbox.experiment.LearningRun` on the actual network (``"actual"``) and on the
        decoupled clusters (``"decoupled"``).

    Returns
    -------
    dict
        ``K_alpha`` learned per cluster on the actual (coupled) network, their gap to the decoupled
        ``Kbar^alpha = sqrt(10)`` and to the best block-diagonal gain for the full network cost
        (``K_alpha_structured``, CasADi + IPOPT), the costs, and ``K_alpha_decoupled``: the same learner on the
        network with its inter-cluster couplings removed (the paper's "ideal decoupled clusters"), where
        ``Kbar^alpha`` is exact. ``y0_alpha_inferred``, ``J_alpha_inferred_x0`` (see above). With
        ``return_runs`` a pair ``(numbers, runs)``.
    """
    from ..experiment import LearningSettings, run_network_learning
    from ..models import NetworkPlant, load_model
    from ..models._network import ClusteredNetwork
    from ..reference import decentral_gain_cost

    plant = load_model("network25")
    settings = LearningSettings(seed=seed, n_intervals=n_intervals)
    run = run_network_learning(plant, "decentral", settings)
    d = run.to_dict()
    net = plant.network
    internal = np.array([e for e in net.edges if net.cluster_of[int(e[0])] == net.cluster_of[int(e[1])]])
    # A chain of negligible links keeps the network connected while the clusters' dynamics decouple.
    heads = [c[0] for c in net.clusters]
    links = [[heads[a], heads[a + 1], 1e-9] for a in range(len(heads) - 1)]
    decoupled = NetworkPlant(network=ClusteredNetwork(net.clusters, np.vstack([internal, links])),
                             design=plant.design, name="network25-decoupled")
    ideal = run_network_learning(decoupled, "decentral", settings)
    structured = d["reference"].get("structured", {})
    Kbar = float(np.sqrt(10.0))
    y0 = np.sqrt(np.asarray(PAPER_7_2_COSTS["Jbar_alpha"]) / Kbar)
    x0 = net.U @ y0
    costs = decentral_gain_cost(net, list(run.learner.gains_), list(plant.design.Q_cluster),
                                list(plant.design.R_cluster), x0=x0)
    out = {
        "K_alpha": [g[0][0] for g in d["gains"]],
        "Kbar_alpha": Kbar,
        "K_rel_gap_decoupled": run.K_rel_gap,
        "K_alpha_structured": None if structured.get("K") is None else [float(k) for k in np.diag(structured["K"])],
        "K_rel_gap_structured": structured.get("K_rel"),
        "J_learned": run.J_on_full,
        "J_Kbar_alpha": run.J_reference,
        "J_structured": structured.get("J"),
        "K_alpha_decoupled": [float(g[0, 0]) for g in ideal.learner.gains_],
        "exploration_s": run.learner.exploration_time_,
        "y0_alpha_inferred": y0.tolist(),
        "J_alpha_inferred_x0": list(costs.J_cluster),
        "paper": {**PAPER["7.2"], **PAPER_7_2_COSTS},
    }
    return (out, {"actual": run, "decoupled": ideal}) if return_runs else out


def section_7_3(
    *, seed: int = 0, n_intervals: int | None = None, observer_settings: Any = None, return_runs: bool = False
) -> dict[str, Any] | tuple[dict[str, Any], dict[str, Any]]:
    """Section 7.3 on the SP plant: Algorithm 2 (observer + slow learner) on ``chow-kokotovic-output``, in its loop.

    The paper's plant of Section 7.1 at eps = 0.01 with ``C = [[1, 1, 0, 0], [0, 0, 1, 1]]`` and
    ``x0 = (1, 2, 1, 0)``. The paper publishes figures (9-12), not numbers, for it: this returns what they show.
    The learned gain is then run with the observer online (``u = -K T x_hat``,
    :func:`~sptoolbox.experiment.simulate_observer_loop`) against the same gain on the true slow state.

    Parameters
    ----------
    seed : int
    n_intervals : int, optional
        Learning intervals (default: the learner's record rule). The paper gathers 0.7 s (70 intervals).
    observer_settings : ObserverSettings, optional
        Default: the informed prior (docs/output.md).
    return_runs : bool, default False
        Also return the :class:`~sptoolbox.experiment.OutputLearningRun` (key ``"output"``), for figures.

    Returns
    -------
    dict
        ``Kbar``, ``K_learned``, ``K_rel_gap``, ``stable`` (the gain on the full plant with the true state),
        ``J_on_full``, ``rms_error_slow``, ``rms_error_fast`` (the estimate over the learning window),
        ``exploration_time_s``, ``closed_loop`` (``ObserverLoop.to_dict()``, or None), ``prior``; ``paper``.
    """
    from ..experiment import LearningSettings, run_output_learning
    from ..models import load_model

    plant = load_model("chow-kokotovic-output")
    run = run_output_learning(plant, LearningSettings(seed=seed, n_intervals=n_intervals), observer_settings)
    loop = run.closed_loop
    out = {
        "Kbar": np.asarray(run.reference_K).tolist(),
        "K_learned": run.learner.K_.tolist(),
        "K_rel_gap": run.K_rel_gap,
        "stable": run.stable,
        "J_on_full": run.J_on_full,
        "rms_error_slow": run.observer["rms_error_slow"],
        "rms_error_fast": run.observer["rms_error_fast"],
        "exploration_time_s": float(run.learner.exploration_time_),
        "closed_loop": None if loop is None else loop.to_dict(),
        "prior": run.observer["prior"],
        "paper": PAPER["7.3"],
    }
    return (out, {"output": run}) if return_runs else out



def table_2(*, seed: int = 0, n_intervals: int = 1900, n_intervals_reduced: int | None = None,
            observer_settings: Any = None, return_runs: bool = False, quick: bool = False,
            within_cluster_gain: float | None = None, n_intervals_shaped: int | None = None,
            ) -> dict[str, Any] | tuple[dict[str, Any], dict[str, Any]]:
    """Table 2 on ``network25``: full-dimensional vs reduced observer-based (output-feedback) designs.

    Every design uses one full-order neuro-adaptive observer (:func:`sptoolbox.experiment.
    run_network_output_learning`): ``A_hat`` with intra-cluster couplings 20 % and inter-cluster couplings 50 % off
    the true ones (paper Section 7.3), ``C`` measuring two agents per cluster, the default
    :class:`~sptoolbox.experiment.ObserverSettings`. The reduced design learns from the cluster averages of
    the estimate (40 unknowns), the full one from the whole estimate (950 unknowns). "Minimum learning time" is
    ``unknowns * T`` as in :func:`table_1`; CPU time is this toolbox's (simulate, observe, learn; one run each,
    ``time.process_time``, the observer-in-the-loop simulation left out), not the paper's MATLAB; ``observe_s``
    and ``learn_s`` are wall-clock seconds (on a busy machine their sum can exceed ``cpu_s``).

    Three designs: ``full``, the full-order design as the paper runs it (the default exploration, ``n_intervals``
    intervals); ``full_shaped``, the same learner with the exploration ``within_cluster_gain`` times stronger in
    the within-cluster directions (:func:`sptoolbox.experiment.within_cluster_shaping`) and ``n_intervals_shaped``
    intervals; ``reduced``. A design whose learning fails is reported with ``status = "failed"``, the CPU time
    spent until the failure, the reason, and a ``diagnosis`` measured on the same record
    (:func:`_estimate_diagnosis`): the learner refitted on the true state, and the largest fraction of the
    observer's actual error it tolerates. The unshaped full design fails on network25: its 950-unknown data matrix
    is so ill-conditioned that an estimate a fraction of a percent off makes ``P_0`` indefinite; the shaped one
    conditions it well enough to learn. Each design that learns is then run with the observer in the loop.

    Parameters
    ----------
    seed : int
    n_intervals : int
        Learning intervals of the full design (and of the reduced one unless ``n_intervals_reduced``).
    n_intervals_reduced : int, optional
    observer_settings : ObserverSettings, optional
    return_runs : bool, default False
        Also return what the figures need per design: the :class:`~sptoolbox.experiment.OutputLearningRun` of a
        design that learned, or for a failed one a dict with its ``trajectory``, fitted ``observer``,
        ``discard`` and ``error``.
    quick : bool, default False
        Skip ``full_shaped`` (about a minute: 240 s of exploration observed); its row then has
        ``status = "not run"``.
    within_cluster_gain : float, optional
        Of ``full_shaped``; default :data:`sptoolbox.experiment._output.SHAPED_FULL_GAIN` (20).
    n_intervals_shaped : int, optional
        Of ``full_shaped``; default :data:`sptoolbox.experiment._output.SHAPED_FULL_INTERVALS` (24,000).

    Returns
    -------
    dict
        Per design (``full``, ``full_shaped``, ``reduced``): ``status`` ("ok", "failed" or "not run"),
        ``unknowns``, ``min_learning_time_s``, ``n_intervals``, ``within_cluster_gain`` (1 unshaped),
        ``exploration_time_s``, ``cpu_s``, ``observe_s``, ``learn_s``, ``K_rel_gap``, ``stable``, ``J_ratio``
        (the learned gain's cost on the plant over the reference gain's), ``condition`` (of the learner's data
        matrix), ``rms_error_slow`` (of the cluster averages), ``rms_error_signal`` and
        ``rms_error_signal_relative`` (of the signal the design learns from: the averages, or the whole state),
        ``closed_loop`` (the learned gain with the observer online, ``ObserverLoop.to_dict()``), ``uncertainty``
        (the learned gain's block jackknife, ``GainUncertainty.to_dict()``) and ``trustworthy`` (no refit of it
        failed and its spread is small), ``error``,
        ``diagnosis`` (failed designs); the published numbers under ``paper``. With ``return_runs`` a pair
        ``(numbers, runs)``.
    """
    from ..errors import SptoolboxError, UncertaintyWarning
    from ..experiment import LearningSettings, n_unknowns, run_network_output_learning
    from ..experiment._output import SHAPED_FULL_GAIN, SHAPED_FULL_INTERVALS
    from ..models import load_model

    plant = load_model("network25")
    net = plant.network
    T = PAPER["table_2"]["interval_s"]
    out: dict[str, Any] = {"paper": PAPER["table_2"]}
    runs: dict[str, Any] = {}
    rs = net.n_clusters * net.state_dim
    sizes = {"full": (net.n_states, net.n_inputs), "reduced": (rs, rs)}
    designs = (("full", "full", n_intervals, 1.0),
               ("full_shaped", "full", n_intervals_shaped or SHAPED_FULL_INTERVALS,
                float(within_cluster_gain or SHAPED_FULL_GAIN)),
               ("reduced", "central", n_intervals_reduced or n_intervals, 1.0))
    for name, learner, n_int, gain in designs:
        dim, m = sizes[learner if learner == "full" else "reduced"]
        unknowns = n_unknowns(dim, m)
        row: dict[str, Any] = {"unknowns": unknowns, "min_learning_time_s": unknowns * T, "n_intervals": n_int,
                               "within_cluster_gain": gain}
        empty = dict(exploration_time_s=None, observe_s=None, learn_s=None, K_rel_gap=None, stable=None,
                     J_ratio=None, condition=None, rms_error_slow=None, rms_error_signal=None,
                     rms_error_signal_relative=None, closed_loop=None, diagnosis=None, uncertainty=None,
                     trustworthy=None)
        if quick and name == "full_shaped":
            row.update(status="not run", cpu_s=None, error="--quick skips the shaped full design (about a minute)",
                       **empty)
            out[name] = row
            continue
        c0 = time.process_time()
        try:
            with warnings.catch_warnings():
                # The jackknife's verdict is the row's (uncertainty, trustworthy; the report marks it), and its
                # advice names learn's options, which a caller of table_2 does not have.
                warnings.simplefilter("ignore", UncertaintyWarning)
                run = run_network_output_learning(plant, learner, LearningSettings(n_intervals=n_int, seed=seed),
                                                  observer_settings,
                                                  within_cluster_gain=None if gain == 1.0 else gain)
        except SptoolboxError as exc:
            cpu = time.process_time() - c0
            err = getattr(exc, "estimation_error", None) or {}
            row.update(status="failed", cpu_s=cpu, error=str(exc), **empty)
            row.update(rms_error_signal=err.get("rms_slow"), rms_error_signal_relative=err.get("rms_slow_relative"))
            if getattr(exc, "observer", None) is not None and getattr(exc, "trajectory", None) is not None:
                row["diagnosis"] = _estimate_diagnosis(plant, learner, exc, seed=seed)
                runs[name] = {"trajectory": exc.trajectory, "observer": exc.observer,  # type: ignore[attr-defined]
                              "discard": exc.discard, "error": str(exc)}  # type: ignore[attr-defined]
        else:
            obs = run.observer
            loop = run.closed_loop
            J, J_ref = run.J_on_full, run.J_reference
            row.update(
                status="ok", cpu_s=time.process_time() - c0 - run.timings.get("closed_loop_cpu_s", 0.0),
                error=None, exploration_time_s=float(run.learner.exploration_time_),
                observe_s=run.timings["observe_s"], learn_s=run.timings["learn_s"], K_rel_gap=run.K_rel_gap,
                stable=run.stable, J_ratio=None if J is None or not J_ref else float(J / J_ref),
                condition=float(run.learner.condition_),
                rms_error_slow=obs.get("rms_error_cluster_averages", obs["rms_error_slow"]),
                rms_error_signal=obs["rms_error_slow"], rms_error_signal_relative=obs["rms_error_slow_relative"],
                closed_loop=None if loop is None else loop.to_dict(), diagnosis=None,
                uncertainty=None if run.uncertainty is None else run.uncertainty.to_dict(),
                trustworthy=None if run.uncertainty is None else bool(run.uncertainty.trustworthy),
            )
            runs[name] = run
        out[name] = row
    return (out, runs) if return_runs else out


def _estimate_diagnosis(plant: Any, learner: str, exc: Any, *, seed: int) -> dict[str, Any]:
    """Why learning from the estimate failed, measured on the failed run's own record (uses the model).

    The learner is refitted on the same record (same ``K0``, weights, discard, interval) with the true state, and
    with ``x - alpha e`` for the observer's actual error ``e = x - x_hat`` scaled down: the largest ``alpha`` on a
    geometric grid for which the refit learns a stabilizing gain says how large an estimation error this design
    tolerates, against the error the observer achieves (``alpha`` halves from just above where the straight line
    through ``P_0``'s smallest eigenvalue at ``alpha = 0`` and 1 crosses zero, until a refit learns; ten tries).

    Returns
    -------
    dict
        ``true_state_K_rel_gap`` (refit on ``x``, against the full LQR), ``true_state_condition`` (of its data
        matrix), ``P0_min_eig_estimate`` (the failed iterate's smallest eigenvalue, when it failed there),
        ``P0_min_eig_true`` (of the true ``P_0``, the cost of ``K0`` on the plant), ``error_relative`` (the
        estimate's RMS error over the learning window relative to the state's), ``tolerated_error_relative``
        (``alpha`` times that; 0 when all ten fail), ``alphas_tried``.
    """
    from types import SimpleNamespace

    import scipy.linalg

    from ..errors import SptoolboxError
    from ..learn import FullStateADP, SlowStateADP
    from ..reference import lqr

    net = plant.network
    traj, observer, discard = exc.trajectory, exc.observer, float(exc.discard)
    full = net.full()
    if learner == "full":
        A, B, T_map = full.A, full.B, np.eye(net.n_states)
        Q, R = plant.full_weights()
        K0 = plant.design.K0_full if plant.design.K0_full is not None else net.M @ plant.design.K0 @ net.T
    else:
        A, B, T_map = full.A, full.B @ net.M, np.asarray(net.T.toarray() if hasattr(net.T, "toarray") else net.T)
        Q, R, K0 = plant.design.Q, plant.design.R, plant.design.K0
    K0 = np.asarray(K0, dtype=float)
    K_ref = lqr(A, B, Q, R).K if learner == "full" else None  # (the reduced design's reference is Kbar's model)
    x, x_hat = np.asarray(traj.x, dtype=float), np.asarray(observer.x_hat_, dtype=float)
    window = traj.t >= traj.t[0] + discard
    e = x - x_hat

    def refit(signal: np.ndarray) -> Any:
        cls = FullStateADP if learner == "full" else SlowStateADP
        est = cls(Q=Q, R=R, K0=K0, discard=discard, interval=getattr(traj, "interval", None))
        data = SimpleNamespace(t=traj.t, u=traj.u, x=signal, y=signal @ T_map.T, interval=getattr(traj, "interval",
                                                                                                  None))
        return est.fit(data)

    def learns(alpha: float) -> bool:
        try:
            K = refit(x - alpha * e).K_
        except SptoolboxError:
            return False
        return bool(np.max(np.linalg.eigvals(A - B @ K @ T_map).real) < 0)

    true_fit = refit(x)
    Acl = A - B @ K0 @ T_map
    P0 = scipy.linalg.solve_continuous_lyapunov(Acl.T, -(T_map.T @ (Q + K0.T @ R @ K0) @ T_map))
    history = getattr(exc, "history", None) or []
    lam_true = float(np.min(np.linalg.eigvalsh((P0 + P0.T) / 2)))
    lam_est = float(history[-1].min_eig_P) if history else None
    # P_0's smallest eigenvalue moves about linearly with alpha (measured), so the search starts one halving above
    # where the line crosses zero instead of at 1/2: each refit of the full design costs seconds.
    k0 = 1
    if lam_est is not None and lam_est < 0 < lam_true:
        k0 = max(1, int(np.floor(-np.log2(lam_true / (lam_true - lam_est)))))
    alphas: list[float] = []
    tolerated = 0.0
    for k in range(k0, k0 + 10):
        alphas.append(0.5 ** k)
        if learns(alphas[-1]):
            tolerated = alphas[-1]
            break
    err_rel = float(np.sqrt(np.mean(np.sum(e[window] ** 2, axis=1)) / np.mean(np.sum(x[window] ** 2, axis=1))))
    return {
        "true_state_K_rel_gap": None if K_ref is None else float(np.linalg.norm(true_fit.K_ - K_ref)
                                                                 / np.linalg.norm(K_ref)),
        "true_state_condition": float(true_fit.condition_),
        "P0_min_eig_estimate": lam_est,
        "P0_min_eig_true": lam_true,
        "error_relative": err_rel,
        "tolerated_error_relative": tolerated * err_rel,
        "alphas_tried": alphas,
    }
