"""The log-log figure of an eps sweep: gain gaps and cost gaps against eps, with the fitted slopes."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from ._figures import _pyplot, save_figure

__all__ = ["plot_gap_study"]

# (row column, slope key, label, marker) per panel; the slope key is looked up in slopes, then extra_slopes.
_GAIN_SERIES = (
    ("K_learned_gap", "K_learned", r"learned $\|K_{\mathrm{learned}}(\varepsilon) - \bar K\|_F$", "o"),
    ("K_exact_slow_gap", "K_exact_slow", r"exact slow model $\|K(\varepsilon) - \bar K\|_F$", "s"),
    ("dK_second_order_residual", "dK_second_order", r"after first order $\|K(\varepsilon) - \bar K - dK\|_F$", "^"),
)
_COST_SERIES = (
    ("J_slow_on_full_gap", "J_slow_on_full", r"$|J(\bar K \mathrm{\ on\ full}) - \bar J|$", "s"),
    ("J_learned_gap", "J_learned", r"$|J(K_{\mathrm{learned}} \mathrm{\ on\ full}) - \bar J|$", "o"),
    ("J_composite_gap", "J_composite",
     r"$|J_{\mathrm{composite}} - J_{\mathrm{full\ opt}}|$ ($Q_{\mathrm{full}}$)", "D"),
)


def _slope_text(s: Any) -> str:
    if s is None or s.slope is None:
        return "no fit"
    if s.ci_low is None:
        return f"slope {s.slope:.2f}"
    return f"slope {s.slope:.2f} [{s.ci_low:.2f}, {s.ci_high:.2f}]"


def _draw(ax: Any, result: Any, series: tuple[tuple[str, str, str, str], ...], colors: list[str]) -> None:
    rows = result.rows
    eps = np.array(result.values, dtype=float)
    slopes = {**result.slopes, **result.extra_slopes}
    for k, (col, key, label, marker) in enumerate(series):
        color = colors[k % len(colors)]
        learned = col in ("K_learned_gap", "J_learned_gap")
        pts = [(r["eps"], r.get(col)) for r in rows
               if r.get(col) is not None and (not learned or r["status"] == "ok")]
        pts = [(x, float(y)) for x, y in pts if np.isfinite(float(y)) and float(y) > 0]
        if not pts:
            continue
        slope = slopes.get(key)
        text = f"{label}: {_slope_text(slope)}"
        if learned:
            # Every seed as a faint point, the per-eps mean with its min-max range as an error bar.
            xs, ys = np.array(pts).T
            ax.scatter(xs, ys, s=9, color=color, alpha=0.25, linewidths=0)
            means, lo, hi, xm = [], [], [], []
            for e in eps:
                v = ys[xs == e]
                if v.size:
                    xm.append(e)
                    means.append(v.mean())
                    lo.append(v.mean() - v.min())
                    hi.append(v.max() - v.mean())
            ax.errorbar(xm, means, yerr=[lo, hi], fmt=marker, color=color, ms=5, capsize=3,
                        label=text + f" (mean, min-max over {len(result.seeds)} seeds)")
        else:
            # Open markers drawn on top: a model-based series can lie on the learned one (the cost of the
            # learned gain differs from the cost of Kbar only at second order).
            xs, ys = np.array(sorted(set(pts))).T
            ax.plot(xs, ys, marker, color=color, ms=8, mfc="none", mew=1.5, zorder=3, label=text)
        if slope is not None and slope.slope is not None:
            grid = np.geomspace(eps.min(), eps.max(), 50)
            ax.plot(grid, slope.predict(grid), "-", color=color, lw=1, alpha=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.25)
    ax.set_xlabel(r"time-scale ratio $\varepsilon$ (dimensionless)")
    ax.legend(loc="upper left", fontsize="x-small", framealpha=0.85)


def plot_gap_study(result: Any, path: str | os.PathLike[str], *, title: str | None = None) -> str:
    """Log-log figure of an eps sweep (:func:`sptoolbox.study.eps_sweep`) with the fitted slopes, saved to ``path``.

    Left panel: gain gaps (Frobenius norm, in the gain's units: input per slow state) of the learned gain (every
    seed, and the per-eps mean with its min-max range), of the exact-slow-model gain ``K(eps)`` and of ``K(eps)``
    after removing the first-order ``dK``. Right panel: cost gaps (in the units of the cost ``J``) of ``Kbar`` and
    of the learned gain on the full plant against ``Jbar``, and of the composite controller against the full
    optimum. Each series has its fitted power law (solid line) and its slope with the confidence interval in the
    legend.

    Parameters
    ----------
    result : SweepResult
        An eps sweep (``result.study == "eps"``).
    path : str or path
        Output file; the format follows the extension (``.png``, ``.pdf``, ``.svg``). Written atomically.
    title : str, optional
        Default: the system and the number of seeds.

    Returns
    -------
    str
        The path written.
    """
    if getattr(result, "study", None) != "eps":
        raise ValueError(f"plot_gap_study draws an eps sweep; got a {getattr(result, 'study', '?')!r} study")
    plt = _pyplot()
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, (ax_k, ax_j) = plt.subplots(1, 2, figsize=(11.5, 4.8), constrained_layout=True)
    _draw(ax_k, result, _GAIN_SERIES, colors)
    ax_k.set_ylabel(r"gain gap $\|\Delta K\|_F$ (input per slow state)")
    ax_k.set_title("slow-state gains vs the ideal design $\\bar K$")
    _draw(ax_j, result, _COST_SERIES, colors[3:] + colors[:3])
    ax_j.set_ylabel(r"cost gap $|\Delta J|$ (units of the cost $J$)")
    ax_j.set_title("costs on the full plant")
    conf = result.config.get("confidence", 0.95)
    fig.suptitle(title or f"O(eps) gaps on {result.system} ({len(result.seeds)} exploration seeds; "
                 f"slopes with {conf:.0%} confidence intervals)")
    return save_figure(fig, path)
