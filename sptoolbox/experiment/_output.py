"""Output feedback (paper Section 4, Algorithm 2; Section 7.3): the observer's prior and the observer learners.

The model generates the data and judges the result; in between, the :class:`~sptoolbox.learn.OutputFeedbackADP`
learner sees only the record ``(t, q, u)``, the observer's design matrices and the weights. The observer's prior
(``A_hat``, optionally ``B_hat``) is built here from the model with documented errors, standing in for a
designer's approximate knowledge.

Behaviour policy and why no coupled plant/observer simulation is needed: the exploration runs under
``u = -K0_q q + e(t)``, a static feedback of the *measured output* with ``K0_q = K0 T C^+`` (the slow gain of the
design table applied to the least-squares state ``C^+ q``), checked to stabilize the plant. The input never
depends on the estimate, so the plant is simulated exactly (matrix exponentials, :func:`sptoolbox.sim.simulate`)
and the observer runs over the record afterwards, as it would over logged data; the nonlinear, stiff
observer/weight ODE is integrated by CasADi's CVODES inside the observer. Only after learning, to judge the
controller as it would be applied (``u = -K T x_hat``), are the plant and the observer simulated together
(:mod:`sptoolbox.experiment._observer_loop`).
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from ..errors import ConvergenceError, ModelError
from ..learn import NeuroAdaptiveObserver, OutputFeedbackADP, kalman_observer_gain
from ..models import Plant
from ..sim import Trajectory
from ._network import judge_network_verdict, network_band
from ._observer_loop import ObserverLoop, closed_loop_horizon, simulate_observer_loop
from ._run import Verdict
from ._settings import LearningSettings, ObserverSettings
from ._sp import judge_sp
from ._spec import LearnerSpec, Setup
from ._steps import boundary_layer, require_stabilizing

__all__ = [
    "sp_observer_prior",
    "make_observer",
    "output_behaviour_gain",
    "observer_error_map",
    "network_output_matrix",
    "network_observer_prior",
    "NetworkOutputLearner",
    "network_loop_initial_state",
    "within_cluster_shaping",
    "OUTPUT_SPECS",
]

NetworkOutputLearner = Literal["central", "full"]

#: The shaped exploration with which the full-order design learns on ``network25`` (``paper.table_2``'s
#: ``full_shaped``): measured on seeds 0-4, gain 20 learns on four with 24,000 intervals and on three with 16,000;
#: gains 10, 15, 30 and 50 fail more often (docs/output.md, "Networks and Table 2").
SHAPED_FULL_GAIN = 20.0
SHAPED_FULL_INTERVALS = 24000


def sp_observer_prior(system: Any, settings: ObserverSettings | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """``(A_hat, B_hat)`` for a singularly perturbed plant in original time, as :class:`ObserverSettings` says.

    Returns
    -------
    A_hat : ndarray of shape (n, n)
        ``[[(1 + s) A11 - shift I, (1 + s) A12], [(1 + f) A21 / eps, (1 + f) A22 / eps]]``.
    B_hat : ndarray of shape (n, m) or None
        ``(1 + b) [B1; B2 / eps]``, or None when the prior leaves ``B`` unknown.
    """
    settings = settings or ObserverSettings()
    slow, fast, inp = settings.resolved()
    s = system
    r = s.n_slow
    A_hat = np.block([
        [(1 + slow) * s.A11 - settings.shift * np.eye(r), (1 + slow) * s.A12],
        [(1 + fast) * s.A21 / s.eps, (1 + fast) * s.A22 / s.eps],
    ])  # fmt: skip
    B_hat = None if inp is None else (1 + inp) * np.vstack([s.B1, s.B2 / s.eps])
    return A_hat, B_hat


def make_observer(A_hat: np.ndarray, C: np.ndarray, B_hat: np.ndarray | None,
                  settings: ObserverSettings | None = None) -> NeuroAdaptiveObserver:
    """The :class:`NeuroAdaptiveObserver` of ``settings`` for a prior ``(A_hat, B_hat)`` and output matrix ``C``."""
    settings = settings or ObserverSettings()
    G = kalman_observer_gain(A_hat, C, measurement=settings.measurement)
    return NeuroAdaptiveObserver(A_hat=A_hat, G=G, C=C, B_hat=B_hat, hidden_units=settings.hidden_units,
                                 eta1=settings.eta1, eta2=settings.eta2, rho1=settings.rho1, rho2=settings.rho2,
                                 seed=settings.seed)


def output_behaviour_gain(A: np.ndarray, B: np.ndarray, C: np.ndarray, K0: np.ndarray | None,
                          T: np.ndarray, *, what: str = "the plant") -> np.ndarray:
    """Behaviour gain on the measured output, ``K0_q = K0 T C^+``, checked to stabilize ``A - B K0_q C``.

    Raises
    ------
    AssumptionError
        The output feedback does not stabilize the plant (and the plant is not stable without it).
    """
    m = B.shape[1]
    K0q = np.zeros((m, C.shape[0])) if K0 is None else np.asarray(K0) @ T @ np.linalg.pinv(C)
    require_stabilizing(A - B @ K0q @ C, subject=f"the output feedback u = -K0 T C^+ q stabilizes {what}", message=(
        f"the output feedback u = -K0 T C^+ q does not stabilize {what} (max Re eig {{margin:.4g}}): the "
        "exploration needs a stabilizing behaviour; give a K0 for which it does, or measure more states"))
    return K0q


def observer_error_map(A: np.ndarray, B: np.ndarray, observer: NeuroAdaptiveObserver) -> np.ndarray:
    """Model-based prediction of the observer's low-frequency estimation error: ``e = x - x_hat ~ E [x; u]``.

    ``E = -N (A_hat N)^+ [A - A_hat, B - B_hat]`` with ``N`` an orthonormal basis of ``ker C`` (derived in
    docs/output.md): once the network has cancelled the part of ``g`` the output error sees, what remains lies in
    ``ker C`` and is fixed by the prior, whatever ``G`` and the learning rates are. Valid for inputs and states
    varying well below the observer poles. Uses the true ``A``, ``B``: an analysis tool, not part of a learner.

    Returns
    -------
    ndarray of shape (n, n + m)
    """
    import scipy.linalg

    d = observer.validate(n_inputs=B.shape[1])
    N = scipy.linalg.null_space(d.C)
    if N.shape[1] == 0:
        return np.zeros((A.shape[0], A.shape[0] + B.shape[1]))
    B_hat = np.zeros_like(B) if d.B_hat is None else d.B_hat
    return -N @ np.linalg.pinv(d.A_hat @ N) @ np.hstack([A - d.A_hat, B - B_hat])


def _observer_summary(est: OutputFeedbackADP, K0q: np.ndarray, predicted: float | None, prior: str) -> dict[str, Any]:
    err = est.estimation_error_
    d = est.observer_.design_
    obs = est.observer_
    return {
        "rms_error_slow": err["rms_slow"],
        "rms_error_fast": err["rms_fast"],
        "transient_discarded_s": float(est.transient_discarded_),
        "hidden_units": int(obs.hidden_units),
        "rms_error_slow_relative": err["rms_slow_relative"],
        "max_error_slow": err["max_slow"],
        "rms_output_error": err["rms_output"],
        "predicted_rms_error_slow": predicted,
        "prior": prior,
        "eta1": float(obs.eta1), "eta2": float(obs.eta2), "rho1": float(obs.rho1), "rho2": float(obs.rho2),
        "poles": [[float(p.real), float(p.imag)] for p in sorted(d.observer_poles, key=lambda z: (z.real, z.imag))],
        "behaviour_gain": np.asarray(K0q).tolist(),
        "window": [err["t_start"], err["t_end"]],
    }


def _fit_with_prediction(est: OutputFeedbackADP, traj: Any, E: Any, T: Any) -> float | None:
    """Fit ``est`` on ``traj``; return the error law's predicted slow RMS over the learning window.

    A failed fit raises its ConvergenceError with the prediction attached (:func:`_attach_prediction`).
    """
    try:
        est.fit(traj)
    except ConvergenceError as exc:
        _attach_prediction(exc, E, T, traj)
        raise
    err = est.estimation_error_
    return _predicted_rms(E, T, traj, (err["t_start"], err["t_end"]))


def _attach_prediction(exc: Exception, E: np.ndarray, T: np.ndarray, traj: Any) -> None:
    """Add the error law's prediction to the measured errors a failed learner attached to its exception."""
    err = getattr(exc, "estimation_error", None)
    if isinstance(err, dict):
        err["predicted_rms_slow"] = _predicted_rms(E, T, traj, (err["t_start"], err["t_end"]))


