"""The slow-state and full-state learners of a singularly perturbed (or LTI) plant: weights, K0, judge, steps.

The model generates the data and judges the result; the learner in the middle only ever receives the
:class:`~sptoolbox.sim.Trajectory` and the design weights.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from .._core._warn import warn
from ..errors import DataError, SptoolboxWarning
from ..learn import FullStateADP, OffPolicyADP, SlowStateADP
from ..models import Design, Plant
from ..sim import Trajectory
from ._run import Verdict
from ._settings import LearningSettings
from ._spec import LearnerSpec, Setup
from ._steps import (
    DEFAULT_INTERVALS,
    RECORD_CYCLES,
    boundary_layer,
    closed_loop_margin,
    default_record,
    require_stabilizing,
)

__all__ = ["LearnerKind", "exploration_band", "learner_weights", "judge", "SP_SPECS"]

LearnerKind = Literal["slow", "full"]


def exploration_band(plant: Plant, learner: LearnerKind) -> tuple[float, float]:
    """Default exploration band for a learner on ``plant`` (rad/s).

    The slow learner gets :func:`sptoolbox.sim.default_band`: well below the fast bandwidth, so the data obey
    the slow model (docs/theory/algorithm-1.md#exploration-band). The full-state learner must identify the
    fast modes too, so its band reaches twice the fastest mode of the full plant (docs/theory/algorithm-1.md#rank).
    """
    from ..sim import default_band

    lo, hi = default_band(plant.system)
    if learner == "slow":
        return lo, hi
    fastest = float(np.max(np.abs(np.linalg.eigvals(plant.system.full().A))))
    return lo, max(2.0 * fastest, 2.0 * hi)


def default_notes(system: Any) -> dict[str, str]:
    """How the defaults follow from the plant's modes, one line each (``exploration.rule`` of ``learn --json``).

    Parameters
    ----------
    system : SingularlyPerturbedSystem

    Returns
    -------
    dict
        ``band``, ``discard`` and ``record``: the rule and the plant's numbers it used.
    """
    fast = system.fast_bandwidth
    decay = system.fast_decay_rate
    w_slow = float(np.max(np.abs(np.linalg.eigvals(system.slow().A))))
    return {
        "band": (f"top = min(fast / 20, 10 w_slow), raised to min(w_slow, fast / 2) when below w_slow / 2; "
                 f"bottom = top / 10; with the fast modes' smallest modulus fast = {fast:.4g} rad/s and the slow "
                 f"model's largest w_slow = {w_slow:.4g} rad/s"),
        "discard": (f"10 / (slowest decay of the fast modes, min |Re eig(A22)| / eps = {decay:.4g} 1/s) = "
                    f"{boundary_layer(decay):.4g} s"),
        "record": (f"learning window >= {RECORD_CYCLES:g} pi unknowns / top of the band, and at least "
                   f"{DEFAULT_INTERVALS} intervals"),  # the numbers are filled in once the band is known
    }


def learner_weights(design: Design, learner: LearnerKind, n_slow: int) -> dict[str, Any]:
    """``Q``, ``R``, ``K0`` a learner gets from a design table (full: ``Q_full``, ``R_full``, ``K0_full``).

    The full-state ``K0`` defaults to the slow ``K0`` extended by zeros on ``z`` (``K0 T``), which stabilizes
    the full plant for small eps when ``K0`` stabilizes the slow model.

    Returns
    -------
    dict
        ``Q`` of shape (d, d), ``R`` of shape (m, m), ``K0`` of shape (m, d) or None (``d = n_slow`` or ``n``).
    """
    if learner == "slow":
        return {"Q": design.Q, "R": design.R, "K0": design.K0}
    K0 = design.K0_full
    if K0 is None and design.K0 is not None:
        n = design.Q_full.shape[0]
        K0 = np.hstack([design.K0, np.zeros((design.K0.shape[0], n - n_slow))])
    return {"Q": design.Q_full, "R": design.R_full, "K0": K0}


def check_initial_gain(
    plant: Plant, learner: LearnerKind, K0: np.ndarray | None, *, behaviour: bool = False
) -> np.ndarray:
    """Kleinman needs a stabilizing K0: refuse up front when there is none (the model is at hand here).

    With ``behaviour``, K0 is also the behaviour policy of a simulated experiment: for the slow learner it must
    then stabilize the full plant too, not only the slow model.

    Returns
    -------
    ndarray of shape (m, d)
        ``K0``, or zeros when the plant is Hurwitz and none is given.
    """
    s = plant.system
    if learner == "slow":
        A, B, what, key = s.slow().A, s.slow().B, "slow model (As, Bs)", "K0"
    else:
        A, B, what, key = s.full().A, s.full().B, "full plant (A, B)", "K0_full"
    m, dim = B.shape[1], A.shape[0]
    if K0 is None:
        require_stabilizing(A, subject=f"the {what} is Hurwitz (no {key} in the design table)", message=(
            f"the {what} is not Hurwitz (max Re eig {{margin:.4g}}) and the design table has no {key}: "
            f"give a stabilizing initial gain {key} of shape ({m}, {dim})"))
        K0 = np.zeros((m, dim))
    else:
        require_stabilizing(A - B @ K0, subject=f"{key} stabilizes the {what}", message=(
            f"{key} does not stabilize the {what} (max Re eig of the closed loop {{margin:.4g}}); "
            "Kleinman's iteration needs a stabilizing initial gain"))
    if behaviour and learner == "slow":
        # The data come from the full plant under u = -K0 y + e(t): a K0 that stabilizes the slow model but not
        # the full plant at this eps (eps above the eps* of K0) would drive the experiment unbounded.
        full = s.full()
        gain = f"{key} = 0 (no {key} in the design table)" if not np.any(K0) else key
        require_stabilizing(full.A - full.B @ K0 @ s.T, subject=f"{gain} stabilizes the full plant", message=(
            f"{gain} stabilizes the slow model but not the full plant at eps = {s.eps:g} (max Re eig of the "
            "full closed loop {margin:.4g}): the behaviour policy u = -K0 y + e(t) would drive the experiment "
            "unbounded; give a K0 that stabilizes the full plant (see `sptoolbox certify` for its eps*)"))
        # A behaviour gain that makes the slow loop as fast as the fast modes breaks the experiment's own time-scale
        # separation: the slow state then excites the fast modes, and the data leave the slow model.
        w_loop = float(np.max(np.abs(np.linalg.eigvals(A - B @ K0)))) if np.any(K0) else 0.0
        if w_loop > s.fast_bandwidth:
            warn(f"{key} makes the slow closed loop faster than the fast modes (its fastest mode {w_loop:.4g} rad/s, "
                 f"the fast modes from {s.fast_bandwidth:.4g} rad/s): the slow state then excites the fast modes and "
                 f"the data follow the slow model less well; use a gentler {key} (a slow loop below the fast modes)",
                 SptoolboxWarning)
    return np.asarray(K0, dtype=float)


def transform(plant: Plant | None) -> np.ndarray | None:
    """``[T; G]`` (x -> [y; z]) of a ``kind = "lti"`` plant, whose users measure the original state ``x``;
    ``None`` for explicit SP plants, whose state is ``[y; z]`` already."""
    dec = None if plant is None else getattr(plant, "decomposition", None)
    return None if dec is None else dec.transform


def full_weights_in_x(weights: dict[str, Any], Tcal: np.ndarray) -> dict[str, Any]:
    """Full-state weights on [y; z] expressed for x = Tcal^-1 [y; z]: Q -> Tcal' Q Tcal, K0 -> K0 Tcal."""
    out = dict(weights)
    out["Q"] = Tcal.T @ np.asarray(weights["Q"]) @ Tcal
    if weights.get("K0") is not None:
        out["K0"] = np.asarray(weights["K0"]) @ Tcal
    return out


def judge_sp(plant: Plant, learner_kind: LearnerKind, K: np.ndarray, *, in_x: bool = True) -> Verdict:
    """The :class:`Verdict` of a slow (vs Kbar) or full-state (vs the full LQR) gain; see :func:`judge`.

    With ``in_x`` (the experiment's convention), a full-state gain of a ``kind = "lti"`` plant is on the
    original ``x``: judged on ``[y; z]``, reported (reference and gap) on ``x``. Without it, on ``[y; z]``.
    Either way the costs are from the design's ``x0`` or expected over ``x0 ~ N(0, I)`` in the model file's
    coordinates (``x`` for ``kind = "lti"``, :attr:`Plant.initial_covariance`); ``extra["J_convention"]``
    says which.
    """
    from ..reference import cost_of_gain, full_lqr, slow_gain_cost, slow_lqr, slow_to_full_gain

    s, d = plant.system, plant.design
    x0, S0 = d.x0, plant.initial_covariance
    K = np.asarray(K, dtype=float)
    Tcal = transform(plant) if in_x and learner_kind != "slow" else None
    K_yz = K if Tcal is None else plant.gain_from_original(K)
    if learner_kind == "slow":
        ref = slow_lqr(s, d.Q, d.R).K
        J = slow_gain_cost(s, K_yz, d.Q, d.R, x0=x0, S0=S0)
        J_ref = slow_gain_cost(s, ref, d.Q, d.R, x0=x0, S0=S0)
        K_full = slow_to_full_gain(s, K_yz)
    else:
        ref = full_lqr(s, d.Q_full, d.R_full).K
        J = cost_of_gain(s, K_yz, d.Q_full, d.R_full, x0=x0, S0=S0)
        J_ref = cost_of_gain(s, ref, d.Q_full, d.R_full, x0=x0, S0=S0)
        K_full = K_yz
    full = s.full()
    stable, max_re = closed_loop_margin(full.A - full.B @ K_full)
    if Tcal is not None:
        ref = plant.gain_to_original(ref)
    return Verdict(reference_K=ref, K_rel_gap=float(np.linalg.norm(K - ref) / np.linalg.norm(ref)), J_on_full=J,
                   J_reference=J_ref, stable=stable, max_real_pole=max_re,
                   extra={"J_convention": plant.cost_convention})


def judge(plant: Plant, learner_kind: LearnerKind, K: np.ndarray) -> dict[str, Any]:
    """Compare a learned gain with the ground truth of ``plant`` (model-based).

    Parameters
    ----------
    plant : Plant
    learner_kind : {"slow", "full"}
    K : array_like of shape (m, r) (slow) or (m, n) (full, on ``[y; z]``)

    Returns
    -------
    dict
        :meth:`Verdict.as_dict`: ``reference_K``, ``K_rel_gap``, ``J_on_full``, ``J_reference``, ``stable``,
        ``max_real_pole``, ``extra`` (``J_convention``: how the costs treat the initial state).
    """
    return judge_sp(plant, learner_kind, K, in_x=False).as_dict()


def make_sp_learner(learner: LearnerKind, weights: dict[str, Any], settings: LearningSettings,
                    discard: float, interval: float | None) -> OffPolicyADP:
    """The unfitted :class:`~sptoolbox.learn.SlowStateADP` or :class:`~sptoolbox.learn.FullStateADP`."""
    cls = SlowStateADP if learner == "slow" else FullStateADP
    return cls(Q=weights["Q"], R=weights["R"], K0=weights["K0"], tol=settings.tol, max_iter=settings.max_iter,
               discard=discard, interval=interval)


def check_data_columns(trajectory: Trajectory, learner: LearnerKind, weights: dict[str, Any]) -> None:
    """Data and design must agree on the sizes; say so in terms of the file's columns, not of Q and R."""
    sig = "y" if learner == "slow" else "x"
    what = "slow states" if learner == "slow" else "states"
    r, m = np.shape(weights["Q"])[0], np.shape(weights["R"])[0]
    have = getattr(trajectory, sig).shape[1]
    if have != r:
        raise DataError(
            f"the data have {have} {sig} column(s) ({sig}1..{sig}{have}) but the design has {r} {what} "
            f"(Q is {r} x {r}): expected columns {sig}1..{sig}{r}"
        )
    if trajectory.n_inputs != m:
        raise DataError(
            f"the data have {trajectory.n_inputs} input column(s) (u1..u{trajectory.n_inputs}) but the design has "
            f"{m} input(s) (R is {m} x {m}): expected columns u1..u{m}"
        )


# --- the pipeline steps of the two learners ----------------------------------------------------------------------


def _prepare(learner: LearnerKind) -> Any:
    def prepare(plant: Plant, settings: LearningSettings, options: dict[str, Any]) -> Setup:
        s = plant.system
        weights = learner_weights(plant.design, learner, s.n_slow)
        weights["K0"] = check_initial_gain(plant, learner, weights["K0"], behaviour=True)
        behaviour = weights["K0"]
        Tcal = transform(plant)
        if learner == "full" and Tcal is not None:
            weights = full_weights_in_x(weights, Tcal)
        dim = s.n_slow if learner == "slow" else s.n_states
        return Setup(dims=(dim, s.n_inputs), n_explore=s.n_inputs, K0=behaviour,
                     default_discard=boundary_layer(s.fast_decay_rate), parts={"weights": weights, "Tcal": Tcal},
                     record_rule=default_record, notes=default_notes(s),
                     band_limit=0.5 * s.fast_bandwidth if learner == "slow" else None,
                     lightly_damped=s.fast_decay_rate < 0.2 * s.fast_bandwidth)

    return prepare


def _band(learner: LearnerKind) -> Any:
    def band(plant: Plant, setup: Setup, unknowns: int, duration: float) -> tuple[float, float]:
        return exploration_band(plant, learner)

    return band


def _simulate(learner: LearnerKind) -> Any:
    def simulate_sp(plant: Plant, setup: Setup, exploration: Any, n_record: int,
                    settings: LearningSettings) -> Trajectory:
        from ..sim import simulate

        s = plant.system
        traj = simulate(s, exploration, n_intervals=n_record, interval=settings.interval,
                        substeps=settings.substeps, K0=setup.K0, x0=plant.design.x0,
                        measure="slow" if learner == "slow" else "full", noise_std=settings.noise_std,
                        seed=settings.seed)
        Tcal = setup.parts["Tcal"]
        if learner == "full":
            # The simulator puts sensor noise on the measured y (= the state here); FullStateADP reads x.
            x = traj.y if Tcal is None else traj.y @ np.linalg.inv(Tcal).T
            return Trajectory(t=traj.t, u=traj.u, x=x, interval=traj.interval)
        if Tcal is not None:
            return Trajectory(t=traj.t, u=traj.u, y=traj.y, x=traj.x @ np.linalg.inv(Tcal).T,
                              interval=traj.interval)
        return traj

    return simulate_sp


def _fit(learner: LearnerKind) -> Any:
    def fit(plant: Plant, setup: Setup, traj: Trajectory, settings: LearningSettings,
            discard: float) -> tuple[Any, None]:
        est = make_sp_learner(learner, setup.parts["weights"], settings, discard, settings.interval)
        return est.fit(traj), None

    return fit


def _judge(learner: LearnerKind) -> Any:
    def judge_gain(plant: Plant, K: np.ndarray) -> Verdict:
        return judge_sp(plant, learner, K)

    return judge_gain


def _spec(learner: LearnerKind, description: str) -> LearnerSpec:
    return LearnerSpec(name=learner, family="sp", kind=learner, description=description,
                       prepare=_prepare(learner), band=_band(learner), simulate=_simulate(learner),
                       fit=_fit(learner), judge=_judge(learner))


SP_SPECS = (
    _spec("slow", "Algorithm 1: the slow state y only, u = -K0 y + e(t); judged against Kbar (slow LQR)"),
    _spec("full", "the full state x, u = -K0_full x + e(t); judged against the full LQR"),
)
