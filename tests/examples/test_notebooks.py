"""The teaching notebooks (examples/notebooks, marimo): each runs as a script, computes what its text says, and the
claims of its "Try" list hold.

The notebooks need marimo (test and teach extras). Run as scripts they take the quick settings
(``SPTOOLBOX_QUICK=1``); their time against the 30 s target is measured by the ``notebooks_quick`` benchmark, not
here. In-process, ``app.run()`` returns every cell's definitions at the sliders' default values.
"""

from __future__ import annotations

import os
import runpy
import subprocess
import sys
import warnings
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("marimo", reason="the notebooks need marimo (pip install 'sptoolbox[teach]')")

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOKS = sorted((ROOT / "examples" / "notebooks").glob("[0-9]*.py"))


def _defs(name: str) -> dict:
    (path,) = [p for p in NOTEBOOKS if p.stem.startswith(name)]
    app = runpy.run_path(str(path))["app"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, defs = app.run()
    return defs


def test_there_are_five_notebooks_and_the_package_ships_the_same_files():
    from sptoolbox.report import notebooks

    assert [p.stem for p in NOTEBOOKS] == ["01_time_scales", "02_algorithm1", "03_gap", "04_certificates",
                                           "05_networks"]
    assert [nb.name for nb in notebooks()] == [p.stem for p in NOTEBOOKS]
    assert all(nb.path.read_bytes() == p.read_bytes() for nb, p in zip(notebooks(), NOTEBOOKS, strict=True))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs_as_a_script_in_quick_mode(path, tmp_path):
    env = dict(os.environ, SPTOOLBOX_QUICK="1", MPLBACKEND="Agg")
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    proc = subprocess.run([sys.executable, str(path)], cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, f"{path.name} failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-4000:]}"
    assert list(tmp_path.iterdir()) == []  # a notebook writes nothing where it is run
    assert len(proc.stdout.strip().splitlines()) == 1  # but says in one line what it computed


def test_time_scales_notebook_shows_the_split_and_an_O_eps_slow_gap():
    d = _defs("01")
    assert np.max(d["eig_fast"].real) == pytest.approx(-46.5, rel=1e-6)  # A22 / eps at eps = 0.01
    assert 0 < d["slow_gap"] < 0.2  # |y - y_s| of the full plant against the reduced model, from x0 = [1, 2, 1, 0]
    # the full loop's slow eigenvalues sit next to the reduced loop's (-0.537 vs -0.535, -7.31 vs -6.88: an
    # O(eps |lambda|^2) shift), the fast ones next to A22 / eps
    slow_full = sorted(d["eig_full"], key=lambda z: -z.real)[: len(d["eig_slow"])]
    np.testing.assert_allclose(sorted(np.real(slow_full)), sorted(np.real(d["eig_slow"])), rtol=0.1)


def test_algorithm1_notebook_defaults_are_accurate():
    d = _defs("02")
    assert d["outcome"]["class"] == "accurate"
    assert d["outcome"]["K_rel"] < d["floor"].tolerance
    assert "accurate" in d["gain_text"].text


def test_gap_notebook_slopes_are_about_one_and_the_composite_about_two():
    slopes = _defs("03")["result"].slopes  # eps from 1e-4 to 1e-2
    assert 0.8 <= slopes["K_learned"].slope <= 1.25
    assert 0.95 <= slopes["K_exact_slow"].slope <= 1.05
    assert 0.9 <= slopes["J_slow_on_full"].slope <= 1.05
    composite = slopes["J_composite"]
    assert 1.8 <= composite.slope <= 2.1 and composite.ci_low < 2 < composite.ci_high


def test_try_gap_rates_bend_at_large_eps():
    from sptoolbox.models import load_model
    from sptoolbox.study import eps_sweep

    wide = eps_sweep(load_model("chow-kokotovic"), list(np.geomspace(1e-4, 0.1, 5)), seeds=0).slopes["J_composite"]
    assert 1.4 <= wide.slope <= 1.8 and wide.ci_high - wide.ci_low > 0.5  # "about 1.6 and its interval widens"


def test_certificates_notebook_finds_eps_star_one_third_and_the_q_range():
    d = _defs("04")
    cert = d["certificate"]
    assert cert.stable and cert.eps_star == pytest.approx(1 / 3, rel=1e-6)  # the 1 + 1 plant at eps = 0.1
    assert 0.3 <= cert.eps_bar_result.value <= cert.eps_star
    assert d["sizing"].q_low == pytest.approx(0.01) and d["sizing"].q_high == pytest.approx(616.65, rel=1e-3)


def test_networks_notebook_decentral_design_stabilizes():
    d = _defs("05")
    assert d["failure"] is None and d["run"].stable and d["run"].K_rel_gap < 0.1


@pytest.mark.parametrize(("learner", "n", "coupling", "expected"), [
    ("central", 500, 0.048, "ok"), ("central", 200, 0.048, "RankError"),
    ("decentral", 2000, 0.4, "ConvergenceError"), ("decentral", 1000, 0.4, "ok"),
])
def test_try_networks_record_and_coupling(learner, n, coupling, expected):
    from sptoolbox.errors import SptoolboxError
    from sptoolbox.experiment import LearningSettings, run_network_learning
    from sptoolbox.models import load_model

    plant = load_model("network25").with_eps(coupling)
    try:
        run = run_network_learning(plant, learner, LearningSettings(n_intervals=n, uncertainty_blocks=None))
        got = "ok"
    except SptoolboxError as exc:
        got = type(exc).__name__
    assert got == expected
    if got == "ok" and learner == "decentral":
        assert 0.25 <= run.K_rel_gap <= 0.4  # "a third away from the decoupled gain"


# --------------------------------------------------------------------------- the "Try" list of notebook 2
def _classify(eps=0.01, top=2.325, n=2000, discard=None, seed=0):
    from sptoolbox.experiment import LearningSettings
    from sptoolbox.models import load_model
    from sptoolbox.reference import slow_lqr
    from sptoolbox.study import atlas_floor, classify_run

    plant = load_model("chow-kokotovic").with_eps(eps)
    s, d = plant.system, plant.design
    settings = LearningSettings(n_intervals=n, band=(top / 10, top), seed=seed, discard=discard,
                                uncertainty_blocks=None)
    return classify_run(plant, settings, Kbar=slow_lqr(s, d.Q, d.R).K, tolerance=atlas_floor(plant).tolerance)


@pytest.mark.parametrize(("top", "low", "high"), [(10.0, 0.008, 0.02), (20.0, 0.07, 0.12), (50.0, 0.13, 0.22)])
def test_try_band_bias(top, low, high):
    out = _classify(top=top)
    assert out["class"] == "biased" and low <= out["K_rel"] <= high, out["K_rel"]


def test_try_the_bias_is_O_eps_omega():
    small = _classify(eps=0.001, top=20.0)
    assert small["class"] == "biased" and 0.0015 <= small["K_rel"] <= 0.004  # a quarter of a per cent
    assert _classify(eps=0.1, top=10.0)["class"] == "not_converged"


def test_try_short_record_and_boundary_layer():
    short = _classify(n=200)
    assert short["class"] == "biased" and 0.05 <= short["K_rel"] <= 0.08
    assert _classify(n=500)["class"] == "accurate"
    kept = _classify(n=100, discard=0.0)
    assert kept["class"] == "destabilizing" and kept["K_rel"] > 1.0  # 144 % off


def test_try_seeds_at_eps_0_1():
    counts = Counter(_classify(eps=0.1, seed=k)["class"] for k in range(20))
    assert counts["accurate"] == 19, counts
