"""SwingNetwork: the swing-equation state space and reading K, D, omega_s back from a linearized A."""

from __future__ import annotations

import numpy as np
import pytest

from sptoolbox.errors import DimensionError, ModelError
from sptoolbox.power import SwingNetwork


def test_state_space_structure(two_area):
    net = two_area()
    A, B = net.A, net.B
    assert A.shape == (8, 8) and B.shape == (8, 4)
    np.testing.assert_array_equal(A[:4, 4:], 10.0 * np.eye(4))
    np.testing.assert_allclose(A[4:, :4], -net.K / net.M[:, None])
    np.testing.assert_allclose(np.diag(A[4:, 4:]), -net.D / net.M)
    np.testing.assert_allclose(B[4:], np.diag(1 / net.M))
    assert net.state_names[0] == "delta G1" and net.state_names[-1] == "omega G4"
    # The common angle mode: K has zero row sums, so A has an eigenvalue at 0.
    assert np.min(np.abs(np.linalg.eigvals(A))) < 1e-9


def test_from_state_matrix_round_trip_with_extra_states(two_area):
    net = two_area(lossy=0.2)
    # Embed the swing rows in a larger model (two extra states) with a permuted state order.
    n = 4
    A = np.zeros((10, 10))
    d, w = np.array([0, 2, 4, 6]), np.array([1, 3, 5, 7])
    A[np.ix_(d, w)] = net.A[:n, n:]
    A[np.ix_(w, d)] = net.A[n:, :n]
    A[np.ix_(w, w)] = net.A[n:, n:]
    A[8, 8] = A[9, 9] = -5.0
    A[w[0], 8] = 0.3  # an extra state driving a speed: not part of K
    back = SwingNetwork.from_state_matrix(A, net.M, delta_index=d, omega_index=w, names=["a", "b", "c", "d"])
    np.testing.assert_allclose(back.K, net.K, rtol=1e-12)
    np.testing.assert_allclose(back.D, net.D, rtol=1e-12)
    assert back.omega_s == pytest.approx(10.0) and back.names == ("a", "b", "c", "d")


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"M": [1.0, -1.0]}, ModelError, "inertia"),
        ({"D": [0.1, -0.1]}, ModelError, "damping"),
        ({"D": [0.1]}, DimensionError, "D"),
        ({"K": [[1.0, -1.0, 0.0]]}, DimensionError, "K"),
        ({"omega_s": 0.0}, ModelError, "omega_s"),
        ({"names": ("G1", "G1")}, ModelError, "distinct"),
    ],
)
def test_bad_input(kwargs, error, match):
    base = {"M": [1.0, 1.0], "D": [0.1, 0.1], "K": [[1.0, -1.0], [-1.0, 1.0]]}
    with pytest.raises(error, match=match):
        SwingNetwork(**{**base, **kwargs})


def test_from_state_matrix_refuses_non_swing_rows():
    A = np.zeros((4, 4))
    A[0, 2], A[1, 3] = 1.0, 2.0  # two different omega_s
    with pytest.raises(ModelError, match="omega_s"):
        SwingNetwork.from_state_matrix(A, [1.0, 1.0], delta_index=[0, 1], omega_index=[2, 3])
