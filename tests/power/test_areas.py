"""Coherent areas of swing networks (Chow's grouping, the k-means variant), COI coordinates, back-projection."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from sptoolbox.errors import ModelError, WeakSeparationWarning
from sptoolbox.power import SwingNetwork, back_projection, coherent_areas, coi_map


def random_grid(sizes, eps, seed, spread=10.0):
    """Machines in groups, strong random couplings inside, eps-weak between; inertias spread up to ``spread``x."""
    rng = np.random.default_rng(seed)
    n = sum(sizes)
    labels = np.repeat(np.arange(len(sizes)), sizes)
    perm = rng.permutation(n)
    labels = labels[perm]
    W = rng.uniform(0.5, 1.5, size=(n, n))
    W = np.triu(W, 1)
    W = W + W.T
    W = np.where(labels[:, None] == labels[None, :], W, eps * W * (rng.uniform(size=(n, n)) < 0.3))
    np.fill_diagonal(W, 0)
    K = np.diag(W.sum(axis=1)) - W
    M = rng.uniform(1.0, spread, size=n)
    groups = [tuple(np.flatnonzero(labels == a)) for a in range(len(sizes))]
    return SwingNetwork(M=M, D=0.1 * M, K=K), groups


@pytest.mark.parametrize("method", ["chow", "kmeans"])
def test_two_area_textbook_grouping(two_area, method):
    res = coherent_areas(two_area(), 2, method=method)
    assert res.areas == ((0, 1), (2, 3))
    assert res.names == (("G1", "G2"), ("G3", "G4"))
    assert res.same_partition([["G3", "G4"], ["G1", "G2"]])
    assert res.coherency < 0.05 and res.eps_spectral < 0.05


def test_default_area_count_is_the_spectral_gap(two_area):
    res = coherent_areas(two_area())
    assert res.n_areas == 2


@pytest.mark.parametrize("method", ["chow", "kmeans"])
@pytest.mark.parametrize("seed", range(8))
def test_planted_areas_found_with_inertias_spread(method, seed):
    net, groups = random_grid([3, 5, 4], eps=0.02, seed=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("error", WeakSeparationWarning)
        res = coherent_areas(net, 3, method=method)
    assert res.same_partition(groups)


def test_lossy_asymmetric_coupling_is_grouped_by_its_own_eigenvectors(two_area):
    net = two_area(lossy=0.3)
    assert not np.allclose(net.K, net.K.T)
    res = coherent_areas(net, 2)
    assert res.areas == ((0, 1), (2, 3)) and res.asymmetry > 0.05


def test_no_clusters_warns():
    rng = np.random.default_rng(1)
    W = rng.uniform(0.5, 1.5, size=(8, 8))
    W = np.triu(W, 1) + np.triu(W, 1).T
    K = np.diag(W.sum(axis=1)) - W
    with pytest.warns(WeakSeparationWarning, match="not a two-time-scale split"):
        coherent_areas(SwingNetwork(M=np.ones(8), D=np.zeros(8), K=K), 3)


@pytest.mark.parametrize(("r", "match"), [(1, "from 2"), (5, "from 2"), (2.5, "integer"), (True, "integer")])
def test_bad_area_count(two_area, r, match):
    with pytest.raises(ModelError, match=match):
        coherent_areas(two_area(), r)


def test_bad_method(two_area):
    with pytest.raises(ModelError, match="chow"):
        coherent_areas(two_area(), 2, method="spectral")


def test_coi_map_and_back_projection(two_area):
    net = two_area()
    areas = ((0, 1), (2, 3))
    T = coi_map(net.M, areas, delta_index=net.delta_index, omega_index=net.omega_index, n_states=8)
    assert T.shape == (4, 8)
    np.testing.assert_allclose(T[0, :2], [2 / 5, 3 / 5])  # inertia-weighted angle of area 1
    np.testing.assert_allclose(T[3, 6:], [1 / 2.5, 1.5 / 2.5])  # speed of area 2
    np.testing.assert_allclose(T.sum(axis=1), 1.0)
    P = back_projection(net.M, areas)
    np.testing.assert_allclose(P.sum(axis=0), 1.0)
    # The centre-of-inertia speed of an area sees its input through 1 / M_area, the other area's not at all.
    TB = T @ net.B @ P
    np.testing.assert_allclose(TB[1], [1 / 5, 0])
    np.testing.assert_allclose(TB[3], [0, 1 / 2.5])
    np.testing.assert_allclose(TB[[0, 2]], 0)


@pytest.mark.parametrize("areas", [((0, 1), (2,)), ((0, 1), (1, 2, 3)), ((0, 1, 2, 3), ())])
def test_areas_must_partition(areas):
    with pytest.raises(ModelError, match="partition"):
        back_projection(np.ones(4), areas)
