"""Log-log slopes with Student-t confidence intervals (sptoolbox.study.loglog_slope)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy import stats

from sptoolbox.study import loglog_slope

EXACT = 1e-12


def test_exact_power_law_recovers_exponent_and_constant():
    x = np.array([0.1, 0.03, 0.01, 0.003, 0.001])
    s = loglog_slope(x, 0.7 * x**2)
    assert_allclose(s.slope, 2.0, atol=EXACT)
    assert_allclose(np.exp(s.intercept), 0.7, rtol=1e-10)
    assert s.n == 5 and s.dropped == 0 and s.r2 == pytest.approx(1.0)
    assert_allclose(s.predict([0.5]), [0.7 * 0.25], rtol=1e-10)


def test_interval_is_t_quantile_times_stderr():
    rng = np.random.default_rng(3)
    x = np.repeat([0.1, 0.03, 0.01, 0.003, 0.001], 4)
    y = 2.0 * x * np.exp(0.3 * rng.normal(size=x.size))
    s = loglog_slope(x, y, confidence=0.9)
    fit = stats.linregress(np.log(x), np.log(y))
    half = stats.t.ppf(0.95, x.size - 2) * fit.stderr
    assert_allclose([s.slope, s.stderr, s.ci_low, s.ci_high], [fit.slope, fit.stderr, fit.slope - half,
                                                                fit.slope + half], rtol=1e-12)
    assert s.confidence == 0.9 and s.contains(s.slope)


def test_interval_covers_the_true_slope_at_its_level():
    # 200 noisy data sets with true slope 1: a 95 % interval must cover it about 95 % of the time.
    rng = np.random.default_rng(11)
    x = np.repeat(np.geomspace(1e-3, 1e-1, 5), 3)
    covered = sum(loglog_slope(x, x * np.exp(0.2 * rng.normal(size=x.size))).contains(1.0) for _ in range(200))
    assert 0.90 <= covered / 200 <= 0.99


def test_unusable_points_are_dropped_and_counted():
    s = loglog_slope([0.1, 0.01, 0.001, 0.0001, 1e-5], [1e-1, 1e-2, 0.0, float("inf"), None])
    assert s.n == 2 and s.dropped == 3
    assert_allclose(s.slope, 1.0, atol=EXACT)
    assert s.stderr is None and s.ci_low is None and "two points" in s.note


def test_too_few_points_give_no_slope_and_say_why():
    s = loglog_slope([0.1, 0.1, 0.1], [1.0, 2.0, 3.0])
    assert s.slope is None and "distinct x" in s.note
    assert loglog_slope([], []).slope is None
    assert not s.contains(1.0)
    with pytest.raises(ValueError, match="no fitted slope"):
        s.predict(1.0)
    assert set(s.to_dict()) >= {"slope", "stderr", "ci_low", "ci_high", "confidence", "n", "dropped", "note"}


@pytest.mark.parametrize("kw, match", [({"confidence": 1.0}, "confidence"), ({"confidence": 0.0}, "confidence")])
def test_bad_arguments(kw, match):
    with pytest.raises(ValueError, match=match):
        loglog_slope([1, 2, 3], [1, 2, 3], **kw)
    with pytest.raises(ValueError, match="same length"):
        loglog_slope([1, 2, 3], [1, 2])
