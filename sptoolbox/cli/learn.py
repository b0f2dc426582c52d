"""CLI commands of the learning layer: ``learn``, ``simulate`` and ``demo``.

``register(subparsers)`` adds them to the ``sptoolbox`` parser; like the rest of the CLI, nothing heavy is imported
until a command runs.
"""

from __future__ import annotations

import argparse
from typing import Any

from ._common import (
    EPS_HELP,
    EXIT_OK,
    SYSTEM_HELP,
    _at_least_one_float,
    _band,
    _fmt,
    _nonneg_float,
    _nonneg_int,
    _path,
    _positive_float,
    _positive_int,
    add_min_gap,
    fmt_matrix,
    labelled_gain,
    print_json,
    print_table,
)

__all__ = ["DEMO_FIGURE", "register"]

DEMO_FIGURE = "sptoolbox-demo-convergence.png"  # the demo's figure when --figure is not given


def _add_experiment_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--samples", type=_positive_int, default=None, metavar="N",
                   help="learning intervals to record after the discard window (default: SP / LTI plants, enough "
                   "for the band to resolve the unknowns and at least 2000; networks 2000)")
    p.add_argument("--interval", type=_positive_float, default=None, metavar="T",
                   help="learning interval in seconds (default 0.01 when simulating; with --data, the file's "
                   "interval or its sample spacing)")
    p.add_argument("--substeps", type=_positive_int, default=10, metavar="K",
                   help="samples per interval (default 10; even counts use Simpson's rule)")
    p.add_argument("--seed", type=_nonneg_int, default=0, help="seed of the exploration design (default 0)")
    p.add_argument("--eps", type=_positive_float, help=EPS_HELP)
    add_min_gap(p)
    p.add_argument("--band", type=_band, metavar="LO,HI",
                   help="exploration band in rad/s (default from the plant's modes: up to the slow modes and "
                   "well below the fast ones for the slow learner, up to twice the fastest mode for the full "
                   "learner; the rule and its numbers are in --json under exploration.rule)")
    p.add_argument("--noise", type=_nonneg_float, default=0.0, metavar="STD",
                   help="standard deviation of additive measurement noise (default 0)")


