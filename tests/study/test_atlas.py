"""The failure-mode atlas (sptoolbox.study.atlas): classes that agree with what is measured on the paper plant,
the same atlas on every executor, and refusals of what is not a grid."""

from __future__ import annotations

import numpy as np
import pytest

from sptoolbox.errors import AssumptionError
from sptoolbox.models import load_model
from sptoolbox.study import (
    ATLAS_CLASSES,
    DEFAULT_BAND_RATIOS,
    DEFAULT_RECORD_FRACTIONS,
    StudyError,
    atlas,
    open_executor,
)


@pytest.fixture(scope="module")
def plant():
    return load_model("chow-kokotovic")


@pytest.fixture(scope="module")
def small(plant):
    return atlas(plant, band_ratios=(0.05, 1.0, 3.0), intervals=(100, 2000), seeds=3)


def test_the_defaults_are_accurate_and_a_band_above_the_fast_modes_is_not(small):
    # The default band ends at 0.05 of the fast bandwidth, the default record is 2,000 intervals
    d = small.default_cell
    assert d["band_ratio"] == pytest.approx(0.05) and d["intervals"] == 2000
    assert d["class"] == "accurate" and d["counts"]["accurate"] == 3
    assert small.cell(0.05, 2000)["class"] == "accurate"
    # A band that reaches the fast bandwidth or beyond biases the gain (O(eps omega)), or worse
    for n in (100, 2000):
        for r in (1.0, 3.0):
            c = small.cell(r, n)
            assert ATLAS_CLASSES.index(c["class"]) >= ATLAS_CLASSES.index("biased"), c
            assert c["K_rel_median"] is None or c["K_rel_median"] > small.tolerance
    # The boundary layer and a short record: 100 intervals of the default band are biased (measured 6.7 %)
    assert small.cell(0.05, 100)["class"] == "biased"


def test_the_floor_and_the_references(small):
    refs = small.references
    # The floor is twice the O(eps) gap of the exact slow model's gain (0.46 % at eps = 0.01)
    assert small.tolerance == pytest.approx(2 * refs["K_exact_rel"])
    assert 0.003 < refs["K_exact_rel"] < 0.007 and refs["K_full_slow_rel"] > 0
    # The learned default gain is nearer Kbar than K(eps) is
    assert refs["default_vs_Kbar"] < refs["K_exact_rel"]
    assert set(refs) >= {"Kbar", "K_exact", "K_full_slow", "default_K_median", "default_vs_K_exact",
                         "default_vs_K_full_slow"}


def test_cells_and_json(small):
    d = small.to_dict()
    assert len(d["cells"]) == 6 and d["seeds"] == 3 and d["classes"] == list(ATLAS_CLASSES)
    for c in d["cells"]:
        assert set(c) == {"band_ratio", "band", "intervals", "class", "counts", "K_rel_median", "K_rel_spread",
                          "errors"}
        assert sum(c["counts"].values()) == 3 and c["class"] in ATLAS_CLASSES
        assert c["band"][1] == pytest.approx(c["band_ratio"] * small.fast_bandwidth)
        assert c["band"][0] == pytest.approx(c["band"][1] / 10)
        if c["K_rel_spread"] is not None:
            assert c["K_rel_spread"] >= 0


def test_same_atlas_on_processes(plant, small):
    with open_executor(workers=2) as ex:
        other = atlas(plant, band_ratios=(0.05, 1.0, 3.0), intervals=(100, 2000), seeds=3, executor=ex)
    assert other.cells == small.cells and other.default_cell == small.default_cell
    assert other.executor.startswith("processes")