def _predicted_rms(E: np.ndarray, T: np.ndarray, traj: Any, window: tuple[float, float]) -> float:
    sel = (traj.t >= window[0] - 1e-12) & (traj.t <= window[1] + 1e-12)
    pred = np.hstack([traj.x, traj.u])[sel] @ E.T @ T.T
    return float(np.sqrt(np.mean(np.sum(pred**2, axis=1))))


def network_output_matrix(network: Any, per_cluster: int = 2) -> np.ndarray:
    """Measurement ``C`` of a clustered network: the first ``per_cluster`` agents listed in each cluster.

    The paper does not say what its network observer measures. The default, two agents of each cluster (the
    reference agent and the next; 10 of the 25 outputs of ``network25``), leaves most agents to be estimated
    while keeping ``(C, A_hat)`` comfortably observable.

    Returns
    -------
    ndarray of shape (r * per_cluster * s, n s)
    """
    s = network.state_dim
    agents = [a for members in network.clusters for a in list(members)[:per_cluster]]
    rows = [a * s + j for a in agents for j in range(s)]
    return np.eye(network.n_states)[rows]


def network_observer_prior(network: Any, *, intra_error: float = 0.2, inter_error: float = 0.5,
                           shift: float = 0.5) -> np.ndarray:
    """``A_hat`` of a clustered network: every coupling weight off by a relative error (paper Section 7.3).

    Intra-cluster weights are scaled by ``1 + intra_error``, inter-cluster ones by ``1 + inter_error`` (the
    paper: 20 % and 50 % off), and ``-shift I`` is added because a Laplacian has the consensus eigenvalue 0:
    ``A_hat = I ⊗ F - Lap_hat ⊗ I_s - shift I``.

    Returns
    -------
    ndarray of shape (n s, n s)
    """
    n, s = network.n_agents, network.state_dim
    w = network.edge_weight * np.where(network.internal_edges, 1.0 + intra_error, 1.0 + inter_error)
    L = np.zeros((n, n))
    for (i, j), wij in zip(network.edge_index, w, strict=True):
        L[i, j] -= wij
        L[j, i] -= wij
        L[i, i] += wij
        L[j, j] += wij
    return np.kron(np.eye(n), np.asarray(network.F)) - np.kron(L, np.eye(s)) - shift * np.eye(n * s)


