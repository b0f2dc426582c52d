"""The scaling study's helpers (``benchmarks/scaling.py``): exponent fit and unknown counts. No timing here."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

from sptoolbox import _cli_bench

suite = _cli_bench.load_suite(_cli_bench.find_suite())
scaling = importlib.import_module(suite.__name__ + ".scaling")


@pytest.mark.parametrize("p", [0.0, 1.0, 2.0, 2.7, 3.0])
def test_fit_exponent_recovers_a_power_law(p: float) -> None:
    x = np.array([25.0, 100.0, 250.0, 500.0, 1000.0, 2000.0])
    assert scaling.fit_exponent(x, 0.3 * x**p) == pytest.approx(p, abs=1e-12)


def test_fit_exponent_is_least_squares_on_logs() -> None:
    x, y = [1.0, 2.0, 4.0], [1.0, 4.0, 8.0]  # log2 y = 0, 2, 3: slope 1.5 by least squares
    assert scaling.fit_exponent(x, y) == pytest.approx(1.5)


def test_fit_exponent_drops_unusable_points_and_refuses_too_few() -> None:
    assert scaling.fit_exponent([1.0, 2.0, 4.0, 8.0], [1.0, 2.0, None, 0.0]) == pytest.approx(1.0)
    assert scaling.fit_exponent([3.0, 3.0], [1.0, 2.0]) is None
    assert scaling.fit_exponent([3.0], [1.0]) is None
    with pytest.raises(ValueError, match="same length"):
        scaling.fit_exponent([1.0, 2.0], [1.0])


def test_unknown_counts_and_cluster_sizes() -> None:
    assert scaling.unknowns("full", 25, 5) == 950  # network25_full: n(n+1)/2 + n^2
    assert scaling.unknowns("central", 1000, 20) == 610  # network1000_central: r(r+1)/2 + r^2
    assert scaling.unknowns("decentral", 1000, 20) == 2
    assert scaling.sizes_for(250, 20) == [13] * 10 + [12] * 10
    assert sum(scaling.sizes_for(2000, 30)) == 2000
