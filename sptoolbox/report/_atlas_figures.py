"""The map of a failure-mode atlas: band top against record length, each cell coloured by its class."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from ._figures import _pyplot, save_figure

__all__ = ["plot_atlas"]

#: Colour per class (colour-blind safe: Okabe-Ito), in the order of ``sptoolbox.study.ATLAS_CLASSES``.
CLASS_COLORS = {"accurate": "#009E73", "biased": "#E69F00", "not_converged": "#56B4E9",
                "rank_deficient": "#999999", "destabilizing": "#D55E00", "error": "#000000"}


def plot_atlas(result: Any, path: str | os.PathLike[str]) -> str:
    """Draw an :class:`~sptoolbox.study.AtlasResult`: one square per cell, its class and median gap to ``Kbar``.

    Columns are the band tops over the fast bandwidth, rows the record lengths; each square is coloured by the
    cell's majority class and labelled with the median ``||K - Kbar|| / ||Kbar||`` of the seeds that learned
    (and ``k/N`` when the seeds disagree). A star marks the learner's default settings (in the upper right corner
    of their position); band ratio 1, the fast bandwidth, is in bold (a dashed line when it falls between columns).

    Parameters
    ----------
    result : AtlasResult
    path : str or path
        Any matplotlib format.

    Returns
    -------
    str
        The path written.
    """
    plt = _pyplot()
    from matplotlib.patches import Patch

    ratios, counts = list(result.band_ratios), list(result.intervals)
    fig, ax = plt.subplots(figsize=(max(8.0, 1.0 * len(ratios) + 2.6), 0.62 * len(counts) + 2.3),
                           constrained_layout=True)
    for c in result.cells:
        i, j = ratios.index(c["band_ratio"]), counts.index(c["intervals"])
        ax.add_patch(plt.Rectangle((i - 0.48, j - 0.46), 0.96, 0.92, color=CLASS_COLORS[c["class"]], alpha=0.85))
        label = "-" if c["K_rel_median"] is None else f"{100 * c['K_rel_median']:.2g} %"
        agree = c["counts"][c["class"]]
        if agree < result.seeds:
            label += f"\n{agree}/{result.seeds}"
        dark = c["class"] in ("destabilizing", "error", "accurate")
        ax.text(i, j, label, ha="center", va="center", fontsize="x-small", color="white" if dark else "black")
    d = result.default_cell
    gap = "-" if d["K_rel_median"] is None else f"{100 * d['K_rel_median']:.2g} %"
    on_grid = (d["band_ratio"] is not None and d["intervals"] is not None
               and ratios[0] <= d["band_ratio"] <= ratios[-1] and counts[0] <= d["intervals"] <= counts[-1])
    if not on_grid:  # (never clamped onto a cell it does not belong to)
        where = ("did not learn" if d["band_ratio"] is None else
                 f"band top {d['band_ratio']:.3g} x fb, {d['intervals']:,} intervals, off the grid")
        fig.text(0.01, 0.005, f"defaults: {d['class']}, {gap} ({where})", fontsize="small", ha="left", va="bottom")
    else:
        x = float(np.interp(np.log(d["band_ratio"]), np.log(ratios), np.arange(len(ratios))))
        y = float(np.interp(np.log(d["intervals"]), np.log(counts), np.arange(len(counts))))
        # (in the square's upper right corner, so the cell's label stays readable)
        ax.plot(x + 0.3, y + 0.24, marker="*", ms=14, mec="black", mfc="white", ls="none",
                label=f"defaults ({d['class']}, {gap})")
    if min(ratios) < 1 < max(ratios) and 1.0 not in ratios:
        ax.axvline(float(np.interp(0.0, np.log(ratios), np.arange(len(ratios)))), color="0.2", ls="--", lw=1)
    ax.set_xticks(range(len(ratios)), [f"{r:g}" for r in ratios])
    for tick, r in zip(ax.get_xticklabels(), ratios, strict=True):
        if r == 1.0:
            tick.set_fontweight("bold")  # the fast bandwidth itself
    ax.set_yticks(range(len(counts)), [f"{n:,}" for n in counts])
    ax.set_xlim(-0.5, len(ratios) - 0.5)
    ax.set_ylim(-0.5, len(counts) - 0.5)
    ax.set_xlabel(f"top of the exploration band / fast bandwidth ({result.fast_bandwidth:.4g} rad/s; 1 in bold)")
    ax.set_ylabel("learning intervals")
    floor = ("twice the O(eps) gap of K(eps)" if result.tolerance_rule.startswith("twice") else
             "eps: K(eps) not available")
    ax.set_title(f"Where the slow-state learner works: {result.system}, {result.seeds} seeds per cell\n"
                 f"accurate: within {100 * result.tolerance:.2g} % of Kbar ({floor})\n"
                 "label: median gap to Kbar of the seeds that learned; k/N: seeds in the cell's class",
                 fontsize="medium")
    present = [k for k in CLASS_COLORS if any(c["class"] == k for c in result.cells) or k == d["class"]]
    handles = [Patch(color=CLASS_COLORS[k], label=k.replace("_", " ")) for k in present]
    star = ax.get_legend_handles_labels()[0]
    ax.legend(handles=handles + star, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small",
              frameon=False)
    return save_figure(fig, path)
