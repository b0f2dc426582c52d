"""Tests of the measured-only simulation path (``simulate(..., record_state=False)``) and of the Sylvester
discretization used for large plants."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sptoolbox.errors import ComputationError
from sptoolbox.models import LTISystem
from sptoolbox.sim import SumOfSinusoids, design_exploration, simulate
from sptoolbox.sim._simulate import SYLVESTER_MIN_STATES, _discretize, _Discretizer

# Both paths are exact; they differ by rounding only (measured 2e-15 at 4 states, 5e-14 at 300).
PATH_RTOL = 1e-11


def _stable_plant(rng: np.random.Generator, n: int, m: int, margin: float = 3.0) -> LTISystem:
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + margin) * np.eye(n)
    return LTISystem(A, rng.standard_normal((n, m)))


@pytest.mark.parametrize("n, m, p", [(4, 1, 2), (30, 3, 5), (SYLVESTER_MIN_STATES + 20, 4, 6)])
def test_measured_path_matches_the_full_record(n, m, p):
    rng = np.random.default_rng(n)
    plant = _stable_plant(rng, n, m)
    C = rng.standard_normal((p, n))
    K = 0.01 * rng.standard_normal((m, p))
    e = design_exploration(m, band=(0.5, 20.0), n_per_input=3, seed=1)
    kw = dict(n_intervals=120, interval=0.01, substeps=7, K0=K, x0=rng.standard_normal(n), measure=C, discard=0.05)
    full = simulate(plant, e, **kw)
    measured = simulate(plant, e, record_state=False, **kw)
    assert measured.x is None
    assert_allclose(measured.t, full.t, rtol=0, atol=0)
    assert_allclose(measured.y, full.y, rtol=PATH_RTOL, atol=PATH_RTOL * np.abs(full.y).max())
    assert_allclose(measured.u, full.u, rtol=PATH_RTOL, atol=PATH_RTOL * np.abs(full.u).max())


def test_measured_path_without_exploration():
    rng = np.random.default_rng(5)
    plant = _stable_plant(rng, 6, 2)
    kw = dict(n_intervals=50, interval=0.02, substeps=4, x0=rng.standard_normal(6), measure="full")
    full = simulate(plant, None, **kw)
    measured = simulate(plant, None, record_state=False, **kw)
    assert_allclose(measured.y, full.y, rtol=PATH_RTOL, atol=1e-14)
    assert np.all(measured.u == 0)


def test_sylvester_discretization_matches_the_augmented_exponential():
    rng = np.random.default_rng(11)
    n = SYLVESTER_MIN_STATES + 4
    plant = _stable_plant(rng, n, 3, margin=0.5)
    S, H, _ = design_exploration(3, band=(0.2, 30.0), n_per_input=5, seed=2).exosystem()
    BH = plant.B @ H
    disc = _Discretizer(plant.A, BH, S)
    assert disc.Pi is not None
    for h in (1e-3, 0.01, 0.7):
        Phi, Gamma = disc(h)
        Phi_ref, Gamma_ref = _discretize(plant.A, BH, S, h)
        assert_allclose(Phi, Phi_ref, rtol=0, atol=1e-12 * np.abs(Phi_ref).max())
        assert_allclose(Gamma, Gamma_ref, rtol=0, atol=1e-10 * np.abs(Gamma_ref).max())


def test_resonant_plant_falls_back_to_the_exponential():
    # Acl has eigenvalues +-1j exactly at the exploration frequency: no steady-state map exists.
    n = SYLVESTER_MIN_STATES
    A = -np.eye(n)
    A[:2, :2] = [[0.0, 1.0], [-1.0, 0.0]]
    B = np.zeros((n, 1))
    B[1, 0] = 1.0
    S, H, _ = SumOfSinusoids(frequencies=[[1.0]], amplitudes=[[1.0]], phases=[[0.0]]).exosystem()
    disc = _Discretizer(A, B @ H, S)
    assert disc.Pi is None
    Phi, Gamma = disc(0.1)
    Phi_ref, Gamma_ref = _discretize(A, B @ H, S, 0.1)
    assert_allclose(Gamma, Gamma_ref, rtol=0, atol=0)


def test_measured_path_reports_a_blow_up():
    plant = LTISystem([[0.5, 0.0], [0.0, -1.0]], [[1.0], [1.0]])
    e = SumOfSinusoids(frequencies=[[1.0]], amplitudes=[[1.0]], phases=[[0.0]])
    with pytest.raises(ComputationError, match="blew up .*does not stabilize"):
        simulate(plant, e, n_intervals=1000, interval=0.1, K0=[[-1.0, 0.0]], measure="full", record_state=False)
