"""sptoolbox: reduced-dimensional RL control for singularly perturbed systems.

Model-free learners (full-state and slow-state ADP) beside model-based references (AREs,
slow/fast decomposition, composite control) so every learned gain can be judged against
ground truth. Implements Mukherjee, Bai & Chakrabortty, "Reduced-Dimensional Reinforcement
Learning Control using Singular Perturbation Approximations".

The public names below are imported lazily (PEP 562) so that ``import sptoolbox`` and the
``sptoolbox`` command start fast; ``from sptoolbox import X`` works as usual.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

_LAZY = {
    # models
    "LTISystem": "sptoolbox.models",
    "SingularlyPerturbedSystem": "sptoolbox.models",
    "SPDecomposition": "sptoolbox.models",
    "Design": "sptoolbox.models",
    "Plant": "sptoolbox.models",
    "decompose": "sptoolbox.models",
    "chang_decoupling": "sptoolbox.models",
    "load_model": "sptoolbox.models",
    "save_model": "sptoolbox.models",
    "parse_model": "sptoolbox.models",
    # references
    "lqr": "sptoolbox.reference",
    "LQRSolution": "sptoolbox.reference",
    "slow_lqr": "sptoolbox.reference",
    "full_lqr": "sptoolbox.reference",
    "composite_control": "sptoolbox.reference",
    "gain_perturbation": "sptoolbox.reference",
    "slow_gain_cost": "sptoolbox.reference",
    "cost_of_gain": "sptoolbox.reference",
    "reference_summary": "sptoolbox.reference",
    # output feedback (paper Section 4, Algorithm 2)
    "NeuroAdaptiveObserver": "sptoolbox.learn",
    "OutputFeedbackADP": "sptoolbox.learn",
    "kalman_observer_gain": "sptoolbox.learn",
    "ObserverSettings": "sptoolbox.experiment",
    "run_output_learning": "sptoolbox.experiment",
    # errors
    "SptoolboxError": "sptoolbox.errors",
    "ModelError": "sptoolbox.errors",
    "DataError": "sptoolbox.errors",
    "ConvergenceError": "sptoolbox.errors",
}

__all__ = sorted(_LAZY) + ["__version__"]


#: The subpackages, reachable as attributes (``sptoolbox.learn``) and imported on first use, as scipy's are.
_SUBPACKAGES = frozenset({"certify", "cli", "errors", "experiment", "learn", "models", "paper", "reference",
                          "report", "sim", "study"})


def __getattr__(name: str) -> Any:
    if name in _SUBPACKAGES:
        return importlib.import_module(f"{__name__}.{name}")
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'sptoolbox' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
