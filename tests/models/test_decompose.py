"""from_lti / decompose: splitting a generic LTI plant (docs/theory/singular-perturbation.md#generic-lti)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from sptoolbox.errors import AssumptionError, ModelError, WeakSeparationWarning
from sptoolbox.models import SingularlyPerturbedSystem, decompose
from tests.conftest import random_sp_system


def test_decompose_paper_plant_recovers_slow_eigenvalues(chow_kokotovic):
    sp = chow_kokotovic.system
    full = sp.full()
    d = SingularlyPerturbedSystem.from_lti(full.A, full.B, n_slow=2)
    lam = np.linalg.eigvals(full.A)
    slow_true = lam[np.argsort(np.abs(lam))[:2]]
    assert_allclose(np.sort_complex(d.slow_eigenvalues), np.sort_complex(slow_true), atol=1e-12)
    # A21 = 0 in Schur coordinates, so the reduced slow model is exact
    assert_allclose(
        np.sort_complex(np.linalg.eigvals(d.system.slow().A)), np.sort_complex(slow_true), atol=1e-9
    )
    # |lambda_2| / |lambda_3| = 0.389 / 46.5
    assert_allclose(d.eps_estimate, np.sort(np.abs(lam))[1] / np.sort(np.abs(lam))[2], rtol=1e-12)


def test_no_gap_is_refused():
    A = np.diag([-1.0, -1.5, -2.0])
    with pytest.raises(ModelError, match=r"no eigenvalue gap at n_slow = 1.*ratio 1.5"):
        decompose(A, np.ones((3, 1)), n_slow=1)


def test_complex_pair_split_is_refused():
    A = np.array([[-1.0, 5.0, 0.0], [-5.0, -1.0, 0.0], [0.0, 0.0, -100.0]])
    with pytest.raises(ModelError, match="no eigenvalue gap at n_slow = 1"):
        decompose(A, np.ones((3, 1)), n_slow=1)
    d = decompose(A, np.ones((3, 1)), n_slow=2)
    assert d.system.n_slow == 2


def test_n_slow_out_of_range():
    with pytest.raises(ModelError, match="n_slow must be between 1 and n - 1 = 2"):
        decompose(-np.eye(3), np.ones((3, 1)), n_slow=3)


def test_given_T_builds_complement():
    A = np.array([[-1.0, 0.0], [0.0, -100.0]])
    d = decompose(A, np.ones((2, 1)), T=[[1.0, 0.0]])
    assert_allclose(np.abs(d.G), [[0.0, 1.0]], atol=1e-12)
    assert_allclose(d.eps, 0.01)


def test_accepts_statespace():
    control = pytest.importorskip("control")
    ss = control.ss(np.diag([-1.0, -50.0]), np.ones((2, 1)), np.eye(2), np.zeros((2, 1)))
    d = decompose(ss, n_slow=1)
    assert_allclose(d.eps_estimate, 1 / 50)


@given(seed=st.integers(0, 2**32 - 1), r=st.integers(1, 3), nf=st.integers(1, 3), m=st.integers(1, 2))
def test_from_lti_round_trips(seed, r, nf, m):
    """Property: the SP form of full() is similar to full() and keeps the slow/fast spectra."""
    rng = np.random.default_rng(seed)
    sp = random_sp_system(rng, r, nf, m, eps=1e-3)
    full = sp.full()
    d = decompose(full.A, full.B, n_slow=r, min_gap=1.5)
    Tc = d.transform
    back = d.system.full()
    assert_allclose(np.linalg.inv(Tc) @ back.A @ Tc, full.A, rtol=1e-7, atol=1e-7 * np.abs(full.A).max())
    assert_allclose(np.linalg.solve(Tc, back.B), full.B, rtol=1e-7, atol=1e-7 * np.abs(full.B).max())
    lam = np.linalg.eigvals(full.A)
    slow = lam[np.argsort(np.abs(lam))[:r]]
    scale = max(1.0, np.abs(slow).max())
    assert_allclose(
        np.sort_complex(np.linalg.eigvals(d.system.slow().A)), np.sort_complex(slow), atol=1e-7 * scale
    )


# --- a given T is checked like a searched split (docs/theory/singular-perturbation.md#generic-lti) ---------------
def _two_mode_plant(w_fast: float, zeta: float = 0.05) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A slow first-order mode (-1) and a lightly damped oscillation at ``w_fast``, states [s, p, v]."""
    A = np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -w_fast**2, -2 * zeta * w_fast]])
    B = np.array([[1.0], [0.0], [1.0]])
    return A, B, np.array([[1.0, 0.0, 0.0]])


def test_given_T_sets_eps_from_the_split_blocks():
    A, B, T = _two_mode_plant(10.0)
    d = decompose(A, B, T=T)
    w_fast = float(np.min(np.abs(np.linalg.eigvals(A[1:, 1:]))))
    assert_allclose(d.eps_estimate, 1.0 / w_fast, rtol=1e-12)  # slow model's |lambda| = 1
    assert_allclose(d.gap, w_fast, rtol=1e-12)


