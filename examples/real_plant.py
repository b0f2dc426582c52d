"""Learning on a real plant (docs/real-plants.md): the Kundur two-area system, with the toolbox's defaults.

Writes three figures into the folder OUT (default ./real_plant):

* ``modes.png``: the full plant's eigenvalues split into slow and fast (the slow states are the areas' centre-of-
  inertia angles and speeds), with the default exploration band and the slowest fast decay 10 / discard marked;
  beside it each mode's decay rate against its modulus, which is why the discard follows |Re lambda|.
* ``convergence.png``: the learned K_k against Kbar over the Kleinman iterations, on the Kundur system and on the
  three-area system (``examples/plants/three_area.json``), with each run's block-jackknife uncertainty K_rel.
* ``band.png``: the top of the exploration band against the gap ||K - Kbar|| / ||Kbar|| for seeds 0-3 (300 s
  of learning data after the default discard), with each run's K_rel beside its true gap.

    python examples/real_plant.py [OUT] [--force]       (SPTOOLBOX_QUICK=1: three band tops, seed 0, 60 s)
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from sptoolbox.errors import SptoolboxError
from sptoolbox.experiment import LearningSettings, run_learning
from sptoolbox.models import load_model
from sptoolbox.report import save_figure, script_arguments
from sptoolbox.report._figures import _pyplot  # the report package's matplotlib (Agg), as the other examples use

PLANTS = Path(__file__).resolve().parent / "plants"
THRESHOLD = 0.03  # UncertaintyWarning above 3 % (docs/theory/algorithm-1.md#uncertainty)


def split_eigenvalues(system):
    """The full plant's eigenvalues, the slow ones first: those nearest the slow model's (r of them)."""
    lam = np.linalg.eigvals(system.full().A)
    slow_model = np.linalg.eigvals(system.slow().A)
    slow_idx: list[int] = []
    for mu in slow_model:
        free = [i for i in range(lam.size) if i not in slow_idx]
        slow_idx.append(min(free, key=lambda i: abs(lam[i] - mu)))
    fast_idx = [i for i in range(lam.size) if i not in slow_idx]
    return lam[slow_idx], lam[fast_idx], slow_model


def figure_modes(run, path):
    """Complex plane with the split, the band and the discard; decay rate against modulus."""
    plt = _pyplot()
    s = run.plant.system
    slow, fast, slow_model = split_eigenvalues(s)
    lo, hi = run.settings.band
    decay = 10.0 / run.discard  # the slowest fast decay rate: the discard is ten of its time constants
    w_slow = float(np.max(np.abs(slow_model)))
    w_fast = s.fast_bandwidth
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 5.6), constrained_layout=True)
    for sign in (1, -1):
        ax.axhspan(sign * lo, sign * hi, color="tab:green", alpha=0.15, lw=0,
                   label=f"exploration band {lo:.2f}-{hi:.2f} rad/s" if sign == 1 else None)
    ax.axvline(-decay, color="tab:red", ls=":", lw=1.5,
               label=f"-10 / discard = -{decay:.2f} 1/s (discard {run.discard:.0f} s)")
    ax.plot(slow.real, slow.imag, "o", color="tab:blue", ms=8, label="slow modes (inter-area, COI)")
    ax.plot(fast.real, fast.imag, "s", color="tab:orange", ms=8, label="fast modes (local swings)")
    ax.plot(slow_model.real, slow_model.imag, "+", color="k", ms=11, mew=1.2, label="slow model $A_s$")
    ax.axvline(0.0, color="0.5", lw=0.8)
    ax.set_xlim(-0.65, 0.1)
    ax.set_ylim(-1.25 * np.max(np.abs(fast.imag)), 1.25 * np.max(np.abs(fast.imag)))
    ax.set_xlabel(r"Re $\lambda$ (1/s)")
    ax.set_ylabel(r"Im $\lambda$ (rad/s)")
    ax.set_title(f"{run.plant.name}: eigenvalues of the full plant, eps = {s.eps:.3f}")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), fontsize="small", ncol=2)
    ax.grid(True, alpha=0.3)

    def nonzero(v):
        return v[np.abs(v) > 1e-9]

    bx.axvspan(lo, hi, color="tab:green", alpha=0.15, lw=0, label="exploration band")
    bx.axhline(decay, color="tab:red", ls=":", lw=1.5, label="slowest fast decay = 10 / discard")
    bx.axvline(w_slow, color="tab:blue", ls="--", lw=1, label=rf"$\omega_s$ = {w_slow:.2f} rad/s")
    bx.axvline(w_fast, color="tab:orange", ls="--", lw=1, label=rf"$\omega_f$ = {w_fast:.2f} rad/s")
    bx.axvline(w_fast / 20, color="0.4", ls="-.", lw=1, label=r"$\omega_f / 20$ (top of the old band)")
    bx.axhline(w_fast, color="0.4", ls=(0, (1, 3)), lw=1.2,
               label=rf"decay the old discard assumed ($\omega_f$: 10 / $\omega_f$ = {10 / w_fast:.2f} s)")
    for v, style, label in ((nonzero(slow), dict(marker="o", color="tab:blue"), "slow modes"),
                            (nonzero(fast), dict(marker="s", color="tab:orange"), "fast modes")):
        bx.plot(np.abs(v), np.abs(v.real), ls="none", ms=8, label=label, **style)
    bx.set_xscale("log")
    bx.set_yscale("log")
    bx.set_xlim(0.02, 40)
    bx.set_ylim(0.08, 15)
    bx.set_xticks([0.1, 1, 10], ["0.1", "1", "10"])
    bx.set_yticks([0.1, 1, 10], ["0.1", "1", "10"])
    bx.set_xlabel(r"modulus $|\lambda|$ (rad/s)")
    bx.set_ylabel(r"decay rate $|$Re $\lambda|$ (1/s)")
    bx.set_title("fast by modulus, as slow as the slow modes by decay")
    bx.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), fontsize="small", ncol=2)
    bx.grid(True, which="both", alpha=0.3)
    return save_figure(fig, path)


def gaps_over_iterations(run):
    """``||K_k - Kbar|| / ||Kbar||`` for k = 0 (K0) and every iterate."""
    Kbar = run.reference_K
    gains = [run.learner.K0] + [h.K for h in run.learner.history_]
    return np.array([np.linalg.norm(np.asarray(K) - Kbar) / np.linalg.norm(Kbar) for K in gains])


def figure_convergence(runs, path):
    """Entries of K_k against Kbar (first plant), and the relative gap of K_k for every plant (log scale)."""
    plt = _pyplot()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10.5, 4.4), constrained_layout=True)
    first = runs[0]
    K = np.array([first.learner.K0] + [h.K for h in first.learner.history_])  # (k, m, r)
    k = np.arange(K.shape[0])
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    m, r = K.shape[1:]
    for i in range(m):
        for j in range(r):
            c = colors[(i * r + j) % len(colors)]
            ax.plot(k, K[:, i, j], marker="o", ms=3, lw=1, color=c)
            ax.axhline(first.reference_K[i, j], color=c, ls="--", lw=0.8)
    ax.plot([], [], color="0.3", marker="o", ms=3, lw=1, label=f"learned $K_k$ ({m * r} entries)")
    ax.plot([], [], color="0.3", ls="--", lw=0.8, label=r"$\bar K$ (dashed)")
    ax.set_xlabel("iteration $k$ ($K_0$ the behaviour gain)")
    ax.set_ylabel("entries of $K_k$ (pu per rad, pu per rad/s)")
    ax.set_title(f"{first.plant.name}: Kleinman iterates from data")
    ax.legend(loc="best", fontsize="small")
    ax.grid(True, alpha=0.3)
    for run, c in zip(runs, ("tab:blue", "tab:purple"), strict=False):
        g = gaps_over_iterations(run)
        bx.semilogy(np.arange(g.size), 100 * g, marker="o", color=c,
                    label=f"{run.plant.name}: gap to $\\bar K$ (final {100 * g[-1]:.2f} %)")
        bx.axhline(100 * run.uncertainty.K_rel, color=c, ls=":", lw=1.2,
                   label=f"{run.plant.name}: jackknife $K_{{rel}}$ = {100 * run.uncertainty.K_rel:.2f} %")
    bx.axhline(100 * THRESHOLD, color="tab:red", ls="--", lw=1, label="3 % (warning threshold)")
    bx.set_xlabel("iteration $k$")
    bx.set_ylabel(r"$\|K_k - \bar K\| / \|\bar K\|$ (%)")
    bx.set_title("gap to $\\bar K$ per iteration (defaults, seed 0)")
    bx.legend(loc="upper right", fontsize="x-small")
    bx.grid(True, which="both", alpha=0.3)
    return save_figure(fig, path)


def band_sweep(plant, tops, seeds, n_intervals, interval):
    """Learn with the band ``(top / 10, top)`` for every top and seed; rows (top, seed, gap, K_rel, failure)."""
    rows = []
    for top in tops:
        for seed in seeds:
            settings = LearningSettings(band=(top / 10, top), n_intervals=n_intervals, interval=interval, seed=seed)
            try:
                with warnings.catch_warnings():
                    # The sweep goes where the warnings point (band near the fast modes, ill-conditioned data,
                    # K_rel above 3 %) on purpose and reports gap and K_rel itself.
                    warnings.simplefilter("ignore")
                    run = run_learning(plant, "slow", settings)
                rows.append((top, seed, run.K_rel_gap, run.uncertainty.K_rel, None))
            except SptoolboxError as exc:
                rows.append((top, seed, None, None, type(exc).__name__))
    return rows


def figure_band(plant, rows, default_top, path, record_s):
    """Top of the band against the gap to Kbar and against K_rel, seeds side by side."""
    plt = _pyplot()
    s = plant.system
    w_slow = float(np.max(np.abs(np.linalg.eigvals(s.slow().A))))
    fig, ax = plt.subplots(figsize=(8.4, 6.4), constrained_layout=True)
    seeds = sorted({seed for _, seed, *_ in rows})
    top_y = 150.0  # where a failed run or a failed refit (K_rel = inf) is drawn
    labelled: set[str] = set()

    def once(label):
        if label in labelled:
            return None
        labelled.add(label)
        return label

    for n, seed in enumerate(seeds):
        shift = 1.035 ** (n - (len(seeds) - 1) / 2)  # seeds side by side
        for top, _, gap, k_rel, _failure in (row for row in rows if row[1] == seed):
            x = top * shift
            if gap is None:
                ax.plot(x, top_y, "v", color="k", ms=6, label=once("learning failed (ConvergenceError)"))
                continue
            ax.plot(x, 100 * gap, "o", color="tab:blue", ms=5, label=once(r"gap $\|K - \bar K\| / \|\bar K\|$"))
            if np.isfinite(k_rel):
                ax.plot([x, x], [100 * gap, 100 * k_rel], color="0.6", lw=0.6)  # a run's gap and its K_rel
                ax.plot(x, 100 * k_rel, "x", color="tab:red", ms=6, label=once(r"jackknife $K_{rel}$ (data alone)"))
            else:
                ax.plot(x, top_y, "x", color="tab:red", ms=6, mew=2, label=once(r"$K_{rel}$ = inf (a refit failed)"))
    ax.axhline(100 * THRESHOLD, color="tab:red", ls="--", lw=1, label="3 % (warning threshold)")
    ax.axvline(s.fast_bandwidth / 20, color="0.4", ls="-.", lw=1, label=r"$\omega_f / 20$ (old default top)")
    same = np.isclose(default_top, w_slow, rtol=1e-6)
    ax.axvline(default_top, color="tab:green", lw=1.5,
               label=(rf"default top = $\omega_s$ = {w_slow:.2f} rad/s (slow modes)" if same
                      else f"default top = {default_top:.2f} rad/s"))
    if not same:
        ax.axvline(w_slow, color="tab:blue", ls="--", lw=1, label=rf"$\omega_s$ = {w_slow:.2f} rad/s (slow modes)")
    ax.axvline(s.fast_bandwidth, color="tab:orange", ls="--", lw=1,
               label=rf"$\omega_f$ = {s.fast_bandwidth:.2f} rad/s (fast modes)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    lo, hi = min(r[0] for r in rows) / 1.5, max(r[0] for r in rows) * 1.5
    ticks = [t for t in (0.1, 0.2, 0.5, 1, 2, 5, 10, 20) if lo <= t <= hi]
    ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
    ax.set_yticks([0.1, 1, 10, 100], ["0.1", "1", "10", "100"])
    ax.set_ylim(0.05, 300)
    ax.set_xlabel("top of the exploration band (rad/s; bottom = top / 10)")
    ax.set_ylabel("relative error (%)")
    which = f"seed {seeds[0]}" if len(seeds) == 1 else f"seeds {seeds[0]}-{seeds[-1]}"
    ax.set_title(f"{plant.name}: top of the band against the gap, {which}, {record_s:.0f} s of learning data")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), fontsize="small", ncol=2)
    ax.grid(True, which="both", alpha=0.3)
    return save_figure(fig, path)


def main() -> None:
    args = script_arguments(__doc__, "real_plant")
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    kundur = load_model(str(PLANTS / "kundur_two_area.json"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the three-area split is weak (eps >= 0.5): known, judged below
        three = load_model(str(PLANTS / "three_area.json"))
        runs = [run_learning(kundur), run_learning(three)]  # the defaults, seed 0
    for run in runs:
        print(f"{run.plant.name}: eps = {run.plant.system.eps:.3f}, band {run.settings.band[0]:.2f}-"
              f"{run.settings.band[1]:.2f} rad/s, discard {run.discard:.0f} s, {run.settings.n_intervals} intervals; "
              f"gap to Kbar {100 * run.K_rel_gap:.2f} %, K_rel {100 * run.uncertainty.K_rel:.2f} %, "
              f"stable {run.stable}, {run.learner.n_iter_} iterations")
    print(f"figure: {figure_modes(runs[0], out / 'modes.png')}")
    print(f"figure: {figure_convergence(runs, out / 'convergence.png')}")

    w_slow = float(np.max(np.abs(np.linalg.eigvals(kundur.system.slow().A))))
    w_fast = kundur.system.fast_bandwidth
    if args.quick:
        tops, seeds, n_intervals = [w_fast / 20, w_slow, w_fast], range(1), 600
    else:
        # The tops of docs/theory/algorithm-1.md#plant-modes (w_fast / 20, 1, 2.5, w_slow, 5) and beyond both ends.
        tops = sorted([0.15, 0.22, w_fast / 20, 0.5, 0.7, 1.0, 1.5, 2.5, w_slow, 5.0, w_fast, 10.0, 15.0])
        seeds, n_intervals = range(4), 3000
    interval = 0.1  # exact integrals over 10 substeps: the gains of 0.01 s intervals at a tenth of the cost
    rows = band_sweep(kundur, tops, seeds, n_intervals, interval)
    print("top of band (rad/s) | seed | gap to Kbar | K_rel")
    for top, seed, gap, k_rel, failure in rows:
        text = failure or f"{100 * gap:7.2f} % | {100 * k_rel:6.2f} %"
        print(f"{top:8.3f} | {seed} | {text}")
    print(f"figure: {figure_band(kundur, rows, runs[0].settings.band[1], out / 'band.png', n_intervals * interval)}")


if __name__ == "__main__":
    main()