def within_cluster_shaping(network: Any, gain: float) -> np.ndarray:
    """Input shaping ``W = P + gain (I - P)``: exploration ``gain`` times stronger within clusters than across.

    ``P = M M^+`` projects an agent input onto its cluster-constant part (``M`` maps cluster inputs to agent
    inputs), so ``W e`` leaves the part of an exploration ``e`` that moves whole clusters as it is and multiplies
    the part that moves agents against their cluster mates by ``gain``. The full-order design needs this on a
    clustered network: its within-cluster (fast) directions are excited only weakly by an unshaped exploration, so
    its data matrix is so ill-conditioned that the observer's estimation error decides the gain
    (docs/output.md, "Networks and Table 2"). Uses only the cluster membership, as Algorithm 3 does.

    Parameters
    ----------
    network : ClusteredNetwork or NetworkPlant
        A network, or a network plant (its ``network``).
    gain : float
        ``>= 1``; 1 gives ``W = I`` (no shaping).

    Returns
    -------
    ndarray of shape (m, m)
        ``m`` agent inputs.

    Raises
    ------
    ModelError
        ``gain`` is not a finite number of at least 1, or ``network`` is not a clustered network.
    """
    g = _option_number("within_cluster_gain", gain, ">= 1", lambda v: v >= 1.0)
    network = getattr(network, "network", network)
    if not hasattr(network, "M"):
        raise ModelError(f"within_cluster_shaping needs a clustered network (or its plant); got "
                         f"{type(network).__name__}")
    M = np.asarray(network.M, dtype=float)
    P = M @ np.linalg.pinv(M)
    return P + g * (np.eye(M.shape[0]) - P)


