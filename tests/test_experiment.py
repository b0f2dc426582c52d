"""The one pipeline: every registered learner through run_experiment, the shared steps, the old import paths.

``tests/data/experiment_before_refactor.json`` holds ``to_dict()`` (without timing values) of each learner on a
small plant, recorded with ``sptoolbox/workflow.py``, ``network_workflow.py`` and ``output_workflow.py`` before
they were merged into :mod:`sptoolbox.experiment`: the registry must reproduce them.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sptoolbox.errors import AssumptionError, ModelError
from sptoolbox.experiment import (
    LEARNERS,
    VERDICT_KEYS,
    LearningSettings,
    Verdict,
    boundary_layer,
    closed_loop_margin,
    discard_window,
    judge,
    judge_network,
    learner_spec,
    n_unknowns,
    record_length,
    require_stabilizing,
    run_experiment,
    run_learning,
    run_network_learning,
)
from sptoolbox.models import NetworkDesign, NetworkPlant, load_model
from sptoolbox.models._network import ClusteredNetwork

BEFORE = json.loads((Path(__file__).parent / "data" / "experiment_before_refactor.json").read_text())

# case -> (plant, registered learner, learning intervals), as recorded.
CASES = {
    "slow": ("chow-kokotovic", "slow", 300),
    "full": ("chow-kokotovic", "full", 300),
    "output": ("chow-kokotovic-output", "output", 600),
    "network-full": ("small", "full", 400),
    "network-central": ("small", "central", 300),
    "network-decentral": ("small", "decentral", 300),
    "network-output-central": ("small", "output-central", 600),
    "network-output-full": ("small", "output-full", 600),
}


def small_network() -> NetworkPlant:
    net = ClusteredNetwork.random([3, 3], seed=1, shuffle=True)
    return NetworkPlant(network=net, design=NetworkDesign.build(net, Q=10.0, R=1.0, K0=1.0), name="small")


def _plant(name: str) -> Any:
    return small_network() if name == "small" else load_model(name)


#: Keys added to the summary since it was recorded (the gain's uncertainty; the band as designed and as drawn and
#: the rule behind the defaults; the output learner's observer-in-the-loop simulation): additions only, every
#: recorded key keeps its place and value.
ADDED = {"uncertainty", "band_drawn", "band_designed", "rule", "J_convention", "rms_per_input", "closed_loop"}


def _same(before: Any, after: Any, path: str = "") -> None:
    """Key for key, in order; numbers to 1e-9 relative (the condition number: 1e-6, it varies run to run)."""
    if isinstance(before, dict):
        assert isinstance(after, dict) and [k for k in after if k not in ADDED] == list(before), path
        for key in before:
            _same(before[key], after[key], f"{path}/{key}")
    elif isinstance(before, list):
        assert isinstance(after, list) and len(after) == len(before), path
        for i, (b, a) in enumerate(zip(before, after, strict=True)):
            _same(b, a, f"{path}[{i}]")
    elif isinstance(before, float) and not isinstance(after, bool):
        assert after == pytest.approx(before, rel=1e-6 if path.endswith("condition") else 1e-9, abs=1e-14), path
    else:
        assert after == before, path


#: Learners registered after the refactor: nothing of the former workflows to reproduce (their own tests pin them).
AFTER_REFACTOR = {("sp", "decentral")}


def test_every_registered_learner_is_recorded():
    recorded = sorted(f"{'network-' if fam == 'network' else ''}{name}" for fam, name in LEARNERS
                      if (fam, name) not in AFTER_REFACTOR)
    assert recorded == sorted(CASES)


@pytest.mark.parametrize("case", list(CASES))
def test_registry_reproduces_the_former_workflows(case):
    plant_name, learner, n = CASES[case]
    before = BEFORE[case]
    if "error" in before:  # the full-dimensional network observer fails on this short record, as it did
        with pytest.raises(Exception) as info:
            run_experiment(_plant(plant_name), learner, LearningSettings(n_intervals=n))
        # The message now goes on to say what to change (K0 was checked): the recorded part is unchanged.
        assert f"{type(info.value).__name__}: {info.value}".startswith(before["error"])
        return
    run = run_experiment(_plant(plant_name), learner, LearningSettings(n_intervals=n))
    after = run.to_dict()
    timings = after.pop("timings")
    assert [k for k in timings if k not in ("uncertainty_s", "closed_loop_s", "closed_loop_cpu_s")
            ] == before["timing_keys"]
    _same({k: v for k, v in before.items() if k != "timing_keys"}, after)
    dim, m = learner_spec(run.plant, learner).prepare(run.plant, LearningSettings(n_intervals=n), {}).dims
    assert after["unknowns"] == n_unknowns(dim, m)


def test_thin_entry_points_are_run_experiment(chow_kokotovic):
    settings = LearningSettings(n_intervals=300)
    assert run_learning(chow_kokotovic, "full", settings).to_dict()["K"] == BEFORE["full"]["K"]
    net = small_network()
    assert run_network_learning(net, "central", settings).to_dict()["K"] == BEFORE["network-central"]["K"]
    with pytest.raises(ModelError, match="learner must be one of slow, full, decentral, output for an SP / LTI plant"):
        run_experiment(chow_kokotovic, "central")
    with pytest.raises(ModelError, match="learner must be one of full, central, decentral, output-central"):
        run_experiment(net, "slow")


def test_n_unknowns():
    # d (d + 1) / 2 + d m: the paper plant's slow (r = 2, m = 1) and full (n = 4) learners, network25's designs.
    assert n_unknowns(2, 1) == 5 and n_unknowns(4, 1) == 14
    assert n_unknowns(25, 25) == 950 and n_unknowns(5, 5) == 40 and n_unknowns(1, 1) == 2
    assert n_unknowns(0, 3) == 0


def test_one_k0_check():
    stable = np.array([[-1.0, 1.0], [0.0, -2.0]])
    assert closed_loop_margin(stable) == (True, -1.0)
    assert closed_loop_margin(eigenvalues=np.array([-1.0, -2.0 + 1j])) == (True, -1.0)
    assert require_stabilizing(stable, message="unused {margin:.4g}") == -1.0
    # A numerically zero pole is not stable, whichever way the closed loop is given.
    assert not closed_loop_margin(np.diag([0.0, -1.0]))[0]
    assert not closed_loop_margin(eigenvalues=np.array([1e-15, -1.0]))[0]
    with pytest.raises(AssumptionError, match=r"^K0 is bad \(max Re eig 0\.5\)$"):
        require_stabilizing(np.diag([0.5, -1.0]), message="K0 is bad (max Re eig {margin:.4g})")


def test_k0_check_messages_of_each_family(chow_kokotovic):
    import dataclasses

    K0 = np.array([[-5.0, 0.0]])  # destabilizes the slow model
    bad = dataclasses.replace(chow_kokotovic, design=dataclasses.replace(chow_kokotovic.design, K0=K0))
    with pytest.raises(AssumptionError, match=r"K0 does not stabilize the slow model \(As, Bs\) \(max Re eig"):
        run_experiment(bad, "slow")
    net = ClusteredNetwork.random([3, 3], seed=1)
    no_k0 = NetworkPlant(network=net, design=NetworkDesign.build(net, Q=1.0, R=1.0), name="no-k0")
    with pytest.raises(AssumptionError, match=r"K0 \(default zeros\) does not stabilize the network .* consensus"):
        run_experiment(no_k0, "central")


def test_windows():
    settings = LearningSettings(n_intervals=100, interval=0.01)
    assert boundary_layer(50.0) == pytest.approx(0.2)
    assert boundary_layer(50.0, 20.0) == pytest.approx(0.5)  # a slower observer pole sets the window
    assert discard_window(settings, 0.2) == 0.2
    assert discard_window(LearningSettings(discard=0.0), 0.2) == 0.0
    assert record_length(settings, 0.2) == 120 and record_length(settings, 0.205) == 121
    assert record_length(settings, 0.0) == 100


def test_one_verdict_shape(chow_kokotovic):
    assert VERDICT_KEYS == ("reference_K", "K_rel_gap", "J_on_full", "J_reference", "stable", "max_real_pole",
                            "extra")
    assert tuple(judge(chow_kokotovic, "slow", [[3.0, 2.0]])) == VERDICT_KEYS
    net = small_network()
    assert tuple(judge_network(net, "central", np.eye(2))) == VERDICT_KEYS
    assert Verdict().as_dict() == dict.fromkeys(VERDICT_KEYS[:-1]) | {"extra": {}}


def test_former_modules_reexport_the_same_objects():
    import sptoolbox
    import sptoolbox.experiment as ex
    import sptoolbox.network_workflow as nw
    import sptoolbox.output_workflow as ow
    import sptoolbox.workflow as wf

    for module in (wf, nw, ow):
        assert Path(module.__file__).name == "__init__.py"  # packages, not modules at the root
        for name in module.__all__:
            assert getattr(module, name) is getattr(ex, name), (module.__name__, name)
    assert sptoolbox.run_output_learning is ex.run_output_learning
    root = Path(sptoolbox.__file__).parent
    assert not any((root / f"{name}.py").exists() for name in ("workflow", "network_workflow", "output_workflow"))


# --- defaults from the plant's modes (docs/theory/algorithm-1.md#plant-modes) -----------------------------------
def _kundur():
    from pathlib import Path

    return load_model(str(Path(__file__).resolve().parents[1] / "examples/plants/kundur_two_area.json"))


def test_the_defaults_follow_the_plants_modes():
    from sptoolbox.experiment import DEFAULT_INTERVALS, default_record

    plant = _kundur()
    s = plant.system
    assert s.fast_decay_rate == pytest.approx(0.25) and s.fast_bandwidth > 28 * s.fast_decay_rate
    run = run_learning(plant, "slow")
    assert run.discard == pytest.approx(10 / s.fast_decay_rate)  # the decay, not the modulus (1.4 s)
    w_slow = float(np.max(np.abs(np.linalg.eigvals(s.slow().A))))
    assert run.settings.band == pytest.approx((w_slow / 10, w_slow))  # up to the slow modes (old: 0.36 rad/s)
    assert run.settings.n_intervals == default_record(run.settings.band, 26, 0.01) > DEFAULT_INTERVALS
    assert run.K_rel_gap <= 0.03 and run.stable and run.uncertainty.trustworthy
    assert set(run.notes) == {"band", "discard", "record"}


def test_the_paper_plant_keeps_its_defaults(chow_kokotovic):
    run = run_learning(chow_kokotovic, "slow")
    assert run.settings.n_intervals == 2000 and run.settings.band == pytest.approx((0.2325, 2.325))
    assert run.discard == pytest.approx(10 / 46.5) and run.K_rel_gap < 2e-3  # Section 7.1: 0.1 % at eps = 0.01


def test_an_untrustworthy_gain_warns_in_python_too():
    from sptoolbox.errors import UncertaintyWarning

    with pytest.warns(UncertaintyWarning, match=r"the data pin the learned gain only to \d+ %"):
        run = run_learning(_kundur(), "slow", LearningSettings(band=(0.036, 0.36), n_intervals=3000, interval=0.1,
                                                               discard=60.0, seed=2))
    assert not run.uncertainty.trustworthy and run.K_rel_gap > 0.03


def test_a_band_over_the_fast_modes_and_a_destabilizing_gain_warn(chow_kokotovic):
    from sptoolbox.errors import SptoolboxWarning

    with pytest.warns(SptoolboxWarning) as record:
        run_learning(chow_kokotovic, "slow", LearningSettings(band=(100.0, 200.0)))
    texts = [str(w.message) for w in record]
    assert any(t.startswith("the exploration band reaches 200 rad/s, above 23.25 rad/s, half the fast bandwidth")
               for t in texts)
    assert all(w.filename == __file__ for w in record)  # attributed to the caller, not to the library


def test_a_rank_failure_names_the_band_and_the_record_it_needs(chow_kokotovic):
    from sptoolbox.errors import RankError

    with pytest.raises(RankError, match=r"here the band ends at 0\.05 rad/s \(as given\), so 5 unknowns need about "
                       r"785 s of learning data: --samples 78540 at --interval 0\.01$"):
        run_learning(chow_kokotovic, "slow", LearningSettings(band=(0.01, 0.05), n_intervals=3, discard=0.0))


def test_an_aggressive_behaviour_gain_and_a_long_discard_warn(chow_kokotovic):
    from sptoolbox.errors import SptoolboxWarning

    fast = dataclasses.replace(chow_kokotovic, design=dataclasses.replace(chow_kokotovic.design,
                                                                            K0=np.array([[200.0, 30.0]])))
    with pytest.warns(SptoolboxWarning, match=r"K0 makes the slow closed loop faster than the fast modes"):
        run_experiment(fast, "slow", LearningSettings(n_intervals=300))
    # A lightly damped fast mode: the default discard dwarfs the learning window, and says so.
    from sptoolbox.errors import ConvergenceError

    with pytest.warns(SptoolboxWarning, match=r"^the default discard, 40 s .* 7 times the 6 s learning window"):
        try:  # so short a window may well not learn; the warning comes first
            run_learning(_kundur(), "slow", LearningSettings(n_intervals=600, uncertainty_blocks=None))
        except ConvergenceError:
            pass


def test_the_record_rule_shows_its_numbers_and_the_test_signal_its_size():
    d = run_learning(_kundur(), "slow").to_dict()
    assert d["exploration"]["rule"]["record"].endswith(": 6106 intervals of 0.01 s = 61.06 s for 26 unknowns and "
                                                       "a band top of 3.344 rad/s")
    rms = d["exploration"]["rms_per_input"]
    assert len(rms) == 4 and all(v > 0 for v in rms)


def test_the_learners_own_warnings_are_the_toolboxs():
    from sptoolbox.errors import ConditioningWarning, ConvergenceWarning, SptoolboxWarning

    assert issubclass(ConditioningWarning, SptoolboxWarning) and issubclass(ConditioningWarning, RuntimeWarning)
    assert issubclass(ConvergenceWarning, SptoolboxWarning) and issubclass(ConvergenceWarning, RuntimeWarning)


def test_a_rank_failure_on_a_record_long_enough_does_not_advise_the_same_record(chow_kokotovic, monkeypatch):
    # (a campaign saw "--samples 3927" advised to a run that used 3927)
    from sptoolbox.errors import RankError
    from sptoolbox.learn import SlowStateADP

    def rank_deficient(self, *args, **kwargs):
        raise RankError("Theta_0 has numerical rank 3 of the 5 needed; widen the band")

    monkeypatch.setattr(SlowStateADP, "fit", rank_deficient)
    with pytest.raises(RankError, match=r"the record \(2000 intervals\) already meets that, so the data are "
                       r"ill-conditioned rather than short") as info:
        run_learning(chow_kokotovic, "slow", LearningSettings(n_intervals=2000))
    assert "--samples" not in str(info.value)
