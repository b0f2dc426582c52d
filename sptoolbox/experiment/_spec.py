"""The shape of a registered learner: :class:`LearnerSpec` (what differs between learners) and :class:`Setup`."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

__all__ = ["LearnerSpec", "Setup", "Family"]

Family = Literal["sp", "network"]


@dataclass
class Setup:
    """What a learner's ``prepare`` step decides before anything is simulated.

    Attributes
    ----------
    dims : (int, int)
        ``(d, m)``: the learner's signal dimension and input count (:func:`~sptoolbox.experiment.n_unknowns`).
    n_explore : int
        Exploration channels (the plant's inputs, or the reduced input ``u_tilde``).
    K0 : ndarray of shape (n_explore, p)
        The behaviour gain of the simulation, already checked to stabilize.
    default_discard : float
        Seconds dropped when ``settings.discard`` is None (:func:`~sptoolbox.experiment.boundary_layer`).
    parts : dict
        Learner-specific pieces for the later steps (weights, the observer, the coordinate change...).
    record_rule : callable, optional
        ``record_rule(band, unknowns, interval) -> n_intervals`` when ``settings.n_intervals`` is None
        (:func:`~sptoolbox.experiment.default_record`); without one, :data:`DEFAULT_INTERVALS`.
    notes : dict
        How each default was chosen, for ``learn --json`` (``exploration.rule``): ``band``, ``discard``,
        ``record``, each one line with the plant's numbers.
    band_limit : float, optional
        Highest band top (rad/s) the learner's data stay consistent with (a reduced learner: half the fast
        bandwidth); a band above it is warned about.
    lightly_damped : bool
        The slowest fast decay is far below the fast modes' modulus (an SP plant's ``fast_decay_rate`` under a
        fifth of its ``fast_bandwidth``): a default discard much longer than the record is then worth a word.
    """

    dims: tuple[int, int]
    n_explore: int
    K0: np.ndarray
    default_discard: float
    parts: dict[str, Any] = field(default_factory=dict)
    record_rule: Callable[[tuple[float, float], int, float], int] | None = None
    notes: dict[str, str] = field(default_factory=dict)
    band_limit: float | None = None
    lightly_damped: bool = False


@dataclass(frozen=True)
class LearnerSpec:
    """One registered learner: the steps of the pipeline that differ between learners.

    The shared steps (unknown count, exploration design, discard window, record length, timings, the run) are
    in :func:`~sptoolbox.experiment.run_experiment`; a spec supplies the rest.

    Attributes
    ----------
    name : str
        The registry key within its family (``--learner`` of ``sptoolbox learn``).
    family : {"sp", "network"}
        Singularly perturbed / LTI plants (:class:`~sptoolbox.models.Plant`) or clustered networks
        (:class:`~sptoolbox.models.NetworkPlant`).
    kind : str
        ``LearningRun.learner_kind`` (and ``"learner"`` of the JSON summary).
    description : str
        One line: what the learner learns and what it is judged against.
    prepare : callable
        ``prepare(plant, settings, options) -> Setup``: checks (K0, observer) and the learner's weights.
    band : callable
        ``band(plant, setup, unknowns, duration) -> (lo, hi)``: the default exploration band (rad/s).
    simulate : callable
        ``simulate(plant, setup, exploration, n_record, settings) -> Trajectory``.
    fit : callable
        ``fit(plant, setup, trajectory, settings, discard) -> (learner, observer summary or None)``.
    judge : callable
        ``judge(plant, K) -> Verdict``.
    closed_loop : callable, optional
        ``closed_loop(plant, setup, learner, verdict) -> result with to_dict()``: the learned controller simulated
        as it would be applied (the output learners: the observer in the loop); None for the rest.
    """

    name: str
    family: Family
    kind: str
    description: str
    prepare: Callable[..., Setup]
    band: Callable[..., tuple[float, float]]
    simulate: Callable[..., Any]
    fit: Callable[..., tuple[Any, dict[str, Any] | None]]
    judge: Callable[..., Any]
    closed_loop: Callable[..., Any] | None = None
