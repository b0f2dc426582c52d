"""Structured optima of reduced network gains (CasADi + IPOPT), cross-checked with scipy."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.optimize import minimize

from sptoolbox.errors import ModelError
from sptoolbox.models._network import ClusteredNetwork, network25
from sptoolbox.reference._network import (
    block_diagonal,
    central_reference,
    decentral_gain_cost,
    decentral_reference,
    reduced_gain_cost,
)
from sptoolbox.reference._structured import (
    STRUCTURED_LIMIT,
    best_decentral_gain,
    best_reduced_gain,
    reduced_gain_gradient,
)

FD = dict(rtol=1e-5, atol=1e-7)  # central differences with h = 1e-5
OPT_K = dict(rtol=0, atol=1e-4)  # two optimizers' stopping points
OPT_J = dict(rtol=1e-8, atol=0)  # costs at those points (flat at the optimum)


@pytest.fixture(scope="module")
def tiny() -> ClusteredNetwork:
    # Unequal clusters and shuffled agents: the closed loop is not symmetric.
    return ClusteredNetwork.random([2, 3, 2], seed=12, shuffle=True, internal=(3.0, 6.0), external=(0.3, 0.8))


def test_gradient_matches_finite_differences(tiny):
    rng = np.random.default_rng(0)
    K = central_reference(tiny, 10.0, 1.0).K + 0.3 * rng.normal(size=(3, 3))
    Q, R = np.diag([10.0, 5.0, 1.0]), np.diag([1.0, 2.0, 0.5])
    x0 = rng.normal(size=7)
    for kw in ({}, {"x0": x0}):
        J, g = reduced_gain_gradient(tiny, K, Q, R, **kw)
        assert_allclose(J, reduced_gain_cost(tiny, K, Q, R, **kw), rtol=1e-10)
        h = 1e-5
        fd = np.zeros_like(K)
        for i in range(3):
            for j in range(3):
                E = np.zeros_like(K)
                E[i, j] = h
                fd[i, j] = (reduced_gain_cost(tiny, K + E, Q, R, **kw) - reduced_gain_cost(tiny, K - E, Q, R, **kw)) / (
                    2 * h
                )
        assert_allclose(g, fd, **FD)


def test_block_diagonal_optimum_matches_scipy(tiny):
    Qc, Rc = [10.0, 4.0, 1.0], [1.0, 1.0, 2.0]
    opt = best_decentral_gain(tiny, Qc, Rc)
    assert opt.success and opt.status == "Solve_Succeeded" and opt.structure == "block_diagonal"
    Q, R = np.diag(Qc), np.diag(Rc)

    def fun(k):
        J, g = reduced_gain_gradient(tiny, np.diag(k), Q, R)
        return J, np.diag(g)

    start = np.array([float(k[0, 0]) for k in decentral_reference(tiny, Qc, Rc).K])
    ref = minimize(fun, start, jac=True, method="BFGS", options={"gtol": 1e-9})
    assert np.abs(ref.jac).max() < 1e-6  # BFGS may stop on "precision loss" this close to the optimum
    assert_allclose(np.diag(opt.K), ref.x, **OPT_K)
    assert_allclose(opt.J, ref.fun, **OPT_J)
    assert_allclose(opt.K, block_diagonal(opt.K_cluster), rtol=0, atol=0)
    assert np.count_nonzero(opt.K - np.diag(np.diag(opt.K))) == 0
    # its cost, evaluated independently, is the decentralized total
    assert_allclose(decentral_gain_cost(tiny, opt.K_cluster, Qc, Rc).J, opt.J, rtol=1e-10)
    assert opt.J <= opt.J_start


def test_full_reduced_optimum_matches_scipy(tiny):
    opt = best_reduced_gain(tiny, 10.0, 1.0)
    assert opt.success and opt.structure == "full" and opt.K_cluster is None

    def fun(k):
        J, g = reduced_gain_gradient(tiny, k.reshape(3, 3), 10.0, 1.0)
        return J, g.ravel()

    start = central_reference(tiny, 10.0, 1.0).K.ravel()
    ref = minimize(fun, start, jac=True, method="BFGS", options={"gtol": 1e-9})
    assert np.abs(ref.jac).max() < 1e-6
    assert_allclose(opt.K, ref.x.reshape(3, 3), **OPT_K)
    assert_allclose(opt.J, ref.fun, **OPT_J)


def test_network25_structured_optima_bound_the_decoupled_designs():
    # The true best gains within each structure cost no more than the model-based ideals they start from, and the
    # centralized structure (more freedom) no more than the block-diagonal one.
    net = network25()
    dec = best_decentral_gain(net, 10.0, 1.0)
    cen = best_reduced_gain(net, 10.0, 1.0)
    assert dec.success and cen.success
    J_decoupled = decentral_gain_cost(net, decentral_reference(net, 10.0, 1.0).K, 10.0, 1.0).J
    J_aggregate = reduced_gain_cost(net, central_reference(net, 10.0, 1.0).K, 10.0, 1.0)
    assert_allclose(dec.J_start, J_decoupled, rtol=1e-10)
    assert_allclose(cen.J_start, J_aggregate, rtol=1e-10)
    assert dec.J < J_decoupled
    assert cen.J <= J_aggregate * (1 + 1e-9)
    assert cen.J <= dec.J
    # First-order optimality, checked with the independent gradient.
    _, g = reduced_gain_gradient(net, dec.K, 10.0, 1.0)
    assert np.abs(np.diag(g)).max() < 1e-6
    _, g = reduced_gain_gradient(net, cen.K, 10.0, 1.0)
    assert np.abs(g).max() < 1e-6
    # The best decentralized gains differ from the decoupled sqrt(10) by a few per cent.
    k = np.array([float(b[0, 0]) for b in dec.K_cluster])
    assert np.all(np.abs(k / np.sqrt(10) - 1) < 0.1)


def test_ipopt_failure_is_a_status_not_a_result():
    net = network25()
    opt = best_decentral_gain(net, 10.0, 1.0, max_iter=1)
    assert not opt.success
    assert opt.status == "Maximum_Iterations_Exceeded"
    assert opt.K is None and opt.K_cluster is None and np.isnan(opt.J)
    assert opt.K_last.shape == (5, 5) and "did not converge" in opt.message


def test_refusals():
    net = network25()
    with pytest.raises(ModelError, match="does not stabilize"):
        best_reduced_gain(net, 10.0, 1.0, K_start=-np.eye(5))
    big = ClusteredNetwork.random([STRUCTURED_LIMIT // 2 + 1, STRUCTURED_LIMIT // 2], seed=1)
    with pytest.raises(ModelError, match=r"refused above STRUCTURED_LIMIT = 50"):
        best_decentral_gain(big)
    with pytest.raises(ModelError, match=r"refused above STRUCTURED_LIMIT = 50"):
        reduced_gain_gradient(big, np.eye(2))
