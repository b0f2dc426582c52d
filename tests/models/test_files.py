"""Model files (TOML/JSON) and the catalogue (docs/models.md#model-files); malformed files: tests/test_bad_input.py."""

from __future__ import annotations

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sptoolbox.errors import ModelFileError
from sptoolbox.models import CATALOGUE, load_model, model_to_dict, parse_model, save_model
from sptoolbox.models._files import dumps_toml

CK = {k: v for k, v in CATALOGUE["chow-kokotovic"].items()}


def write(tmp_path, data, suffix=".json"):
    path = tmp_path / f"plant{suffix}"
    path.write_text(json.dumps(data) if suffix == ".json" else dumps_toml(data))
    return str(path)


def test_catalogue_paper_plant():
    plant = load_model("chow-kokotovic")
    assert plant.system.eps == 0.01
    assert_allclose(plant.design.Q, 10 * np.eye(2))
    assert_allclose(plant.design.x0, [1.0, 2.0, 1.0, 0.0])
    out = load_model("chow-kokotovic-output")
    assert_allclose(out.system.C, [[1, 1, 0, 0], [0, 0, 1, 1]])


def test_eps_override():
    assert load_model("chow-kokotovic", eps=0.001).system.eps == 0.001


@pytest.mark.parametrize("suffix", [".json", ".toml"])
def test_save_load_round_trip(tmp_path, suffix):
    plant = load_model("chow-kokotovic-output")
    path = tmp_path / f"p{suffix}"
    save_model(plant, path)
    back = load_model(path)
    for key in ("A11", "A12", "A21", "A22", "B1", "B2", "C"):
        assert_allclose(getattr(back.system, key), getattr(plant.system, key), rtol=0, atol=0)
    assert back.system.eps == plant.system.eps
    assert_allclose(back.design.Q, plant.design.Q)
    assert_allclose(back.design.x0, plant.design.x0)


def test_refuses_overwrite(tmp_path):
    plant = load_model("chow-kokotovic")
    path = tmp_path / "p.json"
    path.write_text("keep me")
    with pytest.raises(ModelFileError, match="exists; refusing to overwrite"):
        save_model(plant, path)
    assert path.read_text() == "keep me"
    save_model(plant, path, overwrite=True)
    assert load_model(path).system.eps == 0.01


def test_lti_kind_with_n_slow(tmp_path):
    sp = load_model("chow-kokotovic").system
    full = sp.full()
    data = {
        "kind": "lti",
        "A": full.A.tolist(),
        "B": full.B.tolist(),
        "n_slow": 2,
        "eps": 0.01,
        "design": {"Q": 10.0, "R": 1.0, "x0": [1.0, 2.0, 1.0, 0.0]},
    }
    plant = load_model(write(tmp_path, data))
    assert plant.kind == "lti" and plant.system.n_slow == 2 and plant.system.eps == 0.01
    # the design's x0 is given for the original x and mapped to [y; z]
    assert_allclose(plant.transform @ np.array([1.0, 2.0, 1.0, 0.0]), plant.design.x0)


def test_lti_kind_with_T(tmp_path):
    data = {"kind": "lti", "A": [[-1.0, 0.0], [0.0, -100.0]], "B": [[1.0], [1.0]], "T": [[1.0, 0.0]]}
    plant = load_model(write(tmp_path, data, ".toml"))
    assert plant.system.n_slow == 1
    assert_allclose(plant.system.eps, 0.01)


def test_model_to_dict_is_json_ready():
    d = model_to_dict(load_model("chow-kokotovic"))
    assert parse_model(json.loads(json.dumps(d))).system.eps == 0.01


LTI_T = {"kind": "lti", "A": [[-1.0, 0.0], [0.0, -100.0]], "B": [[1.0], [1.0]], "T": [[1.0, 0.0]]}


@pytest.mark.parametrize("suffix", [".json", ".toml"])
def test_names_are_read_and_stored(tmp_path, suffix):
    data = {**LTI_T, "state_names": ["theta", "current"], "input_names": ["voltage"], "slow_names": ["angle"]}
    plant = load_model(write(tmp_path, data, suffix))
    assert plant.state_names == ("theta", "current") and plant.input_names == ("voltage",)
    assert plant.names == {"states": ["theta", "current"], "inputs": ["voltage"], "slow": ["angle"]}
    assert plant.with_eps(0.1).names == plant.names


def test_default_names_and_sp_slow_names(tmp_path):
    assert load_model(write(tmp_path, LTI_T)).names == {"states": ["x1", "x2"], "inputs": ["u1"], "slow": ["y1"]}
    assert not load_model("chow-kokotovic").has_names
    sp = {**CK, "state_names": ["y_a", "y_b", "z_a", "z_b"], "input_names": ["u"]}
    plant = parse_model(sp, source="ck.json")
    assert plant.names["slow"] == ["y_a", "y_b"]  # the first r states of an SP plant are its slow states
    again = parse_model(json.loads(json.dumps(model_to_dict(plant))))
    assert again.state_names == plant.state_names and again.input_names == ("u",)