def test_a_given_T_that_inverts_the_time_scales_is_refused_with_both_figures():
    A, B, _ = _two_mode_plant(10.0)
    T_fast = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])  # calls the oscillation slow, the mode at -1 fast
    with pytest.raises(AssumptionError, match=r"^the split given by T inverts the time scales: its fast block's "
                       r"slowest mode is 1 rad/s and the slow model's fastest 10 rad/s \(ratio 0\.1, need >= "
                       r"min_gap = 1\.5\)"):
        decompose(A, B, T=T_fast)
    # Whatever min_gap says: below 1 it would otherwise accept a slow model ten times faster than its fast block.
    with pytest.raises(AssumptionError, match=r"inverts the time scales: .*ratio 0\.1, below 1, refused whatever "
                       r"min_gap \(now 0\.05\)"):
        decompose(A, B, T=T_fast, min_gap=0.05)


def test_min_gap_of_a_given_T_is_settable():
    A, B, T = _two_mode_plant(1.2)  # fast block only 1.2 times faster than the slow model
    with pytest.raises(AssumptionError, match=r"does not separate the time scales: .*ratio 1\.2, need >= min_gap"):
        decompose(A, B, T=T)
    with pytest.warns(WeakSeparationWarning, match=r"^eps = 0\.833 .*no O\(eps\) guarantee"):
        d = decompose(A, B, T=T, min_gap=1.1)
    assert_allclose(d.eps, 1 / 1.2, rtol=1e-9)
    with pytest.raises(ModelError, match=r"min_gap must be a number > 0; found -1"):
        decompose(A, B, T=T, min_gap=-1)


def test_weak_separation_warns_from_eps_one_half():
    A, B, T = _two_mode_plant(1.9)
    with pytest.warns(WeakSeparationWarning, match=r"eps = 0\.526"):
        decompose(A, B, T=T)
    A, B, T = _two_mode_plant(2.1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        decompose(A, B, T=T)  # eps = 0.476: no warning


def test_undamped_fast_modes_are_named_on_the_imaginary_axis():
    A, B, T = _two_mode_plant(7.2, zeta=0.0)
    with pytest.raises(AssumptionError, match=r"fast block of the split given by T is not Hurwitz \(2 eigenvalue\(s\) "
                       r"on the imaginary axis \(\+-7\.2j\): undamped"):
        decompose(A, B, T=T)


def test_a_T_that_misses_the_slow_subspace_warns():
    # Two slow modes (-0.5, -1) weakly coupled to a fast one (-20); T mixes a slow and the fast state.
    A = np.array([[-0.5, 0.0, 0.1], [0.0, -1.0, 0.1], [0.1, 0.1, -20.0]])
    B = np.eye(3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        decompose(A, B, T=np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]))  # the slow states: no warning
    with pytest.warns(WeakSeparationWarning, match=r"^the slow model of this T misplaces the plant's slow modes by "
                      r"\d+ % .*choose T as aggregates"):
        decompose(A, B, T=np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 1.0]]), min_gap=1.1)


@pytest.mark.parametrize("T,rank", [([[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]], 1), ([[0.0, 0.0, 0.0]], 0),
                                    ([[1.0, 1.0, 0.0], [1.0, 1.0 + 1e-14, 0.0]], 1)])
def test_a_rank_deficient_T_is_refused_with_its_rank(T, rank):
    # (it was "Last 2 dimensions of the array must be square": null(T) then has more than n - r rows)
    A, B, _ = _two_mode_plant(10.0)
    with pytest.raises(ModelError, match=f"^T has rank {rank} but {len(T)} rows: its rows must be linearly "
                       "independent"):
        decompose(A, B, T=np.array(T))


def test_the_rank_of_T_is_about_its_rows_directions_not_their_scale():
    # Two independent rows of scales 1e200 and 1e-200 were called "rank 1"; now the rank test passes them and the
    # conditioning test of [T; G] is what refuses them.
    A, B, _ = _two_mode_plant(10.0)
    with pytest.raises(ModelError, match=r"^\[T; G\] is singular"):
        decompose(A, B, T=np.array([[1e200, 0.0, 0.0], [0.0, 1e-200, 0.0]]))


def test_a_tiny_row_of_T_is_refused_by_the_conditioning_test_not_by_numpy():
    # (null(T) saw one row fewer and [T; G] was not square: "Last 2 dimensions of the array must be square")
    A, B, _ = _two_mode_plant(10.0)
    with pytest.raises(ModelError, match=r"^\[T; G\] is singular"):
        decompose(A, B, T=np.array([[1.0, 0.0, 0.0], [0.0, 1e-17, 0.0]]))
