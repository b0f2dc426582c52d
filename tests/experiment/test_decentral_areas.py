"""`run_experiment(plant, "decentral")` on a `kind = "lti"` plant with `areas`: one slow learner per area.

Measured (seed 0, default settings) on examples/plants/kundur_andes.json, whose areas carry their `power` rows
(each area's electrical power output, a local PMU measurement): each area's learner gets its own delta_coi,
omega_coi and power; both converge in 9 iterations (7 unknowns each, relative residual 1.7e-12), the gain is
within 2.4e-13 (relative) of each area's own LQR (the area models are exact: least-squares residual 1.5e-16),
the full closed loop is stable (max Re -0.2546) and costs J = 95365.2, against 95914.0 for Kbar's per-area
blocks, 92866.3 for the best block-diagonal gain and 90331.5 for the centralized Kbar (design Q = I (x)
diag(1, omega_s^2), R = I; expected over x0 ~ N(0, I)).

Without the power rows area1's iteration fails at P_0 (its own signals follow no LTI model: relative residual
0.727; the tie line couples the areas through the other area's angle, which area1 does not measure). With the
inter-area couplings of A scaled by 1e-4 (row sums kept, so still a Laplacian) and no power rows, both areas
converge in 9 iterations; the gap to Kbar's per-area blocks is 0.27 %.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from sptoolbox.errors import ConvergenceError, ModelError, WeakSeparationWarning
from sptoolbox.experiment import LearningSettings, run_experiment, run_learning, simulate_experiment
from sptoolbox.experiment._areas import area_mask, area_models, judge_areas
from sptoolbox.models import load_model, parse_model
from sptoolbox.reference import slow_gain_cost, slow_lqr

KUNDUR = Path(__file__).resolve().parents[2] / "examples" / "plants" / "kundur_andes.json"


def without_power(data: dict) -> dict:
    """A model file's data with the areas' power rows dropped: each area measures only its own rows of y."""
    for a in data["areas"]:
        a.pop("power", None)
    return data


def weak_ties(path: Path, factor: float) -> Path:
    """kundur_andes.json with the couplings between the two areas' machines scaled by ``factor``, no power rows
    (they belong to the unscaled A)."""
    data = without_power(json.loads(KUNDUR.read_text()))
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
    assert set(d["areas"][0]) == {"name", "slow", "inputs", "measures", "K", "iterations", "converged", "residual"}
    assert d["areas"][0]["measures"] == ["delta_coi", "omega_coi"]
    assert d["reference"]["what"] == "per-area diagonal blocks of Kbar"
    assert {"structured", "centralized"} <= set(d["reference"])
    assert len(d["history"]) == 2  # one history per area


def test_kundur_areas_are_too_coupled():
    """The real tie line, unmeasured: area1's own data follow no LTI model of their own; refused with the cause."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        plant = parse_model(without_power(json.loads(KUNDUR.read_text())), source="kundur-no-power")
    # Warned before learning: each area alone has none of the coupled slow model's modes (37 % apart).
    with pytest.warns(WeakSeparationWarning, match=r"areas are strongly coupled.* 37 % apart"):  # noqa: PT031
        with pytest.raises(ConvergenceError, match=r"area area1: iteration 0: P_0 is indefinite.*do not follow an "
                           r"LTI model of their own.*each area alone 2\.53, 3\.09"):
            run_learning(plant, "decentral")


