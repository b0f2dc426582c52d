"""Coordinates of `kind = "lti"` plants across commands, and bad input that must end in one line, exit 2."""

from __future__ import annotations

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sptoolbox.cli import main


def run(capsys, *argv):
    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse usage errors
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def lti_file(tmp_path):
    """The Section 7.1 plant written as a generic LTI plant in scrambled coordinates x = S [y; z]."""
    from sptoolbox.models import load_model

    sp = load_model("chow-kokotovic").system.full()
    rng = np.random.default_rng(7)
    S = np.eye(4) + 0.3 * rng.normal(size=(4, 4))
    A = S @ sp.A @ np.linalg.inv(S)
    B = S @ sp.B
    data = {"kind": "lti", "A": A.tolist(), "B": B.tolist(), "n_slow": 2,
            "design": {"Q": 10.0, "R": 1.0, "x0": [1.0, 2.0, 1.0, 0.0], "K0": [[1.0, 0.0]], "Q_full": 1.0}}
    path = tmp_path / "lti.json"
    path.write_text(json.dumps(data))
    return path


def test_lti_full_gains_are_in_original_coordinates(capsys, lti_file, tmp_path):
    code, out, err = run(capsys, "reference", str(lti_file), "--json")
    assert code == 0, err
    ref = json.loads(out)
    assert ref["state_coordinates"] == "x" and ref["x0"] == pytest.approx([1.0, 2.0, 1.0, 0.0])
    code, out, err = run(capsys, "learn", str(lti_file), "--learner", "full", "--json")
    assert code == 0, err
    learned = json.loads(out)
    # learn, reference and certify agree on the coordinates of a full-state gain: the original x
    assert_allclose(learned["reference"]["K"], ref["K_full"], rtol=1e-9)
    assert learned["gap"]["K_rel"] < 1e-4
    gain = tmp_path / "K.json"
    gain.write_text(json.dumps({"K": learned["K"]}))
    code, out, err = run(capsys, "certify", str(lti_file), "--gain", str(gain), "--json")
    assert code == 0, err
    assert json.loads(out)["J_on_full"] == pytest.approx(ref["J_full"], rel=1e-6)


def test_lti_learned_full_gain_is_certified_on_x(capsys):
    """`learn --learner full --certify` on a file with T: the certificate reads the learned gain on x, as it is."""
    from pathlib import Path

    kundur = Path(__file__).resolve().parents[2] / "examples" / "plants" / "kundur_two_area.json"
    code, out, err = run(capsys, "learn", str(kundur), "--learner", "full", "--certify", "--json")
    assert code == 0, err
    data = json.loads(out)
    cert = data["certificate"]
    assert cert["stable"] is True and cert["state_coordinates"] == "x"  # was unstable, inf: read on [y; z]
    assert_allclose(cert["K"], data["K"], rtol=1e-12)
    assert cert["J_on_full"] == pytest.approx(data["J_on_full"], rel=1e-9)
    assert data["reference"]["J_on_full"] == pytest.approx(4.22728, rel=1e-5)  # over x0 ~ N(0, I) in x


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["simulate", "network25", "--out", "n.csv"], "for a network use"),
        (["learn", "chow-kokotovic", "--samples", "100000000"], "would need about"),
        (["learn", "chow-kokotovic", "--discard", "1e9"], "would need about"),
        (["learn", "chow-kokotovic", "--samples", "0"], "expected a positive integer"),
        (["learn", "chow-kokotovic", "--band", "5,4"], "expected 0 < LO < HI"),
    ],
)
def test_bad_input_one_line_exit_2(capsys, tmp_path, monkeypatch, argv, needle):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert err.startswith("error: ") and err.count("\n") == 1 and needle in err


def test_certify_refuses_a_network(capsys, tmp_path):
    gain = tmp_path / "K.json"
    gain.write_text(json.dumps({"K": np.eye(5).tolist()}))
    code, _, err = run(capsys, "certify", "network25", "--gain", str(gain))
    assert code == 2 and "certificates are for SP plants" in err