# --- the pipeline steps of the observer learners -----------------------------------------------------------------


def _observer_settings(options: dict[str, Any]) -> ObserverSettings:
    return options.get("observer_settings") or ObserverSettings()


def _prepare_sp(plant: Plant, settings: LearningSettings, options: dict[str, Any]) -> Setup:
    """SP plant with ``C``: observer from :func:`sp_observer_prior`, behaviour ``K0 T C^+`` on ``q``."""
    observer_settings = _observer_settings(options)
    s, d = plant.system, plant.design
    if s.C is None:
        raise ModelError(f"output feedback needs a plant with an output matrix C; {plant.name} has none "
                         "(try chow-kokotovic-output, or add C to the model file)")
    C = s.C
    full = s.full()
    A_hat, B_hat = sp_observer_prior(s, observer_settings)
    observer = make_observer(A_hat, C, B_hat, observer_settings)
    design = observer.validate(n_inputs=s.n_inputs)  # up front: bad priors fail before anything is simulated
    if d.K0 is None:
        require_stabilizing(s.slow().A, message="the slow model is not Hurwitz and the design table has no K0: "
                            "give a stabilizing K0")
    K0 = np.zeros((s.n_inputs, s.n_slow)) if d.K0 is None else d.K0
    K0q = output_behaviour_gain(full.A, full.B, C, K0, s.T, what=f"{plant.name}")
    parts = {"observer": observer, "A": full.A, "B": full.B, "C": C, "system": s, "T": s.T, "fast_map": s.G,
             "Q": d.Q, "R": d.R, "K0": K0, "average": s.T, "prior": observer_settings.describe()}
    return Setup(dims=(s.n_slow, s.n_inputs), n_explore=s.n_inputs, K0=K0q,
                 default_discard=boundary_layer(s.fast_decay_rate, design.slowest_rate), parts=parts)


def _band_sp(plant: Plant, setup: Setup, unknowns: int, duration: float) -> tuple[float, float]:
    from ..sim import default_band

    return default_band(plant.system)


