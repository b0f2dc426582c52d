"""Measure every number the documentation quotes and write them to ``docs/_data/numbers.yml``.

The pages never write a measured number themselves: they write ``{{ num.GROUP.KEY }}`` (mkdocs-macros) and the
site is built from this file, so two pages cannot quote the same quantity differently, and a number goes stale
only together with the file, which ``--check`` (and the test suite) detects.

    python docs/_data/measure.py                # re-measure the deterministic groups, keep the machine ones
    python docs/_data/measure.py --check        # exit 1 when a deterministic number differs from the file
    python docs/_data/measure.py --only cli     # just some groups
    python docs/_data/measure.py --machine      # also re-measure timings (machine- and load-dependent)
    python docs/_data/measure.py --list         # the groups and what each measures

A group is one function returning ``{key: formatted string}``; numbers are formatted here, once, with their unit.
Deterministic groups are seeded and model-based, so they give the same strings on every run and machine (up to the
last printed digit). Machine groups (timings) are re-measured only with ``--machine`` and say where they were
measured.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import functools
import os
import platform
import sys
import tempfile
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
OUT = HERE / "numbers.yml"

Group = Callable[[], dict[str, str]]
GROUPS: dict[str, tuple[Group, bool]] = {}


def group(name: str, *, machine: bool = False) -> Callable[[Group], Group]:
    """Register a measurement group under ``name`` (``machine=True``: timings, re-measured on request only)."""

    def register(fn: Group) -> Group:
        GROUPS[name] = (fn, machine)
        return fn

    return register


# ---------------------------------------------------------------------------------------------------- formatting


def num(x: float, digits: int = 4) -> str:
    """``x`` with ``digits`` decimals."""
    return f"{float(x):.{digits}f}"


def sig(x: float, digits: int = 2) -> str:
    """``x`` with ``digits`` significant digits, in plain or scientific notation as Python's ``g`` chooses."""
    return f"{float(x):.{digits}g}"


def vec(x: Any, digits: int = 4) -> str:
    """A vector or a one-row matrix as ``[a, b, ...]``."""
    return "[" + ", ".join(num(v, digits) for v in np.ravel(x)) + "]"


def pct(x: float, digits: int = 1) -> str:
    """A fraction as a percentage with its unit: ``0.0123 -> '1.2 %'``."""
    return f"{100 * float(x):.{digits}f} %"


def rel(a: Any, b: Any) -> float:
    """``||a - b|| / ||b||`` (Frobenius)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def vecg(x: Any, digits: int = 4) -> str:
    """A vector with ``digits`` significant digits per entry, trailing zeros kept (``3.020``)."""
    return "[" + ", ".join(f"{float(v):#.{digits}g}" for v in np.ravel(x)) + "]"


def sci(x: float, digits: int = 2) -> str:
    """Scientific notation with ``digits`` significant digits and an unpadded exponent: ``6.5e-4``."""
    mantissa, exponent = f"{float(x):.{digits - 1}e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def pct2(x: float) -> str:
    """A fraction as a percentage, 2 significant digits below 10 %, whole percent above: 0.31 %, 6.7 %, 144 %."""
    v = 100 * float(x)
    return f"{v:.0f} %" if v >= 10 else f"{v:.2g} %"


def rng(values: Any, digits: int = 2, unit: str = "") -> str:
    """``lo-hi`` of ``values`` with ``digits`` decimals."""
    lo, hi = min(values), max(values)
    return f"{lo:.{digits}f}-{hi:.{digits}f}{unit}"


def cli_json(*args: str) -> dict[str, Any]:
    """``sptoolbox ARGS --json``, run in this process: the numbers exactly as the command prints them."""
    import contextlib
    import io
    import json

    from sptoolbox.cli import main as cli_main

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        status = cli_main([*args, "--json"])
    if status != 0:
        raise RuntimeError(f"sptoolbox {' '.join(args)} --json exited {status}")
    return json.loads(out.getvalue())


# --------------------------------------------------------------------------------------------------------- groups



@group("paper_plant")
def _paper_plant() -> dict[str, str]:
    """The Section 7.1 plant: reduced model, ideal slow design, costs on the full plant, the paper's learned K."""
    from sptoolbox import paper
    from sptoolbox.certify import certify, q_sizing
    from sptoolbox.models import load_model
    from sptoolbox.reference import full_lqr, gain_perturbation

    plant = load_model("chow-kokotovic")
    s, d = plant.system, plant.design
    slow = s.slow()
    s71 = paper.section_7_1()
    Kbar = np.asarray(s71["Kbar"])
    J_opt = full_lqr(s, d.Q_full, d.R_full, x0=d.x0).J
    cert = certify(plant, Kbar)  # what `sptoolbox certify` prints for Kbar
    dist = float(f"{np.linalg.norm(np.subtract(paper.PAPER['7.1']['K'], Kbar), 2):.2f}")
    gp = gain_perturbation(s, d.Q, d.R)

    def clean(x: Any) -> Any:
        return np.where(np.abs(x) < 5e-5, 0.0, x)  # print 0.0000, not -0.0000

    return {
        "As": "[" + "; ".join(vec(row, 5)[1:-1] for row in slow.A) + "]",
        "Bs": vec(slow.B, 5),
        "Kbar5": vec(Kbar, 5),
        "Kbar_cli": f"[{vec(Kbar, 4)}]",  # as `sptoolbox reference` prints a gain
        "Jbar": num(s71["Jbar"], 4),
        "Jbar5": num(s71["Jbar"], 5),
        "Kbar_cost_full": num(s71["J_Kbar_on_full"], 4),
        "Kbar_cost_full5": num(s71["J_Kbar_on_full"], 5),
        "paper_K_cost_full": num(s71["J_paper_K_on_full"], 4),
        "paper_K_rel_gap": pct(rel(paper.PAPER["7.1"]["K"], Kbar), 1),
        "Kbar_over_full_opt": pct((s71["J_Kbar_on_full"] - J_opt) / J_opt, 3),
        "Kbar_decay_eig": f"{-cert.max_real_eig:.4f}",
        "Kbar_khalil": f"{cert.eps_khalil:.5g}",
        "Kbar_J_bound": f"{cert.J_bound:.5f}",
        "Kbar_J_bound_uniform": f"{cert.J_bound_uniform:.6g}",
        "paper_K_dist": f"{dist:.2f}",
        "paper_K_q_low": f"{q_sizing(plant, learning_error=dist).q_low:.3f}",
        "dK": vec(clean(gp.dK), 4),
        "K_exact_gap": vec(clean(gp.K_exact - Kbar), 4),
    }


@group("slow_learner")
def _slow_learner():
    """The default slow-state run, `sptoolbox learn chow-kokotovic --json`, and the same at other eps."""
    from sptoolbox.experiment import LearningSettings, run_learning
    from sptoolbox.models import load_model

    d = cli_json("learn", "chow-kokotovic")
    full = cli_json("learn", "chow-kokotovic", "--learner", "full")
    e3 = run_learning(load_model("chow-kokotovic", eps=1e-3), "slow", LearningSettings())
    e6 = run_learning(load_model("chow-kokotovic", eps=1e-6), "slow", LearningSettings())
    quick = run_learning(load_model("chow-kokotovic"), "slow", LearningSettings(n_intervals=300))
    from sptoolbox.sim import default_band

    lo, hi = default_band(load_model("chow-kokotovic").system)
    return {
        # The design band of default_band (the JSON's exploration.band lists the frequencies drawn in it).
        "band": f"{lo:.2g}-{hi:.2g} rad/s",
        "K": vec(d["K"], 4),
        "K_rel_pct": pct(d["gap"]["K_rel"], 2),
        "K_rel": sci(d["gap"]["K_rel"], 2),
        "K_rel_cli": f"{d['gap']['K_rel']:.3g}",
        "J_on_full": num(d["J_on_full"], 4),
        "J_on_full5": num(d["J_on_full"], 5),
        "residual": sci(d["residual"], 2),
        "residual_cli": f"{d['residual']:.3g}",
        "discard_s": f"{d['discard']:.3g}",
        "iterations": str(d["iterations"]),
        "K_rel_eps1e3": sci(e3.K_rel_gap, 2),
        "K_rel_eps1e6": sci(e6.K_rel_gap, 2),
        "full_K_rel": sci(full["gap"]["K_rel"], 2),
        "quick_K_rel_pct": pct(quick.K_rel_gap, 2),
    }


