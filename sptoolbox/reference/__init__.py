"""Model-based references: AREs, costs on the full plant, composite control, first-order dK."""

from ._costs import closed_loop as closed_loop
from ._costs import cost_of_gain as cost_of_gain
from ._costs import slow_gain_cost as slow_gain_cost
from ._costs import slow_to_full_gain as slow_to_full_gain
from ._designs import CompositeSolution as CompositeSolution
from ._designs import GainPerturbation as GainPerturbation
from ._designs import composite_control as composite_control
from ._designs import full_lqr as full_lqr
from ._designs import gain_perturbation as gain_perturbation
from ._designs import slow_lqr as slow_lqr
from ._lqr import LQRSolution as LQRSolution
from ._lqr import lqr as lqr
from ._summary import ReferenceSummary as ReferenceSummary
from ._summary import reference_summary as reference_summary

__all__ = [
    "CompositeSolution",
    "GainPerturbation",
    "LQRSolution",
    "ReferenceSummary",
    "closed_loop",
    "composite_control",
    "cost_of_gain",
    "full_lqr",
    "gain_perturbation",
    "lqr",
    "reference_summary",
    "slow_gain_cost",
    "slow_lqr",
    "slow_to_full_gain",
]
