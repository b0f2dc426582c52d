"""`run_experiment(plant, "decentral")` on a `kind = "lti"` plant with `areas`: one slow learner per area.

Measured (seed 0, default settings): on examples/plants/kundur_andes.json area1's iteration fails at P_0 (its
own signals follow no LTI model: relative residual 0.727; the tie line couples the areas through the other
area's angle, which area1 does not measure). With the inter-area couplings of A scaled by 1e-4 (row sums kept,
so still a Laplacian), both areas converge in 9 iterations; the gap to Kbar's per-area blocks is 0.14 %;
J = 105671.8 vs 105671.3 (blocks of Kbar), 105667.0 (best block-diagonal). On the real file (design Q = I (x)
diag(1, omega_s^2), R = I) the blocks of Kbar cost 95914.0, the best block-diagonal gain 92866.3 and the
centralized Kbar 90331.5.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from sptoolbox.errors import ConvergenceError, ModelError, WeakSeparationWarning
from sptoolbox.experiment import LearningSettings, run_experiment, run_learning, simulate_experiment
from sptoolbox.experiment._areas import area_mask, judge_areas
from sptoolbox.models import load_model
from sptoolbox.reference import slow_gain_cost, slow_lqr

KUNDUR = Path(__file__).resolve().parents[2] / "examples" / "plants" / "kundur_andes.json"


def weak_ties(path: Path, factor: float) -> Path:
    """kundur_andes.json with the couplings between the two areas' machines scaled by ``factor``."""
    data = json.loads(KUNDUR.read_text())
    A = np.array(data["A"])
    area = [0, 0, 1, 1]  # machine -> area (GENROU_1, 2 | GENROU_3, 4)
    for i in range(4, 8):
        for j in range(4):
            if area[i - 4] != area[j]:
                A[i, j] *= factor
        A[i, i - 4] = 0.0
        A[i, i - 4] = -A[i, :4].sum()  # the swing rows stay a Laplacian
    data["A"], data["name"] = A.tolist(), "kundur-weak-ties"
    out = path / "kundur_weak.json"
    out.write_text(json.dumps(data))
    return out


@pytest.fixture(scope="module")
def weak_run(tmp_path_factory):
    plant = load_model(weak_ties(tmp_path_factory.mktemp("areas"), 1e-4))
    return plant, run_experiment(plant, "decentral")


def test_weakly_tied_areas_learn_the_blocks(weak_run):
    plant, run = weak_run
    assert run.learner.converged_ and run.learner.n_iter_per_area_ == [9, 9]
    assert run.stable is True and run.max_real_pole < 0
    assert run.K_rel_gap < 0.01  # measured 0.0027 against Kbar's per-area blocks
    st = run.extra["structured"]
    assert st["status"] == "optimal" and st["K_rel"] < 0.03  # measured 0.011
    assert run.J_on_full <= 1.001 * run.J_reference  # measured 72603.9 vs 72603.2
    assert st["J"] <= run.J_reference  # the best block-diagonal gain is no worse than Kbar's blocks


def test_gain_is_block_diagonal(weak_run):
    plant, run = weak_run
    K = run.learner.K_
    mask = area_mask(plant.areas, 2, 4)
    assert K.shape == (2, 4) and np.all(K[~mask] == 0.0)
    assert np.all(run.reference_K[~mask] == 0.0)
    for a, g in zip(plant.areas, run.learner.gains_, strict=True):
        assert g.shape == (len(a.inputs), len(a.slow))
        np.testing.assert_array_equal(K[np.ix_(list(a.inputs), list(a.slow))], g)


def test_same_exploration_as_the_slow_learner(weak_run):
    plant, run = weak_run
    traj, _, discard, _ = simulate_experiment(plant, "slow")
    assert discard == run.discard
    np.testing.assert_array_equal(traj.u, run.trajectory.u)
    np.testing.assert_array_equal(traj.y, run.trajectory.y)


def test_json_keys(weak_run):
    _, run = weak_run
    d = run.to_dict()
    assert d["learner"] == "decentral"
    assert {"K", "P", "iterations", "converged", "samples", "unknowns", "rank", "reference", "gap", "J_on_full",
            "certificate", "gains", "areas", "uncertainty", "exploration"} <= set(d)
    assert [a["name"] for a in d["areas"]] == ["area1", "area2"]
    assert set(d["areas"][0]) == {"name", "slow", "inputs", "K", "iterations", "converged", "residual"}
    assert d["reference"]["what"] == "per-area diagonal blocks of Kbar"
    assert {"structured", "centralized"} <= set(d["reference"])
    assert len(d["history"]) == 2  # one history per area


def test_kundur_areas_are_too_coupled():
    """The real tie line: area1's own data follow no LTI model of their own; refused with the cause named."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        plant = load_model(KUNDUR)
    # Warned before learning: each area alone has none of the coupled slow model's modes (37 % apart).
    with pytest.warns(WeakSeparationWarning, match=r"areas are strongly coupled.* 37 % apart"):  # noqa: PT031
        with pytest.raises(ConvergenceError, match=r"area area1: iteration 0: P_0 is indefinite.*do not follow an "
                           r"LTI model of their own.*each area alone 2\.53, 3\.09"):
            run_learning(plant, "decentral")


def test_kundur_reference():
    """Judging Kbar's own blocks: the best block-diagonal gain lies between them and the centralized Kbar."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        plant = load_model(KUNDUR)
    s, d = plant.system, plant.design
    Kbar = slow_lqr(s, d.Q, d.R).K
    blocks = np.where(area_mask(plant.areas, 2, 4), Kbar, 0.0)
    v = judge_areas(plant, blocks)
    assert v.K_rel_gap == 0.0 and v.stable is True
    assert v.J_reference == pytest.approx(95914.0, rel=1e-4)  # the blocks of Kbar
    assert v.extra["centralized"]["J_on_full"] == pytest.approx(90331.5, rel=1e-4)
    st = v.extra["structured"]
    assert st["status"] == "optimal" and st["J"] == pytest.approx(92866.3, rel=1e-3)
    assert st["J"] == pytest.approx(slow_gain_cost(s, np.array(st["K"]), d.Q, d.R, S0=plant.initial_covariance))


def test_refused_without_areas():
    with pytest.raises(ModelError, match=r"needs areas in the model file \(e\.g\. from sptoolbox import-andes\)"):
        run_experiment(load_model("chow-kokotovic"), "decentral", LearningSettings())
