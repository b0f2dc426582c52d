"""Network references: aggregate slow model, decoupled clusters, costs on the full network (paper Sections 5-7)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from numpy.testing import assert_allclose

from sptoolbox.errors import DimensionError, ModelError
from sptoolbox.models._network import ClusteredNetwork, network25
from sptoolbox.reference._network import (
    COST_LIMIT,
    aggregate_slow_model,
    block_diagonal,
    central_reference,
    closed_loop_eigenvalues,
    decentral_gain_cost,
    decentral_reference,
    reduced_closed_loop,
    reduced_gain_cost,
)

PAPER = dict(rtol=0, atol=5e-5)  # the paper prints 4-5 digits
NUMERIC = dict(rtol=1e-9, atol=1e-10)  # two computations of the same quantity
LYAP = dict(rtol=1e-8, atol=1e-10)  # Lyapunov solutions by two different algorithms


def direct_cost(net, K, Q, R, x0=None):
    """Reference implementation: the formula of docs/theory/singular-perturbation.md#references with scipy's
    Lyapunov solver."""
    A, BM, T = net.full().A, net.full().B @ net.M, net.T
    Acl = A - BM @ K @ T
    if np.linalg.eigvals(Acl).real.max() >= 0:
        return np.inf
    X = sla.solve_continuous_lyapunov(Acl.T, -(T.T @ (Q + K.T @ R @ K) @ T))
    return float(x0 @ X @ x0) if x0 is not None else float(np.trace(X))


def test_decoupled_gains_are_sqrt10_paper_section_7_2():
    # Paper Section 7.2: F = 0, B = I, Q^alpha = 10, R^alpha = 1 give Kbar^alpha = 3.1623 for every cluster.
    for net in (network25(), ClusteredNetwork.random([3, 8, 5, 2], seed=9, shuffle=True)):
        ref = decentral_reference(net, 10.0, 1.0)
        assert len(ref.K) == net.n_clusters
        for K, B in zip(ref.K, ref.B, strict=True):
            assert_allclose(K, [[np.sqrt(10)]], rtol=1e-12)
            assert_allclose(K, [[3.1623]], **PAPER)
            assert_allclose(B, [[1.0]], rtol=1e-12)  # (T B M)_(alpha alpha) = 1 with B = I
        assert_allclose(ref.K_block, np.sqrt(10) * np.eye(net.n_clusters), rtol=1e-12)


def test_decoupled_design_with_per_cluster_weights_and_vector_agents():
    net = ClusteredNetwork.random([3, 4, 2], seed=1, F=[[0.0, 1.0], [-1.0, 0.0]], B=2.0 * np.eye(18))
    Qc = [np.eye(2), 5.0, np.diag([1.0, 3.0])]
    ref = decentral_reference(net, Qc, 1.0, y0=np.ones(6))
    for a in range(3):
        assert_allclose(ref.B[a], 2.0 * np.eye(2), rtol=1e-12)  # T B M block = 2 I
        Q = np.eye(2) * Qc[a] if np.ndim(Qc[a]) == 0 else Qc[a]
        P = sla.solve_continuous_are(net.F, ref.B[a], Q, np.eye(2))
        assert_allclose(ref.P[a], P, **LYAP)
        assert_allclose(ref.J[a], np.ones(2) @ P @ np.ones(2), **LYAP)
    with pytest.raises(ModelError, match=r"Q_cluster has 2 entries; expected one per cluster \(3\)"):
        decentral_reference(net, [1.0, 1.0], 1.0)
    with pytest.raises(DimensionError, match=r"R_cluster\[2\] \(cluster 2\); expected \(2, 2\) but found \(1, 1\)"):
        decentral_reference(net, 1.0, [1.0, 1.0, [[1.0]]])


def test_central_reference_network25_paper_section_7_1():
    # Paper Section 7.1: with Q = 10 I5 the closed-loop slow poles are -3.14, -3.18, -3.17, -3.15, -3.16.
    net = network25()
    ref = central_reference(net, 10.0, 1.0)
    assert ref.method == "decompose" and ref.K.shape == (5, 5)
    assert_allclose(ref.Bs, np.eye(5), atol=1e-12)  # B = I: the reduced input does not reach the fast states
    assert_allclose(np.sort(ref.poles.real), [-3.18, -3.17, -3.16, -3.15, -3.14], atol=0.03)
    # The aggregate model keeps the network's slow eigenvalues up to O(eps^2).
    assert_allclose(np.sort(np.linalg.eigvals(ref.As).real)[::-1], net.slow_eigenvalues(), atol=2e-3)


@pytest.mark.parametrize(
    "net",
    [
        network25(),
        ClusteredNetwork.random([4, 7, 3, 6], seed=2, shuffle=True, F=[[0.0, 1.0], [-1.0, 0.0]]),
        ClusteredNetwork.random([30, 50, 40, 20, 60], seed=3, shuffle=True),
    ],
)
def test_sparse_saddle_point_equals_sp_residualization(net):
    As_d, Bs_d, m1 = aggregate_slow_model(net, method="decompose")
    As_s, Bs_s, m2 = aggregate_slow_model(net, method="sparse")
    assert (m1, m2) == ("decompose", "sparse")
    assert_allclose(As_s, As_d, rtol=1e-8, atol=1e-10)
    assert_allclose(Bs_s, Bs_d, rtol=1e-8, atol=1e-10)


def test_central_reference_on_1000_agents_is_sparse():
    net = ClusteredNetwork.random([50] * 20, seed=4, shuffle=True)
    ref = central_reference(net, 10.0, 1.0)
    assert ref.method == "sparse" and ref.K.shape == (20, 20)
    assert np.all(ref.poles.real < 0)
    # Its closed loop on the full network, by ARPACK: the rightmost eigenvalues are stable.
    lam = closed_loop_eigenvalues(net, ref.K, k=6)
    assert lam.shape == (6,) and lam.real.max() < 0


@pytest.mark.parametrize("x0_seed", [None, 0])
def test_costs_match_a_direct_lyapunov_solve(x0_seed):
    # network25 with a decentralized gain: symmetric closed loop (eigh path); unequal clusters: Schur path.
    for net in (network25(), ClusteredNetwork.random([2, 5, 3], seed=5, shuffle=True)):
        x0 = None if x0_seed is None else np.random.default_rng(x0_seed).normal(size=net.n_states)
        r = net.n_clusters
        Q, R = 10.0 * np.eye(r), np.diag(np.linspace(1.0, 2.0, r))
        for K in (central_reference(net, Q, R).K, decentral_reference(net, 10.0, 1.0).K_block):
            assert_allclose(reduced_gain_cost(net, K, Q, R, x0=x0), direct_cost(net, K, Q, R, x0), **LYAP)
        # Decentralized: per-cluster costs J^alpha add up to the cost of the block-diagonal weights.
        Kc = [np.array([[2.0 + a]]) for a in range(r)]
        Qc, Rc = [float(1 + a) for a in range(r)], [0.5] * r
        dc = decentral_gain_cost(net, Kc, Qc, Rc, x0=x0)
        assert dc.stable and len(dc.J_cluster) == r
        assert_allclose(sum(dc.J_cluster), dc.J, **NUMERIC)
        whole = direct_cost(net, block_diagonal(Kc), np.diag(Qc), np.diag(Rc), x0)
        assert_allclose(dc.J, whole, **LYAP)
        for a in range(r):
            Qa = np.zeros((r, r))
            Qa[a, a] = Qc[a]
            Ra = np.zeros((r, r))
            Ra[a, a] = Rc[a]
            # J^alpha alone: weights only on cluster alpha's average and input
            A, BM, T = net.full().A, net.M, net.T
            Acl = A - BM @ block_diagonal(Kc) @ T
            W = T.T @ (Qa + block_diagonal(Kc).T @ Ra @ block_diagonal(Kc)) @ T
            X = sla.solve_continuous_lyapunov(Acl.T, -W)
            expect = np.trace(X) if x0 is None else x0 @ X @ x0
            assert_allclose(dc.J_cluster[a], expect, **LYAP)


def test_costs_return_the_closed_loop_poles():
    # The eigenvalues come with the decomposition of the Lyapunov solve; they are the closed loop's.
    for net in (network25(), ClusteredNetwork.random([2, 5, 3], seed=5, shuffle=True)):
        r = net.n_clusters
        K = central_reference(net, 10.0 * np.eye(r), np.eye(r)).K
        J, poles = reduced_gain_cost(net, K, 10.0, 1.0, return_poles=True)
        assert J == reduced_gain_cost(net, K, 10.0, 1.0)
        assert_allclose(poles, closed_loop_eigenvalues(net, K), rtol=1e-9, atol=1e-9)
        Kc = [np.array([[2.0 + a]]) for a in range(r)]
        dc = decentral_gain_cost(net, Kc, 1.0, 1.0)
        assert_allclose(dc.poles, closed_loop_eigenvalues(net, block_diagonal(Kc)), rtol=1e-9, atol=1e-9)
    J, poles = reduced_gain_cost(network25(), -0.1 * np.eye(5), 1.0, 1.0, return_poles=True)
    assert J == np.inf and poles[0].real > 0


def test_large_network_cost_by_eigendecomposition_matches_the_schur_path(monkeypatch):
    import sptoolbox.reference._network_costs as rn

    net = ClusteredNetwork.random([60, 80, 70, 90], seed=8, shuffle=True)  # 300 agents: the eigen path
    assert net.n_states >= rn.EIG_GRAMIAN_MIN_STATES
    r = net.n_clusters
    K = central_reference(net, 10.0 * np.eye(r), np.eye(r)).K + 0.01 * np.random.default_rng(1).normal(size=(r, r))
    x0 = np.random.default_rng(2).normal(size=net.n_states)
    by_eig = [reduced_gain_cost(net, K, 10.0, 1.0, x0=x0), reduced_gain_cost(net, K, 10.0, 1.0)]
    monkeypatch.setattr(rn, "EIG_GRAMIAN_MIN_STATES", 10**9)
    by_schur = [reduced_gain_cost(net, K, 10.0, 1.0, x0=x0), reduced_gain_cost(net, K, 10.0, 1.0)]
    assert_allclose(by_eig, by_schur, rtol=1e-10)


def test_ill_conditioned_eigenvectors_fall_back_to_schur():
    from sptoolbox.reference._network_costs import _slow_gramian_by_eig

    n = 8
    A = -np.eye(n) + np.diag(np.full(n - 1, 50.0), 1)  # a defective-like, highly non-normal closed loop
    assert _slow_gramian_by_eig(np.eye(n)[:2], A + 1e-9 * np.diag(np.arange(n)), np.eye(n)) is None


def test_unstable_gain_costs_inf():
    net = network25()
    assert reduced_gain_cost(net, -0.1 * np.eye(5), 1.0, 1.0) == np.inf
    dc = decentral_gain_cost(net, [-0.1] * 5, 1.0, 1.0)
    assert dc.J == np.inf and not dc.stable
    assert closed_loop_eigenvalues(net, -0.1 * np.eye(5))[0].real > 0


def test_symmetric_rightmost_eigenvalues_are_certified_or_refused():
    from sptoolbox.reference._network_closed_loop import _symmetric_rightmost

    net = ClusteredNetwork.random([30, 25, 35, 30], seed=4)
    lam = np.linalg.eigvals(reduced_closed_loop(net, np.diag([0.5, 1.0, 2.0, 3.0])))
    want = np.sort(lam.real)[::-1][:6]
    fast = _symmetric_rightmost(net, np.diag([0.5, 1.0, 2.0, 3.0]), 6)
    assert fast is not None
    assert_allclose(np.sort(fast.real)[::-1], want, rtol=1e-9)
    # An unstable loop (eigenvalues nearest 0 need not be the rightmost) and a non-symmetric one: not certified,
    # so closed_loop_eigenvalues takes ARPACK's rightmost instead.
    assert _symmetric_rightmost(net, -0.5 * np.eye(4), 6) is None
    K_full = np.eye(4) + 0.1 * np.arange(16.0).reshape(4, 4)
    assert _symmetric_rightmost(net, K_full, 6) is None
    unstable = closed_loop_eigenvalues(net, -0.5 * np.eye(4), k=6)
    assert unstable[0].real == pytest.approx(np.max(np.linalg.eigvals(reduced_closed_loop(net, -0.5 * np.eye(4))).real))


def test_closed_loop_forms_agree():
    net = ClusteredNetwork.random([10, 12, 8], seed=7, shuffle=True)
    K = central_reference(net, 10.0, 1.0).K
    dense = reduced_closed_loop(net, K)
    op = reduced_closed_loop(net, K, sparse=True)
    x = np.random.default_rng(1).normal(size=net.n_states)
    assert_allclose(op @ x, dense @ x, **NUMERIC)
    assert_allclose(dense, net.full().A - net.M @ K @ net.T, **NUMERIC)
    lam = closed_loop_eigenvalues(net, K)
    assert lam.shape == (30,) and np.all(np.diff(lam.real) <= 1e-12)
    # A complex pair has one real part: its two members may come in either order, so compare pairs sorted by
    # imaginary part (real parts rounded to tie them), not the solver's order.
    def canonical(z):
        return z[np.lexsort((z.imag, -np.round(z.real, 8)))]

    assert_allclose(canonical(closed_loop_eigenvalues(net, K, k=4)), canonical(lam[:4]), rtol=1e-7)


def test_bad_gains_and_size_limit():
    net = network25()
    with pytest.raises(DimensionError, match=r"Incompatible dimensions of K; expected \(5, 5\) .* found \(4, 4\)"):
        reduced_gain_cost(net, np.eye(4))
    with pytest.raises(ModelError, match=r"K_cluster has 4 entries; expected one per cluster \(5\)"):
        decentral_gain_cost(net, [1.0] * 4)
    with pytest.raises(DimensionError, match=r"K_cluster\[3\] \(cluster 3\); expected \(1, 1\) but found \(2, 2\)"):
        decentral_gain_cost(net, [1.0, 1.0, 1.0, np.eye(2), 1.0])
    with pytest.raises(DimensionError, match=r"x0; expected \(25,\)"):
        reduced_gain_cost(net, np.eye(5), x0=np.ones(5))
    big = ClusteredNetwork.random([COST_LIMIT // 10 + 1] * 10, seed=1)
    with pytest.raises(ModelError, match=r"method='dense' .* refused above COST_LIMIT = 2000 states"):
        reduced_gain_cost(big, np.eye(10), method="dense")
    with pytest.raises(ModelError, match=r"unknown method 'schur'; expected one of 'auto', 'dense', 'lowrank'"):
        decentral_gain_cost(net, [1.0] * 5, method="schur")
    with pytest.raises(ModelError, match=r"method='lowrank' takes x0 or the default S0 = I, not a dense S0"):
        reduced_gain_cost(net, np.eye(5), S0=np.eye(25), method="lowrank")


@pytest.fixture(scope="module")
def vector_net():
    # Non-symmetric closed loops: two-state agents with a damped oscillator F.
    return ClusteredNetwork.random([12, 9, 10], seed=5, state_dim=2, F=[[0.0, 1.0], [-1.0, -0.3]])


@pytest.mark.parametrize("with_x0", [True, False])
@pytest.mark.parametrize("which", ["scalar", "vector"])
def test_lowrank_costs_match_the_dense_path(with_x0, which, vector_net):
    net = ClusteredNetwork.random([30, 25, 35, 30], seed=4) if which == "scalar" else vector_net
    rs, s, r = net.n_slow, net.state_dim, net.n_clusters
    rng = np.random.default_rng(11)
    x0 = rng.standard_normal(net.n_states) if with_x0 else None
    K = central_reference(net, 10.0, 1.0).K + 0.05 * rng.standard_normal((rs, rs))
    J_dense, poles_dense = reduced_gain_cost(net, K, 10.0, 1.0, x0=x0, method="dense", return_poles=True)
    J_low, poles_low = reduced_gain_cost(net, K, 10.0, 1.0, x0=x0, method="lowrank", return_poles=True)
    assert J_low == pytest.approx(J_dense, rel=1e-9)
    # The rightmost r s + 2 (a conjugate pair may come in either order).
    assert_allclose(np.sort_complex(poles_low), np.sort_complex(poles_dense[: rs + 2]), rtol=1e-8)
    blocks = [np.eye(s) * g + 0.1 * rng.standard_normal((s, s)) for g in rng.uniform(1.0, 3.0, r)]
    dense = decentral_gain_cost(net, blocks, 10.0, 1.0, x0=x0, method="dense")
    low = decentral_gain_cost(net, blocks, 10.0, 1.0, x0=x0, method="lowrank")
    assert low.stable and dense.stable
    assert_allclose(low.J_cluster, dense.J_cluster, rtol=1e-9)
    assert low.J == pytest.approx(dense.J, rel=1e-9)


def test_lowrank_cost_of_an_unstable_gain_is_inf():
    net = network25()
    assert reduced_gain_cost(net, -0.1 * np.eye(5), 1.0, 1.0, method="lowrank") == np.inf
    dc = decentral_gain_cost(net, [-0.1] * 5, 1.0, 1.0, method="lowrank")
    assert dc.J == np.inf and not dc.stable and dc.poles[0].real > 0


def test_auto_switches_to_lowrank_above_its_threshold(monkeypatch):
    import sptoolbox.reference._network_costs as network_module

    net = ClusteredNetwork.random([10, 12, 8], seed=7)
    K = central_reference(net, 10.0, 1.0).K
    x0 = np.random.default_rng(3).standard_normal(net.n_states)
    want = direct_cost(net, K, 10.0 * np.eye(3), np.eye(3), x0)
    monkeypatch.setattr(network_module, "LOWRANK_MIN_STATES", 20)  # 30 states: above
    _, poles = reduced_gain_cost(net, K, 10.0, 1.0, x0=x0, return_poles=True)
    assert poles.shape == (net.n_slow + 2,)  # ARPACK's rightmost: the low-rank path ran
    assert reduced_gain_cost(net, K, 10.0, 1.0, x0=x0) == pytest.approx(want, rel=1e-9)


@pytest.mark.parametrize("with_x0", [True, False])
def test_lowrank_cost_of_a_full_gain_too_dense_to_form_uses_woodbury(with_x0, monkeypatch):
    import sptoolbox.models._lti as lti

    net = ClusteredNetwork.random([30, 25, 35, 30], seed=4)
    rng = np.random.default_rng(12)
    K = central_reference(net, 10.0, 1.0).K + 0.05 * rng.standard_normal((4, 4))
    x0 = rng.standard_normal(net.n_states) if with_x0 else None
    want = reduced_gain_cost(net, K, 10.0, 1.0, x0=x0, method="dense")
    monkeypatch.setattr(lti, "SPARSE_NNZ_LIMIT", 2000)  # a full K on 120 agents adds 14,400 nonzeros: refused
    with pytest.raises(ModelError, match="SPARSE_NNZ_LIMIT"):
        net.sparse_system(cluster_inputs=True).closed_loop(K, net.T)
    assert reduced_gain_cost(net, K, 10.0, 1.0, x0=x0, method="lowrank") == pytest.approx(want, rel=1e-9)


def _star_of_cliques(r: int, size: int, w_in: float = 10.0, w_out: float = 0.3) -> ClusteredNetwork:
    clusters = [list(range(a * size, (a + 1) * size)) for a in range(r)]
    edges = [[a * size + i, a * size + j, w_in] for a in range(r) for i in range(size) for j in range(i + 1, size)]
    edges += [[0, a * size, w_out] for a in range(1, r)]
    return ClusteredNetwork(clusters, edges)


def test_certified_poles_are_the_k_rightmost_with_multiplicity():
    # A star of 30 cliques has a 28-fold eigenvalue; k = 15 cuts it, and eigsh missed a copy while
    # the one-sided certificate passed. The second inertia count refuses the cut, so ARPACK's answer is returned.
    from sptoolbox.reference._network_closed_loop import _symmetric_rightmost

    net = _star_of_cliques(30, 5)
    K = 0.5 * np.eye(30)
    k = 15
    dense = np.sort(np.linalg.eigvalsh(reduced_closed_loop(net, K)))[::-1]
    assert np.sum(np.abs(dense - dense[k - 1]) < 1e-9) > 1  # the k-th eigenvalue is repeated beyond k
    for _ in range(5):  # the start vector is fixed now; repeat anyway
        assert _symmetric_rightmost(net, K, k) is None
    got = closed_loop_eigenvalues(net, K, k=k)
    assert got[0].real == pytest.approx(dense[0], abs=1e-8)
    # The simple rightmost eigenvalue alone is certified; with k covering all the copies, a certified answer (if
    # Lanczos found every copy) must be exactly the rightmost ones.
    assert_allclose(_symmetric_rightmost(net, K, 1).real, dense[:1], rtol=0, atol=1e-8)
    k_all = int(np.flatnonzero(np.abs(dense - dense[k - 1]) < 1e-9)[-1]) + 1
    fast = _symmetric_rightmost(net, K, k_all)
    if fast is not None:
        assert_allclose(np.sort(fast.real)[::-1], dense[:k_all], rtol=0, atol=1e-8)


def test_auto_cost_method_is_lowrank_from_1000_states():
    # From 1,000 states the low-rank cost is the faster one for block-diagonal and coupling gains alike; the poles
    # returned show which ran (all n s, or the r s + 2 rightmost). A dense S0 still gets the dense solve there.
    net = ClusteredNetwork.random([100] * 10, seed=3)
    x0 = np.random.default_rng(4).standard_normal(net.n_states)
    dec = decentral_gain_cost(net, [2.0] * 10, 10.0, 1.0, x0=x0)
    assert dec.poles.shape == (net.n_slow + 2,)
    assert dec.J == pytest.approx(decentral_gain_cost(net, [2.0] * 10, 10.0, 1.0, x0=x0, method="dense").J, rel=1e-9)
    K = 2.0 * np.eye(10) + 0.1
    J, poles = reduced_gain_cost(net, K, 10.0, 1.0, x0=x0, return_poles=True)
    assert poles.shape == (net.n_slow + 2,)
    assert J == pytest.approx(reduced_gain_cost(net, K, 10.0, 1.0, x0=x0, method="dense"), rel=1e-9)
    _, poles = reduced_gain_cost(net, K, 10.0, 1.0, S0=np.eye(net.n_states), return_poles=True)
    assert poles.shape == (net.n_states,)
    small = ClusteredNetwork.random([30] * 4, seed=3)
    _, poles = reduced_gain_cost(small, np.eye(4), 10.0, 1.0, return_poles=True)
    assert poles.shape == (small.n_states,)
