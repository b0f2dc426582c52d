"""Model files (TOML/JSON), the catalogue, and their error messages (ARCHITECTURE "Contracts")."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from sptoolbox.errors import ModelFileError
from sptoolbox.models import CATALOGUE, Plant, load_model, model_to_dict, parse_model, save_model
from sptoolbox.models._files import dumps_toml
from tests.conftest import random_sp_system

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


@given(seed=st.integers(0, 2**32 - 1), eps=st.floats(1e-6, 0.5))
def test_toml_round_trip_random(tmp_path_factory, seed, eps):
    """Property: write/read of a random plant is lossless (repr-precision floats)."""
    rng = np.random.default_rng(seed)
    sp = random_sp_system(rng, 2, 2, 1, eps)
    from sptoolbox.models import Design

    plant = Plant(
        system=sp, design=Design.build(2, 4, 1, Q=rng.uniform(1, 5), x0=rng.normal(size=4)), name="r"
    )
    path = tmp_path_factory.mktemp("rt") / "r.toml"
    save_model(plant, path)
    back = load_model(path)
    assert_allclose(back.system.full().A, sp.full().A, rtol=0, atol=0)
    assert_allclose(back.design.x0, plant.design.x0, rtol=0, atol=0)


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


BAD_CASES = [
    ({**CK, "kind": "nonsense"}, r"unknown kind 'nonsense'"),
    ({k: v for k, v in CK.items() if k != "kind"}, r"missing key 'kind'"),
    ({k: v for k, v in CK.items() if k != "A22"}, r"missing key\(s\) \['A22'\]"),
    ({**CK, "A33": [[1.0]]}, r"unknown key\(s\) \['A33'\]"),
    ({**CK, "eps": "small"}, r"eps must be a number > 0; found 'small'"),
    ({**CK, "eps": -0.1}, r"eps must be a finite number > 0; found -0.1"),
    ({**CK, "A12": [[0.0], [0.345]]}, r"A12; expected \(2, 2\) but found \(2, 1\)"),
    ({**CK, "A22": [[0.465, 0.262], [0.0, -1.0]]}, r"Assumption 2 fails"),
    ({**CK, "design": {**CK["design"], "Q": [[1.0, 2.0], [0.0, 1.0]]}}, r"Q must be symmetric"),
    ({**CK, "design": {**CK["design"], "Q": [[-1.0, 0.0], [0.0, 1.0]]}}, r"Q must be positive semi-definite"),
    ({**CK, "design": {**CK["design"], "R": [[0.0]]}}, r"R must be positive definite"),
    ({**CK, "design": {**CK["design"], "x0": [1.0, 2.0]}}, r"x0; expected \(4,\) but found \(2,\)"),
    (
        {**CK, "design": {**CK["design"], "K0": [[1.0, 2.0, 3.0]]}},
        r"K0; expected \(1, 2\) but found \(1, 3\)",
    ),
    ({**CK, "design": {**CK["design"], "Qfull": 1.0}}, r"unknown design key\(s\) \['Qfull'\]"),
    ({**CK, "design": 3}, r"design must be a table"),
    (
        {"kind": "lti", "A": [[-1.0, 0.0], [0.0, -1.2]], "B": [[1.0], [1.0]], "n_slow": 1},
        r"no eigenvalue gap",
    ),
    ({"kind": "lti", "A": [[-1.0]], "B": [[1.0]]}, r"missing key|exactly one of n_slow"),
    (
        {"kind": "lti", "A": [[-1.0, 0.0], [0.0, -100.0]], "B": [[1.0], [1.0]], "n_slow": 1.5},
        r"n_slow must be an integer",
    ),
    ({"kind": "clustered_network"}, r"missing key\(s\) \['clusters', 'edges'\] for kind 'clustered_network'"),
]


@pytest.mark.parametrize("data, match", BAD_CASES)
def test_bad_model_files(tmp_path, data, match):
    path = write(tmp_path, data)
    with pytest.raises(ModelFileError, match=match) as info:
        load_model(path)
    assert str(info.value).startswith(path)
    assert "\n" not in str(info.value)


def test_nan_in_json(tmp_path):
    path = tmp_path / "p.json"
    path.write_text(json.dumps({**CK, "A11": [[float("nan"), 0.4], [0.0, 0.0]]}))
    with pytest.raises(ModelFileError, match=r"A11 has a non-finite entry"):
        load_model(path)


@pytest.mark.parametrize(
    "text, suffix, match",
    [
        ("", ".json", "the file is empty"),
        ('{"kind": "singularly_perturbed", ', ".json", "not valid JSON"),
        ("kind = \n", ".toml", "not valid TOML"),
        ("x", ".yaml", "unknown model-file extension '.yaml'"),
    ],
)
def test_unreadable_files(tmp_path, text, suffix, match):
    path = tmp_path / f"p{suffix}"
    path.write_text(text)
    with pytest.raises(ModelFileError, match=match):
        load_model(path)


def test_missing_file_lists_builtins():
    with pytest.raises(ModelFileError, match="no such file or built-in example.*chow-kokotovic"):
        load_model("does-not-exist.toml")


def test_model_to_dict_is_json_ready():
    d = model_to_dict(load_model("chow-kokotovic"))
    assert parse_model(json.loads(json.dumps(d))).system.eps == 0.01
