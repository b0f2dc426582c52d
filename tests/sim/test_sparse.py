"""Tests of the sparse simulation path (``simulate`` on a :class:`SparseLTISystem`, ``sim/_sparse.py``).

Every case is checked against the dense measured-only path (``simulate`` on the same plant as an LTISystem),
which is exact to round-off itself: the two agree to 1e-14..1e-13 in these cases.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from numpy.testing import assert_allclose

import sptoolbox.models._lti as lti
from sptoolbox.errors import ComputationError, DimensionError, ModelError
from sptoolbox.models import ClusteredNetwork, LTISystem, SparseLTISystem
from sptoolbox.sim import SumOfSinusoids, simulate
from sptoolbox.sim._sparse import _exact_samples, _ShiftedLU, _steady_state, _transient, simulate_sparse

PATH_RTOL = 1e-11


def _sinusoids(rng: np.random.Generator, m: int, k: int, band: tuple[float, float]) -> SumOfSinusoids:
    return SumOfSinusoids(frequencies=rng.uniform(*band, (m, k)), amplitudes=rng.uniform(0.5, 1.0, (m, k)),
                          phases=rng.uniform(0, 2 * np.pi, (m, k)))


def _both(net: ClusteredNetwork, e, K0, x0, **kw):
    """The dense and the sparse measured-only simulation of ``(A, B M)`` measured by ``T``."""
    sparse_sys = net.sparse_system(cluster_inputs=True)
    dense_sys = LTISystem(sparse_sys.A.toarray(), sparse_sys.B)
    common = dict(n_intervals=150, interval=0.01, K0=K0, x0=x0, measure=net.T, record_state=False, **kw)
    return simulate(dense_sys, e, **common), simulate(sparse_sys, e, **common)


def _agree(dense, sparse) -> None:
    assert sparse.x is None
    assert_allclose(sparse.t, dense.t, rtol=0, atol=0)
    assert_allclose(sparse.y, dense.y, rtol=0, atol=PATH_RTOL * np.abs(dense.y).max())
    assert_allclose(sparse.u, dense.u, rtol=0, atol=PATH_RTOL * np.abs(dense.u).max())


@pytest.fixture(scope="module")
def network() -> ClusteredNetwork:
    return ClusteredNetwork.random([30, 30, 30, 30], seed=4)


def test_decentral_behaviour_on_a_network_matches_the_dense_path(network):
    rng = np.random.default_rng(1)
    r = network.n_clusters
    e = _sinusoids(rng, r, 2, (0.01, 0.2))
    _agree(*_both(network, e, 0.5 * np.eye(r), rng.standard_normal(network.n_states)))


def test_full_gain_fast_exploration_and_a_discard_match_the_dense_path(network):
    # Frequencies up to 20 rad/s, far above the slow closed-loop rates: the shifted series and direct solves.
    rng = np.random.default_rng(2)
    r = network.n_clusters
    K = 0.5 * np.eye(r) + 0.1 * rng.standard_normal((r, r))
    e = _sinusoids(rng, r, 4, (1.0, 20.0))
    _agree(*_both(network, e, K, rng.standard_normal(network.n_states), discard=0.3, substeps=7))


def test_non_symmetric_agents_match_the_dense_path():
    F = np.array([[0.0, 1.0], [-1.0, -0.2]])
    net = ClusteredNetwork.random([15, 10, 12], seed=3, state_dim=2, F=F)
    rng = np.random.default_rng(3)
    e = _sinusoids(rng, net.n_slow, 3, (0.1, 3.0))
    _agree(*_both(net, e, np.eye(net.n_slow), rng.standard_normal(net.n_states)))


@pytest.mark.parametrize("case", ["no exploration", "zero x0"])
def test_partial_experiments_match_the_dense_path(network, case):
    rng = np.random.default_rng(4)
    r = network.n_clusters
    e = None if case == "no exploration" else _sinusoids(rng, r, 2, (0.05, 1.0))
    x0 = None if case == "zero x0" else rng.standard_normal(network.n_states)
    _agree(*_both(network, e, 0.5 * np.eye(r), x0))


def test_sensor_noise_is_added_to_the_recorded_signal_only(network):
    rng = np.random.default_rng(5)
    r = network.n_clusters
    e = _sinusoids(rng, r, 2, (0.05, 1.0))
    x0 = rng.standard_normal(network.n_states)
    clean = simulate(network.sparse_system(cluster_inputs=True), e, n_intervals=50, interval=0.01,
                     K0=0.5 * np.eye(r), x0=x0, measure=network.T, record_state=False)
    noisy = simulate(network.sparse_system(cluster_inputs=True), e, n_intervals=50, interval=0.01,
                     K0=0.5 * np.eye(r), x0=x0, measure=network.T, record_state=False, noise_std=0.1, seed=1)
    assert_allclose(noisy.u, clean.u, rtol=0, atol=0)  # the policy acts on the noise-free signal
    assert 0.08 < np.std(noisy.y - clean.y) < 0.12


def _stiff_chain(n: int) -> tuple[sp.csc_array, np.ndarray]:
    """``W`` with decay rates from 0.1 to 1e4 and a weak sparse coupling, and a measurement of 3 rows."""
    rates = np.logspace(-1, 4, n)
    off = 0.01 * np.ones(n - 1)
    W = sp.csc_array(sp.diags([rates, off, off], [0, 1, -1]))
    C = np.random.default_rng(0).standard_normal((3, n))
    return W, C


def test_transient_takes_the_boundary_layer_from_the_exact_exponential():
    W, C = _stiff_chain(400)
    z0 = np.random.default_rng(1).standard_normal(400)
    t = 1e-4 * np.arange(3001)
    info: dict = {}
    Y, ritz = _transient(sp.csc_array(-W), _ShiftedLU(W, 0.0), C, z0, t, 1.0, info)
    reference, _ = _exact_samples(sp.csc_array(-W), C, z0, t)
    assert info["boundary_layer_samples"] > 0  # the fast modes are not in the Krylov space early on
    assert_allclose(Y, reference, rtol=0, atol=1e-10 * np.abs(reference).max())
    assert np.max(ritz.real) < 0


def test_exact_samples_chunks_join_without_a_gap():
    W, C = _stiff_chain(50)
    z0 = np.random.default_rng(2).standard_normal(50)
    t = 0.5 + 0.01 * np.arange(700)  # three chunks of 256, starting after t = 0
    dense = -W.toarray()
    import scipy.linalg

    want = np.array([C @ (scipy.linalg.expm(dense * tk) @ z0) for tk in t[[0, 255, 256, 257, 511, 512, 699]]])
    samples, last = _exact_samples(sp.csc_array(-W), C, z0, t)
    got = samples[[0, 255, 256, 257, 511, 512, 699]]
    assert_allclose(last, scipy.linalg.expm(dense * t[-1]) @ z0, rtol=1e-10, atol=1e-13)
    assert_allclose(got, want, rtol=1e-10, atol=1e-13)


@pytest.mark.parametrize("freq", [[0.0, 10.0, 2e3, 5e4], [0.0, 0.05, 0.2, 1.0]])
def test_steady_state_matches_dense_solves_at_any_frequency(freq):
    # Up to 5e4 rad/s on a chain with rates 0.1..1e4: the Arnoldi space or, where it would grow too far, direct
    # solves; either way every column equals the dense solve.
    W, _ = _stiff_chain(60)
    B = np.random.default_rng(3).standard_normal((60, 2))
    freq = np.array(freq)
    channel = np.array([0, 1, 0, 1])
    X, _, info = _steady_state(W, B, freq, channel)
    dense = W.toarray()
    want = np.stack([np.linalg.solve(dense + 1j * w * np.eye(60), B[:, c])
                     for w, c in zip(freq, channel, strict=True)], axis=1)
    assert info["arnoldi_steps"] >= 1 and info["residual"] <= 1e-9
    assert_allclose(X, want, rtol=0, atol=1e-12 * np.abs(want).max())


def test_an_unstable_behaviour_policy_blows_up_with_the_time(network):
    r = network.n_clusters
    e = _sinusoids(np.random.default_rng(6), r, 2, (0.05, 1.0))
    with pytest.raises(ComputationError, match=r"blew up by t = .*largest closed-loop eigenvalue real part [0-9.]+"):
        simulate(network.sparse_system(cluster_inputs=True), e, n_intervals=3000, interval=0.1, K0=-2.0 * np.eye(r),
                 x0=np.ones(network.n_states), measure=network.T, record_state=False)


def test_a_marginal_mode_at_zero_matches_the_dense_path(network):
    # No feedback: the consensus mode of the Laplacian sits at 0 (W is singular), the exploration is not at 0.
    rng = np.random.default_rng(8)
    e = _sinusoids(rng, network.n_clusters, 1, (0.5, 2.0))
    _agree(*_both(network, e, None, rng.standard_normal(network.n_states)))


def test_exploration_resonant_with_a_mode_at_zero_is_refused(network):
    # A constant input (frequency 0, phase pi / 2) drives the consensus mode at 0: x grows like t, no steady state.
    r = network.n_clusters
    e = SumOfSinusoids(frequencies=np.zeros((r, 1)), amplitudes=np.ones((r, 1)), phases=np.full((r, 1), np.pi / 2))
    with pytest.raises(ComputationError, match="resona"):
        simulate(network.sparse_system(cluster_inputs=True), e, n_intervals=10, interval=0.01, measure=network.T,
                 record_state=False)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(record_state=True), "record_state=False"),
        (dict(measure="full"), r"measure as a \(p, n\) matrix"),
        (dict(measure="slow"), r"measure as a \(p, n\) matrix"),
    ],
)
def test_sparse_settings_that_need_dense_states_are_refused(network, kwargs, match):
    args = dict(n_intervals=10, interval=0.01, measure=network.T, record_state=False) | kwargs
    with pytest.raises(ModelError, match=match):
        simulate(network.sparse_system(cluster_inputs=True), None, **args)


def test_steady_state_falls_back_to_direct_solves_beyond_the_arnoldi_cap(monkeypatch):
    import sptoolbox.sim._sparse as sparse_module

    monkeypatch.setattr(sparse_module, "_ARNOLDI_MAX", 4)  # far too few steps for a stiff chain
    W, _ = _stiff_chain(60)
    B = np.random.default_rng(4).standard_normal((60, 1))
    freq, channel = np.array([0.3, 3e3]), np.array([0, 0])
    X, _, info = _steady_state(W, B, freq, channel)
    want = np.stack([np.linalg.solve(W.toarray() + 1j * w * np.eye(60), B[:, 0]) for w in freq], axis=1)
    assert info["direct"] >= 1
    assert_allclose(X, want, rtol=0, atol=1e-12 * np.abs(want).max())


def test_sparse_system_validates_its_matrices():
    with pytest.raises(ModelError, match="scipy.sparse A"):
        SparseLTISystem(np.eye(3), np.ones((3, 1)))
    with pytest.raises(DimensionError, match="one row per state of A, 3"):
        SparseLTISystem(sp.eye_array(3), np.ones((4, 1)))
    with pytest.raises(DimensionError, match="square"):
        SparseLTISystem(sp.csr_array(np.ones((3, 4))), np.ones((3, 1)))
    with pytest.raises(ModelError, match="non-finite"):
        SparseLTISystem(sp.csr_array(np.array([[np.inf]])), np.ones((1, 1)))


def test_closed_loop_is_sparse_and_refused_above_the_limit(network, monkeypatch):
    sys_ = network.sparse_system(cluster_inputs=True)
    r = network.n_clusters
    Acl = sys_.closed_loop(np.eye(r), network.T)
    assert sp.issparse(Acl)
    assert Acl.nnz <= network.A.nnz + sum(n * n for n in network.cluster_sizes)
    assert_allclose(Acl.toarray(), network.A.toarray() - sys_.B @ network.T, atol=1e-14)
    monkeypatch.setattr(lti, "SPARSE_NNZ_LIMIT", 1000)
    with pytest.raises(ModelError, match="SPARSE_NNZ_LIMIT = 1000"):
        sys_.closed_loop(np.ones((r, r)), network.T)


def test_simulate_sparse_reports_what_it_did(network):
    rng = np.random.default_rng(7)
    r = network.n_clusters
    e = _sinusoids(rng, r, 2, (0.01, 0.2))
    S, H, _ = e.exosystem()
    t = 0.01 * np.arange(101)
    sys_ = network.sparse_system(cluster_inputs=True)
    _, _, info = simulate_sparse(sys_.A, sys_.B, 0.5 * np.eye(r), network.T, H, e.frequencies.ravel(),
                                 e.phases.ravel(), rng.standard_normal(network.n_states), t, scale=1.0,
                                 blew_up=lambda when, spectral: ComputationError(when))
    assert info["residual"] < 1e-10
    assert info["direct"] == 0 and info["arnoldi_steps"] > 1
    assert 0 < info["krylov_vectors"] <= 192
