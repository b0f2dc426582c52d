"""Figure of the measurement-noise study (``examples/noise_study.py``, docs/reliability.md)."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

from ._figures import _pyplot, save_figure

__all__ = ["plot_noise_study"]


def plot_noise_study(rows: Sequence[dict[str, Any]], path: str | os.PathLike[str]) -> str:
    """Relative gain error against measurement-noise level, one line per learning-interval setting.

    Parameters
    ----------
    rows : sequence of dict
        Rows with ``setting``, ``noise_std``, ``K_rel_median`` and ``K_rel_max`` (``None`` when every run at that
        level failed), as ``examples/noise_study.py`` makes them. The noise-free level is drawn at the left edge.
    path : str or path-like
        Output file (written atomically).

    Returns
    -------
    str
        The path written.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    settings = list(dict.fromkeys(r["setting"] for r in rows))
    positive = [r["noise_std"] for r in rows if r["noise_std"] > 0]
    floor = min(positive) / 3 if positive else 1e-4  # where the noise-free point sits on the log axis
    for setting in settings:
        pts = [r for r in rows if r["setting"] == setting and r["K_rel_median"] is not None]
        x = [r["noise_std"] if r["noise_std"] > 0 else floor for r in pts]
        line = ax.loglog(x, [r["K_rel_median"] for r in pts], "o-", label=f"{setting}: median")[0]
        ax.loglog(x, [r["K_rel_max"] for r in pts], "v:", color=line.get_color(), label=f"{setting}: worst")
    ax.set_xlabel("measurement-noise standard deviation on y (noise-free at the left edge)")
    ax.set_ylabel(r"relative gain error $\|K - \bar K\| / \|\bar K\|$")
    ax.set_title("Slow learner on the Section 7.1 plant under sensor noise")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path)
