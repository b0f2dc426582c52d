"""`sptoolbox learn NETWORK --learner output | output-full`: the observer-based designs of a clustered network.

On a network `--learner output` is the reduced design (cluster averages of one network observer's estimate),
`output-full` the full-dimensional one (refused on SP plants); both report like the SP output learner: `observer`,
`closed_loop` (the observer in the loop) and `timings.closed_loop_s`. The full design does not learn on network25
as the paper explores: exit 1 and one line that names the shaped exploration (`--within-cluster-gain`) it learns with.
"""

from __future__ import annotations

import contextlib
import io
import json

import pytest

from sptoolbox.cli import main

LEARN_KEYS = {"K", "P", "iterations", "converged", "samples", "unknowns", "rank", "condition",
              "exploration_time", "reference", "gap", "J_on_full", "certificate", "timings"}
OBSERVER_KEYS = {"rms_error_slow", "rms_error_fast", "transient_discarded_s", "hidden_units"}
CLOSED_LOOP_KEYS = {"stable", "criterion", "decay", "J", "J_state_feedback", "J_rel_gap", "rms_gap", "horizon",
                    "observer_start", "method", "failure", "x0_source", "x0"}


def run(capsys, *argv):
    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse usage errors
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module", name="learned")
def learned_fixture():
    """One JSON run of the reduced design on network25 with the defaults (2000 intervals, seed 0)."""
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["learn", "network25", "--learner", "output", "--json"])
    return code, json.loads(buf.getvalue())


def test_network_output_json(learned):
    code, d = learned
    assert code == 0
    assert LEARN_KEYS <= set(d) and OBSERVER_KEYS <= set(d["observer"])
    assert d["learner"] == "output-central" and d["system"] == "network25"
    assert d["unknowns"] == 40 and d["samples"] == 2000
    assert d["certificate"]["stable"] is True and d["gap"]["K_rel"] <= 0.05
    assert d["observer"]["prior"].startswith("informed") and "C measures 10 of 25 states" in d["observer"]["prior"]
    assert {"simulate_s", "observe_s", "learn_s", "closed_loop_s"} <= set(d["timings"])


def test_network_output_closed_loop_json(learned):
    # The targets of tests/experiment/test_network_observer_loop.py, through the CLI: network25 has no x0 in its
    # design, so the loop starts from models.network_initial_state (seed 7) and says so.
    _, d = learned
    c = d["closed_loop"]
    assert set(c) == CLOSED_LOOP_KEYS
    assert c["stable"] is True and c["failure"] is None and c["observer_start"] == "initial"
    assert 0 <= c["J_rel_gap"] <= 0.05
    assert c["x0_source"] == "network_initial_state(seed=7)" and len(c["x0"]) == 25
    assert c["horizon"] >= 10 / abs(d["certificate"]["max_real_pole"])


def test_network_output_table(capsys):
    code, out, err = run(capsys, "learn", "network25", "--learner", "output", "--samples", "1500")
    assert code == 0, err
    assert "reduced observer-based design" in out and "slow / fast RMS error" in out
    assert "observer in the loop" in out and "from x0 = network_initial_state(seed=7)" in out


def test_full_design_fails_with_one_line(capsys):
    # P_0 indefinite on network25 (the 950-unknown design): a computation that fails on valid input, exit 1.
    code, out, err = run(capsys, "learn", "network25", "--learner", "output-full", "--json")
    assert code == 1 and out == ""
    assert err.startswith("error: learning from the observer's estimate failed") and len(err.splitlines()) == 1
    assert "P_0 is indefinite" in err and "Traceback" not in err
    assert "--within-cluster-gain 20 --samples 24000" in err


def test_within_cluster_gain_reaches_the_full_design(capsys, monkeypatch):
    # The learned shaped design is pinned in tests/paper/test_table_2.py; here only that the flag is passed on.
    import sptoolbox.experiment as experiment
    from sptoolbox.errors import ConvergenceError

    seen = {}

    def fake_run(plant, learner, settings, observer_settings, **kwargs):
        seen.update(learner=learner, n=settings.n_intervals, **kwargs)
        raise ConvergenceError("stopped after the call")

    monkeypatch.setattr(experiment, "run_network_output_learning", fake_run)
    code, _, err = run(capsys, "learn", "network25", "--learner", "output-full", "--within-cluster-gain", "20",
                       "--samples", "16000")
    assert code == 1 and "stopped after the call" in err
    assert seen == {"learner": "full", "n": 16000, "within_cluster_gain": 20.0}


@pytest.mark.parametrize(("argv", "message"), [
    (["chow-kokotovic-output", "--learner", "output-full"], "--learner output-full is the full-dimensional observer "
     "design of a clustered network; chow-kokotovic-output is not one"),
    (["network25", "--learner", "output-full", "--data", "x.csv"], "--data is not supported"),
    (["network25", "--learner", "slow"], "output and output-full"),
    (["network25", "--learner", "output", "--within-cluster-gain", "20"],
     "--within-cluster-gain shapes the exploration of --learner output-full"),
    (["network25", "--learner", "output-full", "--within-cluster-gain", "0.5"],
     "argument --within-cluster-gain: expected a finite number >= 1, got '0.5'"),
])
def test_bad_input_exits_2(capsys, argv, message):
    code, out, err = run(capsys, "learn", *argv)
    assert code == 2 and out == ""
    assert err.startswith("error:") and len(err.strip().splitlines()) == 1 and message in err
