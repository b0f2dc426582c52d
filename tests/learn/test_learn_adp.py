"""The ADP learners: accuracy against model-based references, the Section 7.1 plant, and the estimator contract."""

from __future__ import annotations

import copy
import dataclasses
import doctest

import numpy as np
import pytest
import scipy.linalg
from numpy.testing import assert_allclose

import sptoolbox.learn._adp
import sptoolbox.learn._data
from sptoolbox.errors import ConvergenceError, DataError, DimensionError, ModelError, NotFittedError
from sptoolbox.learn import FullStateADP, OffPolicyADP, SlowStateADP

# Exact samples + Simpson on h = interval / 10: only the quadrature error (~1e-9 relative) remains.
FULL_STATE_RTOL = 1e-6
UNSTABLE_RTOL = 1e-4
# Section 7.1, docs/theory/algorithm-1.md#exploration-band: below 1 % at eps = 0.01 and below 0.2 % at eps = 0.001
# with slow exploration.
SP_REL_ERR_EPS_1E2 = 0.01
SP_REL_ERR_EPS_1E3 = 0.002

FITTED = (
    "K_", "P_", "history_", "n_iter_", "converged_", "n_samples_", "unknowns_", "rank_", "condition_",
    "exploration_time_", "interval_", "learn_time_",
)  # fmt: skip


def _phases(rng, shape):
    return rng.uniform(0.0, 2.0 * np.pi, size=shape)


@pytest.fixture(name="stable_traj")
def stable_traj_fixture(simulate):
    """A stable 2-state, 1-input plant explored open loop (Q, R below)."""
    A = np.array([[-1.0, 0.5], [-0.3, -2.0]])
    B = np.array([[0.0], [1.0]])
    freqs = np.array([[0.5, 1.3, 2.7, 4.1]])
    traj = simulate(
        A, B, freqs=freqs, amps=1.0, phases=_phases(np.random.default_rng(1), freqs.shape),
        x0=[1.0, -1.0], t_final=20.0, step=0.01, interval=0.1,
    )  # fmt: skip
    return A, B, traj


# --- (a), (b): full-state learner against the ARE ----------------------------------------------------------


def test_full_state_stable_plant_matches_are(stable_traj):
    A, B, traj = stable_traj
    Q, R = np.diag([1.0, 2.0]), np.array([[1.0]])
    model = FullStateADP(Q=Q, R=R).fit(traj)  # K0 = 0 is stabilizing: the plant is stable
    P_are = scipy.linalg.solve_continuous_are(A, B, Q, R)
    K_are = np.linalg.solve(R, B.T @ P_are)
    assert model.converged_
    assert_allclose(model.K_, K_are, rtol=FULL_STATE_RTOL)
    assert_allclose(model.P_, P_are, rtol=FULL_STATE_RTOL)
    assert model.K_.shape == (1, 2) and model.P_.shape == (2, 2)


def test_full_state_unstable_two_input_plant(simulate):
    A = np.array([[0.5, 1.0, 0.0], [0.0, -0.2, 1.0], [-0.4, 0.3, 0.8]])
    B = np.array([[1.0, 0.0], [0.0, 0.0], [0.3, 1.0]])
    assert np.max(np.linalg.eigvals(A).real) > 0
    # A stabilizing behaviour policy and initial gain, from a deliberately different design.
    P0 = scipy.linalg.solve_continuous_are(A, B, np.eye(3), 10.0 * np.eye(2))
    K0 = (B.T @ P0) / 10.0
    rng = np.random.default_rng(2)
    freqs = np.array([[0.4, 1.1, 2.3, 3.7, 5.3], [0.7, 1.6, 2.9, 4.4, 6.1]])
    traj = simulate(
        A, B, freqs=freqs, amps=1.0, phases=_phases(rng, freqs.shape), K0=K0, x0=[1.0, 0.0, -1.0],
        t_final=30.0, step=0.01,
    )  # fmt: skip
    Q, R = np.diag([5.0, 1.0, 2.0]), np.diag([1.0, 0.5])
    model = FullStateADP(Q=Q, R=R, K0=K0, interval=0.1).fit(traj)
    P_are = scipy.linalg.solve_continuous_are(A, B, Q, R)
    K_are = np.linalg.solve(R, B.T @ P_are)
    assert model.unknowns_ == 12 and model.rank_ == 12
    assert_allclose(model.K_, K_are, rtol=UNSTABLE_RTOL)
    assert np.max(np.linalg.eigvals(A - B @ model.K_).real) < 0