def test_kundur_reference():
    """Judging Kbar's own blocks: the best block-diagonal gain lies between them and the centralized Kbar."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        plant = parse_model(without_power(json.loads(KUNDUR.read_text())), source="kundur-no-power")
    s, d = plant.system, plant.design
    Kbar = slow_lqr(s, d.Q, d.R).K
    blocks = np.where(area_mask(plant.areas, 2, 4), Kbar, 0.0)
    v = judge_areas(plant, blocks)
    assert v.K_rel_gap == 0.0 and v.stable is True
    assert v.J_reference == pytest.approx(95914.0, rel=1e-4)  # the blocks of Kbar
    assert v.extra["reference_what"] == "per-area diagonal blocks of Kbar" and "area_models" not in v.extra
    assert v.extra["centralized"]["J_on_full"] == pytest.approx(90331.5, rel=1e-4)
    st = v.extra["structured"]
    assert st["status"] == "optimal" and st["J"] == pytest.approx(92866.3, rel=1e-3)
    assert st["J"] == pytest.approx(slow_gain_cost(s, np.array(st["K"]), d.Q, d.R, S0=plant.initial_covariance))


def test_refused_without_areas():
    with pytest.raises(ModelError, match=r"needs areas in the model file \(e\.g\. from sptoolbox import-andes\)"):
        run_experiment(load_model("chow-kokotovic"), "decentral", LearningSettings())


# --- each area measures its power output: the real Kundur file -----------------------------------------------


@pytest.fixture(scope="module")
def power_run():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        plant = load_model(KUNDUR)
        run = run_experiment(plant, "decentral")
    return plant, run, [str(w.message) for w in caught]


def test_kundur_file_has_power_rows(power_run):
    plant, _, _ = power_run
    assert all(a.power is not None and len(a.power) == 8 for a in plant.areas)
    models = area_models(plant)
    assert [m["residual"] < 1e-12 for m in models] == [True, True]  # measured 1.5e-16, 1.4e-16: exact models
    # M_a omega_a' = u_a - w_a - D_a omega_a with D = 0.5 M: F = [[0, omega_s], [0, -0.5]], H = -G.
    for m in models:
        np.testing.assert_allclose(m["F"], [[0.0, 376.99111843], [0.0, -0.5]], atol=1e-9)
        np.testing.assert_allclose(m["H"], -m["G"], rtol=1e-9)


def test_measured_power_learns_each_areas_own_lqr(power_run):
    plant, run, _ = power_run
    L = run.learner
    assert L.converged_ and L.n_iter_per_area_ == [9, 9] and L.unknowns_ == 7  # 3 + 2 + 2 (vech P, K, H'P)
    assert L.residual_ < 1e-9  # measured 1.7e-12: the area's data follow its own model exactly
    mask = area_mask(plant.areas, 2, 4)
    assert np.all(L.K_[~mask] == 0.0)
    # The full closed loop A - B K T is stable (measured max Re -0.2546).
    s = plant.system
    full = s.full()
    assert run.stable is True and np.max(np.linalg.eigvals(full.A - full.B @ L.K_ @ s.T).real) < -0.2
    # Within round-off of each area's LQR of its own model (measured 2.4e-13).
    assert run.K_rel_gap < 1e-8
    assert np.allclose(run.reference_K, [[1.0, 459.405367, 0, 0], [0, 0, 1.0, 456.376984]], rtol=1e-6)
    assert run.to_dict()["reference"]["what"] == (
        "per-area LQR of each area's own model, tie flow as a measured disturbance")


def test_measured_power_costs(power_run):
    """On the full plant: better than Kbar's blocks, above the best block-diagonal gain and the centralized Kbar."""
    _, run, _ = power_run
    ref = run.to_dict()["reference"]
    J = run.J_on_full
    assert J == pytest.approx(95365.2, rel=1e-5) and J == pytest.approx(run.J_reference, rel=1e-9)
    assert ref["blocks_of_Kbar"]["J_on_full"] == pytest.approx(95914.0, rel=1e-5)
    assert ref["structured"]["status"] == "optimal" and ref["structured"]["J"] == pytest.approx(92866.3, rel=1e-4)
    assert ref["centralized"]["J_on_full"] == pytest.approx(90331.5, rel=1e-5)
    assert ref["centralized"]["J_on_full"] < ref["structured"]["J"] < J < ref["blocks_of_Kbar"]["J_on_full"]
    assert [m["residual"] < 1e-12 for m in ref["area_models"]] == [True, True]


def test_measured_power_json_and_no_coupling_warning(power_run):
    _, run, messages = power_run
    d = run.to_dict()
    assert [a["measures"] for a in d["areas"]] == [["delta_coi", "omega_coi", "power"]] * 2
    assert not any("strongly coupled" in m for m in messages)  # with power, the coupling is measured
    assert not any("power row leaves" in m for m in messages)
    assert run.trajectory.w.shape == (run.trajectory.t.size, 2)


def test_measured_power_k0_must_stabilize_each_area_model():
    """A K0 whose area1 angle gain is negative: the tie line keeps the full plant stable (max Re -0.023), but
    area1's own model under it is not, and Kleinman on that model needs it: refused in one line."""
    data = json.loads(KUNDUR.read_text())
    data["design"]["K0"][0][0] *= -0.1
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        plant = parse_model(data, source="k.json")
        with pytest.raises(ModelError, match=r"^area area1: its block of K0 does not stabilize the area's own "
                           r"model \(max Re eig [0-9.e-]+\); give a K0 whose area blocks stabilize each area$"):
            run_experiment(plant, "decentral")


def test_power_in_some_areas_only_is_warned(tmp_path):
    data = json.loads(KUNDUR.read_text())
    del data["areas"][1]["power"]
    path = tmp_path / "half.json"
    path.write_text(json.dumps(data))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        plant = load_model(path)
    with pytest.warns(WeakSeparationWarning, match=r"only area1 of the areas have a power row.* missing in area2"):
        try:
            run_learning(plant, "decentral", LearningSettings(n_intervals=300))
        except ConvergenceError:  # without the power rows the areas fail, as documented
            pass
