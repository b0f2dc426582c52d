"""Validation helpers shared by the model classes and the model-file reader.

The matrix and weight checks are the toolbox's one copy in :mod:`sptoolbox._core._matrices` (the learners use
them too), re-exported here; what only model files need (their top-level table, eps) is written here.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._core._checks import HURWITZ_RTOL as HURWITZ_RTOL
from .._core._checks import hurwitz_margin as hurwitz_margin
from .._core._checks import is_hurwitz as is_hurwitz
from .._core._matrices import as_matrix as as_matrix
from .._core._matrices import as_vector as as_vector
from .._core._matrices import check_shape as check_shape
from .._core._matrices import check_square as check_square
from .._core._matrices import first_text as first_text
from .._core._matrices import weight_matrix as weight_matrix
from ..errors import ModelError, ModelFileError


def check_model_table(
    data: dict[str, Any],
    source: str,
    kind: str,
    allowed: set[str],
    required: set[str],
    design_keys: tuple[str, ...],
) -> dict[str, Any]:
    """Top-level checks every model-file kind shares; returns the raw ``[design]`` table.

    Unknown keys, missing keys, non-string ``name``/``description`` and a ``design`` that is not a table each
    raise :class:`ModelFileError` with a message starting with ``source``.
    """
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ModelFileError(f"{source}: unknown key(s) {unknown} for kind {kind!r}; allowed: {sorted(allowed)}")
    missing = sorted(required - set(data))
    if missing:
        raise ModelFileError(f"{source}: missing key(s) {missing} for kind {kind!r}")
    for key in ("name", "description"):
        if key in data and not isinstance(data[key], str):
            raise ModelFileError(f"{source}: {key} must be a string; found {type(data[key]).__name__}")
    design_raw = data.get("design", {})
    if not isinstance(design_raw, dict):
        raise ModelFileError(f"{source}: design must be a table of {', '.join(design_keys)}")
    return design_raw


def check_names(value: Any, key: str, count: int, what: str, source: str) -> tuple[str, ...]:
    """A model file's ``state_names`` / ``input_names`` / ``slow_names``: a list of ``count`` non-empty strings.

    Parameters
    ----------
    value : object
        What the file holds under ``key``.
    key : str
        The key, for the message.
    count : int
        How many names the plant needs.
    what : str
        One name per what (``"state"``, ``"input"``, ``"slow state"``), for the message.
    source : str
        The file, for the message.

    Returns
    -------
    tuple of str

    Raises
    ------
    ModelFileError
        One line starting with ``source`` and naming ``key``.
    """
    if not isinstance(value, list | tuple):
        raise ModelFileError(
            f"{source}: {key} must be a list of {count} strings, one per {what}; found {type(value).__name__}"
        )
    if len(value) != count:
        raise ModelFileError(f"{source}: {key} has {len(value)} name(s); expected {count}, one per {what}")
    for i, name in enumerate(value):
        if not isinstance(name, str) or not name.strip():
            found = repr(name) if isinstance(name, str) else type(name).__name__
            raise ModelFileError(f"{source}: {key}[{i}] must be a non-empty string; found {found}")
    return tuple(value)


def check_eps(eps: Any) -> float:
    """Validate the singular-perturbation parameter: a finite number > 0."""
    if isinstance(eps, bool) or not isinstance(eps, int | float | np.floating | np.integer):
        raise ModelError(f"eps must be a number > 0; found {eps!r} of type {type(eps).__name__}")
    try:
        value = float(eps)
    except OverflowError:  # (an integer literal beyond every float)
        raise ModelError("eps must be a finite number > 0; found an integer too large for a float") from None
    if not np.isfinite(value) or value <= 0:
        raise ModelError(f"eps must be a finite number > 0; found {value}")
    return value


def check_sp_eps(eps: Any) -> float:
    """:func:`check_eps` for a singularly perturbed plant, whose full model is computed at eps: at least
    :data:`EPS_MIN` (a network's coupling eps has no such floor: it is not stiff)."""
    value = check_eps(eps)
    if value < EPS_MIN:
        raise ModelError(f"eps = {value:g} is below {EPS_MIN:g}: the fast block A22 / eps is then too stiff for double "
                         "precision (its modes are 1e10 times faster than the slow ones); use the reduced model "
                         "(eps -> 0) instead")
    return value


#: The smallest eps the full plant is computed at (below it A22 / eps is too stiff for double precision).
EPS_MIN = 1e-10