# --- (c): paper Section 7.1, the slow-state learner ---------------------------------------------------------

SLOW_FREQS = np.array([[0.3, 0.7, 1.1, 1.7]])  # rad/s, far below the fast bandwidth |lambda(A22)| / eps >= 46
T_SLOW = np.hstack([np.eye(2), np.zeros((2, 2))])
K0_SP = np.array([[1.0, 1.0]])  # stabilizes As - Bs K0 (and the full plant for these eps)


def _kbar(sp_slow_model):
    As, Bs = sp_slow_model()
    Pbar = scipy.linalg.solve_continuous_are(As, Bs, 10.0 * np.eye(2), np.eye(1))
    return Bs.T @ Pbar


def _learn_sp(simulate, sp_plant, eps):
    A, B = sp_plant(eps)
    traj = simulate(
        A, B, freqs=SLOW_FREQS, amps=1.0, phases=_phases(np.random.default_rng(0), SLOW_FREQS.shape), K0=K0_SP,
        T=T_SLOW, x0=[1.0, 2.0, 1.0, 0.0], t_final=30.0, step=0.01, interval=0.1,
    )  # fmt: skip
    # 0.2 s discard: ~10 fast time constants at eps = 0.01 (paper Remark 2: skip the boundary layer).
    return SlowStateADP(Q=10.0, R=1.0, K0=K0_SP, discard=0.2).fit(traj)


def test_section_7_1_kbar_reference(sp_slow_model):
    """docs/theory/singular-perturbation.md#paper-plant: Kbar = [3.16228, 1.99620]; the paper's learned
    K = [3.80, 1.38] is ~24 % away."""
    Kbar = _kbar(sp_slow_model)
    assert_allclose(Kbar, [[3.16228, 1.99620]], atol=1e-5)
    paper_K = np.array([[3.80, 1.38]])
    assert np.linalg.norm(paper_K - Kbar) / np.linalg.norm(Kbar) == pytest.approx(0.237, abs=0.001)


@pytest.mark.parametrize(("eps", "bound"), [(0.01, SP_REL_ERR_EPS_1E2), (0.001, SP_REL_ERR_EPS_1E3)])
def test_section_7_1_slow_state_gain_close_to_kbar(simulate, sp_plant, sp_slow_model, eps, bound):
    model = _learn_sp(simulate, sp_plant, eps)
    Kbar = _kbar(sp_slow_model)
    rel = np.linalg.norm(model.K_ - Kbar) / np.linalg.norm(Kbar)
    assert model.converged_ and model.unknowns_ == 5
    assert rel <= bound, f"||K - Kbar|| / ||Kbar|| = {rel:.3%} at eps = {eps}"


def test_section_7_1_gain_error_is_first_order_in_eps(simulate, sp_plant, sp_slow_model):
    """Paper Theorem 2: K = Kbar + O(eps); the log-log slope of the gain error against eps is about 1."""
    Kbar = _kbar(sp_slow_model)
    eps_values = np.array([0.02, 0.01, 0.005, 0.0025])
    errors = [np.linalg.norm(_learn_sp(simulate, sp_plant, e).K_ - Kbar) for e in eps_values]
    slope = np.polyfit(np.log(eps_values), np.log(errors), 1)[0]
    assert slope == pytest.approx(1.0, abs=0.15)


# --- the estimator contract ---------------------------------------------------------------------------------