@group("boundary_layer")
def _boundary_layer():
    """Keeping the initial boundary layer (--discard 0) against dropping it, by record length and behaviour gain."""
    from sptoolbox.experiment import LearningSettings, run_learning
    from sptoolbox.models import load_model

    plant = load_model("chow-kokotovic")
    high = dataclasses.replace(plant, design=dataclasses.replace(plant.design, K0=np.array([[5.0, 0.0]])))

    def gap(p, **kw):
        return run_learning(p, "slow", LearningSettings(**kw)).K_rel_gap

    high_d0 = [gap(high, discard=0.0, seed=s) for s in range(5)]
    sys_, slow = plant.system, plant.system.slow()
    transient = 10.0 / sys_.fast_bandwidth                                # the default discard, 0.215 s

    def poles(K0):
        ev = np.linalg.eigvals(slow.A - slow.B @ np.atleast_2d(K0))
        ev = sorted(ev, key=lambda z: z.real)
        if abs(ev[0].imag) > 1e-12:
            return f"{ev[0].real:.2f} ± {abs(ev[0].imag):.2f}j"
        return " and ".join(f"{z.real:.2g}" for z in ev)
    return {
        "long_transients": f"{20.0 / transient:.0f}",
        "short_transients": f"{1.0 / transient:.2g}",
        "default_poles": poles(plant.design.K0),
        "high_gain_poles": poles([[5.0, 0.0]]),
        "discard0": pct2(gap(plant, discard=0.0)),
        "short": pct2(gap(plant, n_intervals=100)),
        "short_discard0": pct2(gap(plant, n_intervals=100, discard=0.0)),
        "high_gain": pct2(gap(high)),
        "high_gain_discard0": pct2(high_d0[0]),
        "high_gain_discard0_seeds": f"{100 * min(high_d0):.0f}-{100 * max(high_d0):.0f} %",
    }


@group("band")
def _band():
    """Exploration up to the fast modes: band 10-50 rad/s, seeds 0-2, on the default record."""
    from sptoolbox.experiment import LearningSettings, run_learning
    from sptoolbox.models import load_model

    plant = load_model("chow-kokotovic")
    gaps = [run_learning(plant, "slow", LearningSettings(band=(10.0, 50.0), seed=s)).K_rel_gap for s in range(3)]
    return {"near_fast_K_rel": f"{100 * min(gaps):.0f}-{100 * max(gaps):.0f} %"}


@group("plant_modes")
def _plant_modes() -> dict[str, str]:
    """The Kundur two-area and a three-area power system (examples/plants): defaults from the plant's modes."""
    import warnings

    from sptoolbox.errors import SptoolboxError
    from sptoolbox.experiment import LearningSettings, run_learning
    from sptoolbox.models import load_model

    warnings.simplefilter("ignore")
    kundur = load_model(str(ROOT / "examples/plants/kundur_two_area.json"))
    three = load_model(str(ROOT / "examples/plants/three_area.json"))
    s = kundur.system
    w_slow = float(np.max(np.abs(np.linalg.eigvals(s.slow().A))))
    old_band = (s.fast_bandwidth / 200, s.fast_bandwidth / 20)
    old_discard = 10.0 / s.fast_bandwidth

    last = {}

    def runs(plant, seeds=range(4), **kw):
        out = []
        for seed in seeds:
            try:
                r = run_learning(plant, "slow", LearningSettings(seed=seed, **kw))
                out.append((r.K_rel_gap, r.uncertainty.K_rel, r.stable))
                last[plant.name] = r
            except SptoolboxError as exc:
                out.append((None, None, type(exc).__name__))
        return out

    def span(values, digits=1):
        v = [100 * x for x in values]
        return f"{min(v):.{digits}f}-{max(v):.{digits}f} %"

    old = runs(kundur, band=old_band, discard=old_discard, n_intervals=2000)
    new = runs(kundur)
    run0 = last[kundur.name]  # the defaults' band, discard and record do not depend on the seed
    new3 = runs(three)
    run3 = last[three.name]
    out = {
        "eps": f"{s.eps:.3f}", "fast": f"{s.fast_bandwidth:.2f} rad/s", "decay": f"{s.fast_decay_rate:.2f} 1/s",
        "w_slow": f"{w_slow:.2f} rad/s", "old_band": f"{old_band[0]:.3f}-{old_band[1]:.2f} rad/s",
        "old_discard": f"{old_discard:.2f} s", "old_failed": f"{sum(g is None for g, _, _ in old)} of {len(old)}",
        "band": f"{run0.settings.band[0]:.2f}-{run0.settings.band[1]:.2f} rad/s",
        "discard": f"{run0.discard:.0f} s", "record": f"{run0.settings.n_intervals * run0.settings.interval:.0f} s",
        "intervals": f"{run0.settings.n_intervals}",
        "K_rel": span([g for g, _, _ in new]), "jk": span([u for _, u, _ in new]),
        "stable": str(all(st is True for _, _, st in new)),
        "three_eps": f"{three.system.eps:.3f}", "three_K_rel": span([g for g, _, _ in new3]),
        "three_jk": span([u for _, u, _ in new3]), "three_discard": f"{10 / three.system.fast_decay_rate:.0f} s",
        "three_record": f"{run3.settings.n_intervals * run3.settings.interval:.0f} s",
    }
    # The band's top against the gap to Kbar: 300 s of learning data after the 40 s discard, seeds 0-3 (intervals
    # of 0.1 s: the integrals are exact, so the gains are those of 0.01 s intervals, at a tenth of the cost).
    for key, hi in (("hi036", old_band[1]), ("hi1", 1.0), ("hi25", 2.5), ("hi_slow", w_slow), ("hi5", 5.0)):
        gaps = [g for g, _, _ in runs(kundur, band=(hi / 10, hi), n_intervals=3000, interval=0.1)]
        out[key] = "fails" if None in gaps else span(gaps)
    # What the jackknife sees: an under-excited record (the old band, 300 s) and a band reaching toward the fast
    # modes of the paper's plant (2-20 rad/s; a bias shared by every block).
    low = runs(kundur, band=old_band, n_intervals=3000, interval=0.1, discard=60.0)
    out["low_K_rel"] = span([g for g, _, _ in low], 0)
    out["low_jk"] = span([u for _, u, _ in low], 0)
    paper = runs(load_model("chow-kokotovic"), band=(2.0, 20.0))
    out["bias_K_rel"] = span([g for g, _, _ in paper], 0)
    out["bias_jk"] = span([u for _, u, _ in paper], 0)
    return out


