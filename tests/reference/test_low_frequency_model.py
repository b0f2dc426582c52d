"""The low-frequency slow model ``M y' = As y + Bs u`` and its gain: what the slow-state learner converges to."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from sptoolbox.errors import AssumptionError
from sptoolbox.experiment import LearningSettings, run_learning
from sptoolbox.models import SingularlyPerturbedSystem
from sptoolbox.reference import gain_perturbation, low_frequency_gain, low_frequency_slow_model, slow_lqr
from tests.conftest import random_sp_system


def _transfer(A, B, s):
    return np.linalg.solve(s * np.eye(A.shape[0]) - A, B)


def _full_slow_transfer(sys: SingularlyPerturbedSystem, s: complex) -> np.ndarray:
    """u -> y of the full plant at the complex frequency s."""
    F = np.linalg.inv(s * sys.eps * np.eye(sys.n_fast) - sys.A22)
    return np.linalg.solve(s * np.eye(sys.n_slow) - sys.A11 - sys.A12 @ F @ sys.A21, sys.B1 + sys.A12 @ F @ sys.B2)


def test_without_input_into_the_fast_states_it_is_the_plant_to_second_order():
    # B2 = 0 removes the dropped input-rate term: then the model is the full plant's slow response to O((eps w)^2),
    # while the reduced model (As, Bs) is off by O(eps w).
    rng = np.random.default_rng(3)
    base = random_sp_system(rng, 2, 3, 1, 1e-3)
    sys = SingularlyPerturbedSystem(A11=base.A11, A12=base.A12, A21=base.A21, A22=base.A22, B1=base.B1,
                                    B2=np.zeros_like(base.B2), eps=1e-3)
    low, red = low_frequency_slow_model(sys), sys.slow()
    for w in (0.3, 1.0, 3.0):
        G = _full_slow_transfer(sys, 1j * w)
        err_low = np.linalg.norm(_transfer(low.A, low.B, 1j * w) - G) / np.linalg.norm(G)
        err_red = np.linalg.norm(_transfer(red.A, red.B, 1j * w) - G) / np.linalg.norm(G)
        assert err_low < 1e-2 * err_red, (w, err_low, err_red)


def test_it_is_the_reduced_model_at_eps_zero_and_its_gain_moves_by_O_eps(chow_kokotovic):
    s, d = chow_kokotovic.system, chow_kokotovic.design
    Kbar = slow_lqr(s, d.Q, d.R).K
    gaps = [np.linalg.norm(low_frequency_gain(s.with_eps(e), d.Q, d.R) - Kbar) for e in (1e-3, 1e-4)]
    assert 9.0 < gaps[0] / gaps[1] < 11.0  # a slope of 1: O(eps)
    model = low_frequency_slow_model(s.with_eps(1e-9))
    np.testing.assert_allclose(model.A, s.slow().A, atol=1e-7)


def test_the_slow_state_learner_finds_the_low_frequency_gain_not_Keps(chow_kokotovic):
    # The paper plant at its defaults (eps = 0.01, band to 2.325 rad/s, 2,000 intervals; docs/atlas.md): for
    # seeds 0-3 the learned gain is 0.03-0.06 % from the low-frequency gain, 0.11-0.21 % from Kbar and
    # 0.25-0.35 % from K(eps) (all relative to ||Kbar||).
    s, d = chow_kokotovic.system, chow_kokotovic.design
    Kbar = slow_lqr(s, d.Q, d.R).K
    K_low = low_frequency_gain(s, d.Q, d.R)
    K_eps = gain_perturbation(s, d.Q, d.R).K_exact
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for seed in range(4):
            K = run_learning(chow_kokotovic, "slow", LearningSettings(seed=seed, uncertainty_blocks=None)).learner.K_
            to = {name: np.linalg.norm(K - ref) / np.linalg.norm(Kbar)
                  for name, ref in (("low", K_low), ("Kbar", Kbar), ("Keps", K_eps))}
            assert to["low"] < 1e-3, (seed, to)
            assert to["low"] < 0.6 * to["Kbar"] and to["low"] < 0.3 * to["Keps"], (seed, to)


@pytest.mark.parametrize("eps", [1.0, 3.0])
def test_an_expansion_far_from_I_is_refused(eps):
    one = np.eye(1)
    # M = 1 + eps A12 A22^-2 A21 = 1 - eps: singular at eps = 1, negative at 3
    sys = SingularlyPerturbedSystem(A11=one, A12=one, A21=-one, A22=-one, B1=one, B2=one, eps=eps)
    with pytest.raises(AssumptionError, match="low-frequency slow model needs .* spectral radius"):
        low_frequency_slow_model(sys)


def test_a_plant_is_accepted_and_anything_else_named(chow_kokotovic):
    from sptoolbox.errors import ModelError
    from sptoolbox.models import load_model

    d = chow_kokotovic.design
    np.testing.assert_array_equal(low_frequency_gain(chow_kokotovic, d.Q, d.R),
                                  low_frequency_gain(chow_kokotovic.system, d.Q, d.R))
    for bad in (load_model("network25"), "chow-kokotovic"):
        with pytest.raises(ModelError, match="low_frequency_gain takes a SingularlyPerturbedSystem"):
            low_frequency_gain(bad, d.Q, d.R)
