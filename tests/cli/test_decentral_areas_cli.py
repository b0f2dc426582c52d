"""`sptoolbox learn FILE --learner decentral` on a model file with areas: JSON, table, refusals, exit codes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from sptoolbox.cli import main

KUNDUR = Path(__file__).resolve().parents[2] / "examples" / "plants" / "kundur_andes.json"


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _no_power(data: dict) -> dict:
    for a in data["areas"]:
        a.pop("power", None)
    return data


def _weak(tmp_path: Path) -> str:
    """kundur_andes.json with the inter-area couplings scaled by 1e-4 and no power rows (see
    tests/experiment/test_decentral_areas)."""
    data = _no_power(json.loads(KUNDUR.read_text()))
    A = np.array(data["A"])
    area = [0, 0, 1, 1]
    for i in range(4, 8):
        for j in range(4):
            if area[i - 4] != area[j]:
                A[i, j] *= 1e-4
        A[i, i - 4] = 0.0
        A[i, i - 4] = -A[i, :4].sum()
    data["A"] = A.tolist()
    path = tmp_path / "weak.json"
    path.write_text(json.dumps(data))
    return str(path)


def test_decentral_json_and_table(capsys, tmp_path):
    path = _weak(tmp_path)
    code, out, err = run(capsys, "learn", path, "--learner", "decentral", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["learner"] == "decentral" and d["converged"] and d["certificate"]["stable"] is True
    assert np.asarray(d["K"]).shape == (2, 4) and d["K"][0][2:] == [0.0, 0.0] and d["K"][1][:2] == [0.0, 0.0]
    assert [a["name"] for a in d["areas"]] == ["area1", "area2"]
    assert all(a["converged"] and np.asarray(a["K"]).shape == (1, 2) for a in d["areas"])
    assert d["gap"]["K_rel"] < 0.01
    code, out, _ = run(capsys, "learn", path, "--learner", "decentral")
    assert code == 0
    assert "area-wise decentralized" in out and "area area1" in out and "best block-diagonal gain" in out


def test_decentral_without_areas_exit_2(capsys):
    code, _, err = run(capsys, "learn", "chow-kokotovic", "--learner", "decentral")
    assert code == 2
    assert "needs areas in the model file (e.g. from sptoolbox import-andes)" in err
    assert len(err.strip().splitlines()) == 1


def test_decentral_kundur_coupled_exit_1(capsys, tmp_path):
    path = tmp_path / "no_power.json"
    path.write_text(json.dumps(_no_power(json.loads(KUNDUR.read_text()))))
    code, _, err = run(capsys, "learn", str(path), "--learner", "decentral")
    assert code == 1
    assert "area area1" in err and "do not follow an LTI model of their own" in err


def test_decentral_kundur_with_power(capsys):
    """The real file: each area measures its power output, learns its own LQR; the table says what it measured."""
    code, out, err = run(capsys, "learn", str(KUNDUR), "--learner", "decentral")
    assert code == 0, err
    assert out.count("measures delta_coi, omega_coi, power") == 2
    assert "per-area LQR of each area's own model, tie flow as a measured disturbance" in out
    assert "blocks of Kbar" in out and "centralized Kbar" in out
    assert "strongly coupled" not in err
    code, out, _ = run(capsys, "learn", str(KUNDUR), "--learner", "decentral", "--json")
    d = json.loads(out)
    assert code == 0 and d["converged"] and d["certificate"]["stable"] is True and d["gap"]["K_rel"] < 1e-8
    assert [a["measures"] for a in d["areas"]] == [["delta_coi", "omega_coi", "power"]] * 2


def test_workers_refused_for_areas(capsys, tmp_path):
    code, _, err = run(capsys, "learn", _weak(tmp_path), "--learner", "decentral", "--workers", "2")
    assert code == 2 and "clustered network" in err