def test_the_default_grid_follows_the_plants_record(plant):
    # At least 8 band tops x 6 record lengths (the teaching atlas), the record lengths fractions of the plant's own
    # default record: 50 ... 2,000 on the paper plant, whose defaults are its top row (one seed keeps it short)
    assert len(DEFAULT_BAND_RATIOS) >= 8 and len(DEFAULT_RECORD_FRACTIONS) >= 6
    assert min(DEFAULT_BAND_RATIOS) <= 0.01 and max(DEFAULT_BAND_RATIOS) >= 3
    r = atlas(plant, band_ratios=(0.05,), seeds=1)
    assert r.intervals == (50, 100, 200, 500, 1000, 2000)
    assert r.notes == [] and r.tolerance_rule.startswith("twice the O(eps) gap")


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"band_ratios": ()}, "band_ratios must be numbers > 0"),
    ({"band_ratios": (0.1, -1.0)}, "band_ratios must be numbers > 0"),
    ({"intervals": (0,)}, "intervals must be integers >= 1"),
    ({"intervals": (1.5,)}, "intervals must be integers >= 1"),
    ({"intervals": (True,)}, "intervals must be integers >= 1"),
    ({"band_ratios": ("x",)}, "band_ratios must be numbers > 0"),
    ({"intervals": (100, 100)}, "must not repeat"),
    ({"seeds": 0}, "seeds must be at least 1"),
])
def test_bad_grids_are_refused(plant, kwargs, message):
    with pytest.raises(StudyError, match=message):
        atlas(plant, **kwargs)


def test_a_plant_the_learner_cannot_start_on_is_refused_before_any_run(plant):
    import dataclasses

    import numpy as np

    bad = dataclasses.replace(plant, design=dataclasses.replace(plant.design, K0=np.zeros((1, 2))))
    if np.max(np.linalg.eigvals(plant.system.slow().A).real) < 0:
        pytest.skip("the paper plant's slow model is stable without K0")
    with pytest.raises(AssumptionError):
        atlas(bad, band_ratios=(0.05,), intervals=(100,), seeds=1)


def test_a_network_is_refused():
    with pytest.raises(StudyError, match="network25 is a clustered network"):
        atlas(load_model("network25"))


def test_defaults_off_the_grid_are_noted_not_misplaced(plant, tmp_path):
    r = atlas(plant, band_ratios=(0.5, 1.0), intervals=(100,), seeds=1)
    assert any("lie off the grid" in n for n in r.notes)
    pytest.importorskip("matplotlib")
    from sptoolbox.report import plot_atlas

    assert plot_atlas(r, tmp_path / "a.png").endswith("a.png")


# --------------------------------------------------------------------------- atlas_floor / classify_run alone
def test_classify_run_agrees_with_the_atlas_rule_and_refuses_bad_arguments(chow_kokotovic):
    from sptoolbox.experiment import LearningSettings
    from sptoolbox.models import load_model
    from sptoolbox.reference import slow_lqr
    from sptoolbox.study import atlas_floor, classify_run

    floor = atlas_floor(chow_kokotovic)
    assert floor.tolerance == pytest.approx(0.00914, rel=1e-2) and floor.error is None
    assert atlas_floor(chow_kokotovic.with_eps(0.2)).tolerance == pytest.approx(0.35, rel=0.02)
    s, d = chow_kokotovic.system, chow_kokotovic.design
    Kbar = slow_lqr(s, d.Q, d.R).K
    out = classify_run(chow_kokotovic, LearningSettings(uncertainty_blocks=None), Kbar=Kbar, tolerance=floor.tolerance)
    assert out["class"] == "accurate" and out["run"] is not None and out["K_rel"] < floor.tolerance
    for bad in (-1.0, float("nan"), "0.1", True):
        with pytest.raises(StudyError, match="tolerance must be a number >= 0"):
            classify_run(chow_kokotovic, LearningSettings(), Kbar=Kbar, tolerance=bad)
    for bad in (None, np.eye(3), np.zeros((1, 2))):
        with pytest.raises(StudyError, match=r"Kbar must be a finite, nonzero gain of shape \(1, 2\)"):
            classify_run(chow_kokotovic, LearningSettings(), Kbar=bad, tolerance=0.01)
    for bad, what in ((load_model("network25"), "a clustered network"), ("chow-kokotovic", "str")):
        with pytest.raises(StudyError, match=f"atlas_floor takes a singularly perturbed or LTI plant.*got {what}"):
            atlas_floor(bad)
