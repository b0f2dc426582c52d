"""Data matrices of the off-policy iteration: quadrature, layout and input validation."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sptoolbox.errors import DataError, RankError
from sptoolbox.learn import build_data_matrices

EXACT_RTOL = 1e-12
H = 0.01
# Composite Simpson error bound (b - a) h^4 max|f''''| / 180; the roughest integrand here is cos^2(2t) with
# max|f''''| = 128, on one interval of 0.1 s.
SIMPSON_ATOL = 1.01 * 0.1 * H**4 * 128 / 180


def _smooth_record(n_samples: int = 1001, h: float = H):
    """Closed-form signals, so the interval integrals are known exactly."""
    t = h * np.arange(n_samples)
    y = np.column_stack([np.sin(t), np.cos(2.0 * t)])
    u = np.exp(-0.3 * t)[:, None]
    return t, y, u


def test_layout_and_simpson_accuracy():
    t, y, u = _smooth_record()
    data = build_data_matrices(t, y, u, interval=0.1)
    assert data.rule == "simpson"
    assert (data.n_intervals, data.n_signal, data.n_inputs) == (100, 2, 1)
    assert (data.n_sym, data.unknowns, data.n_features) == (3, 5, 8)
    assert data.Z.shape == (100, 8)
    assert_allclose(data.exploration_time, 10.0)

    # Interval 7 is [0.7, 0.8]; compare with closed-form integrals.
    a, b = 0.7, 0.8
    y1 = lambda s: np.sin(s)  # noqa: E731
    y2 = lambda s: np.cos(2 * s)  # noqa: E731
    int_y1y1 = (b - a) / 2 - (np.sin(2 * b) - np.sin(2 * a)) / 4
    int_y2y2 = (b - a) / 2 + (np.sin(4 * b) - np.sin(4 * a)) / 8
    # sin(s) cos(2s) = (sin 3s - sin s) / 2
    int_y1y2 = (-np.cos(3 * b) + np.cos(3 * a)) / 6 - (-np.cos(b) + np.cos(a)) / 2
    assert_allclose(data.I_sym[7], [int_y1y1, int_y1y2, int_y2y2], rtol=0, atol=SIMPSON_ATOL)
    assert_allclose(
        data.delta_sym[7],
        [y1(b) ** 2 - y1(a) ** 2, y1(b) * y2(b) - y1(a) * y2(a), y2(b) ** 2 - y2(a) ** 2],
        rtol=EXACT_RTOL,
    )
    # y ⊗ u order: column a * m + j.
    from scipy.integrate import quad

    expected_yu = [quad(lambda s: np.sin(s) * np.exp(-0.3 * s), a, b)[0],
                   quad(lambda s: np.cos(2 * s) * np.exp(-0.3 * s), a, b)[0]]  # fmt: skip
    assert_allclose(data.I_yu[7], expected_yu, rtol=0, atol=SIMPSON_ATOL)


def test_odd_substeps_use_trapezoid():
    t, y, u = _smooth_record()
    data = build_data_matrices(t, y, u, interval=0.05)
    assert data.rule == "trapezoid"
    assert data.n_sub == 5


def test_interval_defaults_to_spacing_and_discard_shifts_start():
    t, y, u = _smooth_record()
    data = build_data_matrices(t, y, u, discard=0.25)
    assert data.interval == pytest.approx(0.01)
    assert data.t_start == pytest.approx(0.25)
    assert data.n_intervals == 975  # (10 s - 0.25 s) / 0.01 s


def test_outputs_are_read_only():
    t, y, u = _smooth_record()
    data = build_data_matrices(t, y, u, interval=0.1)
    with pytest.raises(ValueError):
        data.I_sym[0, 0] = 1.0


def test_reports_condition_number():
    t, y, u = _smooth_record()
    data = build_data_matrices(t, y, u, interval=0.1)
    assert data.rank == data.unknowns
    assert 1.0 <= data.condition < 1e8


# --- validation: every bad input has its own one-line message ----------------------------------------------


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [("y", np.nan, "y contains 1 non-finite value"), ("u", np.inf, "u contains 1 non-finite value")],
)
def test_non_finite_samples(field, value, message):
    t, y, u = _smooth_record()
    arrays = {"y": y.copy(), "u": u.copy()}
    arrays[field][17, 0] = value
    with pytest.raises(DataError, match=message) as info:
        build_data_matrices(t, arrays["y"], arrays["u"], interval=0.1)
    assert "first in row 17" in str(info.value)


def test_non_increasing_time():
    t, y, u = _smooth_record()
    t = t.copy()
    t[5] = t[4]
    with pytest.raises(DataError, match=r"t must be strictly increasing; t\[5\]"):
        build_data_matrices(t, y, u, interval=0.1)


def test_uneven_time():
    t, y, u = _smooth_record()
    t = t.copy()
    t[500:] += 0.001
    with pytest.raises(DataError, match="unevenly spaced"):
        build_data_matrices(t, y, u, interval=0.1)


def test_tiny_timestamp_jitter_is_accepted():
    t, y, u = _smooth_record()
    jitter = 1e-9 * np.random.default_rng(3).standard_normal(t.size)  # 1e-7 relative to the spacing
    build_data_matrices(t + jitter, y, u, interval=0.1)


def test_mismatched_rows():
    t, y, u = _smooth_record()
    with pytest.raises(DataError, match="u has 1000 rows but t has 1001 samples"):
        build_data_matrices(t, y, u[:-1], interval=0.1)


def test_wrong_dimensions():
    t, y, u = _smooth_record()
    with pytest.raises(DataError, match=r"y must be an array of shape \(n_samples, n_columns\)"):
        build_data_matrices(t, y[:, :, None], u, interval=0.1)
    with pytest.raises(DataError, match=r"t must be 1-D of shape \(n_samples,\)"):
        build_data_matrices(t[:, None], y, u, interval=0.1)


def test_interval_not_a_multiple_of_spacing():
    t, y, u = _smooth_record()
    with pytest.raises(DataError, match=r"interval 0.105 s is not an integer multiple of the sample spacing"):
        build_data_matrices(t, y, u, interval=0.105)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"interval": -0.1}, "interval must be a positive number"), ({"discard": -1.0}, "discard must be a non-neg")],
)
def test_negative_interval_or_discard(kwargs, message):
    t, y, u = _smooth_record()
    with pytest.raises(DataError, match=message):
        build_data_matrices(t, y, u, **({"interval": 0.1} | kwargs))


def test_discard_leaves_no_data():
    t, y, u = _smooth_record()
    with pytest.raises(DataError, match=r"discard window of 12 s leaves no data: the record spans 0 \.\. 10 s"):
        build_data_matrices(t, y, u, interval=0.1, discard=12.0)
    with pytest.raises(DataError, match="less than one learning interval of 0.5 s"):
        build_data_matrices(t, y, u, interval=0.5, discard=9.8)


def test_growing_record_blames_the_behaviour_policy():
    h = 0.01
    t = h * np.arange(2001)
    y = np.exp(0.5 * t)[:, None] * np.array([[1.0, 0.5]])  # an unstable mode dominating the record
    u = np.sin(t)[:, None]
    with pytest.raises(DataError, match=r"behaviour policy K0 does not stabilize the plant: \|y\| grew from"):
        build_data_matrices(t, y, u, interval=0.1)


def test_too_few_intervals():
    t, y, u = _smooth_record(n_samples=41)  # 0.4 s: 4 intervals of 0.1 s, 5 unknowns
    with pytest.raises(RankError, match="4 learning interval.*need at least 5"):
        build_data_matrices(t, y, u, interval=0.1)


def test_rank_deficiency_without_exploration(simulate):
    # u = -K0 x exactly (no exploration): I_xu is a fixed combination of I_xx whatever the duration.
    A = np.array([[-1.0, 0.5], [-0.3, -2.0]])
    B = np.array([[0.0], [1.0]])
    traj = simulate(A, B, freqs=[[1.0]], amps=0.0, K0=[[0.5, 0.5]], x0=[1.0, -1.0], t_final=10, step=0.01)
    with pytest.raises(RankError, match=r"numerical rank \d of the 5 needed.*u is a fixed linear function of y"):
        build_data_matrices(traj.t, traj.x, traj.u, interval=0.1)


def test_rank_deficiency_from_low_bandwidth(simulate):
    # A fast 4-state plant after its transient, driven by one slow sinusoid: the interval integrals span only a
    # few dimensions, far fewer than the 14 unknowns; the message asks for more bandwidth.
    rng = np.random.default_rng(5)
    A = -5.0 * np.eye(4) + 0.5 * rng.standard_normal((4, 4))
    B = rng.standard_normal((4, 1))
    traj = simulate(A, B, freqs=[[0.5]], amps=1.0, x0=np.ones(4), t_final=30, step=0.01)
    with pytest.raises(RankError, match=r"numerical rank \d+ of the 14 needed.*raise the bandwidth"):
        build_data_matrices(traj.t, traj.x, traj.u, interval=0.1, discard=10.0)
