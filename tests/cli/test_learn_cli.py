"""`sptoolbox learn`, `simulate`, `demo`: JSON keys, recorded data, exit codes."""

from __future__ import annotations

import json

import pytest

from sptoolbox.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


LEARN_KEYS = {"K", "P", "iterations", "converged", "samples", "unknowns", "rank", "condition",
              "exploration_time", "reference", "gap", "J_on_full", "certificate", "timings"}


def test_learn_slow_json(capsys):
    code, out, err = run(capsys, "learn", "chow-kokotovic", "--learner", "slow", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert LEARN_KEYS <= set(d)
    assert d["unknowns"] == 5 and d["rank"] == 5
    assert d["min_samples"] == 5 and d["samples"] >= d["min_samples"]  # data efficiency
    assert d["gap"]["K_rel"] <= 0.01  # the accuracy target at eps = 0.01
    assert d["certificate"]["stable"] is True
    assert set(d["timings"]) >= {"simulate_s", "learn_s"}
    assert len(d["reference"]["K"][0]) == 2


def test_learn_full_json(capsys):
    code, out, _ = run(capsys, "learn", "chow-kokotovic", "--learner", "full", "--json")
    d = json.loads(out)
    assert code == 0 and d["unknowns"] == 14 and d["gap"]["K_rel"] <= 1e-4


def test_learn_table(capsys):
    code, out, _ = run(capsys, "learn", "chow-kokotovic", "--samples", "400")
    assert code == 0 and "learned K" in out and "||K - K_ref|| / ||K_ref||" in out


def test_simulate_then_learn_from_csv(capsys, tmp_path):
    path = tmp_path / "data.csv"
    code, out, err = run(capsys, "simulate", "chow-kokotovic", "--out", str(path), "--samples", "600", "--json")
    assert code == 0, err
    summary = json.loads(out)
    assert summary["columns"] == {"y": 2, "x": 4, "u": 1}
    assert path.read_text().splitlines()[0] == "t,y1,y2,x1,x2,x3,x4,u1"
    code, out, err = run(capsys, "learn", "chow-kokotovic", "--data", str(path), "--interval", "0.01",
                         "--discard", "0.2", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["gap"]["K_rel"] <= 0.01 and d["timings"]["simulate_s"] == 0.0


def test_learn_from_data_and_design_without_model(capsys, tmp_path):
    from sptoolbox.models import load_model, save_model

    data, design = tmp_path / "d.npz", tmp_path / "w.toml"
    assert run(capsys, "simulate", "chow-kokotovic", "--out", str(data), "--samples", "400")[0] == 0
    save_model(load_model("chow-kokotovic"), design)
    code, out, err = run(capsys, "learn", "--data", str(data), "--design", str(design), "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["reference"]["K"] is None and d["certificate"]["stable"] is None


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["learn", "--data", "x.csv"], "learn needs SYSTEM, or --data FILE together with --design FILE"),
        (["learn", "chow-kokotovic", "--samples", "2"], "rank condition fails"),
        (["learn", "chow-kokotovic", "--data", "missing.csv"], "missing.csv"),
        (["simulate", "chow-kokotovic", "--out", "data.txt"], ".txt"),
    ],
)
def test_bad_input_exit_2(capsys, tmp_path, monkeypatch, argv, needle):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, *argv)
    assert code == 2, err
    assert err.startswith("error: ") and err.count("\n") == 1 and needle in err


def test_non_converging_iteration_exits_1(capsys, tmp_path):
    # A 1-iteration cap cannot meet the stopping rule: ConvergenceError, a failed computation (exit 1).
    from sptoolbox import cli

    code = cli.main(["learn", "chow-kokotovic", "--samples", "300", "--json", "--max-iter", "1"])
    out, err = capsys.readouterr()
    assert code == 1 and err.startswith("error: no convergence in 1 iteration")


def test_demo_json(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, "demo", "--json")
    assert code == 0, err
    d = json.loads(out)
    names = [r["design"] for r in d["rows"]]
    assert names[1] == "paper's learned K (Section 7.1)"
    assert d["rows"][1]["K_rel_gap"] == pytest.approx(0.237, abs=1e-3)  # paper's K is 23.7 % off Kbar
    assert d["rows"][2]["K_rel_gap"] <= 0.01
    assert d["figure"] is None or (tmp_path / d["figure"]).exists()