@group("real_plant")
def _real_plant() -> dict[str, str]:
    """docs/real-plants.md: the Kundur system end to end, as the commands print it (run as a user would)."""
    import json
    import subprocess

    path = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env = dict(os.environ, PYTHONPATH=path)  # the tree under measurement, not an installed sptoolbox
    kundur = "examples/plants/kundur_two_area.json"

    import re

    def zeros(text: str) -> str:
        """A round-off zero (``6.5555e-16``, machine-dependent) as ``~0``: the page says so."""
        return re.sub(r"-?\d+(\.\d+)?e-(1[3-9]|[2-9]\d)", "~0", text)

    def run(*args: str, cwd: Path = ROOT) -> tuple[str, list[str], list[str]]:
        """``sptoolbox ARGS`` in a fresh process: stdout, and stderr's ``warning:`` and ``error:`` lines."""
        proc = subprocess.run([sys.executable, "-m", "sptoolbox", *args], cwd=cwd, env=env, capture_output=True,
                              text=True, timeout=600)
        err = zeros(proc.stderr).splitlines()
        return proc.stdout, [x for x in err if x.startswith("warning: ")], [x for x in err if x.startswith("error: ")]

    def table(text: str) -> dict[str, str]:
        """The ``  label    value`` lines of a command's table, by label."""
        rows = {}
        for line in zeros(text).splitlines():
            if line.startswith("  "):
                label, _, value = line.strip().partition("  ")
                rows[label] = value.strip()
        return rows

    def only(lines: list[str], what: str) -> str:
        if len(lines) != 1:
            raise RuntimeError(f"expected one {what} line, got {lines}")
        return lines[0]

    out: dict[str, str] = {}
    # (b) the split, on the Kundur file and on the three-area one (eps >= 0.5).
    ref = table(run("reference", kundur)[0])
    for key, label in (("ref_plant", "plant"), ("ref_eps", "eps"), ("ref_slow", "eig slow model As"),
                       ("ref_fast", "eig fast A22/eps"), ("ref_Jbar", "Jbar"),
                       ("ref_J_kbar", "J of Kbar on full plant"), ("ref_J_opt", "J full optimum")):
        out[key] = ref[label]
    text, warned, _ = run("reference", "examples/plants/three_area.json")
    out["three_warning"] = only(warned, "warning")
    out["three_ref_eps"] = table(text)["eps"]
    # (f) learning with the defaults: the table, then the --json keys the page shows.
    learn = table(run("learn", kundur)[0])
    for key, label in (("learn_data", "data"), ("learn_rank", "unknowns / rank"), ("learn_iter", "iterations"),
                       ("learn_residual", "regression residual"), ("learn_unc", "uncertainty of K (data alone)"),
                       ("learn_gap", "||K - K_ref|| / ||K_ref||"), ("learn_J", "J on full plant (learned / ref)"),
                       ("learn_stable", "stabilizes the full plant")):
        out[key] = learn[label]
    text = run("learn", kundur, "--json")[0]
    d = json.loads(text)
    e, u = d["exploration"], d["uncertainty"]
    out.update({
        "json_rule_band": e["rule"]["band"], "json_rule_discard": e["rule"]["discard"],
        "json_rule_record": e["rule"]["record"],
        "json_band_designed": vecg(e["band_designed"], 4), "json_band_drawn": vecg(e["band_drawn"], 4),
        "json_n_per_input": str(e["n_per_input"]), "json_K_rel": f"{u['K_rel']:#.4g}",
        "json_K_rel_max": f"{u['block_K_rel_max']:#.4g}", "json_gap": f"{d['gap']['K_rel']:#.4g}",
        "unknowns": str(d["unknowns"]), "experiment_s": f"{d['discard'] + d['exploration_time']:.0f} s",
    })
    # (h) the learned gain on the full plant: certify reads K from learn's JSON.
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "run.json").write_text(text, encoding="utf-8")
        cert = table(run("certify", str(ROOT / kundur), "--gain", "run.json", cwd=folder)[0])
        for key, label in (("cert_verdict", "verdict"), ("cert_decay", "decay rate"),
                           ("cert_eps_star", "eps* (pencil)"), ("cert_eps_bar", "eps_bar (LMI)"),
                           ("cert_J", "J on full plant"), ("cert_vs_Jbar", "vs Jbar"),
                           ("cert_vs_opt", "vs full optimum")):
            out[key] = cert[label]
        # Recorded data: simulate stands in for the measurement; learning from it needs the discard by hand.
        out["discard_arg"] = f"{d['discard']:.0f}"
        wrote = run("simulate", str(ROOT / kundur), "--out", "data.npz", cwd=folder)[0].strip()
        out["sim_wrote"] = wrote
        rec = table(run("learn", "--data", "data.npz", "--design", str(ROOT / kundur), "--interval", "0.01",
                        "--discard", out["discard_arg"], cwd=folder)[0])
        out["rec_data"], out["rec_unc"] = rec["data"], rec["uncertainty of K (data alone)"]
        # (i) what fails, and how it says so: model files a user might write, each with one thing wrong.
        model = json.loads((ROOT / kundur).read_text(encoding="utf-8"))
        M = 1.0 / np.diag(np.asarray(model["B"])[4:, :])  # the inertias: Pm_i enters omega_i' as 1 / M_i
        T = np.zeros((6, 8))
        for row, (a, b) in enumerate(((0, 1), (2, 3), (4, 5), (6, 7))):  # intra-area differences: the local swings
            T[row, a], T[row, b] = 1.0, -1.0
        T[4, :4] = T[5, 4:] = M / M.sum()  # and the system's centre of inertia
        A = np.asarray(model["A"])
        A[4:, 4:] = 0.0  # no damping: D = 0
        K0 = np.asarray(model["design"]["K0"])
        variants = {"kundur_local_T.json": {"T": T.tolist(), "design": {}},
                    "kundur_undamped.json": {"A": A.tolist()},
                    "kundur_K0_zero.json": {"design": {**model["design"], "K0": np.zeros_like(K0).tolist()}},
                    "kundur_K0_x10.json": {"design": {**model["design"], "K0": (10 * K0).tolist()}}}
        for name, change in variants.items():
            (folder / name).write_text(json.dumps({**model, **change}), encoding="utf-8")
        out["err_inverted"] = only(run("reference", "kundur_local_T.json", cwd=folder)[2], "error")
        out["err_undamped"] = only(run("reference", "kundur_undamped.json", cwd=folder)[2], "error")
        out["err_k0"] = only(run("learn", "kundur_K0_zero.json", cwd=folder)[2], "error")
        text, warned, _ = run("learn", "kundur_K0_x10.json", cwd=folder)
        if len(warned) != 2:
            raise RuntimeError(f"expected the K0 warning and the uncertainty warning, got {warned}")
        out["high_k0_warning"], out["high_warning"] = sorted(warned, key=lambda w: "K0 makes" not in w)
        out["high_gap"] = table(text)["||K - K_ref|| / ||K_ref||"]
    # The behaviour loop of 10 K0 on the slow model: its fastest mode, against the fast modes' 7.2 rad/s.
    from sptoolbox.models import load_model

    plant = load_model(str(ROOT / kundur))
    As, Bs = plant.system.slow().A, plant.system.slow().B
    out["high_w"] = f"{np.max(np.abs(np.linalg.eigvals(As - Bs @ (10 * plant.design.K0)))):.0f} rad/s"
    out["err_rank"] = only(run("learn", kundur, "--samples", "200")[2], "error")
    out["err_indefinite"] = only(run("learn", kundur, "--band", "0.03,0.3", "--discard", "1.5", "--samples",
                                     "2000")[2], "error")
    # (g) an under-excited record (a band like the old default) and a band up to the fast modes.
    text, warned, _ = run("learn", kundur, "--band", "0.035,0.35", "--samples", "3000", "--interval", "0.1")
    low = table(text)
    out.update(low_warning=only(warned, "warning"), low_gap=low["||K - K_ref|| / ||K_ref||"],
               low_unc=low["uncertainty of K (data alone)"], low_rank=low["unknowns / rank"])
    text, warned, _ = run("learn", kundur, "--band", "0.7,7", "--samples", "3000", "--interval", "0.1")
    fast = table(text)
    out.update(fastband_warning=only(warned, "warning"), fastband_gap=fast["||K - K_ref|| / ||K_ref||"],
               fastband_unc=fast["uncertainty of K (data alone)"], fastband_residual=fast["regression residual"])
    return out


