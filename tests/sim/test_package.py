"""Package-level checks of sptoolbox.sim: public names, doctests, and import cost."""

from __future__ import annotations

import doctest
import importlib
import subprocess
import sys

import pytest

import sptoolbox.sim

# The modules are reached through importlib (module names are private; the package re-exports the API).
MODULES = ["sptoolbox.sim._trajectory", "sptoolbox.sim._exploration", "sptoolbox.sim._simulate"]


@pytest.mark.parametrize("name", MODULES)
def test_doctests(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0
    assert result.failed == 0


def test_public_names():
    assert sorted(sptoolbox.sim.__all__) == [
        "ExcitationWarning",
        "SumOfSinusoids",
        "Trajectory",
        "default_band",
        "design_exploration",
        "simulate",
    ]
    for name in sptoolbox.sim.__all__:
        assert getattr(sptoolbox.sim, name).__module__.startswith("sptoolbox.")


def test_python_control_is_imported_lazily():
    # python-control is imported only when a control.StateSpace is simulated (it takes ~1 s to import).
    code = "import sys, sptoolbox.sim, sptoolbox.trajectory; sys.exit('control' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0


def test_trajectory_imports_no_model_or_simulator():
    # Trajectory is pure numpy: its module imports nothing of the toolbox but the errors and the low-level core
    # (its atomic write and time-grid check, below the models), so a measured record is
    # read without the model side (docs/learners.md#the-model-free-boundary); the learners do not import it at all.
    import grimp

    graph = grimp.build_graph("sptoolbox")
    assert graph.find_modules_directly_imported_by("sptoolbox.sim._trajectory") == {
        "sptoolbox.errors", "sptoolbox._core._io", "sptoolbox._core._checks", "sptoolbox._core._input"}
    code = (
        "import sys, sptoolbox.learn; "
        "sys.exit(any(m.startswith(('sptoolbox.models', 'sptoolbox.sim')) for m in sys.modules))"
    )
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0