def _prepare_network(learner: NetworkOutputLearner) -> Any:
    def prepare(plant: Any, settings: LearningSettings, options: dict[str, Any]) -> Setup:
        """One full-order observer of the network (prior :func:`network_observer_prior`) from ``q = C x``."""
        from ..models import LTISystem

        observer_settings = _observer_settings(options)
        intra_error = _coupling_error("intra_error", options.get("intra_error", 0.2))
        inter_error = _coupling_error("inter_error", options.get("inter_error", 0.5))
        net, d = plant.network, plant.design
        A, B = net.full().A, net.full().B
        C = options.get("C")
        C = network_output_matrix(net) if C is None else np.asarray(C, dtype=float)
        A_hat = network_observer_prior(net, intra_error=intra_error, inter_error=inter_error,
                                       shift=observer_settings.shift)
        _, _, inp = observer_settings.resolved()
        Bin = B @ net.M if learner == "central" else B
        B_hat = None if inp is None else (1.0 + inp) * Bin
        observer = make_observer(A_hat, C, B_hat, observer_settings)
        design = observer.validate(n_inputs=Bin.shape[1])
        rs = net.n_clusters * net.state_dim
        K0 = d.K0 if d.K0 is not None else np.zeros((rs, rs))
        if learner == "central":
            K0q = output_behaviour_gain(A, Bin, C, K0, net.T, what=f"the network {plant.name}")
            T_map, Q, R, K0_learn = net.T, d.Q, d.R, K0
        else:
            K0_full = d.K0_full if d.K0_full is not None else net.M @ K0 @ net.T
            K0q = output_behaviour_gain(A, Bin, C, K0_full, np.eye(net.n_states), what=f"the network {plant.name}")
            Q, R = plant.full_weights()
            T_map, K0_learn = np.eye(net.n_states), K0_full
        prior = (f"{observer_settings.prior}: A_hat = -Lap_hat - {observer_settings.shift:g} I with intra-cluster "
                 f"couplings x {1 + intra_error:g}, inter-cluster x {1 + inter_error:g}; "
                 + ("B unknown (no B_hat)" if B_hat is None else f"B_hat = {1 + inp:g} x the true input matrix")
                 + f"; C measures {C.shape[0]} of {net.n_states} states")
        gain = options.get("within_cluster_gain")
        if gain is not None and learner != "full":
            raise ModelError("within_cluster_gain shapes the agent inputs of the full-order design (output-full); "
                             f"the {learner} design explores the cluster inputs, which have no within-cluster part")
        W = None if gain is None else within_cluster_shaping(net, gain)  # (validates the gain)
        shaping = None if W is None or float(gain) == 1.0 else W
        parts = {"observer": observer, "A": A, "B": Bin, "C": C, "system": LTISystem(A, Bin), "T": T_map,
                 "fast_map": None if learner == "full" else net.G.toarray(), "Q": Q, "R": R, "K0": K0_learn,
                 "average": net.T, "prior": prior, "shaping": shaping,
                 "within_cluster_gain": None if shaping is None else float(gain)}
        fast_decay_rate = net.to_sp().system.fast_decay_rate
        return Setup(dims=(T_map.shape[0], Bin.shape[1]), n_explore=Bin.shape[1], K0=K0q,
                     default_discard=boundary_layer(fast_decay_rate, design.slowest_rate), parts=parts)

    return prepare


def _coupling_error(name: str, value: Any) -> float:
    """A prior's relative coupling error: a finite number above -1 (a weight scaled by ``1 + error > 0``)."""
    return _option_number(name, value, "> -1", lambda v: v > -1.0, why=(
        " (a relative error of the prior's couplings)", f" (1 + {name} scales the couplings)"))


def _option_number(name: str, value: Any, bound: str, ok: Any, why: tuple[str, str] = ("", "")) -> float:
    """A learner option that must be a real number (not a bool) within ``bound``; else one ModelError line.

    ``why`` is appended to the message of a value that is not a number, and of one out of bounds.
    """
    try:
        if isinstance(value, bool):
            raise TypeError
        v = float(value)
    except (TypeError, ValueError):
        raise ModelError(f"{name} must be a number {bound}{why[0]}; got {value!r}") from None
    if not (np.isfinite(v) and ok(v)):
        raise ModelError(f"{name} must be a finite number {bound}{why[1]}; got {value!r}")
    return v


def _band_network(learner: NetworkOutputLearner) -> Any:
    def band(plant: Any, setup: Setup, unknowns: int, duration: float) -> tuple[float, float]:
        return network_band(plant, learner, unknowns=unknowns, duration=duration)

    return band


