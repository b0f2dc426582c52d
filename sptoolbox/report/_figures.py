"""Figures of learning runs."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from .._core._io import write_atomic

__all__ = ["plot_convergence", "save_figure"]


def _pyplot() -> Any:
    try:
        import matplotlib
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("figures need matplotlib: pip install 'sptoolbox[plot]'") from exc
    matplotlib.use("Agg", force=False)  # files only, no screen needed
    import matplotlib.pyplot as plt

    return plt


def plot_convergence(
    history: Sequence[Any],
    path: str | os.PathLike[str],
    *,
    title: str = "Kleinman iteration",
    reference_K: np.ndarray | None = None,
    reference_label: str = "reference",
    reference_P: np.ndarray | None = None,
    reference_P_label: str = "reference",
) -> str:
    """Plot the entries of ``P_k`` and ``K_k`` against the iteration (paper Fig. 2) and save to ``path``.

    Parameters
    ----------
    history : sequence of records with ``P`` (r, r) and ``K`` (m, r)
        A learner's ``history_``.
    path : str or path
        Output file; the format follows the extension (``.png``, ``.pdf``, ``.svg``). Written atomically.
    title : str
    reference_K : ndarray of shape (m, r), optional
        Drawn as dashed lines (e.g. Kbar).
    reference_label : str
        Legend label of the dashed lines (e.g. ``"Kbar"``).
    reference_P : ndarray of shape (r, r), optional
        Drawn as dashed lines in the ``P`` panel (e.g. Pbar, the solution of the slow ARE).
    reference_P_label : str
        Its legend label.

    Returns
    -------
    str
        The path written.
    """
    plt = _pyplot()
    P = np.array([np.asarray(h.P) for h in history])  # (k, r, r)
    K = np.array([np.asarray(h.K) for h in history])  # (k, m, r)
    it = np.arange(len(history))
    fig, (ax_p, ax_k) = plt.subplots(2, 1, figsize=(6.4, 5.6), sharex=True, constrained_layout=True)
    r = P.shape[1]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for a in range(r):
        for b in range(a, r):
            c = colors[(a * r + b) % len(colors)]
            ax_p.plot(it, P[:, a, b], marker="o", ms=3, color=c, label=f"$P_{{{a + 1}{b + 1}}}$")
            if reference_P is not None:
                ax_p.axhline(np.asarray(reference_P)[a, b], color=c, ls="--", lw=1)
    if reference_P is not None:
        ax_p.plot([], [], color="0.4", ls="--", lw=1, label=f"{reference_P_label} (dashed)")
    ax_p.set_ylabel("entries of $P_k$ (plant units)")
    ax_p.set_title(title)
    m = K.shape[1]
    for i in range(m):
        for j in range(r):
            c = colors[(i * r + j) % len(colors)]
            lab = f"$K_{{{j + 1}}}$" if m == 1 else f"$K_{{{i + 1}{j + 1}}}$"
            ax_k.plot(it + 1, K[:, i, j], marker="o", ms=3, color=c, label=lab)
            if reference_K is not None:
                ax_k.axhline(np.asarray(reference_K)[i, j], color=c, ls="--", lw=1)
    if reference_K is not None:
        ax_k.plot([], [], color="0.4", ls="--", lw=1, label=f"{reference_label} (dashed)")
    ax_k.set_xlabel("iteration $k$")
    ax_k.set_ylabel("entries of $K_k$ (plant units)")
    for ax in (ax_p, ax_k):
        ax.grid(True, alpha=0.3)
        if r * (r + 1) // 2 <= 10:
            ax.legend(loc="best", fontsize="small", ncol=2)
    return save_figure(fig, path)


def save_figure(fig: Any, path: str | os.PathLike[str], *, dpi: int = 120) -> str:
    """Save ``fig`` to ``path`` atomically (temporary file in the same folder, then rename) and close it.

    The format follows the extension (``.png``, ``.pdf``, ``.svg``). Returns the path written.
    """
    plt = _pyplot()
    path = os.fspath(path)
    fmt = (os.path.splitext(path)[1] or ".png")[1:].lower()
    try:
        write_atomic(path, lambda tmp: fig.savefig(tmp, dpi=dpi, format=fmt), overwrite=True)
    finally:
        plt.close(fig)
    return path
