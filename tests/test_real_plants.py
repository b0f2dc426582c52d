"""The power systems of ``examples/plants/`` learned with the defaults (docs/real-plants.md).

Seed 0 of ``run_learning`` with default settings, as ``sptoolbox learn FILE`` runs it: the iteration converges,
the gain stabilizes the full plant, it is within 3 % of Kbar, and its own block-jackknife uncertainty says so
(docs/theory/algorithm-1.md#uncertainty). The defaults come from the plant's modes
(docs/theory/algorithm-1.md#plant-modes): the discard from the fast modes' decay, the band up to the slow modes.
Seeds 0-3 are the benchmark cases ``kundur_defaults`` and ``three_area_defaults`` (benchmarks/real_plants.py).
The example script itself runs in quick mode in tests/test_examples.py, which finds every script in examples/.
"""

from __future__ import annotations

import runpy
import warnings
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sptoolbox.errors import WeakSeparationWarning
from sptoolbox.experiment import LearningSettings, run_learning
from sptoolbox.models import load_model

ROOT = Path(__file__).resolve().parents[1]
PLANTS = ROOT / "examples" / "plants"
# docs/real-plants.md: within 3 % of Kbar, and the uncertainty below its 3 % warning threshold.
GAP_TOL = 0.03
K_REL_TOL = 0.03
# Ten time constants of the slowest fast decay (docs/theory/algorithm-1.md#plant-modes).
DISCARD_TIME_CONSTANTS = 10.0


def _load(name: str):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", WeakSeparationWarning)  # three_area: eps >= 0.5, tested below
        return load_model(str(PLANTS / name))


@pytest.fixture(scope="module", params=["kundur_two_area.json", "three_area.json"])
def default_run(request):
    plant = _load(request.param)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", WeakSeparationWarning)
        return run_learning(plant, "slow", LearningSettings(seed=0))


def test_defaults_converge_stabilize_and_land_within_3_percent(default_run):
    run = default_run
    assert run.learner.converged_
    assert run.stable is True and run.max_real_pole < 0
    assert run.K_rel_gap <= GAP_TOL, f"{run.plant.name}: {100 * run.K_rel_gap:.2f} % from Kbar"
    u = run.uncertainty
    assert u is not None and not u.failed
    assert u.K_rel < K_REL_TOL, f"{run.plant.name}: K_rel {100 * u.K_rel:.2f} %"
    assert u.trustworthy


def test_defaults_follow_the_plant_modes(default_run):
    run = default_run
    s = run.plant.system
    # The discard follows the decay |Re lambda| of the lightly damped fast modes, not their modulus.
    assert s.fast_decay_rate < 0.1 * s.fast_bandwidth
    assert_allclose(run.discard, DISCARD_TIME_CONSTANTS / s.fast_decay_rate, rtol=1e-9)
    # Weakly separated (fast < 20 w_slow): the band reaches the slow modes, but at most half-way to the fast ones.
    w_slow = float(np.max(np.abs(np.linalg.eigvals(s.slow().A))))
    lo, hi = run.settings.band
    assert_allclose(hi, min(w_slow, s.fast_bandwidth / 2), rtol=1e-9)
    assert_allclose(lo, hi / 10, rtol=1e-9)
    assert set(run.notes) == {"band", "discard", "record"}


def test_the_three_area_split_warns_weak_separation():
    with pytest.warns(WeakSeparationWarning, match=r"eps = 0\.557.*weakly separated"):
        three = load_model(str(PLANTS / "three_area.json"))
    assert three.system.eps >= 0.5
    with warnings.catch_warnings():
        warnings.simplefilter("error", WeakSeparationWarning)
        kundur = load_model(str(PLANTS / "kundur_two_area.json"))  # eps = 0.465: no warning
    assert kundur.system.eps < 0.5


def test_example_splits_the_kundur_modes():
    ns = runpy.run_path(str(ROOT / "examples" / "real_plant.py"), run_name="real_plant")
    slow, fast, slow_model = ns["split_eigenvalues"](_load("kundur_two_area.json").system)
    assert slow.size == fast.size == 4
    # Slow: the common rotation (0, -0.5) and the inter-area swing; fast: the two local swings, all faster.
    assert np.max(np.abs(slow)) < np.min(np.abs(fast))
    assert_allclose(np.sort_complex(slow), np.sort_complex(slow_model), atol=0.05)