@pytest.mark.parametrize(
    "extra, needle",
    [
        ({"state_names": "theta"}, "plant.json: state_names must be a list of 2 strings, one per state; found str"),
        ({"state_names": ["theta"]}, "plant.json: state_names has 1 name(s); expected 2, one per state"),
        ({"input_names": ["a", "b"]}, "plant.json: input_names has 2 name(s); expected 1, one per input"),
        ({"state_names": ["theta", 3]}, "plant.json: state_names[1] must be a non-empty string; found int"),
        ({"slow_names": [""]}, "plant.json: slow_names[0] must be a non-empty string; found ''"),
        ({"slow_names": ["a", "b"]}, "plant.json: slow_names has 2 name(s); expected 1, one per slow state"),
    ],
)
def test_bad_names_one_line(tmp_path, extra, needle):
    with pytest.raises(ModelFileError) as info:
        load_model(write(tmp_path, {**LTI_T, **extra}))
    message = str(info.value)
    assert message.startswith(str(tmp_path)) and needle in message and "\n" not in message


def test_slow_names_need_T_and_an_lti_file(tmp_path):
    data = {k: v for k, v in LTI_T.items() if k != "T"} | {"n_slow": 1, "slow_names": ["angle"]}
    with pytest.raises(ModelFileError, match="slow_names needs T"):
        load_model(write(tmp_path, data))
    with pytest.raises(ModelFileError, match=r"unknown key\(s\) \['slow_names'\]"):
        parse_model({**CK, "slow_names": ["a", "b"]}, source="ck.json")


GAP_3 = {"kind": "lti", "A": [[-1.0, 0.0], [0.0, -3.0]], "B": [[1.0], [1.0]], "n_slow": 1}  # |l2| / |l1| = 3


def test_min_gap_from_the_file_and_load_model(tmp_path):
    assert load_model(write(tmp_path, GAP_3)).decomposition.gap == pytest.approx(3.0)  # decompose's default, 2
    strict = write(tmp_path, {**GAP_3, "min_gap": 5})
    with pytest.raises(ModelFileError, match=r"plant\.json: no eigenvalue gap at n_slow = 1.*need >= min_gap = 5"):
        load_model(strict)
    assert load_model(strict, min_gap=2.5).system.n_slow == 1  # the argument overrides the file
    with pytest.raises(ModelFileError, match="need >= min_gap = 4"):
        load_model(write(tmp_path, GAP_3, ".toml"), min_gap=4)


def test_min_gap_is_passed_to_decompose_with_T(monkeypatch):
    import sptoolbox.models._files as files

    seen = []
    real = files.decompose

    def spy(*args, **kwargs):
        seen.append(kwargs.get("min_gap"))
        return real(*args, **kwargs)

    monkeypatch.setattr(files, "decompose", spy)
    parse_model({**LTI_T, "min_gap": 7.5})
    parse_model({**LTI_T, "min_gap": 7.5}, min_gap=1.5)
    parse_model(LTI_T)
    assert seen == [7.5, 1.5, None]  # None: not passed, decompose keeps its own default


@pytest.mark.parametrize("value, needle", [(0, "min_gap must be a finite number > 0; found 0"),
                                           (-1.0, "found -1.0"), ("2", "min_gap must be a number > 0; found '2'"),
                                           (True, "found True of type bool"), (float("nan"), "found nan")])
def test_bad_min_gap_one_line(value, needle):
    with pytest.raises(ModelFileError) as info:
        parse_model({**GAP_3, "min_gap": value}, source="gap.json")
    assert str(info.value).startswith("gap.json: ") and needle in str(info.value) and "\n" not in str(info.value)


def test_min_gap_refused_without_a_split():
    with pytest.raises(ModelFileError, match="builtin:chow-kokotovic: min_gap applies to kind 'lti' files"):
        load_model("chow-kokotovic", min_gap=3)
    with pytest.raises(ModelFileError, match=r"unknown key\(s\) \['min_gap'\]"):
        parse_model({**CK, "min_gap": 3}, source="ck.json")
    with pytest.raises(ModelFileError, match="min_gap applies to kind 'lti'"):
        load_model("network25", min_gap=3)


def test_load_model_refuses_what_is_not_a_path():
    import control as ct

    with pytest.raises(ModelFileError, match=r"^load_model takes a built-in name or a model-file path; found a "
                       r"StateSpace .*decompose"):
        load_model(ct.ss(-1.0, 1.0, 1.0, 0.0))
