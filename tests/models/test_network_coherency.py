"""Slow-coherency cluster identification (docs/theory/networks.md#coherency; Chow & Kokotovic 1985)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.sparse as sp
from numpy.testing import assert_allclose

from sptoolbox.errors import DimensionError, ModelError, WeakSeparationWarning
from sptoolbox.models._coherency import identify_clusters
from sptoolbox.models._network import ClusteredNetwork, network25

NUMERIC = dict(rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("method", ["chow", "kmeans"])
@pytest.mark.parametrize(("sizes", "seed"), [([3, 7, 12, 5, 9], 1), ([6, 6, 6, 6], 2), ([2, 15, 4], 3), ([25] * 8, 4)])
def test_recovers_planted_clusters_with_shuffled_indices(sizes, seed, method):
    net = ClusteredNetwork.random(sizes, seed=seed, shuffle=True)
    res = identify_clusters(net, len(sizes), method=method)
    assert res.same_partition(net.clusters)
    assert res.coherency < 0.5  # rows of the slow eigenvectors are tight within groups
    # The re-clustered network is the planted one, so it implies the same eps.
    assert res.network is not None
    assert_allclose(res.eps_coupling, net.eps_coupling, **NUMERIC)
    assert_allclose(res.eps_spectral, net.eps_spectral, **NUMERIC)
    # Chow's grouping matrix has the identity on the reference agents
    assert_allclose(res.Lg[list(res.reference_agents)], np.eye(len(sizes)), atol=1e-9)


def test_network25_and_a_laplacian_given_as_a_matrix():
    net = network25()
    for graph in (net, net.Lap, net.Lap.toarray()):
        res = identify_clusters(graph, 5)
        assert res.clusters == net.clusters
        assert res.coherency < 0.05  # about eps: network25 has eps_spectral 0.0145
    # The wrong number of clusters is visibly less coherent.
    assert identify_clusters(net, 4).coherency > 5 * identify_clusters(net, 5).coherency


def test_large_network_uses_the_sparse_eigensolver():
    net = ClusteredNetwork.random([80] * 25, seed=6, shuffle=True)  # 2,000 agents
    res = identify_clusters(net, 25, method="kmeans")
    assert res.same_partition(net.clusters)


def test_bad_input():
    net = network25()
    with pytest.raises(ModelError, match="unknown coherency method 'spectral'"):
        identify_clusters(net, 5, method="spectral")
    with pytest.raises(ModelError, match="r must be an integer between 1 and the number of agents 25"):
        identify_clusters(net, 26)
    with pytest.raises(DimensionError, match="square"):
        identify_clusters(np.zeros((3, 4)), 2)
    bad = net.Lap.toarray()
    bad[0, 1] = bad[1, 0] = 0.5
    with pytest.raises(ModelError, match=r"Lap\[0, 1\] = 0.5 > 0: not a Laplacian"):
        identify_clusters(bad, 5)
    with pytest.raises(ModelError, match="zero row sums"):
        identify_clusters(sp.eye_array(4), 2)


# --- asymmetric Laplacians (lossy or inertia-weighted couplings) and weak groupings --------------------------------

ASYM = "Lap is not symmetric"
WEAK = "is not a two-time-scale split"


def _averaged_laplacian(L):
    """The Laplacian of the averaged weights (w_ij + w_ji) / 2 of a dense zero-row-sum matrix."""
    W = -(L + L.T) / 2
    np.fill_diagonal(W, 0.0)
    return np.diag(W.sum(axis=1)) - W


def _perturbed(net, level, rng):
    """``net.Lap`` with every directed weight w_ij scaled by its own factor in [1 - level, 1 + level]."""
    W = -net.Lap.toarray()
    np.fill_diagonal(W, 0.0)
    W = W * (1 + level * rng.uniform(-1, 1, W.shape))
    return np.diag(W.sum(axis=1)) - W


def _asymmetry(L):
    return np.linalg.norm(L - L.T) / np.linalg.norm(L)


@pytest.mark.parametrize("method", ["chow", "kmeans"])
@pytest.mark.parametrize(("sizes", "seed"), [([3, 7, 12, 5, 9], 1), ([6, 6, 6, 6], 2), ([2, 15, 4], 3)])
def test_symmetric_input_is_silent_and_unchanged(sizes, seed, method):
    net = ClusteredNetwork.random(sizes, seed=seed, shuffle=True)
    L = net.Lap.toarray()
    noisy = L + 1e-13 * np.triu(np.random.default_rng(seed).uniform(size=L.shape), 1)  # below the old tolerance
    noisy -= np.diag(noisy.sum(axis=1))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        results = [identify_clusters(g, len(sizes), method=method) for g in (net, L, sp.csr_array(L), noisy)]
    for res in results:
        assert res.asymmetry == 0.0
        assert res.clusters == results[0].clusters
        assert_allclose(res.laplacian_eigenvalues, results[0].laplacian_eigenvalues, **NUMERIC)
        assert_allclose(np.abs(res.V), np.abs(results[0].V), rtol=1e-6, atol=1e-9)  # eigenvector signs are free


@pytest.mark.parametrize("method", ["chow", "kmeans"])
@pytest.mark.parametrize(("sizes", "seed"), [([3, 7, 12, 5, 9], 1), ([6, 6, 6, 6], 2), ([2, 15, 4], 3), ([10] * 4, 4)])
def test_a_random_asymmetric_perturbation_still_finds_the_clusters_with_a_warning(sizes, seed, method):
    net = ClusteredNetwork.random(sizes, seed=seed, shuffle=True)
    L = _perturbed(net, 0.5, np.random.default_rng(seed))
    rho = _asymmetry(L)
    assert 0.05 < rho < 0.5
    for graph in (L, sp.csr_array(L)):
        with pytest.warns(WeakSeparationWarning, match=ASYM) as record:
            res = identify_clusters(graph, len(sizes), method=method)
        assert res.same_partition(net.clusters)
        assert not any(WEAK in str(w.message) for w in record)
        assert_allclose(res.asymmetry, rho, **NUMERIC)
        # What was clustered is the Laplacian of the averaged weights: its eigenvalues, its network.
        sym = _averaged_laplacian(L)
        assert_allclose(res.laplacian_eigenvalues, np.linalg.eigvalsh(sym)[: len(sizes) + 1], rtol=1e-9, atol=1e-9)
        assert_allclose(res.network.Lap.toarray(), sym, rtol=0, atol=1e-12)


def test_the_asymmetry_warning_text():
    net = ClusteredNetwork.random([4, 5, 6], seed=3, shuffle=True)
    L = _perturbed(net, 0.3, np.random.default_rng(0))
    with pytest.warns(WeakSeparationWarning) as record:
        identify_clusters(L, 3)
    (message,) = [str(w.message) for w in record]
    assert message == (
        f"Lap is not symmetric (||Lap - Lap'||_F / ||Lap||_F = {_asymmetry(L):.3g}, accepted up to 0.5): clustering "
        "its symmetric part, the Laplacian of the averaged weights (w_ij + w_ji) / 2; the groups are Lap's while "
        "this is small, but the eigenvalues and eps reported are the symmetric part's, not Lap's (for Lap = M^-1 K, "
        "pass the symmetric K = M Lap)"
    )
    assert "\n" not in message
    assert record[0].filename == __file__  # stacklevel: the warning points at the caller


def test_inertia_weighted_swing_couplings():
    net = ClusteredNetwork.random([4, 5, 6], seed=3, shuffle=True)
    K = net.Lap.toarray()
    rng = np.random.default_rng(5)
    # Inertias within a factor 2: accepted through the symmetric part, the right groups.
    L = K / rng.uniform(1, 2, 15)[:, None]
    with pytest.warns(WeakSeparationWarning, match=ASYM):
        assert identify_clusters(L, 3).same_partition(net.clusters)
    # Inertias spread 100x: too asymmetric; the message says what to pass instead, and that works.
    m = np.random.default_rng(0).uniform(1, 100, 15)
    L = K / m[:, None]
    assert _asymmetry(L) > 0.5
    with pytest.raises(ModelError) as info:
        identify_clusters(L, 3)
    assert str(info.value) == (
        f"Lap is too asymmetric for its symmetric part to stand for it (||Lap - Lap'||_F / ||Lap||_F = "
        f"{_asymmetry(L):.3g} > 0.5); expected a nearly symmetric Laplacian: for inertia-weighted swing couplings "
        "Lap = M^-1 K, pass the symmetric K = M Lap instead (same coherent groups; the slow eigenvectors of M^-1 K "
        "are M^-1/2 times those of the symmetric M^-1/2 K M^-1/2)"
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = identify_clusters(np.diag(m) @ L, 3)
    assert res.same_partition(net.clusters)
    # ... the groups of M^-1 K's own slow eigenvectors, M^-1/2 times those of the symmetric M^-1/2 K M^-1/2.
    _, Wm = np.linalg.eigh(K / np.sqrt(np.outer(m, m)))
    V = Wm[:, :3] / np.sqrt(m)[:, None]
    labels = np.argmax(np.abs(V @ np.linalg.inv(V[list(res.reference_agents)])), axis=1)
    assert res.same_partition([np.flatnonzero(labels == a) for a in range(3)])


def test_one_way_graph_is_refused():
    net = ClusteredNetwork.random([4, 5, 6], seed=3, shuffle=True)
    W = -np.triu(net.Lap.toarray(), 1)  # every edge kept in one direction only
    L = np.diag(W.sum(axis=1)) - W
    assert _asymmetry(L) == pytest.approx(0.849, abs=5e-4)
    with pytest.raises(ModelError, match=r"too asymmetric .* = 0\.849 > 0\.5\); expected a nearly symmetric"):
        identify_clusters(sp.csr_array(L), 3)


def test_asymmetric_matrices_that_are_not_laplacians_are_refused():
    L = network25().Lap.toarray()
    bad = L.copy()
    bad[1, 0] = 0.5  # a negative weight in one direction only (the upper triangle is fine)
    bad[1, 1] -= bad[1].sum()
    with pytest.raises(ModelError, match=r"^Lap\[1, 0\] = 0.5 > 0: not a Laplacian with positive weights"):
        identify_clusters(bad, 5)
    bad = L.copy()
    bad[0, 1] *= 1.2  # asymmetric, and row 0 no longer sums to zero
    with pytest.raises(ModelError, match="zero row sums"):
        identify_clusters(bad, 5)
    # The symmetric M^-1/2 K M^-1/2 is not a Laplacian (its null vector is M^1/2 1): refused as before.
    m = np.linspace(1, 3, 25)
    with pytest.raises(ModelError, match=r"zero row sums \(Lap 1 = 0\)"):
        identify_clusters(L / np.sqrt(np.outer(m, m)), 5)


def test_a_weak_grouping_warns_with_its_numbers():
    net = network25()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        good = identify_clusters(net, 5)
    assert good.eps_coupling < 1 and good.coherency < 0.5 and good.eps_spectral < 0.5
    with pytest.warns(WeakSeparationWarning) as record:
        res = identify_clusters(net, 4)
    (message,) = [str(w.message) for w in record]
    assert message == (
        f"at r = 4 the slow/fast split is not a two-time-scale split (eps_coupling = {res.eps_coupling:.3g} >= 1: "
        "the coupling between the groups is as strong as within the weakest; "
        f"eps_spectral = {res.eps_spectral:.3g} > 0.5: the fast modes are not twice as fast as the slow ones; "
        f"coherency = {res.coherency:.3g}): the reduced design built on these groups has no guarantee; try another r"
    )
    assert record[0].filename == __file__
    with pytest.warns(WeakSeparationWarning,
                      match=r"\(coherency = 0\.713 > 0\.5: the slow eigenvectors do not separate these "
                      r"groups; eps_coupling = 237 >= 1"):
        identify_clusters(net, 3)
    # A structureless network cut into 3: one group is not even internally connected.
    with pytest.warns(WeakSeparationWarning,
                      match=r"eps_coupling = inf: a group is not internally connected; .*try another r$"):
        res = identify_clusters(ClusteredNetwork.random([20], seed=3), 3)
    assert res.network is None


def test_the_warning_thresholds_on_random_networks():
    # The measurements behind the limits (identify_clusters Notes), on a sample: the right r with a real
    # time-scale split is never warned, a wrong r or a network without clusters nearly always is.
    sizes_list = [[3, 7, 12, 5, 9], [6, 6, 6, 6], [2, 15, 4], [10, 10, 10], [5, 8, 6, 7, 9, 4]]
    quiet, wrong = 0, []
    for sizes in sizes_list:
        for seed in range(4):
            for eps in (0.1, 0.5, 0.9):
                net = ClusteredNetwork.random(sizes, seed=seed, shuffle=True).with_eps(eps)
                with warnings.catch_warnings():
                    warnings.simplefilter("error")
                    res = identify_clusters(net, len(sizes))
                assert res.same_partition(net.clusters)
                assert res.coherency < 0.5 and res.eps_spectral < 0.5
                quiet += 1
            for dr in (-1, 1):
                with warnings.catch_warnings(record=True) as record:
                    warnings.simplefilter("always")
                    identify_clusters(ClusteredNetwork.random(sizes, seed=seed, shuffle=True), len(sizes) + dr)
                wrong.append(any(WEAK in str(w.message) for w in record))
    assert quiet == 60
    assert np.mean(wrong) >= 0.9  # measured: 96 % (one fewer) and 99.5 % (one more) on 200 networks each