def test_learn_decentral_workers_gives_the_same_gain(capsys):
    # --workers runs the per-cluster iterations on threads; the gain does not depend on it.
    code1, out1, err1 = run(capsys, "learn", "network25", "--learner", "decentral", "--json")
    code2, out2, err2 = run(capsys, "learn", "network25", "--learner", "decentral", "--workers", "2", "--json")
    assert code1 == 0 and code2 == 0, err1 + err2
    assert json.loads(out1)["K"] == json.loads(out2)["K"]


@pytest.mark.parametrize("argv, match", [
    (("learn", "network25", "--learner", "central", "--workers", "2"), "--workers applies to --learner decentral"),
    (("learn", "network25", "--learner", "decentral", "--workers", "0"), "--workers"),
])
def test_learn_workers_refused_where_it_does_not_apply(capsys, argv, match):
    with pytest.raises(SystemExit) as exc:
        code = main(list(argv))
        raise SystemExit(code)
    _, err = capsys.readouterr()
    assert exc.value.code == 2 and match in err and len(err.strip().splitlines()) == 1


# --- defaults from the plant's modes, the uncertainty, warnings (docs/theory/algorithm-1.md#plant-modes) --------
KUNDUR = str(__import__("pathlib").Path(__file__).resolve().parents[2] / "examples/plants/kundur_two_area.json")


def test_learn_json_reports_the_rule_the_band_and_the_uncertainty(capsys):
    code, out, err = run(capsys, "learn", KUNDUR, "--json")
    assert code == 0, err
    d = json.loads(out)
    e = d["exploration"]
    assert set(e["rule"]) == {"band", "discard", "record"}
    assert "0.25 1/s" in e["rule"]["discard"] and e["band_designed"][1] == pytest.approx(3.3444, rel=1e-4)
    assert e["band"] == e["band_drawn"] and e["band_designed"][0] <= e["band_drawn"][0]
    assert e["band_drawn"][1] <= e["band_designed"][1]
    assert d["discard"] == pytest.approx(40.0) and d["samples"] == 6106
    u = d["uncertainty"]
    assert u["K_rel"] < u["threshold"] == 0.03 and u["n_blocks"] == 8 and not u["failed"]
    assert d["gap"]["K_rel"] <= 0.03 and d["certificate"]["stable"] is True
    assert "uncertainty_s" in d["timings"]


def test_given_settings_leave_no_rule_behind(capsys):
    code, out, err = run(capsys, "learn", "chow-kokotovic", "--band", "0.2,2", "--samples", "500", "--discard",
                         "0.5", "--json")
    assert code == 0, err
    e = json.loads(out)["exploration"]
    assert e["rule"] == {} and e["band_designed"] == [0.2, 2.0]


def test_warnings_are_one_line_without_the_library_path(capsys):
    code, out, err = run(capsys, "learn", "chow-kokotovic", "--band", "100,200")
    assert code == 0
    lines = err.strip().splitlines()
    assert lines and all(line.startswith("warning: ") for line in lines), err
    assert any("half the fast bandwidth" in line for line in lines)
    assert "sptoolbox/" not in err and ".py" not in err  # the message, not the source line of the library
    assert "<- see warning" in out


def test_certify_keeps_the_plain_verdict_keys(capsys):
    code, out, err = run(capsys, "learn", "chow-kokotovic", "--certify", "--json")
    assert code == 0, err
    c = json.loads(out)["certificate"]
    assert {"stable", "max_real_pole", "method"} <= set(c)


def test_min_gap_on_the_command_line(capsys):
    three = KUNDUR.replace("kundur_two_area", "three_area")
    code, out, err = run(capsys, "reference", three, "--min-gap", "1.9")
    assert code == 2 and out == ""
    assert err.startswith("error: ") and "does not separate the time scales" in err and "min_gap = 1.9" in err
    code, out, err = run(capsys, "learn", "chow-kokotovic", "--min-gap", "3")
    assert code == 2 and "min_gap" in err  # an SP plant has no split to check
