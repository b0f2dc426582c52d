"""The classical-machine power-system plants in examples/plants/ regenerate, load and keep their properties.

Each make_*.py runs in a fresh interpreter writing to a temporary folder; the output must equal the committed
model file, load with sptoolbox, have one zero (common-rotation) eigenvalue, lightly damped swing modes, and a K0
that stabilizes the full plant.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sptoolbox.models import load_model

PLANTS = Path(__file__).resolve().parents[2] / "examples" / "plants"
CASES = [("make_kundur.py", "kundur_two_area.json", 4), ("make_three_area.py", "three_area.json", 6)]


@pytest.mark.parametrize("script, model, n_machines", CASES, ids=["kundur", "three_area"])
def test_plant_regenerates_and_loads(script, model, n_machines, tmp_path):
    out = tmp_path / model
    proc = subprocess.run([sys.executable, str(PLANTS / script), "--out", str(out)], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr[-3000:]
    new, committed = json.loads(out.read_text()), json.loads((PLANTS / model).read_text())
    for key in ("A", "B", "T"):
        np.testing.assert_allclose(new[key], committed[key], rtol=1e-9, atol=1e-12)
    assert new["design"] == committed["design"]
    for key in ("state_names", "input_names", "slow_names"):  # in the model file itself, no sidecar
        assert new[key] == committed[key]
    assert sorted(p.name for p in tmp_path.iterdir()) == [model]

    A, B, T = (np.array(committed[k]) for k in ("A", "B", "T"))
    n = 2 * n_machines
    assert A.shape == (n, n) and B.shape == (n, n_machines) and T.shape == (n_machines, n)
    lam = np.linalg.eigvals(A)
    assert np.sum(np.abs(lam) < 1e-8) == 1                       # the common rotation
    swing = lam[np.abs(lam.imag) > 1e-6]
    zeta = -swing.real / np.abs(swing)
    assert np.all((zeta > 0.005) & (zeta < 0.1))                  # lightly damped swing modes
    K0 = np.array(committed["design"]["K0"])
    assert np.max(np.linalg.eigvals(A - B @ K0 @ T).real) < -0.05

    plant = load_model(PLANTS / model)
    assert plant.system.n_slow == n_machines
    names = plant.names
    assert all(n.startswith("delta_") for n in names["states"][:n_machines])
    assert all(n.startswith("omega_") for n in names["states"][n_machines:])
    assert all(n.startswith("Pm_") for n in names["inputs"]) and len(names["inputs"]) == n_machines
    assert all("COI" in n for n in names["slow"]) and len(names["slow"]) == n_machines
    assert 0.3 < plant.decomposition.eps_estimate < 0.7           # a weak time-scale separation