def _simulate(plant: Any, setup: Setup, exploration: Any, n_record: int, settings: LearningSettings) -> Trajectory:
    """The plant under ``u = -K0_q q + W e(t)``, recording ``q = C x`` (and the true ``x`` for judging).

    ``W`` is the input shaping of :func:`within_cluster_shaping` (``I`` without one). Shaped, the plant is
    simulated exactly as ``(A, B W)`` under ``u_s = -W^-1 K0_q q + e``, and the record's input is ``u = W u_s``,
    the input the plant received.
    """
    from ..models import LTISystem
    from ..sim import simulate

    p = setup.parts
    W = p.get("shaping")
    system, K0 = p["system"], setup.K0
    if W is not None:
        system, K0 = LTISystem(p["A"], p["B"] @ W), np.linalg.solve(W, setup.K0)
    traj = simulate(system, exploration, n_intervals=n_record, interval=settings.interval,
                    substeps=settings.substeps, K0=K0, x0=plant.design.x0, measure=p["C"],
                    noise_std=settings.noise_std, seed=settings.seed)
    if W is None:
        return traj
    return Trajectory(t=traj.t, u=traj.u @ W.T, y=traj.y, x=traj.x, interval=traj.interval)


def _fit(plant: Any, setup: Setup, traj: Trajectory, settings: LearningSettings,
         discard: float) -> tuple[Any, dict[str, Any]]:
    """Observe, then learn from the estimate; the summary includes the error law's predicted slow RMS."""
    p = setup.parts
    E = observer_error_map(p["A"], p["B"], p["observer"])
    est = OutputFeedbackADP(observer=p["observer"], T=p["T"], fast_map=p["fast_map"], Q=p["Q"], R=p["R"],
                            K0=p["K0"], tol=settings.tol, max_iter=settings.max_iter, discard=discard,
                            interval=settings.interval)
    try:
        predicted = _fit_with_prediction(est, traj, E, p["average"])
    except ConvergenceError as exc:
        if p["fast_map"] is None and hasattr(plant, "network"):
            # The full design of a clustered network: the measured way out (docs/output.md, Networks and Table 2).
            first = str(exc).splitlines()[0]
            g, n = f"{SHAPED_FULL_GAIN:g}", SHAPED_FULL_INTERVALS
            if p.get("shaping") is None:
                exc.args = (f"{first}; the full design of a clustered network needs its exploration shaped toward "
                            f"the within-cluster directions (tuned on network25: within_cluster_gain={g} with "
                            f"n_intervals={n}, CLI --within-cluster-gain {g} --samples {n}; another network may "
                            "need other values), or use the reduced design (--learner output)",)
            else:
                exc.args = (f"{first}; even shaped, the full design is at the edge of what its data carry: lengthen "
                            "the record (n_intervals, --samples), try another gain (within_cluster_gain) or seed, "
                            "or use the reduced design (--learner output)",)
        raise
    summary = _observer_summary(est, setup.K0, predicted, p["prior"])
    if p["fast_map"] is None and hasattr(plant, "network"):
        # rms_error_slow of the full design is still reported on the cluster averages, for comparison.
        err = est.estimation_error_
        e = (traj.x - est.x_hat_)[(traj.t >= err["t_start"] - 1e-12) & (traj.t <= err["t_end"] + 1e-12)]
        summary["rms_error_cluster_averages"] = float(np.sqrt(np.mean(np.sum((e @ p["average"].T) ** 2, axis=1))))
    return est, summary


def _judge_sp(plant: Plant, K: np.ndarray) -> Verdict:
    return judge_sp(plant, "slow", K)


def _closed_loop_sp(plant: Plant, setup: Setup, est: OutputFeedbackADP, verdict: Verdict) -> ObserverLoop | None:
    """``u = -K T x_hat`` with the learner's observer online, and ``u = -K T x``, from the design's ``x0``.

    The observer starts as the learner's did (``x_hat(0) = 0``, ``W(0) = 0``, the seeded ``V(0)``) while the plant
    starts at ``x0``: the loop goes through the observer's convergence transient, as a freshly started controller
    would. The horizon is ten time constants of the slowest mode of ``A - B K T`` (:func:`closed_loop_horizon`).
    None when the design table has no ``x0`` (the costs are then expectations over ``x0 ~ N(0, I)``, which one
    simulation does not give).
    """
    p = setup.parts
    d = plant.design
    if d.x0 is None:
        return None
    horizon = closed_loop_horizon(np.inf if verdict.max_real_pole is None else verdict.max_real_pole)
    return simulate_observer_loop(p["A"], p["B"], p["T"], est.K_, p["Q"], p["R"], est.observer_, d.x0,
                                  horizon=horizon, start="initial", x0_source="design")


