"""A measured exogenous signal: ``y' = F y + G u + H w`` with ``w`` measured, the Kleinman core learns LQR(F, G).

The plant: ``y`` (2 states) driven by the input ``u`` and by a third state ``z`` that is measured (``w = z``) but
not controlled by the learner: ``z' = -0.7 z + 0.4 y_1 + e_2(t)`` (it also feeds back on ``y``, as a tie line
does). Exact samples (tests/learn/conftest.py), so only the quadrature separates the learned gain from the ARE.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from numpy.testing import assert_allclose

from sptoolbox.errors import ConvergenceError, RankError
from sptoolbox.learn import SlowStateADP, build_data_matrices, kleinman_offpolicy

F = np.array([[-1.0, 0.5], [-0.3, -2.0]])
G = np.array([[0.0], [1.0]])
H = np.array([[0.5], [1.0]])
Q = np.diag([1.0, 2.0])
R = np.array([[1.0]])
# Full plant x = [y, z]: input 0 is the learner's u, input 1 drives z (the rest of the grid).
A_FULL = np.block([[F, H], [np.array([[0.4, 0.0]]), np.array([[-0.7]])]])
B_FULL = np.block([[G, np.zeros((2, 1))], [np.zeros((1, 1)), np.ones((1, 1))]])
ARE_RTOL = 1e-6


@pytest.fixture
def traj(simulate):
    rng = np.random.default_rng(0)
    freqs = np.array([[0.5, 1.3, 2.7, 4.1], [0.3, 0.9, 1.9, 3.3]])
    return simulate(A_FULL, B_FULL, freqs=freqs, amps=1.0, phases=rng.uniform(0, 2 * np.pi, freqs.shape),
                    x0=[1.0, -1.0, 0.5], t_final=30.0, step=0.01)


def _signals(traj):
    return traj.t, traj.x[:, :2], traj.u[:, :1], traj.x[:, 2:]


def test_core_learns_the_lqr_gain_of_f_g(traj):
    t, y, u, w = _signals(traj)
    data = build_data_matrices(t, y, u, w=w, interval=0.1)
    assert (data.n_exogenous, data.I_yw.shape, data.unknowns, data.n_features) == (1, (300, 2), 3 + 2 + 2, 10)
    assert data.rank == data.unknowns
    res = kleinman_offpolicy(data, Q, R, np.zeros((1, 2)), tol=1e-10)
    P_are = scipy.linalg.solve_continuous_are(F, G, Q, R)
    K_are = np.linalg.solve(R, G.T @ P_are)
    assert res.converged
    assert_allclose(res.K, K_are, rtol=ARE_RTOL)
    assert_allclose(res.P, P_are, rtol=ARE_RTOL)
    assert_allclose(res.L, H.T @ P_are, rtol=ARE_RTOL)  # the set-aside unknowns are H'P
    assert all(rec.relative_residual < 1e-6 for rec in res.history)
    assert res.history[0].system_shape == (7, 7)


def test_qr_fallback_agrees(traj, monkeypatch):
    import sptoolbox.learn._kleinman as core

    t, y, u, w = _signals(traj)
    data = build_data_matrices(t, y, u, w=w, interval=0.1)
    normal = kleinman_offpolicy(data, Q, R, np.zeros((1, 2)), tol=1e-10)
    monkeypatch.setattr(core, "_solve_normal", lambda N, rhs: None)
    qr = kleinman_offpolicy(data, Q, R, np.zeros((1, 2)), tol=1e-10)
    assert_allclose(qr.K, normal.K, rtol=1e-9)
    assert_allclose(qr.L, normal.L, rtol=1e-9)


def test_without_w_the_coupled_data_follow_no_model_in_y_u(traj):
    """The same record without w: z's push looks like dynamics of y, and no LTI model in (y, u) fits."""
    t, y, u, _ = _signals(traj)
    data = build_data_matrices(t, y, u, interval=0.1)
    assert data.n_exogenous == 0 and data.I_yw.shape == (300, 0) and data.unknowns == 5 and data.n_features == 8
    # measured: P_0 indefinite (smallest eigenvalue -0.892), relative residual 0.601
    with pytest.raises(ConvergenceError, match=r"P_0 is indefinite.*relative residual 0\.6"):
        kleinman_offpolicy(data, Q, R, np.zeros((1, 2)), tol=1e-10)


def test_slow_state_learner_takes_w_in_fit(traj):
    t, y, u, w = _signals(traj)
    from types import SimpleNamespace

    sub = SimpleNamespace(t=t, y=y, u=u, interval=0.1)
    est = SlowStateADP(Q=Q, R=R, tol=1e-10)
    est.fit(sub, w=w)
    K_are = np.linalg.solve(R, G.T @ scipy.linalg.solve_continuous_are(F, G, Q, R))
    assert_allclose(est.K_, K_are, rtol=ARE_RTOL)
    assert est.unknowns_ == 7 and est.rank_ == 7 and est.residual_ < 1e-6
    assert "w" not in est.get_params()  # data, not a hyperparameter
    u_hat = est.uncertainty(n_blocks=4)
    assert not u_hat.failed and u_hat.K_rel < 1e-6


def test_w_in_the_span_of_y_is_refused_with_the_cause(traj):
    t, y, u, _ = _signals(traj)
    with pytest.raises(RankError, match=r"\[I_sym, I_yu, I_yw\] has numerical rank .*w is a fixed linear "
                                        r"function of y"):
        build_data_matrices(t, y, u, w=y @ np.array([[1.0], [2.0]]), interval=0.1)


def test_w_rows_must_match(traj):
    from sptoolbox.errors import DataError

    t, y, u, w = _signals(traj)
    with pytest.raises(DataError, match=r"w has 10 rows but t has 3001 samples"):
        build_data_matrices(t, y, u, w=w[:10], interval=0.1)


def test_a_zero_w_is_named_as_the_cause(traj):
    t, y, u, _ = _signals(traj)
    with pytest.raises(RankError, match=r"a column of w is zero over the record"):
        build_data_matrices(t, y, u, w=np.zeros((t.size, 1)), interval=0.1)
