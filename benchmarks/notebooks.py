"""The teaching notebooks run as scripts in quick mode (target: <= 30 s each, docs/teaching.md).

One case per notebook. The *simulate* phase is the notebook run as a script in a fresh interpreter with
``SPTOOLBOX_QUICK=1``: ``app.run()``, which is all that ``python FILE`` does, interpreter start and imports
included; it prints the notebook's main gain as JSON, which the *learn* phase only reads. ``rel_error`` is that
gain against its model-based reference (notebooks 1 and 4 display Kbar itself: 0 by construction). No certify
phase.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ._harness import Problem, case

__all__ = ["notebook_problem"]

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "examples" / "notebooks"
# The gain each notebook computes at its default settings (an expression on app.run()'s definitions), and its
# reference gain (an expression on the same definitions: model-based, not learned).
_GAINS = {
    "01_time_scales": ("defs['Kbar']", "defs['Kbar']", "Kbar (the notebook displays it)"),
    "02_algorithm1": ("defs['outcome']['K']", "defs['Kbar']", "Kbar; the gain learned at the default settings"),
    "03_gap": ("min(defs['result'].rows, key=lambda r: r['eps'])['K_learned']",
               "min(defs['result'].rows, key=lambda r: r['eps'])['Kbar']",
               "Kbar; the gain learned at the smallest eps of the sweep"),
    "04_certificates": ("defs['K']", "defs['K']", "the certified gain itself (scale 1 x Kbar)"),
    "05_networks": ("defs['run'].learner.K_", "defs['run'].reference_K",
                    "each cluster's decoupled Kbar^alpha; the decentralized learned gain"),
}
_SCRIPT = """
import json, runpy, sys, warnings
import numpy as np
warnings.simplefilter("ignore")
app = runpy.run_path(sys.argv[1])["app"]
_, defs = app.run()
print(json.dumps({"K": np.asarray(%s, dtype=float).tolist(), "ref": np.asarray(%s, dtype=float).tolist()}))
"""


@dataclass
class _Gain:
    """What the harness reads from a learner, taken from the notebook's own output."""

    K_: np.ndarray
    n_samples_: int = 0
    unknowns_: int = 0
    n_iter_: int = 0
    converged_: bool = True


def notebook_problem(name: str) -> Problem:
    """Run ``examples/notebooks/<name>.py`` as a script in quick mode; its main gain against its reference."""
    path = NOTEBOOKS / f"{name}.py"
    gain, ref, what = _GAINS[name]
    env = dict(os.environ, SPTOOLBOX_QUICK="1", MPLBACKEND="Agg")
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)

    def run_script() -> dict[str, Any]:
        proc = subprocess.run([sys.executable, "-c", _SCRIPT % (gain, ref), str(path)], env=env,
                              capture_output=True, text=True, timeout=600)
        if proc.returncode != 0:
            raise RuntimeError(f"{path.name} failed: {proc.stderr.strip().splitlines()[-1:]}")
        out = json.loads(proc.stdout.strip().splitlines()[-1])
        # The reference is the notebook's own model-based gain, known once it ran (read after the phases).
        problem.reference_K = np.asarray(out["ref"])
        return out

    def read(out: dict[str, Any]) -> _Gain:
        return _Gain(K_=np.asarray(out["K"]))

    problem = Problem(simulate=run_script, learn=read, reference_K=np.full((1, 1), np.nan),
                      description=f"notebook {name} as a script in quick mode (python {path.name})",
                      reference=what, notes=["simulate_s = the whole script: interpreter start, imports, every "
                                             "cell at the sliders' defaults"])
    return problem


def _register(name: str) -> None:
    @case(f"notebook_{name}")
    def build(quick: bool) -> Problem:
        return notebook_problem(name)

    build.__doc__ = f"examples/notebooks/{name}.py as a script in quick mode."


for _name in _GAINS:
    _register(_name)
