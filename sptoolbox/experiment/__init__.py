"""The experiment: simulate, learn, judge; one pipeline behind ``sptoolbox learn`` and ``sptoolbox demo``.

This package sits on top of the layers: it uses the model to *generate* data and to *judge* the result, but the
learner in the middle only ever receives the :class:`~sptoolbox.sim.Trajectory` and the design weights
(and the cluster membership, or the observer's prior). Every learner is a :class:`LearnerSpec` in
:data:`LEARNERS` and runs through :func:`run_experiment`; the steps they share are written once:

- the count of unknowns, :func:`n_unknowns` (``d (d + 1) / 2 + d m``);
- the K0 check, :func:`require_stabilizing` (a behaviour / initial gain whose closed loop is not Hurwitz is
  refused before anything is simulated);
- the exploration design, :func:`design_quiet_exploration` (the excitation warning silenced: the learner's
  rank check is the precise test);
- the discard window and the record length, :func:`boundary_layer`, :func:`discard_window`,
  :func:`default_record`, :func:`record_length` (from the plant's modes: docs/theory/algorithm-1.md#plant-modes);
- the verdict, :class:`Verdict` (every judge returns one; :class:`LearningRun` carries its fields).

:func:`run_learning`, :func:`run_network_learning`, :func:`run_output_learning` and
:func:`run_network_output_learning` are the per-family entry points over :func:`run_experiment`;
:func:`learn_from_data` learns from recorded data.

Output feedback (paper Section 4, Algorithm 2): the exploration runs under ``u = -K0_q q + e(t)``, a static
feedback of the *measured output* with ``K0_q = K0 T C^+``, checked to stabilize the plant; the input never
depends on the estimate, so the plant is simulated exactly and the observer runs over the record afterwards, as
it would over logged data. The observer's prior (``A_hat``, optionally ``B_hat``) is built from the model with
documented errors (:func:`sp_observer_prior`, :func:`network_observer_prior`), standing in for a designer's
approximate knowledge.
"""

from __future__ import annotations

from ._network import (
    NETWORK_LEARNERS,
    SPARSE_SIMULATION_STATES,
    NetworkLearner,
    judge_network,
    network_band,
    reduced_experiment_system,
)
from ._observer_loop import ObserverLoop, closed_loop_horizon, simulate_observer_loop
from ._output import (
    NetworkOutputLearner,
    make_observer,
    network_observer_prior,
    network_output_matrix,
    observer_error_map,
    output_behaviour_gain,
    sp_observer_prior,
    within_cluster_shaping,
)
from ._registry import (
    LEARNERS,
    learn_from_data,
    learner_spec,
    run_experiment,
    run_learning,
    run_network_learning,
    run_network_output_learning,
    run_output_learning,
    simulate_experiment,
)
from ._run import VERDICT_KEYS, LearningRun, OutputLearningRun, Verdict
from ._settings import LearningSettings, ObserverSettings, Prior
from ._sp import LearnerKind, exploration_band, judge, learner_weights
from ._spec import LearnerSpec, Setup
from ._steps import (
    DEFAULT_INTERVALS,
    boundary_layer,
    closed_loop_margin,
    default_record,
    design_quiet_exploration,
    discard_window,
    n_unknowns,
    record_length,
    require_stabilizing,
)

__all__ = [
    "DEFAULT_INTERVALS",
    "LEARNERS",
    "NETWORK_LEARNERS",
    "SPARSE_SIMULATION_STATES",
    "VERDICT_KEYS",
    "LearnerKind",
    "LearnerSpec",
    "LearningRun",
    "LearningSettings",
    "NetworkLearner",
    "NetworkOutputLearner",
    "ObserverLoop",
    "ObserverSettings",
    "OutputLearningRun",
    "Prior",
    "Setup",
    "Verdict",
    "boundary_layer",
    "closed_loop_horizon",
    "default_record",
    "closed_loop_margin",
    "design_quiet_exploration",
    "discard_window",
    "exploration_band",
    "judge",
    "judge_network",
    "learn_from_data",
    "learner_spec",
    "learner_weights",
    "make_observer",
    "n_unknowns",
    "network_band",
    "network_observer_prior",
    "network_output_matrix",
    "observer_error_map",
    "output_behaviour_gain",
    "record_length",
    "reduced_experiment_system",
    "require_stabilizing",
    "run_experiment",
    "run_learning",
    "run_network_learning",
    "run_network_output_learning",
    "run_output_learning",
    "simulate_experiment",
    "simulate_observer_loop",
    "sp_observer_prior",
    "within_cluster_shaping",
]
