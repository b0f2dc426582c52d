"""Model-based references: AREs, costs on the full plant, composite control, first-order dK."""

from ._costs import closed_loop as closed_loop
from ._costs import cost_of_gain as cost_of_gain
from ._costs import lti_gain_cost as lti_gain_cost
from ._costs import slow_gain_cost as slow_gain_cost
from ._costs import slow_to_full_gain as slow_to_full_gain
from ._designs import CompositeSolution as CompositeSolution
from ._designs import GainPerturbation as GainPerturbation
from ._designs import composite_control as composite_control
from ._designs import full_lqr as full_lqr
from ._designs import gain_perturbation as gain_perturbation
from ._designs import low_frequency_gain as low_frequency_gain
from ._designs import low_frequency_slow_model as low_frequency_slow_model
from ._designs import slow_lqr as slow_lqr
from ._lqr import LQRSolution as LQRSolution
from ._lqr import lqr as lqr
from ._network import COST_LIMIT as COST_LIMIT
from ._network import CentralReference as CentralReference
from ._network import DecentralCost as DecentralCost
from ._network import DecentralReference as DecentralReference
from ._network import aggregate_slow_model as aggregate_slow_model
from ._network import block_diagonal as block_diagonal
from ._network import central_reference as central_reference
from ._network import closed_loop_eigenvalues as closed_loop_eigenvalues
from ._network import decentral_gain_cost as decentral_gain_cost
from ._network import decentral_reference as decentral_reference
from ._network import reduced_closed_loop as reduced_closed_loop
from ._network import reduced_gain_cost as reduced_gain_cost
from ._structured import STRUCTURED_LIMIT as STRUCTURED_LIMIT
from ._structured import StructuredOptimum as StructuredOptimum
from ._structured import best_decentral_gain as best_decentral_gain
from ._structured import best_reduced_gain as best_reduced_gain
from ._structured import reduced_gain_gradient as reduced_gain_gradient
from ._summary import MAX_FULL_STATES as MAX_FULL_STATES
from ._summary import ReferenceSummary as ReferenceSummary
from ._summary import network_reference_summary as network_reference_summary
from ._summary import reference_summary as reference_summary

__all__ = [
    "COST_LIMIT",
    "STRUCTURED_LIMIT",
    "CentralReference",
    "CompositeSolution",
    "DecentralCost",
    "DecentralReference",
    "GainPerturbation",
    "LQRSolution",
    "ReferenceSummary",
    "StructuredOptimum",
    "aggregate_slow_model",
    "best_decentral_gain",
    "best_reduced_gain",
    "block_diagonal",
    "central_reference",
    "closed_loop",
    "closed_loop_eigenvalues",
    "composite_control",
    "cost_of_gain",
    "decentral_gain_cost",
    "decentral_reference",
    "full_lqr",
    "lti_gain_cost",
    "MAX_FULL_STATES",
    "network_reference_summary",
    "gain_perturbation",
    "low_frequency_gain",
    "low_frequency_slow_model",
    "lqr",
    "reduced_closed_loop",
    "reduced_gain_cost",
    "reduced_gain_gradient",
    "reference_summary",
    "slow_gain_cost",
    "slow_lqr",
    "slow_to_full_gain",
]
