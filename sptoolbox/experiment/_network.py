"""The learners of a clustered network (paper Sections 5-7): full, centralized and decentralized designs.

As for SP plants, the model generates the data and judges the gain; the learner in between gets the
trajectory, the design weights and the cluster membership, never the model.
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np

from .._core._sizes import RIGHTMOST_POLES_STATES, SPARSE_SIMULATION_STATES
from ..errors import ModelError
from ..learn import ClusterADP, DecentralizedClusterADP, FullStateADP
from ..models import NetworkPlant
from ..sim import Trajectory
from ._run import Verdict
from ._settings import LearningSettings
from ._spec import LearnerSpec, Setup
from ._steps import boundary_layer, closed_loop_margin, n_unknowns, require_stabilizing

__all__ = ["NetworkLearner", "NETWORK_LEARNERS", "SPARSE_SIMULATION_STATES", "reduced_experiment_system",
           "network_band", "judge_network", "NETWORK_SPECS"]

NetworkLearner = Literal["full", "central", "decentral"]
NETWORK_LEARNERS = ("full", "central", "decentral")


def reduced_experiment_system(plant: NetworkPlant) -> Any:
    """The plant ``(A, B M)`` that a reduced design explores: sparse from :data:`SPARSE_SIMULATION_STATES` states.

    Returns
    -------
    LTISystem or SparseLTISystem
    """
    from ..models import LTISystem

    net = plant.network
    if net.n_states >= SPARSE_SIMULATION_STATES:
        return net.sparse_system(cluster_inputs=True)
    full = net.full()
    return LTISystem(full.A, full.B @ net.M)


def network_band(
    plant: NetworkPlant, learner: NetworkLearner, *, unknowns: int, duration: float
) -> tuple[float, float]:
    """Default exploration band (rad/s) for a network learner.

    Reduced designs (``central``, ``decentral``) start from :func:`sptoolbox.sim.default_band` of the network
    (from its sparse spectrum; well below the fast bandwidth, docs/theory/algorithm-1.md#exploration-band), but
    their interval integrals must also span the unknowns: about ``hi * duration / pi`` dimensions
    (docs/theory/algorithm-1.md#rank), so the upper edge is raised to ``pi * unknowns / duration`` when that
    is higher, capped at half the fast bandwidth. The full design needs broadband excitation up to twice the
    fastest mode.
    """
    from ..sim import default_band

    net = plant.network
    lo, hi = default_band(net)
    if learner == "full":
        fastest = float(np.max(np.abs(np.linalg.eigvals(net.full().A))))
        return lo, max(2.0 * fastest, math.pi * unknowns / duration, 2.0 * hi)
    hi = min(max(hi, math.pi * unknowns / duration), 0.5 * net.fast_bandwidth)
    return min(lo, hi / 10.0), hi


def learner_dims(plant: NetworkPlant, learner: NetworkLearner) -> tuple[int, int, int]:
    """(signal dim, input dim, unknowns per iteration) of a network learner."""
    net = plant.network
    if learner == "full":
        n, m = net.n_states, net.n_inputs
    elif learner == "central":
        n = m = net.n_clusters * net.state_dim
    else:
        n = m = net.state_dim
    return n, m, n_unknowns(n, m)


def initial_gains(plant: NetworkPlant, learner: NetworkLearner) -> np.ndarray:
    """Behaviour / initial gain on the learner's signal, checked to stabilize (the model is at hand here).

    Returns
    -------
    ndarray
        ``K0_full`` of shape (n_inputs, n_states) for ``full``; ``K0`` of shape (r s, r s) otherwise
        (``decentral``: its diagonal blocks only).
    """
    from ..reference import closed_loop_eigenvalues

    net, d = plant.network, plant.design
    if learner == "full":
        A, B = net.full().A, net.full().B
        K0 = d.K0_full
        if K0 is None and d.K0 is not None:
            K0 = net.M @ d.K0 @ net.T
        key = "K0_full"
        if K0 is None:
            K0 = np.zeros((net.n_inputs, net.n_states))
        check: dict[str, Any] = {"A_cl": A - B @ K0}
    else:
        K0 = d.K0 if d.K0 is not None else np.zeros((net.n_clusters * net.state_dim,) * 2)
        key = "K0"
        if learner == "decentral":
            s = net.state_dim
            K0 = np.zeros_like(K0) + np.kron(np.eye(net.n_clusters), np.ones((s, s))) * K0  # its diagonal blocks
        # Through the network's own closed loop: dense eigenvalues for small networks, the rightmost few by
        # ARPACK on the sparse loop for large ones; the tolerance is judge_network's.
        # From RIGHTMOST_POLES_STATES on, only the rightmost few are computed.
        k = net.n_slow + 2 if net.n_states >= RIGHTMOST_POLES_STATES else None
        check = {"eigenvalues": closed_loop_eigenvalues(net, K0, k=k)}
    default = "(default zeros) " if key != "K0_full" and d.K0 is None else ""
    require_stabilizing(**check, message=(
        f"{key} {default}does not stabilize the network (max Re eig of the closed loop {{margin:.4g}}; the "
        f"consensus mode of a Laplacian is at 0): give a stabilizing {key} in the design table"))
    return np.asarray(K0, dtype=float)


def judge_network_verdict(plant: NetworkPlant, learner: NetworkLearner, K: np.ndarray) -> Verdict:
    """The :class:`Verdict` of a network gain; see :func:`judge_network`."""
    from ..reference import (
        STRUCTURED_LIMIT,
        best_decentral_gain,
        central_reference,
        decentral_gain_cost,
        decentral_reference,
        lqr,
        lti_gain_cost,
        reduced_gain_cost,
    )

    net, d = plant.network, plant.design
    K = np.asarray(K, dtype=float)
    extra: dict[str, Any] = {}
    if learner == "central":
        ref = central_reference(net, d.Q, d.R).K
        J, eig = reduced_gain_cost(net, K, d.Q, d.R, x0=d.x0, return_poles=True)
        J_ref = reduced_gain_cost(net, ref, d.Q, d.R, x0=d.x0)
    elif learner == "decentral":
        s, r = net.state_dim, net.n_clusters
        blocks = [K[a * s : (a + 1) * s, a * s : (a + 1) * s] for a in range(r)]
        dec = decentral_reference(net, list(d.Q_cluster), list(d.R_cluster))
        ref = dec.K_block
        cost = decentral_gain_cost(net, blocks, list(d.Q_cluster), list(d.R_cluster), x0=d.x0)
        J, eig = cost.J, cost.poles
        J_ref = decentral_gain_cost(net, list(dec.K), list(d.Q_cluster), list(d.R_cluster), x0=d.x0).J
        if net.n_states <= STRUCTURED_LIMIT:
            opt = best_decentral_gain(net, list(d.Q_cluster), list(d.R_cluster), x0=d.x0)
            extra["structured"] = {
                "status": opt.status,
                "K": None if opt.K is None else np.asarray(opt.K).tolist(),
                "J": opt.J,
                "K_rel": None if opt.K is None else float(np.linalg.norm(K - opt.K) / np.linalg.norm(opt.K)),
            }
    else:
        Q_full, R_full = plant.full_weights()
        A, B = net.full().A, net.full().B
        ref = lqr(A, B, Q_full, R_full, name="the full network (A, B)").K
        J = lti_gain_cost(A, B, K, Q_full, R_full, x0=d.x0)
        J_ref = lti_gain_cost(A, B, ref, Q_full, R_full, x0=d.x0)
        eig = np.linalg.eigvals(A - B @ K)
    # The relative margin of is_hurwitz (a numerically zero pole is not "stable"), scaled by the eigenvalues at
    # hand: large networks only compute the rightmost few.
    stable, max_re = closed_loop_margin(eigenvalues=eig)
    return Verdict(reference_K=ref, K_rel_gap=float(np.linalg.norm(K - ref) / np.linalg.norm(ref)), J_on_full=J,
                   J_reference=J_ref, stable=stable, max_real_pole=max_re, extra=extra)


def judge_network(plant: NetworkPlant, learner: NetworkLearner, K: np.ndarray) -> dict[str, Any]:
    """Compare a learned network gain with the model-based reference.

    ``central``: the aggregate slow-model Kbar; ``decentral``: the decoupled per-cluster Kbar^alpha (and, for
    small networks, the best block-diagonal gain for the full network cost, CasADi + IPOPT); ``full``: the full
    LQR. Costs are on the full network from ``x0`` (expected over ``x0 ~ N(0, I)`` without one).

    Parameters
    ----------
    plant : NetworkPlant
    learner : {"full", "central", "decentral"}
    K : array_like of shape (m, d)
        ``(n_inputs, n_states)`` (full) or ``(r s, r s)`` (central; decentral: block diagonal).

    Returns
    -------
    dict
        :meth:`Verdict.as_dict` (``extra`` holds ``structured`` for small decentral networks).
    """
    return judge_network_verdict(plant, learner, K).as_dict()


def check_workers(settings: LearningSettings) -> None:
    """``settings.workers`` must be a positive integer (threads of the decentralized learner)."""
    workers = settings.workers
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ModelError(f"settings.workers must be a positive integer (threads for the decentral learner); "
                         f"got {workers!r}")


# --- the pipeline steps of the three learners --------------------------------------------------------------------


def _prepare(learner: NetworkLearner) -> Any:
    def prepare(plant: NetworkPlant, settings: LearningSettings, options: dict[str, Any]) -> Setup:
        check_workers(settings)
        net = plant.network
        n, m, _ = learner_dims(plant, learner)
        K0 = initial_gains(plant, learner)
        n_explore = net.n_inputs if learner == "full" else net.n_clusters * net.state_dim
        return Setup(dims=(n, m), n_explore=n_explore, K0=K0, default_discard=boundary_layer(net.fast_decay_rate))

    return prepare


def _band(learner: NetworkLearner) -> Any:
    def band(plant: NetworkPlant, setup: Setup, unknowns: int, duration: float) -> tuple[float, float]:
        return network_band(plant, learner, unknowns=unknowns, duration=duration)

    return band


def _simulate(learner: NetworkLearner) -> Any:
    def simulate_network(plant: NetworkPlant, setup: Setup, exploration: Any, n_record: int,
                         settings: LearningSettings) -> Trajectory:
        from ..sim import simulate

        net = plant.network
        if learner == "full":
            system, measure = net.full(), "full"
        else:
            system, measure = reduced_experiment_system(plant), net.T
        # The reduced learners read y = T x only: the state is then propagated at interval boundaries alone.
        traj = simulate(system, exploration, n_intervals=n_record, interval=settings.interval,
                        substeps=settings.substeps, K0=setup.K0, x0=plant.design.x0, measure=measure,
                        noise_std=settings.noise_std, seed=settings.seed, record_state=learner == "full")
        if learner == "full":
            # The simulator puts sensor noise on the measured y (= the state here); FullStateADP reads x.
            traj = Trajectory(t=traj.t, u=traj.u, x=traj.y, interval=traj.interval)
        return traj

    return simulate_network


def _fit(learner: NetworkLearner) -> Any:
    def fit(plant: NetworkPlant, setup: Setup, traj: Trajectory, settings: LearningSettings,
            discard: float) -> tuple[Any, None]:
        net, d, K0 = plant.network, plant.design, setup.K0
        common = dict(tol=settings.tol, max_iter=settings.max_iter, discard=discard, interval=settings.interval)
        clusters = [list(c) for c in net.clusters]
        if learner == "full":
            Q_full, R_full = plant.full_weights()
            est: Any = FullStateADP(Q=Q_full, R=R_full, K0=K0, **common)
        elif learner == "central":
            est = ClusterADP(clusters=clusters, state_dim=net.state_dim, Q=d.Q, R=d.R, K0=K0, **common)
        else:
            s = net.state_dim
            K0_blocks = [K0[a * s : (a + 1) * s, a * s : (a + 1) * s] for a in range(net.n_clusters)]
            est = DecentralizedClusterADP(clusters=clusters, state_dim=s, Q=list(d.Q_cluster),
                                          R=list(d.R_cluster), K0=K0_blocks, n_jobs=settings.workers, **common)
        return est.fit(traj), None

    return fit


def _judge(learner: NetworkLearner) -> Any:
    def judge_gain(plant: NetworkPlant, K: np.ndarray) -> Verdict:
        return judge_network_verdict(plant, learner, K)

    return judge_gain


def _spec(learner: NetworkLearner, description: str) -> LearnerSpec:
    return LearnerSpec(name=learner, family="network", kind=learner, description=description,
                       prepare=_prepare(learner), band=_band(learner), simulate=_simulate(learner),
                       fit=_fit(learner), judge=_judge(learner))


NETWORK_SPECS = (
    _spec("full", "every agent's state and input, u = -K0_full x + e(t); judged against the full LQR"),
    _spec("central", "the cluster averages y = T x through u = M u_tilde; judged against the aggregate Kbar"),
    _spec("decentral", "Algorithm 3, one learner per cluster; judged against the decoupled Kbar^alpha"),
)
