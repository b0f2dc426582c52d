"""Low-rank ADI Lyapunov solves (``reference/_lowrank.py``), against scipy's dense solver."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp
from numpy.testing import assert_allclose

from sptoolbox.errors import ComputationError
from sptoolbox.reference._lowrank import _adi_factor, lowrank_lyapunov, wachspress_shifts


def _stable_sparse(n: int, seed: int, symmetric: bool) -> sp.csc_array:
    rng = np.random.default_rng(seed)
    R = sp.random_array((n, n), density=0.05, random_state=rng)
    R = R + R.T if symmetric else R
    # Diagonally dominant with decay rates from 1 to 1e3: stable, with a wide spectrum.
    D = sp.diags_array(np.geomspace(1.0, 1e3, n) + abs(R).sum(axis=1))
    return sp.csc_array(R - D)


@pytest.mark.parametrize("transpose", [False, True])
@pytest.mark.parametrize("symmetric", [True, False])
def test_lowrank_solution_matches_the_dense_lyapunov_solve(transpose, symmetric):
    A = _stable_sparse(120, 1, symmetric)
    F = np.random.default_rng(2).standard_normal((120, 3))
    lam = np.linalg.eigvals(A.toarray())
    blocks: list[np.ndarray] = []
    info = lowrank_lyapunov(A, F, blocks.append, spectrum=(-lam.real.max(), abs(A).sum(axis=0).max()),
                            transpose=transpose)
    Z = np.hstack(blocks)
    Ad = A.toarray().T if transpose else A.toarray()
    X = sla.solve_continuous_lyapunov(Ad, -F @ F.T)
    assert info["residual"] <= 1e-13
    assert_allclose(Z @ Z.T, X, rtol=0, atol=1e-11 * np.abs(X).max())


def test_wachspress_shifts_span_the_spectrum_and_reach_the_tolerance():
    a, b = 0.5, 3313.0
    s = wachspress_shifts(a, b, tol=1e-13)
    assert np.all(np.diff(s) < 0) and a < s[-1] < s[0] < b
    assert _adi_factor(a, b, s) ** 2 <= 1e-13
    assert _adi_factor(a, b, s[:-1]) ** 2 > 1e-13  # the smallest count that does
    assert_allclose(wachspress_shifts(2.0, 2.0), [2.0])


def test_bad_spectrum_and_non_convergence_are_errors():
    with pytest.raises(ComputationError, match="0 < a <= b"):
        wachspress_shifts(0.0, 1.0)
    A = _stable_sparse(60, 3, True)
    F = np.ones((60, 1))
    # A spectrum estimate far from the truth (rates 1..1e3, told 1e6): one shift, far too large, cycled.
    with pytest.raises(ComputationError, match="did not converge: relative residual"):
        lowrank_lyapunov(A, F, lambda Z: None, spectrum=(1e6, 1e6))


def test_zero_right_hand_side_is_solved_without_steps():
    A = _stable_sparse(20, 4, True)
    assert lowrank_lyapunov(A, np.zeros((20, 1)), lambda Z: None, spectrum=(1.0, 1e3))["steps"] == 0


@pytest.mark.parametrize("transpose", [False, True])
def test_sparse_plus_low_rank_solves_by_woodbury(transpose):
    from sptoolbox.reference._lowrank import SparseLowRank

    A = _stable_sparse(80, 5, False)
    rng = np.random.default_rng(6)
    U, V = 0.3 * rng.standard_normal((80, 4)), rng.standard_normal((4, 80)) / 10
    dense = A.toarray() - U @ V
    lam = np.linalg.eigvals(dense)
    assert lam.real.max() < 0
    F = rng.standard_normal((80, 2))
    blocks: list[np.ndarray] = []
    low = SparseLowRank(A, U, V)
    assert low.norm1_bound() >= np.abs(dense).sum(axis=0).max()
    lowrank_lyapunov(low, F, blocks.append, spectrum=(-lam.real.max(), low.norm1_bound()), transpose=transpose)
    Z = np.hstack(blocks)
    X = sla.solve_continuous_lyapunov(dense.T if transpose else dense, -F @ F.T)
    assert_allclose(Z @ Z.T, X, rtol=0, atol=1e-11 * np.abs(X).max())