@pytest.mark.parametrize("attr", FITTED)
def test_not_fitted_error_before_fit(attr):
    model = SlowStateADP(Q=1.0, R=1.0)
    with pytest.raises(NotFittedError, match=r"^SlowStateADP is not fitted yet; call fit\(trajectory\) first$"):
        getattr(model, attr)
    assert not hasattr(model, attr)  # NotFittedError is an AttributeError


def test_unknown_attribute_is_a_plain_attribute_error():
    with pytest.raises(AttributeError) as info:
        FullStateADP(Q=1.0, R=1.0).no_such_thing  # noqa: B018
    assert not isinstance(info.value, NotFittedError)


def test_unfitted_learner_copies():
    model = SlowStateADP(Q=1.0, R=1.0, interval=0.1)
    clone = copy.deepcopy(model)
    assert clone.get_params() == model.get_params()
    assert repr(clone) == "SlowStateADP(Q=1.0, R=1.0, interval=0.1)"


def test_init_only_stores_hyperparameters():
    Q = np.eye(2)
    model = FullStateADP(Q=Q, R=1.0, K0=None, tol=1e-6, max_iter=7, discard=0.5, interval=0.2)
    assert model.Q is Q
    assert model.get_params() == {
        "Q": Q, "R": 1.0, "K0": None, "tol": 1e-6, "max_iter": 7, "discard": 0.5, "interval": 0.2,
        "raise_on_max_iter": True,
    }  # fmt: skip
    with pytest.raises(TypeError):
        FullStateADP(np.eye(2), 1.0)  # keyword-only


def test_fitted_attributes(stable_traj):
    _, _, traj = stable_traj
    model = FullStateADP(Q=np.diag([1.0, 2.0]), R=1.0)
    assert model.fit(traj) is model
    assert model.n_samples_ == 200 and model.unknowns_ == 5 and model.rank_ == 5
    assert model.interval_ == pytest.approx(0.1)
    assert model.exploration_time_ == pytest.approx(model.n_samples_ * model.interval_)
    assert model.n_iter_ == len(model.history_) and model.converged_
    assert 1.0 <= model.condition_ < 1e6
    assert model.learn_time_ > 0
    rec = model.history_[-1]
    assert rec.P.shape == (2, 2) and rec.K.shape == (1, 2) and rec.residual >= 0
    assert_allclose(rec.K, model.K_, rtol=0, atol=0)


def test_interval_precedence(stable_traj):
    _, _, traj = stable_traj  # traj.interval = 0.1
    assert FullStateADP(Q=1.0, R=1.0, interval=0.2).fit(traj).interval_ == pytest.approx(0.2)
    assert FullStateADP(Q=1.0, R=1.0).fit(traj).interval_ == pytest.approx(0.1)
    no_interval = dataclasses.replace(traj, interval=None)
    model = FullStateADP(Q=1.0, R=1.0).fit(no_interval)
    assert model.interval_ == pytest.approx(0.01)
    assert model.n_samples_ == 2000


def test_slow_and_full_learners_differ_only_in_the_signal(stable_traj):
    _, _, traj = stable_traj
    as_slow = dataclasses.replace(traj, y=traj.x)
    slow = SlowStateADP(Q=2.0, R=1.0).fit(as_slow)
    full = FullStateADP(Q=2.0, R=1.0).fit(traj)
    assert_allclose(slow.K_, full.K_, rtol=0, atol=0)


def test_missing_signal_is_a_data_error(stable_traj):
    _, _, traj = stable_traj
    with pytest.raises(DataError, match=r"FullStateADP needs trajectory\.x, which is missing"):
        FullStateADP(Q=1.0, R=1.0).fit(dataclasses.replace(traj, x=None))
    with pytest.raises(DataError, match=r"SlowStateADP needs trajectory\.y, which is missing"):
        SlowStateADP(Q=1.0, R=1.0).fit(traj)  # traj.y is None


