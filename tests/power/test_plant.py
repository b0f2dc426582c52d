"""Area plants: the model file a power import writes, read back by every command's loader."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from sptoolbox.errors import AssumptionError, ModelError, ModelFileError, WeakSeparationWarning
from sptoolbox.models import load_model, parse_model
from sptoolbox.power import area_plant, coherent_areas


def plant_of(net, areas=None):
    areas = areas if areas is not None else coherent_areas(net, 2)
    return area_plant(net.A, net.B, net, areas, delta_index=net.delta_index, omega_index=net.omega_index,
                      state_names=net.state_names, name="two-area")


def test_area_plant_file_round_trip(two_area, tmp_path):
    net = two_area()
    p = plant_of(net)
    assert p.B.shape == (8, 2) and p.T.shape == (4, 8) and p.K0.shape == (2, 4)
    assert np.max(np.linalg.eigvals(p.closed_loop(p.K0)).real) < 0
    # K0 is decentralized: area a's input reads area a's coordinates only.
    assert p.K0[0, 2:].tolist() == [0, 0] and p.K0[1, :2].tolist() == [0, 0]
    path = tmp_path / "g.json"
    path.write_text(json.dumps(p.to_dict()))
    plant = load_model(path)
    assert [a.machines for a in plant.areas] == [("G1", "G2"), ("G3", "G4")]
    assert [a.slow for a in plant.areas] == [(0, 1), (2, 3)] and [a.inputs for a in plant.areas] == [(0,), (1,)]
    assert plant.names["slow"][:2] == ["delta_coi area1", "omega_coi area1"]
    assert plant.system.eps < 0.2


def test_toml_round_trip(two_area, tmp_path):
    from sptoolbox.models._files import dumps_toml

    p = plant_of(two_area())
    path = tmp_path / "g.toml"
    path.write_text(dumps_toml(p.to_dict()))
    assert load_model(path).areas == load_model_from_dict(p.to_dict()).areas


def load_model_from_dict(data):
    return parse_model(data, source="<dict>")


def test_given_areas_and_an_area_without_inputs(two_area):
    net = two_area()
    with pytest.raises(ModelError, match="area 2 .* has no machine with an input"):
        area_plant(net.A, net.B[:, :2], net, ((0, 1), (2, 3)), delta_index=net.delta_index,
                   omega_index=net.omega_index, input_machines=[0, 1])


def test_no_stabilizing_initial_gain_names_the_modes(two_area):
    net = two_area()
    A = np.zeros((9, 9))
    A[:8, :8] = net.A
    A[8, 8] = 0.2  # an unstable mode the areas' inputs do not reach
    B = np.vstack([net.B, np.zeros((1, 4))])
    with pytest.raises(AssumptionError, match="0.2"):
        area_plant(A, B, net, ((0, 1), (2, 3)), delta_index=net.delta_index, omega_index=net.omega_index)


@pytest.mark.parametrize(
    ("areas", "match"),
    [
        ([{"slow": [0, 1], "inputs": [0]}], "each of the 4 slow states"),
        ([{"slow": [0, 1], "inputs": [0]}, {"slow": [2, 3], "inputs": [0]}], r"areas\[1\]: inputs index 0 is also"),
        ([{"slow": [0, 1], "inputs": [0]}, {"slow": [2, 3], "inputs": []}], "non-empty list"),
        ([{"slow": [0, 1], "inputs": [0]}, {"slow": [2, 3]}], "missing key 'inputs'"),
        ([{"slow": [0, 1], "inputs": [0], "colour": 1}, {"slow": [2, 3], "inputs": [1]}], "unknown key 'colour'"),
        ([{"slow": [0, 1.5], "inputs": [0]}, {"slow": [2, 3], "inputs": [1]}], "0-based integer"),
        ([{"name": "a", "slow": [0, 1], "inputs": [0]}, {"name": "a", "slow": [2, 3], "inputs": [1]}], "share a name"),
        ([{"slow": [0, 1], "inputs": [0], "machines": ["G1"]}, {"slow": [2, 3], "inputs": [1], "machines": ["G1"]}],
         "machine 'G1' is in areas"),
        ("area1", "non-empty list"),
        ([{"slow": [0, 1], "inputs": [0]}, {"slow": [2, 7], "inputs": [1]}],
         r"areas\[1\]: slow index 7 is out of range; expected 0 \.\. 3"),
        ([{"slow": [0, 1], "inputs": [0]}, {"slow": [1, 2, 3], "inputs": [1]}],
         r"areas\[1\]: slow index 1 is also in areas\[0\]"),
        ([{"slow": [0, 1], "inputs": [0]}, {"slow": [2, 3], "inputs": [5]}], r"areas\[1\]: inputs index 5 is out"),
    ],
)
def test_bad_areas_in_a_model_file(two_area, areas, match):
    data = plant_of(two_area()).to_dict()
    data["areas"] = areas
    with pytest.raises(ModelFileError, match=match):
        parse_model(data, source="g.json")


def test_areas_need_T(two_area):
    data = plant_of(two_area()).to_dict()
    del data["T"], data["slow_names"]
    data["n_slow"] = 4
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", WeakSeparationWarning)
        with pytest.raises(ModelFileError, match="areas needs T"):
            parse_model(data, source="g.json")


def test_area_power_rows_make_each_area_model_exact(two_area, tmp_path):
    """power_a = -sum_i (M_i A[omega_i] + D_i e_omega_i): T_a A is exactly a combination of T_a and power_a, with
    M_a omega_a' = u_a - w_a - D_a omega_a (D_i / M_i uniform in the area)."""
    net = two_area()
    p = plant_of(net)
    path = tmp_path / "g.json"
    path.write_text(json.dumps(p.to_dict()))
    plant = load_model(path)
    rows = p.area_power()
    assert rows.shape == (2, 8)
    for a, area in enumerate(plant.areas):
        assert area.power == tuple(rows[a])
        Ta = p.T[list(area.slow)]
        Z = np.vstack([Ta, rows[a]])
        coef, *_ = np.linalg.lstsq(Z.T, (Ta @ p.A).T, rcond=None)
        assert np.linalg.norm(Z.T @ coef - (Ta @ p.A).T) <= 1e-12 * np.linalg.norm(Ta @ p.A)
        M_a = net.M[list(p.area_machines[a])].sum()
        assert coef.T[1, 2] == pytest.approx(-1.0 / M_a, rel=1e-12)  # omega_a' = ... - w_a / M_a
        assert (Ta @ p.B)[1].tolist() == pytest.approx([1.0 / M_a if k == a else 0.0 for k in range(2)])
    # The machines' powers add up to zero over the grid for a lossless network: what one area exports, the other
    # imports (the angle columns of the two rows cancel).
    np.testing.assert_allclose(rows[:, p.delta_index].sum(axis=0), 0.0, atol=1e-12)


@pytest.mark.parametrize(
    ("power", "match"),
    [
        ([0.0] * 7, r"areas\[0\]: power must be a list of 8 finite numbers .* found 7 entries"),
        ([0.0] * 8, r"areas\[0\]: power is all zeros"),
        ([0.0] * 7 + [float("nan")], r"power must be a list of 8 finite numbers .* found 8 entries, one of them nan"),
        ([0.0] * 7 + [True], "one of them True"),
        ("w", r"found 'w'"),
    ],
)
def test_bad_power_row(two_area, power, match):
    data = plant_of(two_area()).to_dict()
    data["areas"][0]["power"] = power
    with pytest.raises(ModelFileError, match=match):
        parse_model(data, source="g.json")


def test_areas_without_power_still_read(two_area):
    data = plant_of(two_area()).to_dict()
    for a in data["areas"]:
        del a["power"]
    assert all(a.power is None for a in parse_model(data, source="g.json").areas)