@group("power")
def _power() -> dict[str, str]:
    """docs/power.md: ANDES's Kundur and NPCC cases imported and learned with the defaults, as a user runs them."""
    import json
    import subprocess

    path = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env = dict(os.environ, PYTHONPATH=path)

    def run(*args: str, cwd: Path) -> tuple[dict[str, Any], list[str]]:
        """``sptoolbox ARGS --json`` in a fresh process: its JSON and its ``warning:`` / ``error:`` lines."""
        proc = subprocess.run([sys.executable, "-m", "sptoolbox", *args, "--json"], cwd=cwd, env=env,
                              capture_output=True, text=True, timeout=600)
        lines = [x for x in proc.stderr.splitlines() if x.startswith(("warning: ", "error: "))]
        return (json.loads(proc.stdout) if proc.stdout.strip() else {}), lines

    def zeta(z: complex) -> str:
        return f"{-z.real / abs(z):.3f}"

    import warnings

    from sptoolbox.power import from_andes

    out: dict[str, str] = {}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        imp, warned = run("import-andes", "kundur", "--out", "kundur.json", cwd=folder)
        out["k_areas"] = " / ".join("{" + ", ".join(a["machines"]) + "}" for a in imp["areas"])
        out["k_coherency"] = f"{imp['coherency']['coherency']:.3f}"
        out["k_eps_spectral"] = f"{imp['coherency']['eps_spectral']:.3f}"
        out["k_eps"] = f"{imp['eps']:.3f}"
        (mode,) = imp["slow_modes"]
        out["k_hz"] = f"{mode['frequency_hz']:.3f} Hz"
        out["k_zeta_open"] = f"{mode['damping_ratio']:.3f}"
        out["k_import_warning"] = warned[0] if warned else "(none)"
        learn, warned = run("learn", "kundur.json", cwd=folder)
        (folder / "run.json").write_text(json.dumps(learn), encoding="utf-8")
        cert, _ = run("certify", "kundur.json", "--gain", "run.json", cwd=folder)
        out["k_cert_verdict"] = "stable" if cert["stable"] else "not stable"
        out["k_cert_decay"] = f"{cert['decay_rate']:.3f} 1/s"
        out["k_cert_vs_opt"] = pct(cert["suboptimality_vs_full"])
        out["k_gap"] = pct2(learn["gap"]["K_rel"])
        out["k_K_rel"] = pct2(learn["uncertainty"]["K_rel"])
        out["k_iterations"] = str(learn["iterations"])
        out["k_J_ratio"] = f"{learn['J_on_full'] / learn['reference']['J_on_full']:.5f}"
        out["k_stable"] = str(learn["certificate"]["stable"])
        out["k_samples"] = str(learn["samples"])
        out["k_discard"] = f"{learn['discard']:.0f} s"
        K = np.asarray(learn["K"])
        # The decentralized design: each area with its angle, speed and power output; then without the power rows.
        dec, _ = run("learn", "kundur.json", "--learner", "decentral", cwd=folder)
        ref = dec["reference"]
        out["d_iterations"] = str(dec["iterations"])
        out["d_unknowns"] = str(dec["unknowns"])
        # Round-off level (the area model is exact): quoted as a bound, the digits are the machine's.
        out["d_gap"] = "below 1e-10" if dec["gap"]["K_rel"] < 1e-10 else sci(dec["gap"]["K_rel"], 1)
        out["d_stable"] = str(dec["certificate"]["stable"])
        out["d_J"] = f"{dec['J_on_full']:.0f}"
        out["d_J_best"] = f"{ref['structured']['J']:.0f}"
        out["d_J_blocks"] = f"{ref['blocks_of_Kbar']['J_on_full']:.0f}"
        out["d_J_central"] = f"{ref['centralized']['J_on_full']:.0f}"
        out["d_K_area1"] = vecg(dec["areas"][0]["K"][0], 5)
        K_dec = np.asarray(dec["K"])
        model = json.loads((folder / "kundur.json").read_text(encoding="utf-8"))
        for area in model["areas"]:
            del area["power"]
        (folder / "no_power.json").write_text(json.dumps(model), encoding="utf-8")
        _, lines = run("learn", "no_power.json", "--learner", "decentral", cwd=folder)
        out["d_np_warning"] = next(x for x in lines if "strongly coupled" in x)
        out["d_np_error"] = next(x for x in lines if x.startswith("error: ")).split("; K0 was checked")[0]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            plant = from_andes("kundur")
            full = from_andes("kundur", machines="full", areas=plant.area_machines)
        out["k_zeta_k0"] = zeta(plant.inter_area_mode(plant.K0))
        out["k_zeta_learned"] = zeta(plant.inter_area_mode(K))
        out["d_zeta"] = zeta(plant.inter_area_mode(K_dec))
        out["kf_states"] = str(full.A.shape[0])
        out["kf_hz"] = f"{full.inter_area_mode().imag / (2 * np.pi):.3f} Hz"
        out["kf_zeta_open"] = zeta(full.inter_area_mode())
        out["kf_zeta_learned"] = zeta(full.inter_area_mode(K))
        out["kf_max_re"] = f"{np.max(np.linalg.eigvals(full.closed_loop(K)).real):.3f}"
        _, errors = run("import-andes", "kundur", "--machines", "full", "--out", "full.json", cwd=folder)
        out["kf_error"] = errors[-1]
        # NPCC: two areas found, a weak split accepted from min_gap 1.3.
        _, errors = run("import-andes", "npcc", "--areas", "2", "--out", "npcc.json", cwd=folder)
        out["n_error"] = errors[-1]
        imp, warned = run("import-andes", "npcc", "--areas", "2", "--min-gap", "1.3", "--out", "npcc.json",
                          cwd=folder)
        km, _ = run("import-andes", "npcc", "--areas", "2", "--min-gap", "1.3", "--method", "kmeans", "--out",
                    "npcc_kmeans.json", cwd=folder)
        out["n_kmeans_coherency"] = f"{km['coherency']['coherency']:.3g}"
        out["n_sizes"] = " and ".join(str(len(a["machines"])) for a in imp["areas"])
        out["n_coherency"] = f"{imp['coherency']['coherency']:.3f}"
        out["n_eps_spectral"] = f"{imp['coherency']['eps_spectral']:.3f}"
        out["n_eps"] = f"{imp['eps']:.3f}"
        out["n_states"] = str(imp["n_states"])
        (mode,) = imp["slow_modes"][:1]
        out["n_hz"] = f"{mode['frequency_hz']:.3f} Hz"
        out["n_zeta_open"] = f"{mode['damping_ratio']:.3f}"
        # A cheaper input (R = 0.01 I): the gain then damps NPCC's inter-area mode.
        run("import-andes", "npcc", "--areas", "2", "--min-gap", "1.3", "--input-weight", "0.01", "--out",
            "npcc_r.json", cwd=folder)
        cheap, _ = run("learn", "npcc_r.json", cwd=folder)
        out["n_r_gap"] = pct2(cheap["gap"]["K_rel"])
        K_cheap = np.asarray(cheap["K"])
        # The decentralized design on NPCC's two areas, each with its power output.
        ndec, _ = run("learn", "npcc.json", "--learner", "decentral", cwd=folder)
        out["nd_iterations"] = str(ndec["iterations"])
        out["nd_stable"] = str(ndec["certificate"]["stable"])
        out["nd_J"] = f"{ndec['J_on_full']:.4g}"
        out["nd_J_blocks"] = f"{ndec['reference']['blocks_of_Kbar']['J_on_full']:.4g}"
        out["nd_J_central"] = f"{ndec['reference']['centralized']['J_on_full']:.4g}"
        best = ndec["reference"]["structured"]
        out["nd_J_best"] = f"{best['J']:.4g}" if best["J"] is not None else best["status"]
        learn, _ = run("learn", "npcc.json", cwd=folder)
        (folder / "nrun.json").write_text(json.dumps(learn), encoding="utf-8")
        cert, _ = run("certify", "npcc.json", "--gain", "nrun.json", cwd=folder)
        out["n_cert_verdict"] = "stable" if cert["stable"] else "not stable"
        out["n_cert_method"] = cert["method"]
        out["n_cert_vs_opt"] = pct(cert["suboptimality_vs_full"])
        out["n_gap"] = pct2(learn["gap"]["K_rel"])
        out["n_K_rel"] = pct2(learn["uncertainty"]["K_rel"])
        out["n_J_ratio"] = f"{learn['J_on_full'] / learn['reference']['J_on_full']:.5f}"
        out["n_stable"] = str(learn["certificate"]["stable"])
        K = np.asarray(learn["K"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        npcc = from_andes("npcc", areas=2, min_gap=1.3)
        from sptoolbox.power import coi_map, linearize_andes

        lin = linearize_andes("npcc", machines="full")
    # Where the second area's machines are: the case's own regions (its Area table, by bus).
    from collections import Counter

    import andes

    andes.config_logger(stream_level=50)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ss = andes.load(andes.get_case("npcc/npcc.raw"), addfile=andes.get_case("npcc/npcc_full.dyr"),
                        setup=True, no_output=True, default_config=True)
    region = dict(zip(ss.Area.idx.v, ss.Area.name.v, strict=True))
    bus_region = {b: region[a] for b, a in zip(ss.Bus.idx.v, ss.Bus.area.v, strict=True)}
    machine_region = {m.name.v[i]: bus_region[m.bus.v[i]] for m in (ss.GENCLS, ss.GENROU) for i in range(m.n)}
    counts = Counter(machine_region[g] for g in npcc.areas.names[1])
    out["n_area2_regions"] = ", ".join(f"{n} in {r}" for r, n in counts.most_common())
    out["n_zeta_learned"] = zeta(npcc.inter_area_mode(K))
    out["n_zeta_k0"] = zeta(npcc.inter_area_mode(npcc.K0))
    out["n_r_zeta"] = zeta(npcc.inter_area_mode(K_cheap))
    # The same gain on ANDES's full 334-state NPCC: one unstable mode stays, an exciter mode no input reaches.
    T = coi_map(lin.M, npcc.area_machines, delta_index=lin.delta_index, omega_index=lin.omega_index,
                n_states=lin.A.shape[0])
    B = lin.machine_B @ npcc.P
    lam, V = np.linalg.eig(lin.A)
    k = int(np.argmax(lam.real))
    W = np.linalg.inv(V)
    part = np.abs(V[:, k] * W[k])
    top = np.argsort(-part)[:2]
    out["nf_states"] = str(lin.A.shape[0])
    out["nf_unstable"] = f"{lam[k].real:.4f} 1/s"
    out["nf_states_of_mode"] = " and ".join(lin.state_names[i] for i in top)
    out["nf_ctrb"] = sci(float(np.max(np.abs(W[k] @ lin.machine_B))) / float(np.max(np.abs(W[k]))), 1)
    cl = np.linalg.eigvals(lin.A - B @ K @ T)
    out["nf_max_re"] = f"{np.max(cl.real):.4f}"
    out["nf_second_re"] = f"{np.sort(cl.real)[-2]:.3f}"
    return out


@group("output")
def _output():
    """Output feedback on chow-kokotovic-output with the defaults (run_output_learning), and its quick run."""
    from sptoolbox.experiment import run_output_learning
    from sptoolbox.models import load_model

    run = run_output_learning(load_model("chow-kokotovic-output"))
    o = run.observer
    poles = sorted(np.asarray(o["poles"], float).tolist(), key=lambda p: -p[0])
    return {
        "K": vec(run.learner.K_, 4),
        "K_rel": pct(run.K_rel_gap, 2),
        "rms_slow": f"{o['rms_error_slow']:.3g}",
        "rms_slow_rel": pct(o["rms_error_slow_relative"], 1),
        "max_slow": f"{o['max_error_slow']:.3f}",
        "law": f"{o['predicted_rms_error_slow']:#.2g}",
        "y_rms": f"{o['rms_error_slow'] / o['rms_error_slow_relative']:.2g}",
        "max_real_pole": f"{run.to_dict()['certificate']['max_real_pole']:.3f}",
        "poles": ", ".join(f"{p[0]:.1f}" + (f" ± {abs(p[1]):.1f}j" if p[1] > 0 else "")
                           for p in poles if p[1] >= 0),
        **_observer_loop(run),
        **_network_observer_loop(),
    }


def _observer_loop(run: Any) -> dict[str, str]:
    """The learned gain with the observer in the loop (run.closed_loop), and where its extra cost comes from."""
    from scipy.integrate import cumulative_trapezoid

    from sptoolbox.experiment import simulate_observer_loop

    loop = run.closed_loop
    s, d = run.plant.system, run.plant.design
    T = s.T

    def stage(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        y = x @ T.T
        return np.einsum("ij,jk,ik->i", y, d.Q, y) + np.einsum("ij,jk,ik->i", u, d.R, u)

    # The cost excess of the observer loop over the true-state loop, accumulated in time (trapezoid on the grid).
    excess = cumulative_trapezoid(stage(loop.x, loop.u) - stage(loop.x_state_feedback, loop.u_state_feedback),
                                  loop.t, initial=0.0)
    early = excess[np.searchsorted(loop.t, 0.2)] / excess[-1]
    late = loop.t >= run.discard
    err_late = float(np.sqrt(np.mean(np.sum(((loop.x - loop.x_hat)[late] @ T.T) ** 2, axis=1))))
    y_rms = float(np.sqrt(np.mean(np.sum((loop.x_state_feedback @ T.T) ** 2, axis=1))))
    full = s.full()
    learned = simulate_observer_loop(full.A, full.B, T, run.learner.K_, d.Q, d.R, run.learner.observer_, d.x0,
                                     horizon=loop.horizon, start="learned")
    return {
        "loop_J": f"{loop.J:.4g}",
        "loop_J_sf": f"{loop.J_state_feedback:.4g}",
        "loop_J_gap": pct(loop.J / loop.J_state_feedback - 1, 1),
        "loop_J_gap_learned": pct(learned.J / learned.J_state_feedback - 1, 1),
        "loop_excess_early": pct(early, 0),
        "loop_rms_gap": f"{loop.rms_gap:.2g}",
        "loop_rms_gap_rel": pct(loop.rms_gap / y_rms, 1),
        "loop_y_rms": f"{y_rms:.2g}",
        "loop_err_late": f"{err_late:.1g}",
        "loop_horizon": f"{loop.horizon:g} s",
        "loop_decay": sci(loop.decay, 1),
    }


def _network_observer_loop() -> dict[str, str]:
    """The network loop: `sptoolbox learn network25 --learner output` (the reduced design), key closed_loop."""
    import re

    import scipy.linalg

    from sptoolbox.models import load_model

    d = cli_json("learn", "network25", "--learner", "output")
    c = d["closed_loop"]
    # The RMS of |T x| of the true-state loop over the same grid (its own x0 and gain; matrix exponentials).
    net = load_model("network25").network
    A, B, T = net.full().A, net.full().B @ net.M, net.T
    Acl = A - B @ np.asarray(d["K"]) @ T
    t = np.linspace(0.0, c["horizon"], int(round(c["horizon"] / 0.01)) + 1)
    y = np.array([T @ scipy.linalg.expm(Acl * ti) @ np.asarray(c["x0"]) for ti in t])
    y_rms = float(np.sqrt(np.mean(np.sum(y**2, axis=1))))
    return {
        "net_K_rel": pct(d["gap"]["K_rel"], 2),
        "net_max_real_pole": f"{d['certificate']['max_real_pole']:.3f}",
        "net_loop_states": re.search(r"(\d+) states", c["method"]).group(1),
        "net_loop_J": f"{c['J']:.4g}",
        "net_loop_J_sf": f"{c['J_state_feedback']:.4g}",
        "net_loop_J_gap": pct(c["J_rel_gap"], 1),
        "net_loop_rms_gap": f"{c['rms_gap']:.2g}",
        "net_loop_rms_gap_rel": pct(c["rms_gap"] / y_rms, 1),
        "net_loop_y_rms": f"{y_rms:.2g}",
        "net_loop_horizon": f"{c['horizon']:g} s",
        "net_loop_decay": sci(c["decay"], 1),
    }


@group("output_tuning")
def _output_tuning():
    """The rows of examples/output_feedback_tuning.py (full mode): RMS slow error, relative, error law, K gap."""
    import runpy

    ns = runpy.run_path(str(ROOT / "examples" / "output_feedback_tuning.py"), run_name="docs_numbers")
    res = ns["study"]()
    ids = {"informed (default)": "informed", "slow rows 50 % off": "slow50", "fast rows 5 % off": "fast5",
           "fast rows 20 % off": "fast20", "B_hat 20 % off": "bhat20", "B unknown": "b_unknown",
           "paper (all 20 %, B unknown)": "paper", "measurement 0.01": "g_slow", "measurement 0.0001": "g_default",
           "measurement 1e-06": "g_fast", "eta1 1, eta2 0.01, G slow": "eta1_1", "eta1 10, eta2 0.1, G slow": "eta1_10",
           "eta1 100, eta2 1, G slow": "eta1_100", "eta1 1000, eta2 10, G slow": "eta1_1000",
           "eta1 1000, eta2 10, G default": "eta1_1000_gdefault"}
    out = {}
    for rows in res.values():
        for label, _, r in rows:
            key = ids[label]
            if key in ("informed", "g_default"):
                continue  # the default run: the output group's rms_slow, rms_slow_rel, law, K_rel
            out[f"{key}_rms"] = f"{r['rms']:#.3g}"
            out[f"{key}_rel"] = f"{100 * r['rel']:.1f} %" if r["rel"] < 0.1 else f"{100 * r['rel']:.0f} %"
            out[f"{key}_law"] = f"{r['predicted']:#.2g}" if r["predicted"] < 0.01 else f"{r['predicted']:#.3g}"
            out[f"{key}_K"] = "failed" if r["status"] == "failed" else pct(r["K_gap"], 2)
    # Observer poles (eigenvalues of A_hat - G C) of the slow and the fast G; they do not depend on the data.
    from sptoolbox.experiment import LearningSettings, ObserverSettings, run_output_learning
    from sptoolbox.models import load_model

    for key, m in (("g_slow", 1e-2), ("g_fast", 1e-6)):
        run = run_output_learning(load_model("chow-kokotovic-output"), LearningSettings(n_intervals=300),
                                  ObserverSettings(measurement=m))
        re_ = sorted(p[0] for p in run.observer["poles"])          # most negative first
        out[f"{key}_poles"] = f"{re_[-1]:.2g} ... {re_[0]:.0f}"
        if key == "g_fast":
            out["g_fast_fastest"] = f"{re_[0]:.0f}"
    # The paper's prior with 300 intervals learns, far from Kbar:
    d = cli_json("learn", "chow-kokotovic-output", "--learner", "output", "--prior", "paper", "--samples", "300")
    out["paper_300_K"] = pct(d["gap"]["K_rel"], 0)
    return out


@functools.cache
def _table_2_result():
    """One paper.table_2() for both of its groups (about two minutes: the shaped full design observes 240 s)."""
    from sptoolbox import paper

    return paper.table_2()


@group("table_2")
def _table_2():
    """paper.table_2(): the network output-feedback designs (deterministic columns)."""
    t = _table_2_result()
    f, r, sh = t["full"], t["reduced"], t["full_shaped"]
    d = f["diagnosis"] or {}
    out = {
        "full_status": f["status"],
        "full_rms": f"{f['rms_error_signal']:.3g}",
        "full_rms_rel": pct(f["rms_error_signal_relative"], 0),
        "reduced_K_rel": pct(r["K_rel_gap"], 2),
        "reduced_rms": f"{r['rms_error_signal']:.2g}",
        "reduced_rms_rel": pct(r["rms_error_signal_relative"], 1),
    }
    if d:  # why the full design failed, measured on its own record (paper._section7._estimate_diagnosis)
        out.update({
            "full_true_state_K_rel": f"{d['true_state_K_rel_gap']:.1e}",
            "full_condition": f"{d['true_state_condition']:.1e}",
            "full_P0_min_est": f"{d['P0_min_eig_estimate']:.3g}",
            "full_P0_min_true": f"{d['P0_min_eig_true']:.2g}",
            "full_tolerated_rel": pct(d["tolerated_error_relative"], 3),
            "full_tolerance_factor": f"{d['error_relative'] / d['tolerated_error_relative']:.0f}",
        })
    out["shaped_status"] = sh["status"]
    if sh["status"] == "ok":  # the full design with shaped exploration (within_cluster_gain)
        loop = sh["closed_loop"]
        out.update({
            "shaped_gain": f"{sh['within_cluster_gain']:g}",
            "shaped_intervals": f"{sh['n_intervals']:,}",
            "shaped_exploration": f"{sh['exploration_time_s']:.0f} s",
            "shaped_K_rel": pct(sh["K_rel_gap"], 0),
            "shaped_J_ratio": f"{sh['J_ratio']:.3f}",
            "shaped_condition": f"{sh['condition']:.1e}",
            "shaped_rms_rel": pct(sh["rms_error_signal_relative"], 0),
            "shaped_loop": "stable" if loop["stable"] else "NOT stable",
            "shaped_loop_J_gap": pct(loop["J_rel_gap"], 1),
            "shaped_trustworthy": "yes" if sh["trustworthy"] else "no",
            "shaped_jackknife_blocks": str(sh["uncertainty"]["n_blocks"]),
            "shaped_jackknife_K_rel": ("a refit failed" if sh["uncertainty"]["failed"] else
                                       pct(sh["uncertainty"]["K_rel"], 0)),
        })
    loop = r["closed_loop"]
    out.update({"reduced_loop": "stable" if loop["stable"] else "NOT stable",
                "reduced_loop_J_gap": pct(loop["J_rel_gap"], 1)})
    return out


@group("table_1")
def _table_1():
    """Table 1's minimum learning times: unknowns (n(n+1)/2 + n m, P symmetric) times T = 0.01 s, network25."""
    from sptoolbox.experiment import n_unknowns
    from sptoolbox.models import load_model

    net = load_model("network25").network
    n, m, r = net.n_states, net.n_inputs, net.n_slow
    full, red = n_unknowns(n, m), n_unknowns(r, net.n_reduced_inputs)
    return {"min_time_full": f"{full * 0.01:.1f} s", "min_time_reduced": f"{red * 0.01:.1f} s"}


@group("table_1_cpu", machine=True)
def _table_1_cpu():
    """paper.table_1(): CPU seconds (simulate + learn, one run) of the full-state and reduced designs."""
    from sptoolbox import paper

    t = paper.table_1()
    f, r = t["full"]["cpu_s"], t["reduced"]["cpu_s"]
    return {"full": f"{f:#.2g} s", "reduced": f"{r:#.2g} s", "ratio": f"{f / r:.0f}x"}


@group("atlas")
def _atlas():
    """The failure-mode atlas of the paper plant at its default grid (sptoolbox.study.atlas; about 10 s serially)."""
    from sptoolbox.models import load_model
    from sptoolbox.study import atlas

    r = atlas(load_model("chow-kokotovic"))
    cells = r.cells
    by_class: dict[str, int] = {}
    for c in cells:
        by_class[c["class"]] = by_class.get(c["class"], 0) + 1
    accurate_tops = sorted({c["band_ratio"] for c in cells if c["class"] == "accurate"})
    refs, d = r.references, r.default_cell
    at = {(c["band_ratio"], c["intervals"]): c for c in cells}
    return {
        "fast_bandwidth": f"{r.fast_bandwidth:.3g} rad/s",
        "tolerance": pct(r.tolerance, 2),
        "n_cells": str(len(cells)),
        "n_accurate": str(by_class.get("accurate", 0)),
        "n_biased": str(by_class.get("biased", 0)),
        "n_failed": str(len(cells) - by_class.get("accurate", 0) - by_class.get("biased", 0)),
        "accurate_top_max": f"{max(accurate_tops):g}" if accurate_tops else "none",
        "default_class": d["class"],
        "default_K_rel": pct2(d["K_rel_median"]),
        "K_exact_rel": pct2(refs["K_exact_rel"]),
        "K_full_slow_rel": pct2(refs["K_full_slow_rel"]),
        "default_vs_K_exact": pct2(refs["default_vs_K_exact"]),
        "K_low_rel": pct2(refs["K_low_frequency_rel"]),
        "default_vs_K_low": pct2(refs["default_vs_K_low_frequency"]),
        "default_vs_K_full_slow": pct2(refs["default_vs_K_full_slow"]),
        "cell_0_5_2000": pct2(at[(0.5, 2000)]["K_rel_median"]),
        "cell_1_2000": pct2(at[(1.0, 2000)]["K_rel_median"]),
        "cell_0_05_100": pct2(at[(0.05, 100)]["K_rel_median"]),
        "cell_0_05_100_class": at[(0.05, 100)]["class"],
    }


@group("teaching")
def _teaching():
    """The exercises of docs/teaching.md: the minimum learning time on network25 (central design), eps* of the
    certificates notebook's 1 + 1 plant against the gain's scale, the notebooks' default cells."""
    import re

    from sptoolbox.certify import eps_star
    from sptoolbox.errors import RankError
    from sptoolbox.experiment import LearningSettings, run_network_learning
    from sptoolbox.models import SingularlyPerturbedSystem, load_model
    from sptoolbox.reference import slow_lqr

    net = load_model("network25")
    out = {}
    for key, n, band in (("default_75", 75, None), ("fast_75", 75, (10.0, 100.0)), ("fast_40", 40, (10.0, 100.0))):
        try:
            run = run_network_learning(net, "central", LearningSettings(n_intervals=n, band=band,
                                                                         uncertainty_blocks=None))
            out[f"{key}_result"] = f"{pct2(run.K_rel_gap)} from Kbar"
        except RankError as exc:
            rank = re.search(r"numerical rank (\d+) of the (\d+)", str(exc))
            out[f"{key}_result"] = f"rank {rank.group(1)} of {rank.group(2)}"
        if band is None:
            band = run_network_learning(net, "central", LearningSettings(uncertainty_blocks=None)).settings.band
            out["default_band"] = f"{band[0]:.2g} to {band[1]:.3g} rad/s"
    out["fast_bandwidth"] = f"{net.network.fast_bandwidth:.3g} rad/s"

    def m(v):
        return np.array([[float(v)]])

    one = SingularlyPerturbedSystem(A11=m(3), A12=m(2), A21=m(2), A22=m(-1), B1=m(0), B2=m(2), eps=0.1)
    Kbar = slow_lqr(one, np.eye(1), np.eye(1)).K
    out["one_Kbar"] = f"{Kbar.item():.4f}"
    stars = {c: eps_star(one, c * Kbar).value for c in (0.5, 1.0, 2.0, 5.0)}
    out["one_eps_star_scales"] = ", ".join(f"{v:.4g}" for v in stars.values())
    out["one_eps_star_scale_0_4"] = f"{eps_star(one, 0.4 * Kbar).value:g}"
    # Notebook 2 with the band moved to 50 rad/s (the screenshot of docs/teaching.md), seed 0
    from sptoolbox.study import atlas_floor, classify_run

    plant = load_model("chow-kokotovic")
    d = plant.design
    cell = classify_run(plant, LearningSettings(band=(5.0, 50.0), uncertainty_blocks=None),
                        Kbar=slow_lqr(plant.system, d.Q, d.R).K, tolerance=atlas_floor(plant).tolerance)
    out["band_50_class"] = cell["class"]
    out["band_50_K_rel"] = pct2(cell["K_rel"])
    return out


@group("notebooks_time", machine=True)
def _notebooks_time():
    """Each teaching notebook run as a script in quick mode (python FILE, SPTOOLBOX_QUICK=1): median of 3."""
    import os
    import subprocess
    import sys
    import time

    root = Path(__file__).resolve().parents[2]
    env = dict(os.environ, SPTOOLBOX_QUICK="1", MPLBACKEND="Agg", PYTHONPATH=str(root))
    out = {}
    for path in sorted((root / "examples" / "notebooks").glob("[0-9]*.py")):
        times = []
        for _ in range(3):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, str(path)], env=env, check=True, capture_output=True)
            times.append(time.perf_counter() - t0)
        out[f"nb{path.stem[:2]}"] = f"{float(np.median(times)):.1f} s"
    out["load"] = f"{os.getloadavg()[0]:.1f}"
    return out


@group("table_2_seeds")
def _table_2_seeds():
    """How often Table 2's shaped full design learns: seeds 0-4 with table_2's gain and record (about 4 minutes)."""
    from sptoolbox.errors import SptoolboxError
    from sptoolbox.experiment import LearningSettings, run_network_output_learning
    from sptoolbox.experiment._output import SHAPED_FULL_GAIN, SHAPED_FULL_INTERVALS
    from sptoolbox.models import load_model

    plant = load_model("network25")
    learned, failed, stable_loops = [], [], 0
    for seed in range(5):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # (a jackknife warning is the table's business, not this count's)
                run = run_network_output_learning(plant, "full", LearningSettings(n_intervals=SHAPED_FULL_INTERVALS,
                                                                                  seed=seed),
                                                  within_cluster_gain=SHAPED_FULL_GAIN)
        except SptoolboxError:
            failed.append(seed)
            continue
        learned.append(seed)
        stable_loops += bool(run.stable and run.closed_loop is not None and run.closed_loop.stable)
    return {"learned": f"{len(learned)} of 5", "learned_seeds": ", ".join(map(str, learned)) or "none",
            "failed_seeds": ", ".join(map(str, failed)) or "none", "stable_loops": f"{stable_loops} of {len(learned)}"}


@group("table_2_cpu", machine=True)
def _table_2_cpu():
    """paper.table_2(): CPU seconds (simulate + observe + learn, one run) of the two output-feedback designs."""
    t = _table_2_result()
    shaped = t["full_shaped"]["cpu_s"]
    return {"full": f"{t['full']['cpu_s']:.2g} s", "reduced": f"{t['reduced']['cpu_s']:.2g} s",
            "shaped": "-" if shaped is None else f"{shaped:.2g} s"}


@group("network25")
def _network25():
    """network25: eps estimates, centralized slow poles, decentralized gains (Section 7.2, 0.2 s and 20 s)."""
    from sptoolbox import paper
    from sptoolbox.models import load_model
    from sptoolbox.reference import central_reference

    plant = load_model("network25")
    net = plant.network
    poles = sorted(float(p.real) for p in central_reference(net, plant.design.Q, plant.design.R).poles)
    poles1000 = sorted(float(p.real) for p in central_reference(net, 1000.0 * np.eye(5), plant.design.R).poles)
    from sptoolbox.reference import decentral_gain_cost, reduced_gain_cost

    d = plant.design
    J_dec = decentral_gain_cost(net, [np.array([[np.sqrt(10.0)]])] * 5, list(d.Q_cluster), list(d.R_cluster)).J
    J_agg = reduced_gain_cost(net, central_reference(net, d.Q, d.R).K, d.Q, d.R)
    s02 = paper.section_7_2(n_intervals=20)
    s20 = paper.section_7_2()
    return {
        "eps_coupling": f"{net.eps_coupling:.4f}",
        "eps_spectral": f"{net.eps_spectral:.4f}",
        "central_poles": ", ".join(f"{p:.3f}" for p in poles),
        "central_poles_range": f"{poles[0]:.3f} ... {poles[-1]:.3f}",
        "central_poles_q1000": f"{np.mean(poles1000):.1f}",
        "decentral_K_02": vecg(s02["K_alpha"], 4),
        "decentral_K_02_range": rng(s02["K_alpha"], 2),
        "decentral_K_02_vs_structured": pct(s02["K_rel_gap_structured"], 1),
        "decentral_K_20": vecg(s20["K_alpha"], 4),
        "decentral_K_20_range": rng(s20["K_alpha"], 2),
        "decentral_K_20_below_sqrt10": (f"{100 * (1 - max(s20['K_alpha']) / np.sqrt(10)):.1f}-"
                                        f"{100 * (1 - min(s20['K_alpha']) / np.sqrt(10)):.1f} %"),
        "decentral_K_20_vs_structured": pct(s20["K_rel_gap_structured"], 1),
        "structured_K_range": rng(s20["K_alpha_structured"], 2),
        "structured_K": ", ".join(f"{k:.4f}" for k in s20["K_alpha_structured"]),
        **{f"structured_K_c{i}": f"{k:.3f}" for i, k in enumerate(s20["K_alpha_structured"])},
        **{f"decentral_K_20_c{i}": f"{k:.3f}" for i, k in enumerate(s20["K_alpha"])},
        "decentral_K_20_vs_structured_max": pct(np.max(np.abs(np.subtract(s20["K_alpha"], s20["K_alpha_structured"]))
                                                       / np.asarray(s20["K_alpha_structured"])), 1),
        "J_decoupled": f"{J_dec:.6f}",
        "J_structured": f"{s20['J_structured']:.6f}",
        "J_structured_saving": pct((J_dec - s20["J_structured"]) / J_dec, 2),
        "J_aggregate": f"{J_agg:.6f}",
        "J_alpha_02": vec(s02["J_alpha_inferred_x0"], 3),
        # `sptoolbox learn network25 --learner central|full` with the CLI defaults (2,000 intervals).
        "central_K_rel": sci(cli_json("learn", "network25", "--learner", "central")["gap"]["K_rel"], 2),
        "full_K_rel": sci(cli_json("learn", "network25", "--learner", "full")["gap"]["K_rel"], 2),
        # The same learner on the decoupled clusters, whose ideal gain is sqrt(10): the largest deviation.
        "decoupled_K_error": sci(max(abs(k - np.sqrt(10.0)) for k in s02["K_alpha_decoupled"]), 1),
    }


@group("examples")
def _examples():
    """Numbers the example scripts print that docs/examples.md quotes (full mode unless named quick)."""
    from sptoolbox.certify import certify
    from sptoolbox.experiment import LearningSettings, run_learning
    from sptoolbox.models import parse_model

    spec = {"kind": "singularly_perturbed", "name": "lag-double-integrator", "eps": 0.1,
            "A11": [[0.0, 1.0], [0.0, 0.0]], "A12": [[0.0], [1.0]], "A21": [[0.0, 0.0]], "A22": [[-1.0]],
            "B1": [[0.0], [0.0]], "B2": [[1.0]],
            "design": {"Q": [[1.0, 0.0], [0.0, 1.0]], "R": [[1.0]], "x0": [1.0, 0.0, 0.0], "K0": [[1.0, 2.0]]}}
    plant = parse_model(spec)
    run = run_learning(plant, "slow", LearningSettings(n_intervals=2000))  # as examples/certify_learned_gain.py
    cert = certify(plant, run.learner.K_)
    quick = run_learning(plant, "slow", LearningSettings(n_intervals=300))
    return {
        "certify_K": vec(run.learner.K_, 4),
        "certify_K_rel": pct(run.K_rel_gap, 2),
        "certify_eps_star": f"{cert.eps_star:.4g}",
        "certify_eps_bar": f"{cert.eps_bar_lmi:.4g}",
        "certify_khalil": f"{cert.eps_khalil:.2f}",
        "certify_quick_K_rel": pct(quick.K_rel_gap, 0),
    }


@group("gap")
def _gap():
    """The 20-seed eps sweep of docs/gap.md (rows identical on every executor, so deterministic)."""
    from sptoolbox.study import eps_sweep, open_executor

    with open_executor(workers=2) as ex:
        res = eps_sweep("chow-kokotovic", [0.1, 0.03, 0.01, 0.003, 0.001], seeds=20, z_weight=1.0, executor=ex)
    k, j = res.slopes["K_learned"], res.slopes["J_slow_on_full"]
    failed = sum(1 for r in res.rows if r["eps"] == 0.1 and r["status"] == "failed")
    return {
        "K_learned_slope": f"{k.slope:.3f}",
        "K_learned_ci_low": f"{k.ci_low:.3f}",
        "K_learned_ci_high": f"{k.ci_high:.3f}",
        "K_learned_n": str(k.n),
        "J_slow_on_full_slope": f"{j.slope:.3f}",
        "failed_eps0_1": str(failed),
    }


# ----------------------------------------------------------------------------------------------- machine groups
@group("reproduce_time", machine=True)
def _reproduce_time():
    """Wall clock of `sptoolbox reproduce` (full and --quick) and its computation (sum of `seconds`)."""
    out = {}
    for name, extra in (("full", []), ("quick", ["--quick"])):
        folder = os.path.join(tempfile.mkdtemp(), "rep")
        t0 = time.perf_counter()
        d = cli_json("reproduce", "--out", folder, *extra)
        out[f"{name}_wall_s"] = f"{time.perf_counter() - t0:.0f} s"
        out[f"{name}_compute_s"] = f"{sum(d['seconds'].values()):.2g} s"
        out[f"{name}_table_2_s"] = f"{d['seconds']['table_2']:.2g} s"
        if name == "full":
            out["table_1_s"] = f"{d['seconds']['table_1']:.2g} s"
    out["load"] = f"{os.getloadavg()[0]:.1f}"
    return out


@group("large_networks")
def _large_networks() -> dict[str, str]:
    """The bench suite's 1,000- and 10,000-agent networks (benchmarks/large_networks.py): eps and edges."""
    sys.path.insert(0, str(ROOT))
    try:
        from benchmarks.large_networks import network1000_plant, network10000_plant
    finally:
        sys.path.remove(str(ROOT))
    n1, n2 = network1000_plant().network, network10000_plant().network
    return {
        "eps1000": sci(n1.eps_coupling, 2),
        "eps10000": sci(n2.eps_coupling, 2),
        "edges10000": f"{n2.n_edges:,}",
    }


@group("atlas_time", machine=True)
def _atlas_time() -> dict[str, str]:
    """`sptoolbox bench --case atlas_paper_plant gap_eps_sweep_20_seeds --repeats 3`: the atlas against the gap sweep
    (the baseline of the same run, on the same two worker processes), idle and beside a concurrent atlas."""
    import json
    import subprocess

    cmd = [sys.executable, "-m", "sptoolbox.cli", "bench", "--case", "atlas_paper_plant", "gap_eps_sweep_20_seeds",
           "--repeats", "3", "--json"]
    out: dict[str, str] = {}
    for label in ("idle", "loaded"):
        load = None
        if label == "loaded":  # a second atlas on both cores for the whole measurement
            load = subprocess.Popen([sys.executable, "-c", "from sptoolbox.models import load_model\n"
                                     "from sptoolbox.study import atlas, open_executor\n"
                                     "with open_executor(workers=2) as ex:\n"
                                     "    [atlas(load_model('chow-kokotovic'), executor=ex) for _ in range(20)]"],
                                    cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            d = json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True, cwd=ROOT).stdout)
        finally:
            if load is not None:
                load.kill()
        a, g = d["atlas_paper_plant"]["total_s"], d["gap_eps_sweep_20_seeds"]["total_s"]
        out[f"{label}_atlas_s"] = f"{a:.3g} s"
        out[f"{label}_gap_s"] = f"{g:.3g} s"
        out[f"{label}_ratio"] = f"{a / g:.2f}"
        out[f"{label}_load"] = f"{d['atlas_paper_plant']['load_avg'][0]:.1f}"
    return out


