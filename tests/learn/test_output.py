"""OutputFeedbackADP (paper Algorithm 2) on the Section 7.1 plant measured through C (Section 7.3)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
import scipy.linalg

from sptoolbox.errors import ConvergenceError, DataError, DimensionError, ModelError, NotFittedError
from sptoolbox.learn import NeuroAdaptiveObserver, OutputFeedbackADP, SlowStateADP, kalman_observer_gain

EPS = 0.01
C = np.array([[1.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 1.0]])  # paper Section 7.3
T = np.hstack([np.eye(2), np.zeros((2, 2))])
Q, R, K0 = 10.0 * np.eye(2), np.eye(1), np.array([[1.0, 0.0]])
KBAR = np.array([[3.16228, 1.99620]])  # docs/theory/singular-perturbation.md#paper-plant, paper Section 7.1
X0 = np.array([1.0, 2.0, 1.0, 0.0])
# Output-feedback targets: K within 10 % of Kbar, slow-state RMS estimation error <= 0.05. On this short record the
# informed prior measures 0.4 % and 0.014.
K_TOL, RMS_TOL = 0.10, 0.05


def _prior(A, fast_error=0.0):
    """A_hat of SP structure: slow rows 20 % off and shifted by -0.5 I, fast rows scaled by 1 + fast_error."""
    A_hat = A.copy()
    A_hat[:2, :2] = 1.2 * A[:2, :2] - 0.5 * np.eye(2)
    A_hat[:2, 2:] = 1.2 * A[:2, 2:]
    A_hat[2:] = (1.0 + fast_error) * A[2:]
    return A_hat


def _plant():
    """Paper Section 7.1 plant (Chow & Kokotovic 1976) in original time."""
    A11, A12 = np.array([[0.0, 0.4], [0.0, 0.0]]), np.array([[0.0, 0.0], [0.345, 0.0]])
    A21, A22 = np.array([[0.0, -0.524], [0.0, 0.0]]), np.array([[-0.465, 0.262], [0.0, -1.0]])
    A = np.block([[A11, A12], [A21 / EPS, A22 / EPS]])
    B = np.vstack([np.ones((2, 1)), np.ones((2, 1)) / EPS])
    return A, B


@pytest.fixture(scope="module", name="record")
def record_fixture():
    """Exact samples under the behaviour u = -K0 T C^+ q + e(t) (output feedback only), e a sum of sines."""
    A, B = _plant()
    K0q = K0 @ T @ np.linalg.pinv(C)
    freqs, phases, step, t_final = np.array([0.3, 0.9, 2.1]), np.array([0.4, 2.0, 4.1]), 0.002, 6.0
    k = freqs.size
    M = np.zeros((4 + 2 * k, 4 + 2 * k))
    M[:4, :4] = A - B @ K0q @ C
    for j, w in enumerate(freqs):  # exosystem [sin, cos] pairs, e = sum of the sines
        M[:4, 4 + 2 * j] = B[:, 0]
        M[4 + 2 * j, 5 + 2 * j], M[5 + 2 * j, 4 + 2 * j] = w, -w
    Phi = scipy.linalg.expm(M * step)
    n = int(round(t_final / step))
    xi = np.empty((n + 1, M.shape[0]))
    xi[0] = np.concatenate([X0, np.ravel(np.column_stack([np.sin(phases), np.cos(phases)]))])
    for i in range(n):
        xi[i + 1] = Phi @ xi[i]
    x = xi[:, :4]
    u = xi[:, 4::2].sum(axis=1, keepdims=True) - x @ C.T @ K0q.T
    traj = SimpleNamespace(t=step * np.arange(n + 1), y=x @ C.T, x=x, u=u, interval=0.01)
    return A, B, traj  # traj.y is q = C x; traj.x the true state, for the error report only


@pytest.fixture(scope="module", name="fitted")
def fitted_fixture(record):
    A, B, traj = record
    return _learner(A, B).fit(traj)


def _learner(A, B, *, B_hat=True, fast_error=0.0, **kwargs):
    A_hat = _prior(A, fast_error)
    obs = NeuroAdaptiveObserver(A_hat=A_hat, G=kalman_observer_gain(A_hat, C, measurement=1e-4), C=C,
                                B_hat=B if B_hat else None, eta1=100.0, eta2=1.0)
    return OutputFeedbackADP(observer=obs, T=T, Q=Q, R=R, K0=K0, **kwargs)


def test_informed_prior_learns_kbar(record, fitted):
    A, B, traj = record
    est = fitted
    true_state = SlowStateADP(Q=Q, R=R, K0=K0, discard=est.transient_discarded_).fit(
        SimpleNamespace(t=traj.t, y=traj.x @ T.T, u=traj.u, interval=traj.interval))
    gap = np.linalg.norm(est.K_ - KBAR) / np.linalg.norm(KBAR)
    assert gap <= K_TOL and est.converged_
    assert np.linalg.norm(est.K_ - true_state.K_) / np.linalg.norm(true_state.K_) < 0.03
    err = est.estimation_error_
    assert err["rms_slow"] <= RMS_TOL and err["rms_fast"] < RMS_TOL and err["rms_output"] < err["rms_slow"]
    assert err["t_start"] == pytest.approx(traj.t[0] + est.transient_discarded_, abs=0.0021)  # one sample
    assert est.y_hat_.shape == (traj.t.size, 2) and est.x_hat_.shape == (traj.t.size, 4)
    assert est.unknowns_ == 5 and est.n_samples_ == int((6.0 - est.transient_discarded_) / 0.01 + 1e-9)
    assert np.isfinite(est.condition_) and est.observe_time_ <= est.learn_time_


def test_auto_discard_is_ten_observer_time_constants(record, fitted):
    A, B, traj = record
    est = fitted
    assert est.transient_discarded_ == pytest.approx(10.0 / est.observer_.design_.slowest_rate)
    fixed = _learner(A, B, discard=1.0).fit(traj)
    assert fixed.transient_discarded_ == 1.0 and fixed.n_samples_ < est.n_samples_


def test_without_the_true_state_only_the_output_error_is_reported(record, fitted):
    A, B, traj = record
    est = _learner(A, B).fit(SimpleNamespace(t=traj.t, q=traj.y, u=traj.u, interval=traj.interval))
    assert est.estimation_error_["rms_slow"] is None and est.estimation_error_["rms_output"] > 0
    np.testing.assert_allclose(est.K_, fitted.K_)  # q read from trajectory.q as from trajectory.y


def test_the_observer_passed_in_is_not_fitted(fitted):
    est = fitted
    with pytest.raises(NotFittedError):
        _ = est.observer.x_hat_
    assert est.observer_ is not est.observer and est.observer_.x_hat_ is est.x_hat_


def test_not_fitted():
    with pytest.raises(NotFittedError):
        _ = OutputFeedbackADP(observer=None, T=T, Q=Q, R=R).y_hat_


def test_unknown_input_matrix_breaks_the_estimate(record):
    """The paper's literal setting (B unknown): the slow estimate is off by about the size of the signal, because
    B u is invisible in ker C at low frequency; learning then fails or lands far from Kbar (docs/output.md)."""
    A, B, traj = record
    est = _learner(A, B, B_hat=False, fast_error=0.2)
    try:
        est.fit(traj)
    except ConvergenceError as exc:
        assert "learning from the observer's estimate failed" in str(exc) and "% of the signal" in str(exc)
    else:
        assert est.estimation_error_["rms_slow_relative"] > 0.5
        assert np.linalg.norm(est.K_ - KBAR) / np.linalg.norm(KBAR) > K_TOL


def test_bad_design_inputs(record):
    A, B, traj = record
    obs = _learner(A, B).observer
    with pytest.raises(DimensionError, match=r"T has shape \(2, 3\)"):
        OutputFeedbackADP(observer=obs, T=np.ones((2, 3)), Q=Q, R=R, K0=K0).fit(traj)
    with pytest.raises(ModelError, match="dependent rows"):
        OutputFeedbackADP(observer=obs, T=np.ones((2, 4)), Q=Q, R=R, K0=K0).fit(traj)
    with pytest.raises(ModelError, match="NeuroAdaptiveObserver"):
        OutputFeedbackADP(observer="luenberger", T=T, Q=Q, R=R, K0=K0).fit(traj)
    with pytest.raises(ModelError, match="discard"):
        OutputFeedbackADP(observer=obs, T=T, Q=Q, R=R, K0=K0, discard="later").fit(traj)
    with pytest.raises(DataError, match="measured output"):
        OutputFeedbackADP(observer=obs, T=T, Q=Q, R=R, K0=K0).fit(SimpleNamespace(t=traj.t, u=traj.u))
    with pytest.raises(DimensionError, match=r"Incompatible dimensions of K0; expected \(1, 2\) but found \(1, 3\)"):
        OutputFeedbackADP(observer=obs, T=T, Q=Q, R=R, K0=[[1.0, 0.0, 0.0]]).fit(traj)

