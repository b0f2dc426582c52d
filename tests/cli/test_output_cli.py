"""`sptoolbox learn SYSTEM --learner output`: JSON keys, the output-feedback targets, exit codes."""

from __future__ import annotations

import json

import pytest

from sptoolbox.cli import main

LEARN_KEYS = {"K", "P", "iterations", "converged", "samples", "unknowns", "rank", "condition",
              "exploration_time", "reference", "gap", "J_on_full", "certificate", "timings"}
OBSERVER_KEYS = {"rms_error_slow", "rms_error_fast", "transient_discarded_s", "hidden_units"}


def run(capsys, *argv):
    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse usage errors
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module", name="learned")
def learned_fixture():
    """One JSON run with the defaults (2000 intervals), shared by the tests that read it."""
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["learn", "chow-kokotovic-output", "--learner", "output", "--json"])
    return code, json.loads(buf.getvalue())


def test_output_learner_json(learned):
    code, d = learned
    assert code == 0
    assert LEARN_KEYS <= set(d) and OBSERVER_KEYS <= set(d["observer"])
    assert d["learner"] == "output" and d["system"] == "chow-kokotovic-output"
    assert d["unknowns"] == 5 and d["samples"] == 2000
    # The output-feedback targets on the Section 7.3 plant.
    assert d["gap"]["K_rel"] <= 0.10 and d["certificate"]["stable"] is True
    assert d["observer"]["rms_error_slow"] <= 0.05
    assert d["observer"]["hidden_units"] == 10 and d["observer"]["transient_discarded_s"] == d["discard"]
    assert d["observer"]["prior"].startswith("informed")
    assert set(d["timings"]) >= {"simulate_s", "observe_s", "learn_s"}


def test_output_learner_closed_loop_json(learned):
    # The learned gain with the observer in the loop (u = -K T x_hat), simulated from x0 = [1, 2, 1, 0]: the
    # targets of docs/output.md#the-observer-in-the-loop.
    _, d = learned
    c = d["closed_loop"]
    assert {"stable", "J", "J_state_feedback", "rms_gap", "horizon", "method", "criterion"} <= set(c)
    assert c["stable"] is True and c["failure"] is None
    assert abs(c["J"] / c["J_state_feedback"] - 1) <= 0.05 and c["rms_gap"] < 0.05
    assert c["horizon"] >= 10 / abs(d["certificate"]["max_real_pole"])
    assert c["J_state_feedback"] == pytest.approx(d["J_on_full"], rel=1e-6)
    assert "closed_loop_s" in d["timings"]


def test_output_learner_table(capsys):
    code, out, err = run(capsys, "learn", "chow-kokotovic-output", "--learner", "output", "--samples", "400")
    assert code == 0, err
    assert "observer" in out and "slow / fast RMS error" in out and "Algorithm 2" in out
    assert "observer in the loop" in out and "u = -K T x_hat over" in out and "with u = -K T x" in out


def test_paper_prior_fails_with_one_line(capsys):
    code, out, err = run(capsys, "learn", "chow-kokotovic-output", "--learner", "output", "--prior", "paper",
                         "--samples", "600", "--json")
    assert code == 1 and out == ""
    assert err.startswith("error: learning from the observer's estimate failed") and len(err.splitlines()) == 1


@pytest.mark.parametrize(("argv", "message"), [
    (["chow-kokotovic"], "output matrix C"),
    (["chow-kokotovic-output", "--data", "x.csv"], "--data is not supported"),
    (["chow-kokotovic-output", "--prior", "exact"], "invalid choice"),
])
def test_bad_input_exits_2(capsys, argv, message):
    code, out, err = run(capsys, "learn", *argv[:1], "--learner", "output", *argv[1:])
    assert code == 2 and out == ""
    assert err.startswith("error:") and len(err.strip().splitlines()) == 1 and message in err