@group("bench", machine=True)
def _bench() -> dict[str, str]:
    """`sptoolbox bench --repeats 3 --blas-threads 1 --json`, the whole suite: docs/benchmarks.md's latest run."""
    import json
    import subprocess

    def t3(x: Any) -> str:
        """3 significant digits, trailing zeros kept (``0.0900``, ``12.7``); ``-`` for a phase the case lacks."""
        return "-" if x is None else f"{float(x):#.3g}".rstrip(".")

    def count(x: Any) -> str:
        return "-" if x is None else str(int(x))

    def e2(x: Any) -> str:
        return "-" if x is None else f"{float(x):.2e}"

    formats = {"simulate_s": t3, "learn_s": t3, "certify_s": t3, "total_s": t3, "rel_error": e2,
               "samples": count, "unknowns": count, "peak_mb": t3}
    # A fresh process: --blas-threads must be set before numpy loads.
    cmd = [sys.executable, "-m", "sptoolbox.cli", "bench", "--repeats", "3", "--blas-threads", "1", "--json"]
    start = datetime.datetime.now(datetime.UTC)
    d = json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True, cwd=ROOT).stdout)
    end = datetime.datetime.now(datetime.UTC)
    out = {"date": f"{start:%Y-%m-%d %H:%M}-{end:%H:%M} UTC"}
    loads = []
    for name, c in d.items():
        if c.get("skipped") or c.get("error"):
            raise RuntimeError(f"bench case {name} did not run: {c.get('skipped') or c.get('error')}")
        key = name.replace("-", "_")
        for metric, fmt in formats.items():
            out[f"{key}__{metric}"] = fmt(c[metric])
        out[f"target__{key}"] = {True: "met", False: "missed", None: "no target"}[c["met"]]
        if c.get("load_avg"):
            loads.append(c["load_avg"][0])
        if c.get("speedup_vs"):
            for phase in ("learn", "simulate", "total"):
                out[f"{key}__speedup_{phase}"] = f"{c[f'speedup_{phase}']:.1f}x"
    out["network10000_decentral__rss_peak_mb"] = f"{d['network10000_decentral']['rss_peak_mb']:.0f}"
    lo, hi = (min(loads), max(loads)) if loads else (os.getloadavg()[0],) * 2
    out["load"] = f"{lo:.1f}" if f"{lo:.1f}" == f"{hi:.1f}" else f"{lo:.1f}-{hi:.1f}"
    return out