def register(sub: Any) -> None:
    """Add ``learn``, ``simulate`` and ``demo`` to the subparsers of the ``sptoolbox`` parser."""
    p = sub.add_parser(
        "learn", help="learn a gain from data without the model and judge it against the references",
        description="Simulate an exploration experiment on SYSTEM (or read recorded data with --data), run the "
        "model-free off-policy Kleinman iteration, and compare the learned gain with the model-based reference.",
    )
    p.add_argument("system", metavar="SYSTEM", nargs="?", help=SYSTEM_HELP + " (optional with --data --design)")
    p.add_argument("--learner", choices=("slow", "full", "central", "decentral", "output", "output-full"),
                   default=None,
                   help="slow: the slow state only (Algorithm 1; default for SP plants); full: the full state; "
                   "networks: central (cluster averages, default for networks) or decentral (Algorithm 3); "
                   "decentral on a plant whose model file has areas (sptoolbox import-andes): one slow learner per "
                   "area on its own rows of y and its own inputs, K block diagonal; "
                   "output: from q = C x through the neuro-adaptive observer (Algorithm 2; SP plants with C; on a "
                   "network the reduced design on the cluster averages of the estimate); output-full: networks "
                   "only, the full-dimensional observer design (the whole estimate, every agent input)")
    p.add_argument("--prior", choices=("informed", "paper"), default="informed",
                   help="observer prior for --learner output / output-full (docs/output.md): informed (default; SP "
                   "plants: B and the fast rows of A known; networks: B known) or paper (SP plants: A_hat 20 %% off "
                   "in every block; both: B unknown)")
    p.add_argument("--within-cluster-gain", type=_at_least_one_float, default=None, metavar="G",
                   help="--learner output-full only: explore G times more strongly in the within-cluster "
                   "directions of the agent inputs than in the cluster-wide ones (G >= 1; default 1, unshaped). "
                   "network25's full design learns with G = 20 and --samples 24000 and fails unshaped "
                   "(docs/output.md)")
    _add_experiment_args(p)
    p.add_argument("--discard", type=_nonneg_float, default=None, metavar="S",
                   help="seconds of initial data the learner drops (default: 10 time constants of the slowest "
                   "decaying fast mode, 10 / min |Re eig(A22)/eps|, when simulating; 0 with --data)")
    p.add_argument("--tol", type=_positive_float, default=1e-8,
                   help="relative stopping rule ||P_k - P_(k-1)|| < TOL max(1, ||P_k||) (default 1e-8)")
    p.add_argument("--max-iter", type=_positive_int, default=50, metavar="N",
                   help="maximum Kleinman iterations (default 50); not converging is a failure (exit 1)")
    p.add_argument("--data", type=_path, metavar="FILE",
                   help="learn from recorded data (.csv or .npz) instead of simulating")
    p.add_argument("--design", type=_path, metavar="FILE", help="model file whose [design] table gives the weights "
                   "(default: SYSTEM's)")
    p.add_argument("--workers", type=_positive_int, default=1, metavar="N",
                   help="threads for the per-cluster iterations of --learner decentral (default 1; same result for "
                   "any N; pays on long records, see docs/benchmarks.md)")
    p.add_argument("--certify", action="store_true",
                   help="attach the full certificate of the learned gain (LMIs, eps*, cost bound) under "
                   "'certificate' (SP plants)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.set_defaults(func=_cmd_learn)

    p = sub.add_parser("simulate", help="write the exploration data a learner would use (CSV or NPZ)",
                       description="Simulate the exploration experiment of `sptoolbox learn` and write the "
                       "trajectory (t, y, x, u) to FILE.")
    p.add_argument("system", metavar="SYSTEM", help=SYSTEM_HELP)
    p.add_argument("--out", required=True, type=_path, metavar="FILE", help="output file, .csv or .npz")
    p.add_argument("--learner", choices=("slow", "full"), default="slow",
                   help="whose experiment to simulate (behaviour gain and exploration band); default slow")
    _add_experiment_args(p)
    p.add_argument("--force", action="store_true", help="overwrite FILE if it exists")
    p.add_argument("--json", action="store_true", help="print a JSON summary of what was written")
    p.set_defaults(func=_cmd_simulate)

    p = sub.add_parser("demo", help="the main job on the paper plant: learn the slow gain, compare",
                       description="On the Section 7.1 plant: simulate, learn the slow gain without the model, "
                       "compare with Kbar, the paper's learned K, the full LQR and the full-state learner.")
    p.add_argument("--eps", type=_positive_float, help="override the plant's eps (default 0.01)")
    p.add_argument("--seed", type=_nonneg_int, default=0, help="seed of the exploration design")
    p.add_argument("--figure", default=None, type=_path, metavar="PATH",
                   help="where to save the convergence figure of P_k and K_k (needs matplotlib; an existing PATH is "
                   f"refused without --force; default {DEMO_FIGURE}, which is kept with a note if it exists)")
    p.add_argument("--no-figure", action="store_true", help="do not save the figure")
    p.add_argument("--force", action="store_true", help="overwrite the figure if it exists")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.set_defaults(func=_cmd_demo)


def _settings(args: argparse.Namespace) -> Any:
    from ..experiment import LearningSettings

    return LearningSettings(n_intervals=args.samples, interval=args.interval or 0.01, substeps=args.substeps,
                            seed=args.seed, band=args.band, discard=getattr(args, "discard", None),
                            noise_std=args.noise, tol=getattr(args, "tol", 1e-8),
                            max_iter=getattr(args, "max_iter", 50), workers=getattr(args, "workers", 1))


_LEARNER_TEXT = {
    "slow": "Algorithm 1, slow state",
    "full": "full state",
    "central": "centralized reduced design, cluster averages",
    "decentral": "cluster-wise decentralized design, Algorithm 3",
    "output": "output feedback through the neuro-adaptive observer, Algorithm 2",
}

#: The output learners on a clustered network (one full-order observer of every agent).
_NETWORK_OUTPUT_TEXT = {
    "output": "reduced observer-based design: cluster averages of the network observer's estimate",
    "output-full": "full-dimensional observer-based design: the whole estimate, every agent input",
}


_AREAS_TEXT = "area-wise decentralized design, one slow learner per area of the model file"


def _cmd_learn(args: argparse.Namespace) -> int:
    from ..errors import DataError, ModelError
    from ..experiment import learn_from_data, run_learning
    from ..models import NetworkPlant, load_model

    if args.system is None and not (args.data and args.design):
        raise ModelError("learn needs SYSTEM, or --data FILE together with --design FILE")
    plant = None if args.system is None else load_model(args.system, eps=args.eps, min_gap=args.min_gap)
    is_network = isinstance(plant, NetworkPlant)
    if args.learner is None:
        args.learner = "central" if is_network else "slow"
    if is_network and args.learner == "slow":
        raise ModelError("a clustered network has learners full, central, decentral, output and output-full; 'slow' "
                         "is for SP plants")
    if not is_network and args.learner == "central":
        raise ModelError(f"--learner {args.learner} needs a clustered_network plant; {args.system} is not one")
    if not is_network and args.learner == "output-full":
        raise ModelError(f"--learner output-full is the full-dimensional observer design of a clustered network; "
                         f"{args.system or 'recorded data'} is not one (an SP plant with C: --learner output)")
    if args.within_cluster_gain is not None and args.learner != "output-full":
        raise ModelError(f"--within-cluster-gain shapes the exploration of --learner output-full (a clustered "
                         f"network's full-dimensional observer design); got --learner {args.learner}")
    if args.learner in ("output", "output-full") and args.data:
        raise ModelError(f"--learner {args.learner} simulates the plant under a feedback of q = C x and runs the "
                         "observer over it; --data is not supported")
    if args.workers != 1 and not (is_network and args.learner == "decentral"):
        raise ModelError(f"--workers applies to --learner decentral of a clustered network (per-cluster "
                         f"iterations); got --learner {args.learner}"
                         + ("" if is_network or plant is None else f" on {args.system}"))
    if args.certify and is_network:
        raise ModelError("--certify is available for SP plants; for networks the certificate is the eigenvalue check")
    design_plant = _design_plant(args.design, plant) if args.design else plant
    if args.data:
        from ..sim import Trajectory

        if is_network or args.learner in ("central", "decentral"):
            raise ModelError("--data is supported for the slow and full learners of SP plants")
        traj = Trajectory.load(args.data)
        try:
            run = learn_from_data(traj, design_plant, args.learner, plant=plant, interval=args.interval,
                                  discard=args.discard or 0.0, settings=_settings(args))
        except DataError as exc:
            # The loader names the file in its messages; the learner, which sees arrays, cannot: add it.
            raise type(exc)(f"{args.data}: {exc}") from None
    else:
        if args.design:
            import dataclasses

            plant = dataclasses.replace(plant, design=design_plant.design)
        if args.learner in ("output", "output-full") and is_network:
            from ..experiment import ObserverSettings, run_network_output_learning

            run = run_network_output_learning(plant, "full" if args.learner == "output-full" else "central",
                                              _settings(args), ObserverSettings(prior=args.prior),
                                              within_cluster_gain=args.within_cluster_gain)
        elif args.learner == "output":
            from ..experiment import ObserverSettings, run_output_learning

            run = run_output_learning(plant, _settings(args), ObserverSettings(prior=args.prior))
        elif is_network:
            from ..experiment import run_network_learning

            run = run_network_learning(plant, args.learner, _settings(args))
        else:
            run = run_learning(plant, args.learner, _settings(args))
    data = run.to_dict()
    if args.certify and plant is not None:
        import time

        from .certify import certificate_dict

        t0 = time.perf_counter()
        simple = data["certificate"]
        # (a decentralized area gain is a slow gain u = -K y whose off-area blocks are zero)
        data["certificate"] = certificate_dict(plant, run.learner.K_, gain="slow" if args.learner in
                                               ("output", "decentral") else args.learner)
        # The documented keys of the plain verdict stay, beside the certificate's own (a script reading
        # certificate.max_real_pole must not break when --certify is added).
        for key, value in simple.items():
            data["certificate"].setdefault(key, value)
        data["timings"]["certify_s"] = time.perf_counter() - t0
    if args.json:
        print_json(data)
        return EXIT_OK
    areas = data.get("areas")
    if areas is not None:
        what = _AREAS_TEXT
    else:
        what = _NETWORK_OUTPUT_TEXT[args.learner] if is_network and args.learner.startswith("output") \
            else _LEARNER_TEXT[args.learner]
    rows = [
        ("learner", f"{args.learner} ({what})"),
        ("system", f"{data['system']} (eps = {data['eps']:g})" if plant else f"recorded data {args.data}"),
        ("data", f"{data['samples']} intervals of {data['interval']:g} s = {data['exploration_time']:g} s "
                 f"(discarded first {data['discard']:.3g} s)"),
        ("unknowns / rank", f"{data['unknowns']} / {data['rank']} (condition {data['condition']:.3g})"),
        ("iterations", f"{data['iterations']} ({'converged' if data['converged'] else 'NOT converged'})"),
        ("regression residual", f"{_fmt(data['residual'], '.3g')} (relative, last iteration)"),
    ]
    # With names in the model file, the gains are labelled blocks (rows: inputs; columns: the learner's signal).
    # (--data --design without SYSTEM: the design file's names.)
    labels = plant if plant is not None else design_plant
    named = labels is not None and getattr(labels, "has_names", False) and (
        args.learner in ("slow", "full", "output") or areas is not None)
    columns = "states" if args.learner == "full" else "slow"

    def gain(label: str, K: Any) -> list[tuple[str, str]]:
        if not named:
            return [(label, fmt_matrix(K))]
        return labelled_gain(label, K, labels.names["inputs"], labels.names[columns])

    rows += gain("learned K", data["K"])
    for a in areas or []:
        rows.append((f"  area {a['name']}", f"K = {fmt_matrix(a['K'])} on y rows {a['slow']}, inputs {a['inputs']}: "
                     f"{a['iterations']} iterations ({'converged' if a['converged'] else 'NOT converged'}); "
                     f"measures {', '.join(a['measures'])}"))
    u = data.get("uncertainty")
    if u is not None:
        flag = "" if not u["failed"] and u["K_rel"] != "inf" and u["K_rel"] <= u["threshold"] else "  <- see warning"
        rows.append(("uncertainty of K (data alone)",
                     f"{_fmt(100 * u['K_rel'] if u['K_rel'] != 'inf' else 'inf', '.2g')} % (block jackknife over "
                     f"{u['n_blocks']} blocks){flag}"))
    if run.reference_K is not None:
        # An area run's reference says what it is on its own row (the sentence would widen the whole table).
        label = "reference K" if areas is not None else f"reference K ({data['reference']['what']})"
        rows += [
            *([("reference", data["reference"]["what"])] if areas is not None else []),
            *gain(label, data["reference"]["K"]),
            ("||K - K_ref|| / ||K_ref||", f"{data['gap']['K_rel']:.3g}"),
            ("J on full plant (learned / ref)", f"{_fmt(data['J_on_full'])} / {_fmt(data['reference']['J_on_full'])}"
             + (f" ({data['J_convention']})" if data.get("J_convention") else "")),
            ("stabilizes the full plant", f"{data['certificate']['stable']} ({data['certificate']['method']})"),
        ]
        ref = data["reference"]
        if areas is not None:
            st = ref["structured"]
            rows.append(("best block-diagonal gain", f"{fmt_matrix(st['K'])}: J {_fmt(st['J'])}, gap "
                         f"{st['K_rel']:.3g} (L-BFGS-B on the full-plant cost)" if st["K"] is not None
                         else f"not found ({st['status']})"))
            if "blocks_of_Kbar" in ref:
                rows.append(("blocks of Kbar", f"J {_fmt(ref['blocks_of_Kbar']['J_on_full'])} (Kbar's per-area "
                             "blocks)"))
            rows.append(("centralized Kbar (not decentral)", f"J {_fmt(ref['centralized']['J_on_full'])} (every input "
                         "sees every slow state)"))
        elif "structured" in ref and ref["structured"]["K_rel"] is not None:
            rows.append(("gap to best block-diagonal gain", f"{ref['structured']['K_rel']:.3g} "
                         "(CasADi + IPOPT, full network cost)"))
    full_order = data.get("learner") == "output-full"  # (learns from the whole estimate: no slow / fast split)
    if "observer" in data:
        o = data["observer"]
        errors = (f"RMS error {_fmt(o['rms_error_slow'])} (whole state; cluster averages "
                  f"{_fmt(o.get('rms_error_cluster_averages', '-'))})" if full_order else
                  f"slow / fast RMS error {_fmt(o['rms_error_slow'])} / {_fmt(o['rms_error_fast'])}")
        rows.append(("observer", f"{errors} (learning window), first {o['transient_discarded_s']:.3g} s dropped, "
                     f"{o['hidden_units']} hidden units; prior {o['prior'].split(':')[0]}"))
    shaped = (data.get("exploration") or {}).get("within_cluster_gain")
    if shaped is not None:
        rows.append(("exploration shaping", f"within-cluster directions x {shaped:g} (--within-cluster-gain)"))
    if "closed_loop" in data:
        c = data["closed_loop"]
        verdict = "stable" if c["stable"] else "NOT stable" + (f" ({c['failure']})" if c["failure"] else "")
        gap = "" if c["J_rel_gap"] == "inf" else f" ({100 * c['J_rel_gap']:+.2g} %)"
        start = "x0" if c["x0_source"] == "design" else f"x0 = {c['x0_source']}"
        law, truth, what = ("u = -K x_hat", "u = -K x", "state") if full_order else ("u = -K T x_hat", "u = -K T x",
                                                                                   "slow-state")
        rows.append(("observer in the loop", f"{law} over {c['horizon']:g} s from {start}: {verdict} "
                     f"(simulated decay); J {_fmt(c['J'])} vs {_fmt(c['J_state_feedback'])} with {truth}{gap}, "
                     f"{what} RMS gap {_fmt(c['rms_gap'])}"))
    t = data["timings"]
    extra = [f"{label} {t[key]:.3f} s" for key, label in (("observe_s", "observer"), ("uncertainty_s", "jackknife"),
                                                            ("closed_loop_s", "observer loop")) if key in t]
    rows.append(("time simulate / learn", f"{t['simulate_s']:.3f} s / {t['learn_s']:.3f} s"
                 + (f" ({', '.join(extra)})" if extra else "")))
    print_table(rows, title="sptoolbox learn")
    return EXIT_OK


def _design_plant(path: str, plant: Any) -> Any:
    """The plant of a ``--design`` file, checked against SYSTEM: same kind of model, same sizes."""
    from ..errors import ModelError
    from ..models import NetworkPlant, load_model

    source = load_model(path)
    net = isinstance(source, NetworkPlant)
    if plant is None:
        if net:
            raise ModelError(f"--design {path} is a clustered_network file; --data learns the slow or full gain of "
                             "an SP plant, whose file has a [design] table for it")
        return source
    if net != isinstance(plant, NetworkPlant):
        what = "a clustered_network file" if net else "a singularly perturbed / LTI plant file"
        raise ModelError(f"--design {path} is {what}; its weights do not fit {plant.name} "
                         f"({'a clustered network' if not net else 'an SP plant'})")

    def sizes(p: Any) -> str:
        if isinstance(p, NetworkPlant):
            n = p.network
            return f"{n.n_agents} agents in {n.n_clusters} clusters, state dimension {n.state_dim}"
        s = p.system
        return f"{s.n_slow} slow and {s.n_fast} fast states, {s.n_inputs} input(s)"

    if sizes(source) != sizes(plant):
        raise ModelError(f"--design {path} is for a plant with {sizes(source)}; {plant.name} has {sizes(plant)}")
    return source


def _cmd_simulate(args: argparse.Namespace) -> int:
    import numpy as np

    from .._core._outputs import check_output
    from ..errors import ModelError
    from ..experiment import simulate_experiment
    from ..models import NetworkPlant, load_model
    from ..sim import Trajectory

    Trajectory.format_of(args.out)
    check_output(args.out, args.force, "data file")
    plant = load_model(args.system, eps=args.eps, min_gap=args.min_gap)
    if isinstance(plant, NetworkPlant):
        raise ModelError("simulate writes the experiment of the slow/full learners of SP plants; for a network use "
                         "`sptoolbox learn SYSTEM --learner central|decentral|full`")
    settings = _settings(args)
    traj, e, discard, _ = simulate_experiment(plant, args.learner, settings)
    s = plant.system
    path = traj.save(args.out, overwrite=args.force)
    # The learning intervals after the discard window (the record rule may have chosen them).
    intervals = int(round(traj.duration / settings.interval)) - int(np.ceil(discard / settings.interval - 1e-9))
    summary = {"out": str(path), "samples": int(traj.n_samples), "intervals": intervals,
               "interval": settings.interval, "duration": float(traj.duration),
               "columns": {"y": 0 if traj.y is None else traj.y.shape[1],
                           "x": 0 if traj.x is None else traj.x.shape[1], "u": traj.u.shape[1]},
               "band": [float(b) for b in e.band], "system": plant.name, "eps": s.eps, "discard": discard,
               "state_coordinates": "x" if plant.decomposition is not None else "[y; z]"}
    if args.json:
        print_json(summary)
    else:
        print(f"wrote {summary['samples']} samples ({summary['duration']:g} s, learn with --discard {discard:.3g} "
              f"--interval {settings.interval:g}; "
              f"y: {summary['columns']['y']}, "
              f"x: {summary['columns']['x']}, u: {summary['columns']['u']} columns) to {path}")
    return EXIT_OK


def _cmd_demo(args: argparse.Namespace) -> int:
    import numpy as np

    from .._core._outputs import check_output
    from ..experiment import LearningSettings, run_learning
    from ..models import load_model
    from ..paper import PAPER
    from ..reference import slow_gain_cost

    PAPER_K = PAPER["7.1"]["K"]  # the paper's learned gain at eps = 0.01 (Section 7.1), shown for comparison

    # A path the user chose is refused up front if it exists (nothing computed); the default one is kept with a
    # note, so that running the README's `sptoolbox demo` a second time still shows the results.
    figure_path = DEMO_FIGURE if args.figure is None else args.figure
    if not args.no_figure and args.figure is not None:
        check_output(figure_path, args.force, "figure")
    plant = load_model("chow-kokotovic", eps=args.eps)
    s, d = plant.system, plant.design
    slow_run = run_learning(plant, "slow", LearningSettings(seed=args.seed))
    full_run = run_learning(plant, "full", LearningSettings(seed=args.seed))
    Kbar = slow_run.reference_K
    J_paper = slow_gain_cost(s, PAPER_K, d.Q, d.R, x0=d.x0)

    def rel(K: Any, ref: Any) -> float:
        return float(np.linalg.norm(np.asarray(K) - ref) / np.linalg.norm(ref))

    table = [
        {"design": "Kbar (ideal slow LQR, model-based)", "K": Kbar.tolist(), "samples": None, "unknowns": None,
         "learn_s": None, "K_rel_gap": 0.0, "J_on_full": slow_run.J_reference},
        {"design": "paper's learned K (Section 7.1)", "K": PAPER_K, "samples": None, "unknowns": None,
         "learn_s": None, "K_rel_gap": rel(PAPER_K, Kbar), "J_on_full": J_paper},
        {"design": "slow-state ADP (Algorithm 1)", "K": slow_run.learner.K_.tolist(),
         "samples": slow_run.learner.n_samples_, "unknowns": slow_run.learner.unknowns_,
         "learn_s": slow_run.timings["learn_s"], "K_rel_gap": slow_run.K_rel_gap, "J_on_full": slow_run.J_on_full},
        {"design": "full LQR (model-based)", "K": full_run.reference_K.tolist(), "samples": None,
         "unknowns": None, "learn_s": None, "K_rel_gap": 0.0, "J_on_full": full_run.J_reference},
        {"design": "full-state ADP", "K": full_run.learner.K_.tolist(), "samples": full_run.learner.n_samples_,
         "unknowns": full_run.learner.unknowns_, "learn_s": full_run.timings["learn_s"],
         "K_rel_gap": full_run.K_rel_gap, "J_on_full": full_run.J_on_full},
    ]
    figure = None
    figure_note = None
    if not args.no_figure:
        figure, figure_note = _save_convergence_figure(slow_run, figure_path, args.force)
    if args.json:
        print_json({"system": plant.name, "eps": s.eps, "rows": table, "figure": figure, "figure_note": figure_note,
                    "slow": slow_run.to_dict(), "full": full_run.to_dict()})
        return EXIT_OK
    print(f"sptoolbox demo: paper Section 7.1 plant (Chow & Kokotovic 1976), eps = {s.eps:g}, Q = 10 I, R = 1, "
          f"x0 = {fmt_matrix(d.x0, 3)}")
    print("the learners see only trajectory data and the weights; the model is used to generate data and to judge")
    print()
    head = f"  {'design':<36} {'K':<40} {'intervals':>9} {'unknowns':>8} {'learn s':>8} {'|K-Kref|/|Kref|':>15} " \
           f"{'J on full':>10}"
    print(head)
    print("  " + "-" * (len(head) - 2))
    for row in table:
        K = fmt_matrix(row["K"], 4)
        K = K if len(K) <= 40 else K[:37] + "..."
        print(f"  {row['design']:<36} {K:<40} {_blank(row['samples']):>9} {_blank(row['unknowns']):>8} "
              f"{_blank(row['learn_s'], '.4f'):>8} {row['K_rel_gap']:>15.3g} {row['J_on_full']:>10.5g}")
    print()
    print("  gaps: slow learner vs Kbar; full learner vs full LQR. J: cost on the full eps-plant from x0 "
          "(slow designs: weight on y only).")
    if figure:
        print(f"  convergence figure of P_k and K_k: {figure}")
    elif figure_note:
        print(f"  note: {figure_note}")
    return EXIT_OK


def _blank(value: Any, fmt: str = "") -> str:
    return "" if value is None else format(value, fmt)


def _save_convergence_figure(run: Any, path: str, force: bool) -> tuple[str | None, str | None]:
    """Save the P_k / K_k convergence figure; return (path, None) or (None, why not)."""
    import os

    if os.path.exists(path) and not force:
        return None, f"figure not written: {path} exists (use --force to overwrite)"
    from ..report import plot_convergence

    try:
        plot_convergence(run.learner.history_, path, title=f"Slow-state ADP on {run.plant.name}, eps = "
                         f"{run.plant.system.eps:g}", reference_K=run.reference_K)
    except ImportError:
        return None, "figure not written: matplotlib is not installed (pip install 'sptoolbox[plot]')"
    return path, None
