"""Plant models: LTI and singularly perturbed systems, design weights, model files, catalogue."""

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
from ._lti import from_statespace as from_statespace
from ._sp import SingularlyPerturbedSystem as SingularlyPerturbedSystem

__all__ = [
    "CATALOGUE",
    "ChangDecoupling",
    "Design",
    "LTISystem",
    "Plant",
    "SPDecomposition",
    "SingularlyPerturbedSystem",
    "chang_decoupling",
    "decompose",
    "from_statespace",
    "load_model",
    "model_to_dict",
    "parse_model",
    "save_model",
]
