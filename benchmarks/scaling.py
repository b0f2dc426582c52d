"""Scaling study (issue 8): time and learn-phase memory of the network designs vs agents and vs clusters.

Run from the checkout root (not a bench case; it takes minutes)::

    python -m benchmarks.scaling [--quick] [--repeats N] [--out FILE.json]

Every point is one network of the :mod:`benchmarks.large_networks` family (:func:`large_networks.network_plant`,
the same generator and weights, sized per point) run through the same three phases as the ``network1000_*``
bench cases: simulate (behaviour-gain check, band, exact simulation), learn, certify (closed-loop poles and cost
on the full network). Sweeps:

- agents 25, 100, 250, 500, 1000, 2000 with 20 clusters (5 for 25 agents), centralized reduced and
  decentralized designs;
- clusters 5, 10, 20, 30 at 1,000 agents, both reduced designs;
- the full-state design (``FullStateADP`` on every agent's state and input, ``n(n+1)/2 + n^2`` unknowns) at 25
  and 50 agents in clusters of 5; 100 agents (15,050 unknowns) is not run, see docs/benchmarks.md.

Times are medians of ``--repeats`` runs (default 3) with ``OPENBLAS_NUM_THREADS=1`` (the script re-executes
itself with it set); ``peak_mb`` is the tracemalloc peak of one extra learn run (as in ``sptoolbox bench``).
Growth exponents are least-squares slopes of log(time) on log(agents) (or log(clusters)), per phase.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import time
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import large_networks
from ._harness import BLAS_THREAD_VARIABLES, Problem, _learn_peak_mb, _rel_error, _timed

__all__ = ["fit_exponent", "full_problem", "measure", "reduced_problem", "run_study", "sizes_for", "unknowns"]

AGENTS = (25, 100, 250, 500, 1000, 2000)
CLUSTERS_AT_1000 = (5, 10, 20, 30)
FULL_AGENTS = (25, 50)
QUICK_AGENTS = (25, 100, 250)
QUICK_CLUSTERS = (5, 10)
QUICK_FULL = (25,)
PHASES = ("simulate_s", "learn_s", "certify_s", "total_s", "peak_mb", "simulate_us_per_sample",
          "learn_us_per_sample")


def sizes_for(n_agents: int, n_clusters: int) -> list[int]:
    """Cluster sizes as even as possible: ``n_agents`` agents in ``n_clusters`` clusters (the first ones larger)."""
    q, rem = divmod(n_agents, n_clusters)
    if q < 1:
        raise ValueError(f"{n_agents} agents cannot fill {n_clusters} clusters")
    return [q + 1] * rem + [q] * (n_clusters - rem)


def unknowns(design: str, n: int, r: int, m: int | None = None) -> int:
    """Unknowns per Kleinman iteration (scalar agents): full ``n(n+1)/2 + n m`` (``m = n`` agent inputs),
    central ``r(r+1)/2 + r^2``, decentral per cluster ``s(s+1)/2 + s^2`` with ``s = 1`` (the cluster average)."""
    if design == "full":
        m = n if m is None else m
        return n * (n + 1) // 2 + n * m
    if design == "central":
        return r * (r + 1) // 2 + r * r
    if design == "decentral":
        return 2
    raise ValueError(f"unknown design {design!r}")


def _intervals(design: str, n: int, r: int, fast_bandwidth: float) -> int:
    """Learning intervals of 0.01 s: the bench cases' 3,000, or more when the rank condition needs it.

    The data span about ``hi * duration / pi`` dimensions (THEORY §3) and the reduced designs' band stops at half
    the fast bandwidth (:func:`sptoolbox.network_workflow.network_band`), so a network with small clusters (slow
    fast modes) and many unknowns needs ``duration >= pi * unknowns / hi``; 25 % is added, and twice the unknowns
    is the floor (least squares needs more rows than unknowns).
    """
    k = unknowns(design, n, r)
    need = math.pi * k / (0.5 * fast_bandwidth) / 0.01 if design != "full" else 0.0
    return max(large_networks.N_INTERVALS, 2 * k, math.ceil(1.25 * need))


def reduced_problem(design: str, n_agents: int, n_clusters: int) -> Problem:
    """The ``network1000_*`` phases on an ``n_agents`` / ``n_clusters`` network (``design``: central, decentral)."""
    plant = large_networks.network_plant(sizes_for(n_agents, n_clusters))
    n_intervals = _intervals(design, n_agents, n_clusters, plant.network.fast_bandwidth)
    return large_networks._problem(design, plant=plant, n_intervals=n_intervals)


def full_problem(n_agents: int, n_clusters: int) -> Problem:
    """Full-state design on the same network family: every agent's state and input, ``Q = 10 I``, ``R = I``,
    behaviour ``u = -M K0 T x + e(t)``, vs the full LQR; certify as ``network25_full``."""
    import scipy.linalg

    from sptoolbox.learn import FullStateADP
    from sptoolbox.models import LTISystem
    from sptoolbox.network_workflow import _initial_gains, network_band
    from sptoolbox.sim import ExcitationWarning, design_exploration, simulate

    from .networks import _certify_fn

    plant = large_networks.network_plant(sizes_for(n_agents, n_clusters))
    net, d = plant.network, plant.design
    full = net.full()
    A, B = np.asarray(full.A, dtype=float), np.asarray(full.B, dtype=float)
    A = A.toarray() if hasattr(A, "toarray") else A
    # Q = 10 I as in network25_full (the toolbox default T'QT weighs the cluster averages only, so P_0 is singular
    # on the fast subspace; see docs/benchmarks.md, "Scaling").
    R = plant.full_weights()[1]
    Q = large_networks.Q_WEIGHT * np.eye(net.n_states)
    n_unk = unknowns("full", net.n_states, net.n_clusters, net.n_inputs)
    n_intervals = _intervals("full", net.n_states, net.n_clusters, net.fast_bandwidth)
    interval = 0.01
    duration = n_intervals * interval
    discard = 10.0 / net.fast_bandwidth
    n_record = n_intervals + int(np.ceil(discard / interval - 1e-9))
    system = LTISystem(A, B)

    def run_simulation() -> Any:
        K0 = _initial_gains(plant, "full")
        band = network_band(plant, "full", unknowns=n_unk, duration=duration)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ExcitationWarning)
            e = design_exploration(net.n_inputs, band=band, n_unknowns=n_unk, duration=duration,
                                   seed=large_networks.SEED)
        return simulate(system, e, n_intervals=n_record, interval=interval, K0=K0, x0=d.x0, measure="full")

    K0_full = _initial_gains(plant, "full")

    def learn(traj: Any) -> Any:
        return FullStateADP(Q=Q, R=R, K0=K0_full, tol=1e-6, interval=interval, discard=discard).fit(traj)

    P = scipy.linalg.solve_continuous_are(A, B, Q, R)
    return Problem(simulate=run_simulation, learn=learn, reference_K=np.linalg.solve(R, B.T @ P),
                   certify=_certify_fn(A, B, np.eye(A.shape[0]), Q, R), reference="full LQR (scipy ARE)",
                   notes=[f"{n_intervals} intervals of {interval:g} s, tol 1e-6"])


def measure(problem: Problem, repeats: int) -> dict[str, Any]:
    """Median wall-clock time per phase over ``repeats`` runs, plus the learn-phase tracemalloc peak (MB)."""
    runs: dict[str, list[float]] = {k: [] for k in ("simulate_s", "learn_s", "certify_s", "total_s")}
    data = fitted = None
    verdict: dict[str, Any] = {}
    for _ in range(repeats):
        data = None
        data, ts, _ = _timed(problem.simulate)
        fitted, tl, _ = _timed(problem.learn, data)
        verdict, tc, _ = _timed(problem.certify, np.asarray(fitted.K_)) if problem.certify else ({}, 0.0, 0.0)
        for key, value in zip(runs, (ts, tl, tc, ts + tl + tc), strict=True):
            runs[key].append(value)
    out: dict[str, Any] = {k: statistics.median(v) for k, v in runs.items()}
    out.update(runs_s=runs, peak_mb=_learn_peak_mb(problem.learn, data), rel_error=_rel_error(fitted.K_,
               problem.reference_K), samples=int(fitted.n_samples_), unknowns=int(fitted.unknowns_),
               iterations=int(fitted.n_iter_), stable=verdict.get("stable"))
    return out


def fit_exponent(x: Sequence[float], y: Sequence[float]) -> float | None:
    """Least-squares slope of ``log y`` on ``log x`` (the growth exponent ``p`` of ``y ~ c x^p``).

    Parameters
    ----------
    x, y : sequence of float, same length
        Sizes and measured costs; pairs with a non-positive or non-finite value are dropped.

    Returns
    -------
    float or None
        The slope, or ``None`` when fewer than two distinct valid ``x`` remain.
    """
    if len(x) != len(y):
        raise ValueError(f"x and y must have the same length; got {len(x)} and {len(y)}")
    pts = [(math.log(a), math.log(b)) for a, b in zip(x, y, strict=True)
           if a is not None and b is not None and a > 0 and b > 0 and math.isfinite(a) and math.isfinite(b)]
    lx = np.array([p[0] for p in pts])
    if len(pts) < 2 or np.ptp(lx) == 0:
        return None
    ly = np.array([p[1] for p in pts])
    slope = np.polyfit(lx, ly, 1)[0]
    return float(slope)


def _exponents(points: list[dict[str, Any]], key: str) -> dict[str, float | None]:
    if key == "agents" and points[0]["design"] != "full":
        points = [p for p in points if p["clusters"] == 20]  # the 25-agent point has 5 clusters: not in the fit
    return {ph: fit_exponent([p[key] for p in points], [p.get(ph) for p in points]) for ph in PHASES}


def run_study(*, quick: bool = False, repeats: int = 3, progress: Any = None) -> dict[str, Any]:
    """Run every sweep; returns ``{"sweeps": {...}, "exponents": {...}, "environment": {...}}``."""
    agents = QUICK_AGENTS if quick else AGENTS
    clusters = QUICK_CLUSTERS if quick else CLUSTERS_AT_1000
    full_agents = QUICK_FULL if quick else FULL_AGENTS
    fixed_agents = 250 if quick else 1000
    plan: list[tuple[str, str, int, int]] = []
    for design in ("central", "decentral"):
        plan += [(f"{design}_vs_agents", design, n, 5 if n < 100 else 20) for n in agents]
        plan += [(f"{design}_vs_clusters", design, fixed_agents, r) for r in clusters]
    plan += [("full_vs_agents", "full", n, n // 5) for n in full_agents]
    sweeps: dict[str, list[dict[str, Any]]] = {}
    for sweep, design, n, r in plan:
        if progress:
            progress(f"{sweep}: {n} agents / {r} clusters ...")
        t0 = time.perf_counter()
        problem = full_problem(n, r) if design == "full" else reduced_problem(design, n, r)
        build_s = time.perf_counter() - t0
        point = {"agents": n, "clusters": r, "design": design, "build_s": build_s,
                 "unknowns_theory": unknowns(design, n, r), **measure(problem, repeats)}
        for ph in ("simulate", "learn"):  # the sample count varies (rank condition): also per learning interval
            point[f"{ph}_us_per_sample"] = 1e6 * point[f"{ph}_s"] / point["samples"]
        sweeps.setdefault(sweep, []).append(point)
        if progress:
            progress(f"  total {point['total_s']:.3g} s (sim {point['simulate_s']:.3g}, learn {point['learn_s']:.3g}, "
                     f"cert {point['certify_s']:.3g}), peak {point['peak_mb']:.3g} MB, err {point['rel_error']:.2e}")
    exponents = {name: _exponents(pts, "clusters" if name.endswith("_clusters") else "agents")
                 for name, pts in sweeps.items()}
    env = {"repeats": repeats, "quick": quick, "load_avg_end": list(os.getloadavg()),
           "blas_threads": {k: os.environ.get(k) for k in BLAS_THREAD_VARIABLES},
           "numpy": np.__version__, "python": sys.version.split()[0],
           "date_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime())}
    return {"sweeps": sweeps, "exponents": exponents, "environment": env}


def _table(study: dict[str, Any]) -> str:
    lines = ["| sweep | agents | clusters | unknowns | samples | simulate_s | learn_s | certify_s | total_s | peak_mb "
             "| rel_error |", "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for name, pts in study["sweeps"].items():
        for p in pts:
            lines.append(f"| {name} | {p['agents']} | {p['clusters']} | {p['unknowns']} | {p['samples']} | "
                         f"{p['simulate_s']:.3g} | {p['learn_s']:.3g} | {p['certify_s']:.3g} | {p['total_s']:.3g} | "
                         f"{p['peak_mb']:.3g} | {p['rel_error']:.2e} |")
    lines += ["", "| sweep | " + " | ".join(PHASES) + " |", "|---|" + "---:|" * len(PHASES)]
    for name, ex in study["exponents"].items():
        lines.append(f"| {name} | " + " | ".join("-" if ex[k] is None else f"{ex[k]:.2f}" for k in PHASES) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Command line: ``python -m benchmarks.scaling [--quick] [--repeats N] [--out FILE.json]``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if any(os.environ.get(v) != "1" for v in BLAS_THREAD_VARIABLES):
        # numpy is loaded already (by this package); its BLAS reads the thread count once: start afresh.
        env = dict(os.environ, **{v: "1" for v in BLAS_THREAD_VARIABLES})
        os.execve(sys.executable, [sys.executable, "-m", "benchmarks.scaling", *argv], env)
    parser = argparse.ArgumentParser(prog="python -m benchmarks.scaling")
    parser.add_argument("--quick", action="store_true", help="small sizes, for a smoke run")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per point (median reported)")
    parser.add_argument("--out", type=Path, help="write the JSON results here (refused if it exists)")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be >= 1")
    if args.out is not None and args.out.exists():
        parser.error(f"{args.out} exists; remove it first")
    study = run_study(quick=args.quick, repeats=args.repeats, progress=lambda m: print(m, file=sys.stderr, flush=True))
    print(_table(study))
    if args.out is not None:
        from sptoolbox.models._files import atomic_write_text

        atomic_write_text(args.out, json.dumps(study, indent=1) + "\n", overwrite=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
