"""Figures of output-feedback runs: actual vs estimated slow and fast states and P/K convergence (paper Figs. 9-11)."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from ._figures import plot_convergence

__all__ = ["plot_state_estimates", "plot_output_feedback"]


def plot_state_estimates(
    t: Any,
    x: Any,
    x_hat: Any,
    path: str | os.PathLike[str],
    *,
    slow_map: Any,
    fast_map: Any = None,
    discard: float | None = None,
    title: str = "Neuro-adaptive observer",
    max_lines: int = 6,
) -> str:
    """Actual (solid) vs estimated (dashed) slow and fast states against time, each with its error panel.

    Parameters
    ----------
    t : array_like of shape (N,)
    x, x_hat : array_like of shape (N, n)
        True state (simulation) and the observer's estimate.
    path : str or path
        Output file (format from the extension); written atomically.
    slow_map : array_like of shape (r, n)
        ``T``: the slow coordinates drawn in the top panel (``y = T x``).
    fast_map : array_like of shape (n - r, n), optional
        The fast coordinates of the bottom panel (default: an orthonormal basis of ``ker T``).
    discard : float, optional
        Seconds of observer transient the learner dropped, shaded.
    title : str
    max_lines : int
        At most this many coordinates per panel (the first ones), so network plots stay readable.

    Returns
    -------
    str
        The path written.
    """
    import scipy.linalg

    from ._section7_figures import figure_estimates

    T = np.atleast_2d(np.asarray(slow_map, dtype=float))
    F = scipy.linalg.null_space(T).T if fast_map is None else np.atleast_2d(np.asarray(fast_map, dtype=float))
    maps = [(T, "slow states", "y")] + ([(F, "fast states", "z")] if F.shape[0] else [])
    return figure_estimates(t, x, x_hat, path, maps=maps, discard=discard, title=title, max_lines=max_lines)


def plot_output_feedback(
    learner: Any,
    trajectory: Any,
    path: str | os.PathLike[str],
    *,
    reference_K: np.ndarray | None = None,
    title: str = "Output-feedback ADP",
) -> list[str]:
    """The two figures of an output-feedback run: state estimates and the P/K convergence (paper Figs. 9-11).

    Parameters
    ----------
    learner : OutputFeedbackADP
        Fitted (``x_hat_``, ``history_``, ``transient_discarded_``, its ``T`` and ``fast_map``).
    trajectory : object
        The record it was fitted on, with the true state ``x`` (simulation).
    path : str or path
        File of the state figure; the convergence figure goes next to it as ``<stem>-convergence<ext>``.
    reference_K : ndarray of shape (m, r), optional
        Drawn dashed in the convergence figure (e.g. Kbar).
    title : str

    Returns
    -------
    list of str
        ``[state figure, convergence figure]``.
    """
    if getattr(trajectory, "x", None) is None:
        raise ValueError("plot_output_feedback needs the true state trajectory.x (a simulated record)")
    path = os.fspath(path)
    stem, ext = os.path.splitext(path)
    states = plot_state_estimates(trajectory.t, trajectory.x, learner.x_hat_, path, slow_map=learner.T,
                                  fast_map=learner.fast_map, discard=learner.transient_discarded_,
                                  title=f"{title}: actual vs estimated states")
    conv = plot_convergence(learner.history_, f"{stem}-convergence{ext or '.png'}",
                            title=f"{title}: Kleinman iteration on y_hat", reference_K=reference_K)
    return [states, conv]