@group("rank")
def _rank() -> dict[str, str]:
    """network25, full-state data (1,900 intervals of 0.01 s under u = -0.5 x + e(t)): rank of [I_xx, I_xu]."""
    from sptoolbox.learn import build_data_matrices
    from sptoolbox.models import load_model
    from sptoolbox.sim import design_exploration, simulate

    net = load_model("network25").network
    full = net.full()
    x0 = np.random.default_rng(0).normal(size=net.n_states)
    out = {}
    for key, hi, per_input in (("band5", 5.0, 8), ("band30", 30.0, 8), ("band100", 100.0, 20)):
        e = design_exploration(net.n_inputs, band=(0.5, hi), n_per_input=per_input, seed=0)
        tr = simulate(full, e, n_intervals=1900, interval=0.01, substeps=10, K0=0.5 * np.eye(net.n_states),
                      x0=x0, measure="full")
        data = build_data_matrices(tr.t, tr.x, tr.u, interval=0.01, check_rank=False, signal_name="x")
        out[key] = str(data.rank)
    return out


# ------------------------------------------------------------------------------------------------------- file I/O


def _load() -> dict[str, Any]:
    import yaml

    if not OUT.exists():
        return {}
    with OUT.open(encoding="utf-8") as f:
        return yaml.safe_load(f) or {}


