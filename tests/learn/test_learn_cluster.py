"""Cluster learners (paper Sections 5-6, Algorithm 3): centralized reduced and cluster-wise decentralized."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sptoolbox.errors import DataError, DimensionError, ModelError, NotFittedError
from sptoolbox.learn import ClusterADP, DecentralizedClusterADP, cluster_averages
from sptoolbox.models import LTISystem, decompose
from sptoolbox.reference import lqr
from sptoolbox.sim import design_exploration, simulate

SIZES = [2, 3, 4, 3]


_Q_SHAPE = r"cluster 1: Incompatible dimensions of Q; expected \(1, 1\) but found \(2, 2\)"


@pytest.fixture(scope="module")
def network():
    """A 12-agent, 4-cluster consensus network with shuffled agent indices (F = 0, B = I)."""
    rng = np.random.default_rng(3)
    perm = rng.permutation(sum(SIZES))
    clusters, k = [], 0
    for size in SIZES:
        clusters.append(sorted(int(i) for i in perm[k : k + size]))
        k += size
    n, r = sum(SIZES), len(SIZES)
    W = np.zeros((n, n))
    for c in clusters:
        for a in range(len(c)):
            for b in range(a + 1, len(c)):
                W[c[a], c[b]] = W[c[b], c[a]] = rng.uniform(5, 10)
    for a in range(r - 1):
        i, j = clusters[a][0], clusters[a + 1][-1]
        W[i, j] = W[j, i] = rng.uniform(0.1, 0.3)
    A = -(np.diag(W.sum(1)) - W)
    U = np.zeros((n, r))
    for a, c in enumerate(clusters):
        U[c, a] = 1.0
    T = np.linalg.solve(U.T @ U, U.T)
    G = np.vstack([np.eye(n)[i] - np.eye(n)[c[0]] for c in clusters for i in c[1:]])
    dec = decompose(A, U, T=T, G=G)  # input u = M u_tilde with M = U (scalar agents)
    e = design_exploration(r, band=(0.05, dec.system.fast_bandwidth / 20), n_unknowns=26, seed=0)
    K0 = np.eye(r)  # the aggregate model has a zero (consensus) mode: K0 = 0 would not stabilize
    traj = simulate(LTISystem(A, U), e, n_intervals=8000, interval=0.01, K0=K0, x0=rng.normal(size=n), measure=T)
    return dict(clusters=clusters, A=A, U=U, T=T, dec=dec, traj=traj, K0=K0)


def test_cluster_averages_from_membership(network):
    x = network["traj"].x
    assert_allclose(cluster_averages(x, [np.array(c) for c in network["clusters"]], 1), x @ network["T"].T,
                    atol=1e-14)


def test_centralized_gain_near_aggregate_kbar(network):
    # Target: within 3 % of the aggregate slow-model Kbar.
    slow = network["dec"].system.slow()
    r = slow.A.shape[0]
    Kbar = lqr(slow.A, slow.B, 10 * np.eye(r), np.eye(r)).K
    est = ClusterADP(clusters=network["clusters"], Q=10.0, R=1.0, K0=network["K0"], discard=1.0).fit(network["traj"])
    assert est.K_.shape == (r, r) and est.unknowns_ == r * (r + 1) // 2 + r * r
    assert np.linalg.norm(est.K_ - Kbar) / np.linalg.norm(Kbar) < 0.03


def test_agent_level_inputs_are_reduced(network):
    traj = network["traj"]
    agent_u = traj.u @ network["U"].T  # u = M u_tilde
    from sptoolbox.sim import Trajectory

    agent_traj = Trajectory(t=traj.t, u=agent_u, x=traj.x, interval=traj.interval)
    kw = dict(clusters=network["clusters"], Q=10.0, R=1.0, K0=network["K0"], discard=1.0)
    K_agent, K_reduced = ClusterADP(**kw).fit(agent_traj).K_, ClusterADP(**kw).fit(traj).K_
    # the same data up to the round-off of averaging M u_tilde back
    assert np.linalg.norm(K_agent - K_reduced) <= 1e-9 * np.linalg.norm(K_reduced)
    bad = Trajectory(t=traj.t, u=agent_u + 1e-3 * np.arange(agent_u.shape[1]), x=traj.x, interval=traj.interval)
    with pytest.raises(DataError, match="agent inputs of cluster .* differ"):
        ClusterADP(**kw).fit(bad)


def test_aggregated_data_without_agent_states(network):
    # The local aggregators' output alone (y = T x, no x): the same data, so the same gain to round-off.
    from sptoolbox.sim import Trajectory

    traj = network["traj"]
    averaged = Trajectory(t=traj.t, u=traj.u, y=traj.y, interval=traj.interval)
    kw = dict(clusters=network["clusters"], Q=10.0, R=1.0, K0=network["K0"], discard=1.0)
    def close(a, b):  # relative to the gain's norm: averaging T x differs from y = T x by round-off only
        return np.linalg.norm(a - b) <= 1e-9 * np.linalg.norm(b)

    assert close(ClusterADP(**kw).fit(averaged).K_, ClusterADP(**kw).fit(traj).K_)
    dec = dict(kw, K0=1.0)
    assert close(DecentralizedClusterADP(**dec).fit(averaged).K_, DecentralizedClusterADP(**dec).fit(traj).K_)
    wrong = Trajectory(t=traj.t, u=traj.u, y=traj.y[:, :3], interval=traj.interval)
    with pytest.raises(DataError, match="y has 3 columns; expected 4 cluster averages"):
        ClusterADP(**kw, state_dim=1).fit(wrong)
    with pytest.raises(DataError, match="needs trajectory.x .* or trajectory.y"):
        # Learners take any object with the attributes (duck typing); Trajectory itself refuses this one.
        from types import SimpleNamespace

        ClusterADP(**kw).fit(SimpleNamespace(t=traj.t, u=traj.u, y=None, x=None, interval=traj.interval))


def test_decentralized_gains_near_decoupled_kbar(network):
    # Paper Section 7.2 (docs/theory/networks.md#algorithm-3): F = 0, B = I, Q = 10, R = 1 gives
    # Kbar^alpha = sqrt(10) for every cluster; target: within 5 % (the paper's learned gains are 3.13-3.20).
    est = DecentralizedClusterADP(clusters=network["clusters"], Q=10.0, R=1.0, K0=1.0, discard=1.0)
    est.fit(network["traj"])
    gains = np.array([g[0, 0] for g in est.gains_])
    assert np.all(np.abs(gains - np.sqrt(10)) / np.sqrt(10) < 0.05), gains
    assert est.K_.shape == (4, 4) and np.count_nonzero(est.K_ - np.diag(np.diag(est.K_))) == 0
    assert est.converged_ and len(est.history_) == 4
    # residual_: the worst cluster's final relative residual (noise-free data: quadrature and O(eps) only)
    assert est.residual_ == max(h[-1].relative_residual for h in est.history_) and est.residual_ < 0.05


@pytest.mark.parametrize("n_jobs", [2, 3, -1])
def test_decentralized_threads_give_the_same_gains_bit_for_bit(network, n_jobs):
    kw = dict(clusters=network["clusters"], Q=[10.0, 20.0, 5.0, 1.0], R=1.0, K0=1.0, discard=1.0)
    serial = DecentralizedClusterADP(**kw).fit(network["traj"])
    threaded = DecentralizedClusterADP(n_jobs=n_jobs, **kw).fit(network["traj"])
    assert np.array_equal(threaded.K_, serial.K_) and np.array_equal(threaded.P_, serial.P_)
    assert threaded.n_iter_per_cluster_ == serial.n_iter_per_cluster_
    assert threaded.get_params()["n_jobs"] == n_jobs


@pytest.mark.parametrize("n_jobs", [0, -2, 1.5, True, "2"])
def test_decentralized_bad_n_jobs(network, n_jobs):
    est = DecentralizedClusterADP(clusters=network["clusters"], Q=10.0, R=1.0, K0=1.0, n_jobs=n_jobs)
    with pytest.raises(ModelError, match=r"n_jobs must be a positive integer, -1 \(one per CPU\) or None"):
        est.fit(network["traj"])


def test_decentralized_threads_report_the_first_failing_cluster(network):
    # Clusters 1 and 3 get a bad weight; with threads the error still names cluster 1, as the serial loop does.
    Qs = [10.0, np.eye(2), 10.0, np.eye(3)]
    for n_jobs in (None, 4):
        with pytest.raises(DimensionError, match=_Q_SHAPE):
            DecentralizedClusterADP(clusters=network["clusters"], Q=Qs, R=1.0, K0=1.0, n_jobs=n_jobs).fit(
                network["traj"])


def test_decentralized_per_cluster_weights(network):
    Qs = [10.0, 20.0, 5.0, 1.0]
    est = DecentralizedClusterADP(clusters=network["clusters"], Q=Qs, R=1.0, K0=1.0, discard=1.0)
    est.fit(network["traj"])
    # Each cluster's iteration uses only its own average, input and weights: cluster a's gain is the one a
    # uniform-weight run with Q = Qs[a] gives for that cluster.
    for a, q in enumerate(Qs):
        uniform = DecentralizedClusterADP(clusters=network["clusters"], Q=q, R=1.0, K0=1.0, discard=1.0)
        assert_allclose(est.gains_[a], uniform.fit(network["traj"]).gains_[a], rtol=1e-12)
    assert np.all(np.diff([g[0, 0] for g in est.gains_]) * np.diff(Qs) > 0)  # larger weight, larger gain
    with pytest.raises(DimensionError, match="Q lists 3 per-cluster values; expected one per cluster"):
        DecentralizedClusterADP(clusters=network["clusters"], Q=[1.0, 2.0, 3.0], R=1.0).fit(network["traj"])
    with pytest.raises(DimensionError, match=_Q_SHAPE):
        DecentralizedClusterADP(clusters=network["clusters"], Q=[1.0, np.eye(2), 1.0, 1.0], R=1.0).fit(
            network["traj"])


@pytest.mark.parametrize(
    "clusters, match",
    [
        ([[0, 1], [1, 2]], "agent 1 is in cluster 0 and in cluster 1"),
        ([[0, 1], [3]], r"agent\(s\) \[2\] are missing"),
        ([[0, 1], []], "cluster 1 must be a non-empty list"),
        ("abc", "clusters must be a non-empty list"),
    ],
)
def test_bad_clusters(clusters, match):
    from types import SimpleNamespace

    traj = SimpleNamespace(t=np.arange(10.0), x=np.zeros((10, 3)), u=np.zeros((10, 2)))
    with pytest.raises(ModelError, match=match):
        ClusterADP(clusters=clusters, Q=1.0, R=1.0).fit(traj)


def test_not_fitted():
    with pytest.raises(NotFittedError, match="DecentralizedClusterADP is not fitted yet"):
        _ = DecentralizedClusterADP(clusters=[[0]], Q=1.0, R=1.0).gains_
    with pytest.raises(NotFittedError):
        _ = ClusterADP(clusters=[[0]], Q=1.0, R=1.0).K_