#: ``ObserverLoop.x0_source`` of a network loop started from :func:`sptoolbox.models.network_initial_state`.
NETWORK_X0_SOURCE = "network_initial_state(seed=7)"


def network_loop_initial_state(plant: Any) -> tuple[np.ndarray, str]:
    """``(x0, source)`` of a network's observer-in-the-loop run: the design's ``x0``, else the figures' one.

    ``design.x0`` when the model file gives one (``source = "design"``); otherwise
    :func:`sptoolbox.models.network_initial_state` with seed 7, the initial state the report's network figures
    start from (``source = "network_initial_state(seed=7)"``).
    """
    from ..models import network_initial_state

    d = plant.design
    if d.x0 is not None:
        return np.asarray(d.x0, dtype=float), "design"
    return network_initial_state(plant.network, seed=7), NETWORK_X0_SOURCE


def _closed_loop_network(plant: Any, setup: Setup, est: OutputFeedbackADP, verdict: Verdict) -> ObserverLoop:
    """``u = -K T x_hat`` with the network observer online, and ``u = -K T x``, from one initial state.

    ``central``: the reduced gain on the cluster averages of the estimate, ``u_tilde = -K T x_hat``, entering
    through ``B M`` (the learner's input matrix); ``full``: ``u = -K x_hat`` on every agent (``T = I``). The
    observer starts as the learner's did (``x_hat(0) = 0``, ``W(0) = 0``, the seeded ``V(0)``). The initial state
    is the design's ``x0``, else :func:`sptoolbox.models.network_initial_state` (seed 7, the report's network
    figures' start; network25's design has no ``x0``): the result's ``x0_source`` says which. The costs are from
    that one state, so ``J_state_feedback`` equals the verdict's ``J_on_full`` only with a design ``x0`` (without
    one, the verdict's cost is the expectation over ``x0 ~ N(0, I)``). The horizon is ten time constants of the
    slowest mode of the full closed loop (:func:`closed_loop_horizon`).
    """
    p = setup.parts
    x0, source = network_loop_initial_state(plant)
    horizon = closed_loop_horizon(np.inf if verdict.max_real_pole is None else verdict.max_real_pole)
    return simulate_observer_loop(p["A"], p["B"], p["T"], est.K_, p["Q"], p["R"], est.observer_, x0,
                                  horizon=horizon, start="initial", x0_source=source)


def _judge_network(learner: NetworkOutputLearner) -> Any:
    def judge_gain(plant: Any, K: np.ndarray) -> Verdict:
        return judge_network_verdict(plant, learner, K)

    return judge_gain


OUTPUT_SPECS = (
    LearnerSpec(name="output", family="sp", kind="output", prepare=_prepare_sp, band=_band_sp, simulate=_simulate,
                fit=_fit, judge=_judge_sp, closed_loop=_closed_loop_sp,
                description="Algorithm 2: the slow state estimated from q = C x by the neuro-adaptive observer; "
                "judged against Kbar; then simulated with the observer in the loop"),
    *(LearnerSpec(name=f"output-{learner}", family="network", kind=f"output-{learner}",
                  prepare=_prepare_network(learner), band=_band_network(learner), simulate=_simulate, fit=_fit,
                  judge=_judge_network(learner), closed_loop=_closed_loop_network, description=description)
      for learner, description in (
          ("central", "cluster averages of one network observer's estimate; judged against the aggregate Kbar; "
           "then simulated with the observer in the loop"),
          ("full", "the whole estimate and every agent input; judged against the full LQR; then simulated with "
           "the observer in the loop"))),
)
