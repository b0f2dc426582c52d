"""The registry of learners and the one pipeline they all run through: :func:`run_experiment`.

Simulate, learn, judge: the model generates the exploration data and judges the gain; the learner in the middle
only ever receives the :class:`~sptoolbox.sim.Trajectory` and the design weights (and, for networks, the
cluster membership; for output feedback, the observer's prior).
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any, Literal

import numpy as np

from .._core._warn import warn
from ..errors import ConvergenceError, DataError, ModelError, RankError, SptoolboxWarning, UncertaintyWarning
from ..learn import UNCERTAINTY_WARN, GainUncertainty
from ..models import Design, NetworkPlant, Plant
from ..sim import Trajectory
from ._areas import AREA_SPECS
from ._network import NETWORK_LEARNERS, NETWORK_SPECS, NetworkLearner
from ._output import OUTPUT_SPECS, NetworkOutputLearner
from ._run import LearningRun, OutputLearningRun, Verdict
from ._settings import LearningSettings, ObserverSettings
from ._sp import (
    SP_SPECS,
    LearnerKind,
    check_data_columns,
    check_initial_gain,
    full_weights_in_x,
    judge_sp,
    learner_weights,
    make_sp_learner,
    transform,
)
from ._spec import Family, LearnerSpec, Setup
from ._steps import (
    DEFAULT_INTERVALS,
    RECORD_CYCLES,
    design_quiet_exploration,
    discard_window,
    n_unknowns,
    record_length,
)

__all__ = [
    "LEARNERS",
    "learner_spec",
    "run_experiment",
    "simulate_experiment",
    "learn_from_data",
    "run_learning",
    "run_network_learning",
    "run_output_learning",
    "run_network_output_learning",
]

#: What to change when the data do not pin a gain down, in the names of LearningSettings and of the command line.
_ADVICE = ("lengthen the record (n_intervals, --samples), move the band toward the slow modes (band, --band) or drop "
           "more of the start (discard, --discard)")

#: Every registered learner, keyed by ``(family, name)``: ``("sp", "slow" | "full" | "output" | "decentral")`` and
#: ``("network", "full" | "central" | "decentral" | "output-central" | "output-full")``.
LEARNERS: dict[tuple[Family, str], LearnerSpec] = {
    (spec.family, spec.name): spec for spec in (*SP_SPECS, *AREA_SPECS, *NETWORK_SPECS, *OUTPUT_SPECS)
}


def _family(plant: Any) -> Family:
    return "network" if isinstance(plant, NetworkPlant) or hasattr(plant, "network") else "sp"


def learner_spec(plant: Any, learner: str) -> LearnerSpec:
    """The registered :class:`LearnerSpec` of ``learner`` for the kind of ``plant``.

    Raises
    ------
    ModelError
        No such learner for this kind of plant.
    """
    family = _family(plant)
    spec = LEARNERS.get((family, learner))
    if spec is None:
        names = ", ".join(name for fam, name in LEARNERS if fam == family)
        what = "a clustered network" if family == "network" else "an SP / LTI plant"
        raise ModelError(f"learner must be one of {names} for {what}; found {learner!r}")
    return spec


def _explore(spec: LearnerSpec, plant: Any, settings: LearningSettings,
             setup: Setup) -> tuple[Trajectory, Any, float, LearningSettings]:
    """The shared front half: exploration design, discard window, record length, simulation.

    Returns the settings with ``n_intervals`` resolved (the learner's record rule when it was None).
    """
    unknowns = n_unknowns(*setup.dims)
    # Which defaults the plant's modes decide (their rule goes into the run's notes).
    defaulted = {"band": settings.band is None, "discard": settings.discard is None,
                 "record": settings.n_intervals is None}
    setup.notes = {key: text for key, text in setup.notes.items() if defaulted.get(key, False)}
    n_first = DEFAULT_INTERVALS if settings.n_intervals is None else settings.n_intervals
    band = settings.band or spec.band(plant, setup, unknowns, n_first * settings.interval)
    if settings.n_intervals is None:
        rule = setup.record_rule
        n = rule(band, unknowns, settings.interval) if rule is not None else DEFAULT_INTERVALS
        settings = dataclasses.replace(settings, n_intervals=n)
        if "record" in setup.notes:
            setup.notes["record"] += (f": {n} intervals of {settings.interval:g} s = {n * settings.interval:.4g} s for "
                                      f"{unknowns} unknowns and a band top of {band[1]:.4g} rad/s")
    settings = dataclasses.replace(settings, band=(float(band[0]), float(band[1])))
    if setup.band_limit is not None and band[1] > setup.band_limit:
        warn(
            f"the exploration band reaches {band[1]:.4g} rad/s, above {setup.band_limit:.4g} rad/s, half the fast "
            f"bandwidth {2 * setup.band_limit:.4g} rad/s: there the slow state no longer follows the slow model, so "
            "the learned gain is biased and may not stabilize the plant (docs/theory/algorithm-1.md#exploration-band); "
            "keep the band below the fast modes (the default does)", SptoolboxWarning)
    exploration = design_quiet_exploration(setup.n_explore, band, unknowns, settings)
    discard = discard_window(settings, setup.default_discard)
    window = settings.n_intervals * settings.interval
    if settings.discard is None and setup.lightly_damped and discard > 5 * window:
        warn(f"the default discard, {discard:.4g} s (ten time constants of the slowest-decaying fast mode), is "
             f"{discard / window:.0f} times the {window:.4g} s learning window: a fast mode this lightly damped makes "
             "the experiment long; a shorter discard (discard / --discard) may do as well, as its uncertainty will "
             "tell", SptoolboxWarning)
    traj = spec.simulate(plant, setup, exploration, record_length(settings, discard), settings)
    return traj, exploration, discard, settings


def run_experiment(
    plant: Any, learner: str, settings: LearningSettings | None = None, **options: Any
) -> LearningRun:
    """Simulate an exploration experiment on ``plant``, learn with ``learner`` from its data, and judge the gain.

    The one pipeline behind every learner (see :data:`LEARNERS`): the learner's ``prepare`` checks the behaviour
    gain (and builds the observer), then the shared steps design the exploration (``settings.band`` or the
    learner's default band, :func:`~sptoolbox.experiment.n_unknowns` unknowns, the excitation warning
    silenced), record ``settings.n_intervals`` intervals after the discard window, fit the learner and judge it.

    Parameters
    ----------
    plant : Plant or NetworkPlant
    learner : str
        A registered name for the kind of plant: ``slow``, ``full``, ``output``, ``decentral`` (SP / LTI plants;
        ``decentral`` needs ``areas`` in the model file: one slow learner per area); ``full``,
        ``central``, ``decentral``, ``output-central``, ``output-full`` (clustered networks).
    settings : LearningSettings, optional
    **options
        Learner options: ``observer_settings`` (:class:`ObserverSettings`; output learners), and for the network
        output learners ``C`` (measurement matrix, shape (q, n s)), ``intra_error``, ``inter_error``,
        ``within_cluster_gain`` (``output-full``: :func:`within_cluster_shaping`);
        ``closed_loop=False`` skips the observer-in-the-loop simulation of the output learners.

    Returns
    -------
    LearningRun
        An :class:`OutputLearningRun` (with ``observer``) for the output learners, also with ``closed_loop``
        (the learned gain on the observer's estimate, simulated: :func:`simulate_observer_loop`).

    Raises
    ------
    ModelError
        Unknown learner, or a plant that does not fit it.
    AssumptionError
        No stabilizing behaviour / initial gain.
    """
    spec = learner_spec(plant, learner)
    settings = settings or LearningSettings()
    t0 = time.perf_counter()
    setup = spec.prepare(plant, settings, options)
    traj, exploration, discard, settings = _explore(spec, plant, settings, setup)
    t1 = time.perf_counter()
    try:
        est, observer = spec.fit(plant, setup, traj, settings, discard)
    except ConvergenceError as exc:
        text = str(exc).splitlines()[0]
        if "is indefinite" not in text or spec.kind.startswith("output") or spec.name == "decentral":
            raise  # (the output learners' message already names the observer's estimate, the areas' the coupling)
        # The experiment checked that the behaviour gain stabilizes the plant, so the data are at fault.
        band = f"move the band (band, --band; now {settings.band[0]:.3g},{settings.band[1]:.3g} rad/s)"
        changes = [f"drop more of the start (discard, --discard; now {discard:.3g} s)",
                   f"lengthen the record (n_intervals, --samples; now {settings.n_intervals})", band]
        if settings.noise_std > 0:
            changes.insert(0, f"average the noise with longer intervals (interval, --interval; now "
                              f"{settings.interval:g} s)")
        if setup.band_limit is not None and settings.band[1] > setup.band_limit:
            changes.insert(0, changes.pop(changes.index(band)) + ": it reaches above the fast modes' half")
        first = "K0 was checked to stabilize the plant" if "P_0 is" in text else "K0 stabilizes the plant (checked)"
        raise ConvergenceError(f"{text}; here {first}, so the data are at fault: " + ", ".join(changes[:-1])
                               + f" or {changes[-1]}", exc.history) from None
    except RankError as exc:
        # The learner sees only the data; the experiment knows the band and the plant's modes behind it.
        unknowns = n_unknowns(*setup.dims)
        seconds = RECORD_CYCLES * np.pi * unknowns / settings.band[1]
        where = "set by the plant's modes" if "band" in setup.notes else "as given"
        text = str(exc).splitlines()[0]
        if setup.band_limit is not None:
            # The learner, blind to the fast modes, may advise more bandwidth; a reduced learner's band must stay
            # below them, so the record is the way out: keep the learner's diagnosis, replace its advice.
            text = text.split("; ")[0]
        needed = int(np.ceil(seconds / settings.interval))
        if settings.n_intervals is not None and needed <= settings.n_intervals:
            # The record already has that length: the rule of thumb is met, so more of it is not the way out
            # (it was advising the very --samples in use); the band and the plant's conditioning are.
            advice = (f"the record ({settings.n_intervals} intervals) already meets that, so the data are "
                      "ill-conditioned rather than short: widen the band (--band) or check the slow coordinates "
                      "(T) for near-dependent rows")
        else:
            advice = f"--samples {needed} at --interval {settings.interval:g}"
        raise RankError(
            f"{text}; here the band ends at {settings.band[1]:.4g} rad/s ({where}), so "
            f"{unknowns} unknowns need about {seconds:.3g} s of learning data: {advice}"
        ) from None
    t2 = time.perf_counter()
    verdict = spec.judge(plant, est.K_)
    if verdict.stable is False:
        warn(
            f"the learned gain does not stabilize the full plant (largest real part of the closed loop "
            f"{verdict.max_real_pole:.4g}): do not apply it; see the uncertainty and the settings that were used",
            SptoolboxWarning)
    uncertainty, seconds = gain_uncertainty(est, settings)
    closed_loop, t3, c3 = None, time.perf_counter(), time.process_time()
    if spec.closed_loop is not None and options.get("closed_loop", True):
        closed_loop = spec.closed_loop(plant, setup, est, verdict)
    loop_seconds, loop_cpu = time.perf_counter() - t3, time.process_time() - c3
    common = dict(learner=est, learner_kind=spec.kind, trajectory=traj, plant=plant, settings=settings,
                  exploration=exploration, discard=discard, uncertainty=uncertainty, notes=setup.notes,
                  **verdict.as_dict())
    if setup.parts.get("within_cluster_gain") is not None:  # (shaped exploration: in the JSON's exploration)
        common["extra"] = {**common["extra"], "within_cluster_gain": setup.parts["within_cluster_gain"]}
    if observer is None:
        timings = {"simulate_s": t1 - t0, "learn_s": t2 - t1}
    else:
        timings = {"simulate_s": t1 - t0, "observe_s": est.observe_time_, "learn_s": (t2 - t1) - est.observe_time_}
    if uncertainty is not None:
        timings["uncertainty_s"] = seconds
    if closed_loop is not None:
        timings["closed_loop_s"] = loop_seconds
        timings["closed_loop_cpu_s"] = loop_cpu  # (process CPU, for CPU-time tables that leave the loop out)
    if observer is None:
        return LearningRun(timings=timings, **common)
    return OutputLearningRun(timings=timings, observer=observer, closed_loop=closed_loop, **common)


def gain_uncertainty(est: Any, settings: LearningSettings) -> tuple[GainUncertainty | None, float]:
    """The learned gain's block-jackknife uncertainty, warned about when it is large; and its seconds.

    Parameters
    ----------
    est : OffPolicyADP
        A fitted learner.
    settings : LearningSettings
        ``uncertainty_blocks`` (None: skipped).

    Returns
    -------
    uncertainty : GainUncertainty or None
    seconds : float
    """
    if settings.uncertainty_blocks is None:
        return None, 0.0
    t0 = time.perf_counter()
    u = est.uncertainty(n_blocks=settings.uncertainty_blocks)
    seconds = time.perf_counter() - t0
    if u.failed and any("numerical rank" in f for f in u.failed):
        warn(
            f"the record is too short to check the learned gain: without one of its {u.n_blocks} blocks the data no "
            f"longer determine it ({u.failed[0]}); the gain rests on about the least data that could give it: "
            "lengthen the record (n_intervals, --samples) to have it checked", UncertaintyWarning)
    elif u.failed:
        warn(
            f"the learned gain is not supported by its own data: refitting without one block of the record failed "
            f"({u.failed[0]}); {_ADVICE}", UncertaintyWarning)
    elif u.K_rel > UNCERTAINTY_WARN:
        worst = int(np.argmax(u.block_K_rel))
        where = ("the first block (a transient left in? raise discard, --discard)" if worst == 0 else
                 f"block {worst} of {u.n_blocks}")
        warn(
            f"the data pin the learned gain only to {100 * u.K_rel:.2g} % (block jackknife over {u.n_blocks} "
            f"blocks; above {100 * UNCERTAINTY_WARN:g} %; most sensitive to {where}): {_ADVICE}",
            UncertaintyWarning)
    return u, seconds


def simulate_experiment(
    plant: Plant, learner: LearnerKind = "slow", settings: LearningSettings | None = None
) -> tuple[Trajectory, Any, float, dict[str, Any]]:
    """The exploration experiment a learner on ``plant`` gets: behaviour ``u = -K0 y + e(t)`` from ``x0``.

    The front half of :func:`run_experiment` for the slow and full learners of an SP plant. Records
    ``settings.n_intervals`` learning intervals after the discard window (the boundary layer, recorded too so
    the learner can drop it). For a ``kind = "lti"`` plant the state ``x`` of the trajectory is the original
    state (``x = Tcal^-1 [y; z]``) and the full-state weights are mapped to it.

    Returns
    -------
    trajectory : Trajectory
    exploration : SumOfSinusoids
    discard : float
        Seconds the learner should drop.
    weights : dict
        ``Q``, ``R``, ``K0`` for the learner, in the coordinates of the trajectory's signal.
    """
    if learner not in ("slow", "full"):
        raise ModelError(f"learner must be 'slow' or 'full'; found {learner!r}")
    settings = settings or LearningSettings()
    spec = LEARNERS[("sp", learner)]
    setup = spec.prepare(plant, settings, {})
    traj, exploration, discard, _ = _explore(spec, plant, settings, setup)
    return traj, exploration, discard, setup.parts["weights"]


def run_learning(
    plant: Plant, learner: LearnerKind | Literal["decentral"] = "slow", settings: LearningSettings | None = None
) -> LearningRun:
    """Simulate an exploration experiment on ``plant``, learn from its data, and judge the gain.

    The behaviour policy is ``u = -K0 y + e(t)`` (slow) or ``u = -K0_full x + e(t)`` (full) with ``K0`` from
    the design table (zeros when the plant is stable and none is given), from ``x0`` of the design table.
    ``decentral`` (a plant whose model file has ``areas``) runs the slow learner's experiment and learns each
    area's block of ``K`` from the area's own rows of ``y`` and columns of ``u`` (the diagonal blocks of ``K0``
    start it). ``run_experiment(plant, learner, settings)`` for an SP / LTI plant.

    Parameters
    ----------
    plant : Plant
    learner : {"slow", "full", "decentral"}
    settings : LearningSettings, optional

    Returns
    -------
    LearningRun

    Raises
    ------
    AssumptionError
        No stabilizing initial gain.
    """
    if learner not in ("slow", "full", "decentral"):
        raise ModelError(f"learner must be 'slow', 'full' or 'decentral'; found {learner!r}")
    return run_experiment(plant, learner, settings)


def run_network_learning(
    plant: NetworkPlant, learner: NetworkLearner = "central", settings: LearningSettings | None = None
) -> LearningRun:
    """Simulate an exploration experiment on a clustered network, learn, and judge.

    ``central`` and ``decentral`` explore through the reduced input ``u = M u_tilde`` with behaviour
    ``u_tilde = -K0 y + e(t)`` (``y = T x``, the cluster averages; ``decentral`` uses the diagonal blocks of
    ``K0``); ``full`` explores every agent input with ``u = -K0_full x + e(t)`` (default ``M K0 T``).
    ``run_experiment(plant, learner, settings)`` for a network.

    Parameters
    ----------
    plant : NetworkPlant
    learner : {"full", "central", "decentral"}
    settings : LearningSettings, optional

    Returns
    -------
    LearningRun
    """
    if learner not in NETWORK_LEARNERS:
        raise ModelError(f"learner must be one of {', '.join(NETWORK_LEARNERS)} for a network; found {learner!r}")
    return run_experiment(plant, learner, settings)


def run_output_learning(
    plant: Plant,
    settings: LearningSettings | None = None,
    observer_settings: ObserverSettings | None = None,
) -> OutputLearningRun:
    """Output-feedback experiment on an SP plant with an output matrix ``C`` (paper Section 7.3).

    Simulates the plant under ``u = -K0_q q + e(t)`` (``K0_q = K0 T C^+``, see :mod:`sptoolbox.experiment`) with
    the slow learner's exploration band, records ``q = C x`` (and the true ``x`` for judging), runs
    :class:`~sptoolbox.learn.OutputFeedbackADP` with the observer of ``observer_settings``, and judges the gain
    against Kbar on the full plant (:func:`~sptoolbox.experiment.judge`). ``run_experiment(plant, "output", ...)``.

    Parameters
    ----------
    plant : Plant
        Its system must have ``C`` (e.g. ``load_model("chow-kokotovic-output")``).
    settings : LearningSettings, optional
        ``n_intervals`` after the discard window; ``discard=None`` drops ``max(10 slowest fast time constants,
        10 / min |Re eig(A_hat - G C)|)``.
    observer_settings : ObserverSettings, optional

    Returns
    -------
    OutputLearningRun
        ``learner_kind = "output"``; ``observer`` holds the estimation errors (``rms_error_slow`` over the
        learning window, ...), the prior and the observer poles.
    """
    run = run_experiment(plant, "output", settings, observer_settings=observer_settings)
    assert isinstance(run, OutputLearningRun)
    return run


def run_network_output_learning(
    plant: Any,
    learner: NetworkOutputLearner = "central",
    settings: LearningSettings | None = None,
    observer_settings: ObserverSettings | None = None,
    *,
    C: np.ndarray | None = None,
    intra_error: float = 0.2,
    inter_error: float = 0.5,
    closed_loop: bool = True,
    within_cluster_gain: float | None = None,
) -> OutputLearningRun:
    """Observer-based learning on a clustered network: reduced (``central``) or full-dimensional (``full``).

    One full-order observer (all ``n s`` agent states, prior :func:`network_observer_prior`) estimates the state
    from ``q = C x`` (default :func:`network_output_matrix`). ``central``: the cluster averages of the estimate,
    ``y_hat = T x_hat``, and the reduced input ``u_tilde`` (``u = M u_tilde``) feed the Kleinman core (reference:
    the aggregate Kbar); ``full``: the whole estimate and every agent input (reference: the full LQR). The
    behaviour is ``u_tilde = -K0 T C^+ q + e(t)`` (``central``) or ``u = -M K0 T C^+ q + e(t)`` (``full``), checked
    to stabilize. ``observer_settings.prior`` decides ``B_hat``: ``"informed"`` uses the true input matrix
    (``B M`` or ``B``), ``"paper"`` none; ``slow_error`` / ``fast_error`` do not apply (the coupling errors do).
    ``run_experiment(plant, f"output-{learner}", ...)``.

    Parameters
    ----------
    plant : NetworkPlant
    learner : {"central", "full"}
    settings : LearningSettings, optional
    observer_settings : ObserverSettings, optional
    C : ndarray of shape (q, n s), optional
        What is measured (default :func:`network_output_matrix`).
    intra_error, inter_error : float
        Relative errors of the prior's intra- and inter-cluster couplings.
    closed_loop : bool, default True
        After learning, simulate the learned gain on the observer's estimate, ``u = -K T x_hat`` (``central``:
        the reduced input through ``B M``; ``full``: ``T = I``), against the same gain on the true state, from
        the design's ``x0`` or, without one (``network25``), :func:`sptoolbox.models.network_initial_state`
        (``closed_loop.x0_source`` says which; :func:`simulate_observer_loop`). False skips it.
    within_cluster_gain : float, optional
        ``full`` only: explore ``within_cluster_gain`` times more strongly in the within-cluster directions of the
        agent inputs than in the cluster-wide ones (:func:`within_cluster_shaping`; ``>= 1``). On ``network25``
        the full design learns with 20 and 24,000 intervals (on four seeds of five) and fails unshaped
        (docs/output.md).

    Returns
    -------
    OutputLearningRun
        ``learner_kind`` is ``"output-central"`` or ``"output-full"``; ``closed_loop`` the
        :class:`ObserverLoop` (None with ``closed_loop=False``).
    """
    if learner not in ("central", "full"):
        raise ModelError(f"learner must be 'central' or 'full' for network output feedback; found {learner!r}")
    if not hasattr(plant, "network"):
        raise ModelError("run_network_output_learning needs a clustered network plant (load_model of a "
                         f"clustered_network file); got {type(plant).__name__} (an SP plant: run_output_learning)")
    shaping = {} if within_cluster_gain is None else {"within_cluster_gain": within_cluster_gain}
    run = run_experiment(plant, f"output-{learner}", settings, observer_settings=observer_settings, C=C,
                         intra_error=intra_error, inter_error=inter_error, closed_loop=closed_loop, **shaping)
    assert isinstance(run, OutputLearningRun)
    return run


def learn_from_data(
    trajectory: Trajectory,
    design: Design | Plant,
    learner: LearnerKind = "slow",
    *,
    plant: Plant | None = None,
    interval: float | None = None,
    discard: float = 0.0,
    settings: LearningSettings | None = None,
) -> LearningRun:
    """Learn from recorded data with the weights of ``design``; judge against ``plant`` when one is given.

    Parameters
    ----------
    trajectory : Trajectory
        Recorded data: ``y`` of shape (N, r) for the slow learner, ``x`` of shape (N, n) for the full one, and
        ``u`` of shape (N, m).
    design : Design or Plant
        Weights (``Q``, ``R``, ``K0``; full: ``Q_full``, ``R_full``, ``K0_full``), or a plant whose design table
        gives them (for a ``kind = "lti"`` plant the full-state data ``x`` are in its original coordinates).
    learner : {"slow", "full"}
    plant : Plant, optional
        A model to judge the result against; without one, no reference is computed.
    interval : float, optional
        Learning interval (default: the trajectory's, else its sample spacing).
    discard : float
        Seconds of initial data dropped.
    settings : LearningSettings, optional
        ``tol`` and ``max_iter`` of the iteration.

    Returns
    -------
    LearningRun
    """
    settings = settings or LearningSettings()
    if learner == "slow" and trajectory.y is None:
        raise DataError("the slow learner needs the measured signal y (columns y1..yr); the data have none")
    if learner == "full" and trajectory.x is None:
        raise DataError("the full-state learner needs the state x (columns x1..xn); the data have none")
    Tcal = None
    if isinstance(design, Plant):
        Tcal = transform(design) if learner == "full" else None
        design = design.design
    if not isinstance(design, Design):
        raise ModelError(
            f"design must be the Design (or the Plant) of a singularly perturbed or LTI plant; found "
            f"{type(design).__name__} (a clustered network's weights are learned with `sptoolbox learn NETWORK`)"
        )
    n_slow = design.Q.shape[0]
    weights = learner_weights(design, learner, n_slow)
    check_data_columns(trajectory, learner, weights)
    if weights["K0"] is None and plant is not None:
        weights["K0"] = check_initial_gain(plant, learner, None)
    if Tcal is not None:
        weights = full_weights_in_x(weights, Tcal)
    t0 = time.perf_counter()
    est = make_sp_learner(learner, weights, settings, discard, interval).fit(trajectory)
    t1 = time.perf_counter()
    verdict = Verdict() if plant is None else judge_sp(plant, learner, est.K_)
    uncertainty, seconds = gain_uncertainty(est, settings)
    timings = {"simulate_s": 0.0, "learn_s": t1 - t0}
    if uncertainty is not None:
        timings["uncertainty_s"] = seconds
    return LearningRun(learner=est, learner_kind=learner, trajectory=trajectory, plant=plant,
                       timings=timings, settings=settings, discard=discard, uncertainty=uncertainty,
                       **verdict.as_dict())