def test_base_class_does_not_pick_a_signal(stable_traj):
    _, _, traj = stable_traj
    with pytest.raises(TypeError, match="OffPolicyADP does not choose a signal"):
        OffPolicyADP(Q=1.0, R=1.0).fit(traj)


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        # The words of a model file's weights (one checker, sptoolbox._core._matrices), with the data's sizes.
        ({"Q": np.eye(3)}, DimensionError,
         r"^Incompatible dimensions of Q; expected \(2, 2\) but found \(3, 3\) \(a signal of 2 columns\)$"),
        ({"R": np.eye(2)}, DimensionError,
         r"^Incompatible dimensions of R; expected \(1, 1\) but found \(2, 2\) \(an input of 1 column\)$"),
        ({"K0": np.zeros((1, 3))}, DimensionError,
         r"^Incompatible dimensions of K0; expected \(1, 2\) but found \(1, 3\)"),
        ({"Q": np.diag([1.0, -1.0])}, ModelError, "Q must be positive semi-definite"),
        ({"Q": np.array([[1.0, 1.0], [0.0, 1.0]])}, ModelError, "Q must be symmetric"),
        ({"R": 0.0}, ModelError, "R must be positive definite"),
    ],
)
def test_bad_weights(stable_traj, kwargs, error, message):
    _, _, traj = stable_traj
    params = {"Q": 1.0, "R": 1.0} | kwargs
    with pytest.raises(error, match=message):
        FullStateADP(**params).fit(traj)


@pytest.mark.parametrize(("kwargs", "message"), [({"tol": 0.0}, "tol must be"), ({"max_iter": 0}, "max_iter must")])
def test_bad_hyperparameters(stable_traj, kwargs, message):
    _, _, traj = stable_traj
    with pytest.raises(ValueError, match=message):
        FullStateADP(Q=1.0, R=1.0, **kwargs).fit(traj)


def test_diverging_iteration_raises_convergence_error(stable_traj):
    _, _, traj = stable_traj
    model = FullStateADP(Q=1.0, R=1.0, K0=[[0.0, -4.0]])  # destabilizes the plant
    with pytest.raises(ConvergenceError, match="initial gain K0 does not stabilize") as info:
        model.fit(traj)
    assert len(info.value.history) >= 1
    with pytest.raises(NotFittedError):
        model.K_  # noqa: B018


def test_stalling_iteration(stable_traj):
    _, _, traj = stable_traj
    with pytest.raises(ConvergenceError, match=r"no convergence in 1 iteration") as info:
        FullStateADP(Q=1.0, R=1.0, max_iter=1).fit(traj)
    assert len(info.value.history) == 1
    with pytest.warns(RuntimeWarning, match="no convergence"):
        model = FullStateADP(Q=1.0, R=1.0, max_iter=1, raise_on_max_iter=False).fit(traj)
    assert not model.converged_ and model.n_iter_ == 1


def test_fit_does_not_mutate_inputs(stable_traj):
    _, _, traj = stable_traj
    before = copy.deepcopy(traj)
    Q, K0 = np.diag([1.0, 2.0]), np.array([[0.1, 0.2]])
    Q_before, K0_before = Q.copy(), K0.copy()
    model = FullStateADP(Q=Q, R=1.0, K0=K0).fit(traj)
    for field in ("t", "x", "u"):
        assert_allclose(getattr(traj, field), getattr(before, field), rtol=0, atol=0)
    assert traj.interval == before.interval
    assert_allclose(Q, Q_before, rtol=0, atol=0)
    assert_allclose(K0, K0_before, rtol=0, atol=0)
    assert model.Q is Q and model.K0 is K0
    model.K_[0, 0] = 99.0  # the learned gain is the caller's to modify; it is not shared with the inputs
    assert_allclose(K0, K0_before, rtol=0, atol=0)


@pytest.mark.parametrize("module", [sptoolbox.learn._adp, sptoolbox.learn._data])
def test_docstring_examples(module):
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0