def _write(data: dict[str, Any]) -> None:
    import yaml

    header = ("# Generated by docs/_data/measure.py: do not edit by hand; re-run the script.\n"
              "# The pages quote these as {{ num.GROUP.KEY }}.\n")
    text = header + yaml.safe_dump(data, sort_keys=True, allow_unicode=True, width=1000)
    # Atomic: a failed or interrupted run leaves the old file whole.
    fd, tmp = tempfile.mkstemp(dir=OUT.parent, prefix=".numbers.", suffix=".yml")
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, OUT)


def measure(names: list[str]) -> dict[str, dict[str, str]]:
    """Run the named groups and return ``{group: {key: text}}``, with each group's time on stderr."""
    results = {}
    for name in names:
        fn, _ = GROUPS[name]
        t0 = time.perf_counter()
        values = fn()
        bad = {k: v for k, v in values.items() if not isinstance(v, str)}
        if bad:
            raise TypeError(f"group {name!r} returned non-string values {bad}: format them in the group")
        results[name] = values
        print(f"measured {name}: {len(values)} numbers in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return results


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python docs/_data/measure.py", description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare with the file instead of writing it")
    parser.add_argument("--only", nargs="+", metavar="GROUP", help="measure only these groups")
    parser.add_argument("--machine", action="store_true", help="also re-measure the machine-dependent groups")
    parser.add_argument("--list", action="store_true", help="list the groups and exit")
    args = parser.parse_args(argv)
    if args.list:
        for name, (fn, machine) in GROUPS.items():
            doc = (fn.__doc__ or "").strip().splitlines()[0] if fn.__doc__ else ""
            print(f"{name:24s} {'machine' if machine else 'deterministic':13s} {doc}")
        return 0
    unknown = sorted(set(args.only or []) - set(GROUPS))
    if unknown:
        parser.error(f"unknown group(s) {', '.join(unknown)}; expected some of {', '.join(GROUPS)}")
    names = args.only or [n for n, (_, machine) in GROUPS.items() if args.machine or not machine]
    fresh = measure(names)
    old = _load()
    if args.check:
        diffs = [f"num.{g}.{k}: file has {old.get(g, {}).get(k)!r}, measured {v!r}"
                 for g, values in fresh.items() for k, v in values.items() if old.get(g, {}).get(k) != v]
        diffs += [f"num.{g}.{k}: in the file but no longer measured"
                  for g in fresh for k in old.get(g, {}) if k not in fresh[g]]
        for line in diffs:
            print(line, file=sys.stderr)
        print(f"{len(diffs)} number(s) differ from docs/_data/numbers.yml" if diffs else "numbers.yml is current")
        return 1 if diffs else 0
    # Groups not re-measured this time are kept; groups that no longer exist are dropped.
    data = {g: v for g, v in old.items() if g in GROUPS}
    data.update(fresh)
    stamp = dict(old.get("_measured", {}))
    if any(GROUPS[n][1] for n in names):
        stamp["machine"] = f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores"
        stamp["machine_date"] = datetime.date.today().isoformat()
    data["_measured"] = stamp
    _write(data)
    print(f"wrote {OUT} ({sum(len(v) for g, v in data.items() if g != '_measured')} numbers)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
