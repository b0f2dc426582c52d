"""The steps every experiment shares, each written once: unknowns, the K0 check, the exploration, the windows.

Every learner of :mod:`sptoolbox.experiment` goes through these: the count of unknowns sizes the exploration
(:func:`n_unknowns`, defined in ``sptoolbox/_core/_counts.py``), the behaviour / initial gain is checked to
stabilize before anything is simulated (:func:`require_stabilizing`), the exploration signal is designed with
the excitation warning silenced (:func:`design_quiet_exploration`), and the record is the learning window plus
the dropped boundary layer (:func:`discard_window`, :func:`record_length`).
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from .._core._checks import is_hurwitz_eigenvalues, stability, unstable_modes
from .._core._counts import n_unknowns
from ..errors import AssumptionError

__all__ = [
    "n_unknowns",
    "closed_loop_margin",
    "require_stabilizing",
    "design_quiet_exploration",
    "boundary_layer",
    "discard_window",
    "record_length",
    "default_record",
    "DEFAULT_INTERVALS",
]

#: Time constants of the boundary layer that the learner drops (paper Remark 2): ten.
BOUNDARY_LAYER_TIME_CONSTANTS = 10.0
#: Learning intervals when ``settings.n_intervals`` is None and the learner has no rule of its own (the paper's
#: 2,000 intervals of 0.01 s), and the least the record rule of :func:`default_record` gives.
DEFAULT_INTERVALS = 2000
#: :func:`default_record`: the learning window holds ``RECORD_CYCLES * pi * unknowns / hi`` seconds, i.e. about
#: ``RECORD_CYCLES / 2`` half-cycles of the band's top frequency per unknown.
RECORD_CYCLES = 2.5


def closed_loop_margin(
    A_cl: np.ndarray | None = None, *, eigenvalues: np.ndarray | None = None
) -> tuple[bool, float]:
    """Whether a closed loop is Hurwitz, and its largest real part.

    Parameters
    ----------
    A_cl : ndarray of shape (n, n), optional
        The closed-loop matrix: tested by :func:`~sptoolbox._core._checks.is_hurwitz` (relative margin
        ``HURWITZ_RTOL max(1, ||A_cl||_1)``).
    eigenvalues : ndarray of shape (k,), optional
        Closed-loop eigenvalues already computed (e.g. the rightmost few of a large sparse loop): the same
        relative margin, scaled by ``max(1, max |lambda|)``.

    Returns
    -------
    stable : bool
    margin : float
        Largest real part of the closed-loop eigenvalues.
    """
    if eigenvalues is not None:
        return is_hurwitz_eigenvalues(eigenvalues)
    if A_cl is None:
        raise TypeError("closed_loop_margin needs A_cl or eigenvalues")
    verdict = stability(A_cl)
    return verdict.stable, verdict.margin


def require_stabilizing(
    A_cl: np.ndarray | None = None, *, eigenvalues: np.ndarray | None = None, message: str,
    subject: str = "the closed loop is stable",
) -> float:
    """The K0 check: refuse up front a behaviour / initial gain whose closed loop is not Hurwitz.

    Kleinman's iteration needs a stabilizing initial gain, and the simulated experiment needs a bounded
    behaviour; the model is at hand in the experiment, so this is checked before anything is simulated.

    Parameters
    ----------
    A_cl : ndarray of shape (n, n), optional
        The closed-loop matrix (e.g. ``A - B K0``).
    eigenvalues : ndarray of shape (k,), optional
        Its eigenvalues, when already computed.
    message : str
        What to say when the loop is not stable, with ``{margin}`` (formatted ``.4g``) for the largest real part.
    subject : str, default "the closed loop is stable"
        What could not be decided, when double precision cannot tell (the verdict's status ``"unresolved"``, e.g.
        ``K0 = [1e154, 0]``, whose closed loop spans 154 orders of magnitude): the message is then ``cannot decide
        whether {subject}: ...``, never "does not stabilize" with a negative largest real part.

    Returns
    -------
    float
        The largest real part (negative).

    Raises
    ------
    AssumptionError
        The closed loop is not Hurwitz, or its stability cannot be decided.
    """
    if A_cl is None:
        stable, margin = closed_loop_margin(eigenvalues=eigenvalues)
        if stable:
            return margin
        lam = np.asarray(eigenvalues)
        modes = unstable_modes(lam)
        text = message.format(margin=margin)
        raise AssumptionError(f"{text} ({modes})" if "imaginary axis" in modes else text)
    verdict = stability(A_cl)
    if verdict.stable:
        return verdict.margin
    if verdict.status == "unresolved":
        raise AssumptionError(f"cannot decide whether {subject}: {verdict.reason}; scale the model or the gain down")
    text = message.format(margin=verdict.margin)
    if verdict.status == "marginal":  # a real part of 1e-16 says nothing; name the undamped modes
        text = f"{text} ({verdict.reason})"
    raise AssumptionError(text)


def design_quiet_exploration(
    n_inputs: int, band: tuple[float, float], unknowns: int, settings: Any
) -> Any:
    """The exploration signal of an experiment: :func:`sptoolbox.sim.design_exploration` without its warning.

    The bandwidth rule of thumb behind :class:`~sptoolbox.sim.ExcitationWarning` is conservative for small
    problems; the learner's rank check reports precisely what is short when something is.

    Parameters
    ----------
    n_inputs : int
        Exploration channels.
    band : (float, float)
        Band in rad/s.
    unknowns : int
        Unknowns per iteration (:func:`n_unknowns`).
    settings : LearningSettings
        ``n_intervals * interval`` is the duration, ``seed`` the seed.

    Returns
    -------
    SumOfSinusoids
    """
    from ..sim import ExcitationWarning, design_exploration

    duration = settings.n_intervals * settings.interval
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExcitationWarning)
        return design_exploration(n_inputs, band=band, n_unknowns=unknowns, duration=duration, seed=settings.seed)


def boundary_layer(fast_decay_rate: float, *observer_rates: float) -> float:
    """Default discard window: ten slowest fast time constants, or ten of the slowest observer pole if longer.

    Parameters
    ----------
    fast_decay_rate : float
        ``min |Re eig(A22)| / eps`` of the plant (1/s): the slowest decay of the fast modes, which for lightly
        damped fast oscillations is far below their modulus (docs/theory/algorithm-1.md#plant-modes).
    *observer_rates : float
        ``min |Re eig(A_hat - G C)|`` of an observer whose transient must die out too.

    Returns
    -------
    float
        Seconds.
    """
    return max(BOUNDARY_LAYER_TIME_CONSTANTS / rate for rate in (fast_decay_rate, *observer_rates))


def discard_window(settings: Any, default: float) -> float:
    """Seconds of initial data the learner drops: ``settings.discard``, or ``default`` when it is None."""
    return float(default) if settings.discard is None else settings.discard


def record_length(settings: Any, discard: float) -> int:
    """Intervals to record: ``settings.n_intervals`` plus the discard window on top (rounded up).

    The learner then keeps exactly ``n_intervals`` intervals after dropping ``discard`` seconds.
    """
    return settings.n_intervals + int(np.ceil(discard / settings.interval - 1e-9))


def default_record(band: tuple[float, float], unknowns: int, interval: float) -> int:
    """Default learning intervals: enough for the band to resolve the unknowns, at least :data:`DEFAULT_INTERVALS`.

    Rank needs bandwidth: a record of ``D`` seconds of sinusoids below ``hi`` rad/s carries about ``hi D / pi``
    independent samples per signal (docs/theory/algorithm-1.md#rank), so the window is
    ``D = RECORD_CYCLES pi unknowns / hi`` (2.5 times the bare count, for conditioning). On the paper's plant
    (5 unknowns, ``hi`` = 2.3 rad/s) this is 17 s and the 2,000 intervals of 0.01 s stand; on a two-area power
    system (26 unknowns, ``hi`` = 3.3 rad/s) it is 61 s (docs/theory/algorithm-1.md#plant-modes).

    Parameters
    ----------
    band : (float, float)
        The exploration band in rad/s.
    unknowns : int
        Unknowns per Kleinman iteration (:func:`n_unknowns`).
    interval : float
        Learning interval in seconds.

    Returns
    -------
    int
    """
    seconds = RECORD_CYCLES * np.pi * unknowns / float(band[1])
    return max(DEFAULT_INTERVALS, int(np.ceil(seconds / interval - 1e-9)))
