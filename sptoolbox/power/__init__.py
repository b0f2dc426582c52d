"""Power systems: swing-equation networks, coherent areas, ANDES import (docs/power.md).

ANDES (the optional extra ``power``) is imported only by :func:`from_andes` / :func:`linearize_andes`; the rest
needs numpy alone.
"""

from ._andes import ANDES_CASES as ANDES_CASES
from ._andes import INPUT_KINDS as INPUT_KINDS
from ._andes import MACHINE_MODELS as MACHINE_MODELS
from ._andes import AndesLinearization as AndesLinearization
from ._andes import linearize_andes as linearize_andes
from ._areas import PowerAreas as PowerAreas
from ._areas import back_projection as back_projection
from ._areas import coherent_areas as coherent_areas
from ._areas import coi_map as coi_map
from ._plant import PowerPlant as PowerPlant
from ._plant import area_plant as area_plant
from ._plant import from_andes as from_andes
from ._plant import initial_area_gain as initial_area_gain
from ._swing import SwingNetwork as SwingNetwork

__all__ = [
    "ANDES_CASES",
    "INPUT_KINDS",
    "MACHINE_MODELS",
    "AndesLinearization",
    "PowerAreas",
    "PowerPlant",
    "SwingNetwork",
    "area_plant",
    "back_projection",
    "coherent_areas",
    "coi_map",
    "from_andes",
    "initial_area_gain",
    "linearize_andes",
]
