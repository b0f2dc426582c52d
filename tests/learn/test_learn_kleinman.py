"""The off-policy Kleinman core: Kleinman's monotonicity, problem size, divergence and stalling."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from numpy.testing import assert_allclose

from sptoolbox.errors import ConvergenceError, DimensionError
from sptoolbox.learn import build_data_matrices, kleinman_offpolicy

# Kleinman: P_(k+1) <= P_k in the Loewner order on exact data; quadrature leaves ~1e-9 of slack.
LOEWNER_ATOL = 1e-8
ARE_RTOL = 1e-6
RESIDUAL_RTOL = 1e-6  # exact samples: the equations hold up to the quadrature error

A_STABLE = np.array([[-1.0, 0.5], [-0.3, -2.0]])
B_STABLE = np.array([[0.0], [1.0]])
Q2 = np.diag([1.0, 2.0])
R1 = np.array([[1.0]])


def _record(simulate, t_final=20.0, seed=0):
    rng = np.random.default_rng(seed)
    freqs = np.array([[0.5, 1.3, 2.7, 4.1]])
    return simulate(
        A_STABLE, B_STABLE, freqs=freqs, amps=1.0, phases=rng.uniform(0, 2 * np.pi, freqs.shape),
        x0=[1.0, -1.0], t_final=t_final, step=0.01,
    )  # fmt: skip


def test_p_monotone_non_increasing(simulate):
    traj = _record(simulate)
    data = build_data_matrices(traj.t, traj.x, traj.u, interval=0.1)
    K0 = np.array([[4.0, -1.0]])  # stabilizing, far from optimal: several visible iterations
    assert np.all(np.linalg.eigvals(A_STABLE - B_STABLE @ K0).real < 0)
    res = kleinman_offpolicy(data, Q2, R1, K0, tol=1e-10)
    assert res.converged and res.n_iter >= 4
    for prev, cur in zip(res.history, res.history[1:], strict=False):
        assert np.linalg.eigvalsh(prev.P - cur.P)[0] >= -LOEWNER_ATOL
    P_are = scipy.linalg.solve_continuous_are(A_STABLE, B_STABLE, Q2, R1)
    assert_allclose(res.P, P_are, rtol=ARE_RTOL)
    # P_0 is the cost of K0 itself: the Lyapunov solution of the closed loop.
    Ac = A_STABLE - B_STABLE @ K0
    P0 = scipy.linalg.solve_continuous_lyapunov(Ac.T, -(Q2 + K0.T @ R1 @ K0))
    assert_allclose(res.history[0].P, P0, rtol=ARE_RTOL)
    # ... and K_1 is Kleinman's improvement R^-1 B' P_0, found without B.
    assert_allclose(res.history[0].K, np.linalg.solve(R1, B_STABLE.T @ P0), rtol=ARE_RTOL)
    assert all(rec.relative_residual < RESIDUAL_RTOL for rec in res.history)


def test_iteration_size_does_not_depend_on_sample_count(simulate, monkeypatch):
    """Every iteration solves a system of size `unknowns` built from the Gram blocks, for any record length."""
    import sptoolbox.learn._kleinman as core

    solved: list[tuple[int, ...]] = []
    real_solve = core._solve_normal

    def spy(N, rhs):
        solved.append(np.shape(N))
        return real_solve(N, rhs)

    monkeypatch.setattr(core, "_solve_normal", spy)
    shapes = {}
    for t_final in (10.0, 40.0):
        traj = _record(simulate, t_final=t_final)
        data = build_data_matrices(traj.t, traj.x, traj.u, interval=0.1)
        solved.clear()
        res = kleinman_offpolicy(data, Q2, R1, np.zeros((1, 2)))
        assert solved and all(shape == (data.unknowns, data.unknowns) for shape in solved)
        assert all(rec.system_shape == (data.unknowns, data.unknowns) for rec in res.history)
        assert res.factor_shape == (data.n_features, data.n_features)
        shapes[data.n_intervals] = res.history[0].system_shape
    assert set(shapes) == {100, 400}
    assert len(set(shapes.values())) == 1


def test_ill_conditioned_iteration_falls_back_to_qr(simulate, monkeypatch):
    """When the normal equations are not trusted, the QR path gives the same answer."""
    import sptoolbox.learn._kleinman as core

    traj = _record(simulate)
    data = build_data_matrices(traj.t, traj.x, traj.u, interval=0.1)
    fast = kleinman_offpolicy(data, Q2, R1, np.zeros((1, 2)))
    monkeypatch.setattr(core, "_solve_normal", lambda N, rhs: None)
    slow = kleinman_offpolicy(data, Q2, R1, np.zeros((1, 2)))
    assert_allclose(slow.K, fast.K, rtol=1e-9)
    assert_allclose(slow.P, fast.P, rtol=1e-9)


def test_non_stabilizing_initial_gain_raises_with_history(simulate):
    traj = _record(simulate)
    data = build_data_matrices(traj.t, traj.x, traj.u, interval=0.1)
    K_bad = np.array([[0.0, -4.0]])  # A - B K has an eigenvalue in the right half-plane
    assert np.any(np.linalg.eigvals(A_STABLE - B_STABLE @ K_bad).real > 0)
    with pytest.raises(ConvergenceError, match="P_0 is indefinite.*initial gain K0 does not stabilize") as info:
        kleinman_offpolicy(data, Q2, R1, K_bad)
    assert len(info.value.history) == 1
    assert info.value.history[0].min_eig_P < 0


def test_max_iter_raises_by_default_with_history(simulate):
    traj = _record(simulate)
    data = build_data_matrices(traj.t, traj.x, traj.u, interval=0.1)
    with pytest.raises(ConvergenceError, match=r"no convergence in 2 iteration\(s\)") as info:
        kleinman_offpolicy(data, Q2, R1, np.array([[4.0, -1.0]]), max_iter=2)
    assert [rec.k for rec in info.value.history] == [0, 1]


def test_max_iter_returns_when_asked(simulate):
    traj = _record(simulate)
    data = build_data_matrices(traj.t, traj.x, traj.u, interval=0.1)
    res = kleinman_offpolicy(data, Q2, R1, np.array([[4.0, -1.0]]), max_iter=2, raise_on_max_iter=False)
    assert not res.converged and res.n_iter == 2
    assert res.K is res.history[-1].K


def test_weight_shapes_are_checked(simulate):
    traj = _record(simulate)
    data = build_data_matrices(traj.t, traj.x, traj.u, interval=0.1)
    with pytest.raises(DimensionError, match=r"Incompatible dimensions of Q; expected \(2, 2\) but found \(3, 3\)"):
        kleinman_offpolicy(data, np.eye(3), R1, np.zeros((1, 2)))


def test_does_not_mutate_k0(simulate):
    traj = _record(simulate)
    data = build_data_matrices(traj.t, traj.x, traj.u, interval=0.1)
    K0 = np.array([[4.0, -1.0]])
    kleinman_offpolicy(data, Q2, R1, K0)
    assert_allclose(K0, [[4.0, -1.0]], rtol=0, atol=0)


def test_round_off_floor_counts_as_converged(simulate):
    """A tolerance below what arithmetic allows stops at the floor (steps stop shrinking), not at max_iter."""
    traj = _record(simulate)
    data = build_data_matrices(traj.t, traj.x, traj.u, interval=0.1)
    res = kleinman_offpolicy(data, Q2, R1, np.zeros((1, 2)), tol=1e-30, max_iter=50)
    assert res.converged and res.n_iter < 50
    last, before = res.history[-1], res.history[-2]
    assert last.dP >= before.dP  # the rule that stopped it
    P_are = scipy.linalg.solve_continuous_are(A_STABLE, B_STABLE, Q2, R1)
    assert_allclose(res.P, P_are, rtol=ARE_RTOL)


def test_indefinite_bound_widens_with_the_residual_for_a_singular_q_only():
    # A singular Q may give a singular P whose zero eigenvalues move by the regression error; a definite Q may not.
    from sptoolbox.learn._kleinman import _PSD_RTOL, _PSD_RTOL_MAX, _psd_tolerance

    assert _psd_tolerance(False, 1e-3) == _PSD_RTOL
    assert _psd_tolerance(True, 1e-12) == _PSD_RTOL
    assert _psd_tolerance(True, 1e-7) == pytest.approx(1e-6)
    assert _psd_tolerance(True, 1.0) == _PSD_RTOL_MAX
    assert _psd_tolerance(True, float("nan")) == _PSD_RTOL
