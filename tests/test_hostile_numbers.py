"""Numbers that are not numbers, or not floats: one-line errors, exit status 2 (a campaign found tracebacks).

An integer literal beyond every float (1 followed by 400 zeros) in a matrix, eps, a scalar Q, x0 or a gain file;
booleans where numbers belong (``true`` is not 1); qsize's q range and learning error beyond what the solves
survive.
"""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from sptoolbox.cli import main
from sptoolbox.models import CATALOGUE

BIG = "1" + "0" * 400


def _model(tmp_path, name, mutate):
    data = copy.deepcopy(CATALOGUE["chow-kokotovic"])
    mutate(data)
    path = tmp_path / name
    path.write_text(json.dumps(data).replace('"__BIG__"', BIG))
    return path


@pytest.mark.parametrize(("name", "mutate", "message"), [
    ("bigA.json", lambda d: d["A11"][0].__setitem__(0, "__BIG__"),
     "A11 has an entry too large for a floating-point number"),
    ("bigeps.json", lambda d: d.__setitem__("eps", "__BIG__"), "eps must be a finite number > 0; found an integer "
     "too large for a float"),
    ("bigQ.json", lambda d: d["design"].__setitem__("Q", "__BIG__"), "Q is too large for a floating-point number"),
    ("bigx0.json", lambda d: d["design"].__setitem__("x0", ["__BIG__", 0, 0, 0]),
     "x0 has an entry too large for a floating-point number"),
    ("boolA.json", lambda d: d["A11"][0].__setitem__(0, True), "A11 must be a numeric matrix; found the boolean True"),
    ("boolQ.json", lambda d: d["design"].__setitem__("Q", True), "Q must be a number or a matrix; found True"),
])
def test_model_files(capsys, tmp_path, name, mutate, message):
    path = _model(tmp_path, name, mutate)
    assert main(["reference", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {path}: ") and message in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(("text", "message"), [
    ('{"K": [[' + BIG + ', 1.0]]}', "K has an entry too large for a floating-point number"),
    ('{"K": [[true, 1.0]]}', "K must be a numeric matrix; found the boolean True in it (write 1 or 0)"),
    ('{"K": [["3.1", 2.0]]}', "K must be a numeric matrix; found the string '3.1' in it"),
])
def test_gain_files(capsys, tmp_path, text, message):
    gain = tmp_path / "K.json"
    gain.write_text(text)
    assert main(["certify", "chow-kokotovic", "--gain", str(gain)]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(("argv", "message"), [
    (["--q-max", "1e200"], "--q-max 1e+200: at most 1e+12"),
    (["--learning-error", "1e200"], "--learning-error must be 'exact-slow' or a number in [0, 1e+12]"),
])
def test_qsize_ranges(capsys, argv, message):
    assert main(["qsize", "chow-kokotovic", *argv]) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize(("arrays", "message"), [
    ({"interval": np.array(True)}, "array 'interval' holds booleans; expected real numbers"),
    ({"interval": np.array("0.01")}, "array 'interval' holds strings"),
    ({"u": np.zeros((5, 1), dtype=complex)}, "array 'u' holds complex numbers"),
    ({"y": np.ones((5, 2)) + 1j}, "array 'y' holds complex numbers"),
])
def test_npz_records_hold_real_numbers_only(tmp_path, arrays, message):
    from sptoolbox.errors import DataError
    from sptoolbox.sim import Trajectory

    base = {"t": np.arange(5) * 0.01, "u": np.zeros((5, 1)), "y": np.ones((5, 2))}
    path = tmp_path / "d.npz"
    np.savez(path, **{**base, **arrays})
    with pytest.raises(DataError, match=message):
        Trajectory.load(path)


def test_gap_eps_list_refuses_an_empty_item(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["gap", "chow-kokotovic", "--eps", "0.1,,0.2"])
    assert exc.value.code == 2 and "an empty item in '0.1,,0.2'" in capsys.readouterr().err


def test_an_initial_state_whose_cost_would_overflow_is_refused(capsys, tmp_path):
    # Before: x0 = 1e200 gave J = "inf" (read as "does not stabilize") or "nan"
    path = _model(tmp_path, "bigx0f.json", lambda d: d["design"].__setitem__("x0", [1e200, 0, 0, 0]))
    assert main(["reference", str(path)]) == 2
    err = capsys.readouterr().err
    assert "x0 entries must be at most 1e+100 in size (found 1e+200)" in err and len(err.strip().splitlines()) == 1
    from sptoolbox.errors import ModelError
    from sptoolbox.models import load_model
    from sptoolbox.reference import slow_gain_cost

    plant = load_model("chow-kokotovic")
    with pytest.raises(ModelError, match="x0 is too large for the cost"):
        slow_gain_cost(plant.system, [[3.16, 2.0]], np.eye(2), np.eye(1), x0=[1e200, 0, 0, 0])


@pytest.mark.parametrize("k0", [[1e30, 0.0], [1e154, 0.0], [1e17, 1e17], [1e154, 1e150]])
def test_a_huge_initial_gain_is_undecidable_not_destabilizing(capsys, tmp_path, k0):
    # The slow loop As - Bs K0 is stable (eigenvalues near -1.163 or -0.396 beside one near -k0), but its round-off
    # error bound exceeds them. It was refused as "does not stabilize (max Re eig -1.163) (... on the imaginary
    # axis (-1.163))", and with [1e17, 1e17], whose slow eigenvalue computes as 0, as "on the imaginary axis (0)".
    def huge(data):
        data["design"]["K0"] = [k0]

    path = _model(tmp_path, "k0.json", huge)
    assert main(["learn", str(path), "--samples", "300"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: cannot decide whether K0 stabilizes the slow model (As, Bs): 1 eigenvalue(s) (")
    assert "within round-off of the imaginary axis (error bound" in err
    if k0[1] == 0.0:
        assert "1 eigenvalue(s) (-1.163) within round-off" in err
    assert "does not stabilize" not in err and len(err.splitlines()) == 1


def test_complex_and_boolean_gains_are_refused_in_files_and_in_python(capsys, tmp_path):
    # (a complex .npz gain was certified STABLE after numpy dropped its imaginary part with a warning)
    from sptoolbox.certify import certify
    from sptoolbox.errors import ModelError
    from sptoolbox.models import load_model

    np.savez(tmp_path / "k.npz", K=np.array([[1 + 1j, 2.0]]))
    assert main(["certify", "chow-kokotovic", "--gain", str(tmp_path / "k.npz")]) == 2
    err = capsys.readouterr().err
    assert err == f"error: {tmp_path / 'k.npz'}: K must be a real matrix; found the complex number (1+1j) in it\n"
    plant = load_model("chow-kokotovic")
    with pytest.raises(ModelError, match="found the complex number"):
        certify(plant, np.array([[1 + 1j, 1.0]]))
    with pytest.raises(ModelError, match="found the boolean True"):
        certify(plant, np.array([[True, False]]))


@pytest.mark.parametrize("suffix", [".json", ".toml"])
def test_an_integer_of_5000_digits_is_refused_naming_the_file(capsys, tmp_path, suffix):
    # (Python's own limit on integer literals surfaced as a bare ValueError without the file name)
    path = tmp_path / f"m{suffix}"
    digits = "1" + "0" * 5000
    path.write_text(f'{{"kind": "singularly_perturbed", "eps": {digits}}}' if suffix == ".json"
                    else f'kind = "singularly_perturbed"\neps = {digits}\n')
    assert main(["reference", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {path}: cannot read a number in it (Exceeds the limit (4300 digits)")
    assert len(err.splitlines()) == 1


def test_a_null_entry_is_named_as_null(capsys, tmp_path):
    # (it was "non-finite entry (NaN or inf)": numpy reads None as NaN)
    def null(data):
        data["A11"][0][1] = None

    path = _model(tmp_path, "null.json", null)
    assert main(["reference", str(path)]) == 2
    assert "A11 must be a numeric matrix; found null (an empty entry) in it" in capsys.readouterr().err


@pytest.mark.parametrize("array", [np.array([["2020-01-01", "2020-01-02"]], dtype="datetime64[D]"),
                                   np.array([[1, 2]], dtype="timedelta64[s]"),
                                   np.zeros((1, 2), dtype=[("a", float)])])
def test_gains_of_dates_durations_or_records_are_refused(capsys, tmp_path, array):
    np.savez(tmp_path / "k.npz", K=array)
    assert main(["certify", "chow-kokotovic", "--gain", str(tmp_path / "k.npz")]) == 2
    assert "K must be a numeric matrix; found an array of dtype" in capsys.readouterr().err


@pytest.mark.parametrize("damage", ["truncated", "corrupt"])
def test_damaged_npz_files_are_one_line(capsys, tmp_path, damage):
    # (zipfile.BadZipFile and zlib.error were tracebacks for gain files; zlib.error for data files too)
    np.savez_compressed(tmp_path / "k.npz", K=np.array([[3.16228, 1.9962]]))
    raw = (tmp_path / "k.npz").read_bytes()
    bad = tmp_path / "bad.npz"
    bad.write_bytes(raw[:100] if damage == "truncated" else raw[:40] + bytes(20) + raw[60:])
    assert main(["certify", "chow-kokotovic", "--gain", str(bad)]) == 2
    assert capsys.readouterr().err.startswith(f"error: {bad}: cannot read the .npz file (")
    assert main(["learn", "chow-kokotovic", "--data", str(bad)]) == 2
    assert capsys.readouterr().err.startswith(f"error: cannot read {bad} as an NPZ archive: ")
