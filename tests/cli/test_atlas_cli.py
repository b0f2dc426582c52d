"""`sptoolbox atlas SYSTEM`: the failure-mode map from the command line (text, --json, --out DIR), bad input."""

from __future__ import annotations

import json

import pytest

from sptoolbox.cli import atlas as atlas_cli
from sptoolbox.cli import main
from sptoolbox.study import DEFAULT_BAND_RATIOS, DEFAULT_RECORD_FRACTIONS

SMALL = ["--band-ratios", "0.05,1", "--intervals", "100,2000", "--seeds", "2"]
# The paper plant with a K0 that does not stabilize its slow model
BAD_K0 = """kind = "singularly_perturbed"
name = "bad-k0"
eps = 0.01
A11 = [[0.0, 1.0], [0.0, 0.0]]
A12 = [[0.0, 0.0], [1.0, 0.0]]
A21 = [[0.0, 0.0], [0.0, 0.0]]
A22 = [[-1.0, 0.0], [0.0, -1.0]]
B1 = [[0.0], [0.0]]
B2 = [[0.0], [1.0]]

[design]
Q = [[1.0, 0.0], [0.0, 1.0]]
R = [[1.0]]
K0 = [[0.0, 0.0]]
"""


def run(capsys, *argv):
    try:
        code = main(list(argv))
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def test_the_cli_grid_is_the_library_grid():
    assert atlas_cli.DEFAULT_BAND_RATIOS == DEFAULT_BAND_RATIOS
    assert atlas_cli.DEFAULT_RECORD_FRACTIONS == DEFAULT_RECORD_FRACTIONS


def test_json_and_out(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    out_dir = tmp_path / "atlas"
    code, out, err = run(capsys, "atlas", "chow-kokotovic", *SMALL, "--json", "--out", str(out_dir))
    assert code == 0, err
    d = json.loads(out)
    assert {"cells", "default_cell", "references", "tolerance", "band_ratios", "intervals", "seeds"} <= set(d)
    assert len(d["cells"]) == 4 and d["default_cell"]["class"] == "accurate"
    assert (out_dir / "atlas.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.loads((out_dir / "atlas.json").read_text())["cells"] == d["cells"]
    # Without --force the files are not overwritten, and nothing is computed first
    code, out, err = run(capsys, "atlas", "chow-kokotovic", *SMALL, "--out", str(out_dir))
    assert code == 2 and "exists" in err and "--force" in err and out == ""


def test_text(capsys):
    code, out, err = run(capsys, "atlas", "chow-kokotovic", *SMALL)
    assert code == 0, err
    assert out.startswith("sptoolbox atlas: chow-kokotovic, band tops 2 x record lengths 2 x seeds 2")
    assert "ok accurate, bias biased" in out and "twice the O(eps) gap" in out
    assert "default settings" in out and "band top 0.05 x fb, 2,000 intervals: accurate" in out
    assert "K(eps), exact slow model" in out


@pytest.mark.parametrize(("argv", "message"), [
    (["chow-kokotovic", "--band-ratios", "0.1,x"], "expected comma-separated numbers > 0"),
    (["chow-kokotovic", "--band-ratios", "0.1,-2"], "expected numbers > 0; got -2.0"),
    (["chow-kokotovic", "--band-ratios", "0.1,,0.2"], "empty value in '0.1,,0.2'"),
    (["chow-kokotovic", "--intervals", "100,1.5"], "expected comma-separated integers >= 1"),
    (["chow-kokotovic", "--intervals", "100,100"], "repeated value"),
    (["chow-kokotovic", "--seeds", "0"], "--seeds"),
    (["network25"], "network25 is a clustered network"),
    (["no-such-plant"], "no-such-plant"),
    (["BADK0"], "K0"),
])
def test_bad_input_exits_2(capsys, argv, message, tmp_path):
    if argv == ["BADK0"]:  # a plant the learner cannot start on: refused before the sweep, as learn refuses it
        path = tmp_path / "bad.toml"
        path.write_text(BAD_K0)
        argv = [str(path)]
    code, out, err = run(capsys, "atlas", *argv)
    assert code == 2 and out == ""
    assert err.startswith("error:") and len(err.strip().splitlines()) == 1 and message in err, err
