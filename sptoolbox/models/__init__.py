"""Plant models: LTI and singularly perturbed systems, design weights, model files, catalogue."""

from ._coherency import CoherencyResult as CoherencyResult
from ._coherency import identify_clusters as identify_clusters
from ._decompose import SPDecomposition as SPDecomposition
from ._decompose import decompose as decompose
from ._decoupling import ChangDecoupling as ChangDecoupling
from ._decoupling import chang_decoupling as chang_decoupling
from ._design import Design as Design
from ._design import Plant as Plant
from ._files import CATALOGUE as CATALOGUE
from ._files import load_model as load_model
from ._files import model_to_dict as model_to_dict
from ._files import parse_model as parse_model
from ._files import save_model as save_model
from ._lti import LTISystem as LTISystem
from ._lti import SparseLTISystem as SparseLTISystem
from ._lti import from_statespace as from_statespace
from ._network import DENSE_LIMIT as DENSE_LIMIT
from ._network import ClusteredNetwork as ClusteredNetwork
from ._network import NetworkDesign as NetworkDesign
from ._network import NetworkPlant as NetworkPlant
from ._network import network25 as network25
from ._network import network25_model as network25_model
from ._network import network_initial_state as network_initial_state
from ._network import network_to_dict as network_to_dict
from ._network import parse_network as parse_network
from ._sp import SingularlyPerturbedSystem as SingularlyPerturbedSystem

__all__ = [
    "CATALOGUE",
    "DENSE_LIMIT",
    "ChangDecoupling",
    "ClusteredNetwork",
    "CoherencyResult",
    "NetworkDesign",
    "NetworkPlant",
    "Design",
    "LTISystem",
    "Plant",
    "SPDecomposition",
    "SingularlyPerturbedSystem",
    "SparseLTISystem",
    "chang_decoupling",
    "decompose",
    "from_statespace",
    "identify_clusters",
    "network25",
    "network25_model",
    "network_initial_state",
    "network_to_dict",
    "parse_network",
    "load_model",
    "model_to_dict",
    "parse_model",
    "save_model",
]
