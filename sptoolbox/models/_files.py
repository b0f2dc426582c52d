"""Model files (TOML or JSON) and the catalogue of built-in plants.

Schema (docs/models.md#model-files)::

    kind = "singularly_perturbed"      # eps, A11, A12, A21, A22, B1, B2, optional C
    kind = "lti"                       # A, B, optional C, and n_slow or T (optional G, eps, min_gap, slow_names
                                       # with T)
    name = "..."                       # optional
    description = "..."                # optional
    state_names = [...]                # optional, one string per state; input_names: one per input
    [design]                           # optional: Q, R, x0, K0, Q_full, R_full, K0_full

Matrices are nested lists (rows); a scalar is accepted for a 1 x 1 matrix and, for
``Q``/``R``, as a multiple of the identity.
"""

from __future__ import annotations

import json
import math
import os
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from .._core._input import check_readable, loads_json, read_text
from .._core._io import write_atomic
from ..errors import ModelError, ModelFileError, SptoolboxError
from ._areas_file import check_areas
from ._checks import as_matrix, check_model_table, check_names
from ._decompose import decompose
from ._design import Design, Plant
from ._network import NetworkPlant, network25_model, network_to_dict, parse_network
from ._sp import SingularlyPerturbedSystem, check_eps

__all__ = ["load_model", "parse_model", "save_model", "model_to_dict", "dumps_toml", "CATALOGUE"]

_SP_KEYS = {"A11", "A12", "A21", "A22", "B1", "B2", "eps"}
_LTI_KEYS = {"A", "B"}
_COMMON = {"kind", "name", "description", "design", "C"}
_NAMES = {"state_names", "input_names"}
_OPTIONAL = {
    "singularly_perturbed": set(_NAMES),
    "lti": {"n_slow", "T", "G", "eps", "min_gap", "slow_names", "areas"} | _NAMES,
}

# Paper Section 7.1 (plant of Chow & Kokotovic 1976); Section 7.3 adds C.
_CHOW_KOKOTOVIC: dict[str, Any] = {
    "kind": "singularly_perturbed",
    "description": "Chow & Kokotovic (1976) plant, paper Section 7.1: 2 slow, 2 fast states, 1 input",
    "eps": 0.01,
    "A11": [[0.0, 0.4], [0.0, 0.0]],
    "A12": [[0.0, 0.0], [0.345, 0.0]],
    "A21": [[0.0, -0.524], [0.0, 0.0]],
    "A22": [[-0.465, 0.262], [0.0, -1.0]],
    "B1": [[1.0], [1.0]],
    "B2": [[1.0], [1.0]],
    # The paper does not publish its initial gain; K0 = [1, 0] stabilizes the slow model (As has a zero
    # eigenvalue, so K0 = 0 would not) and, as K0 T, the full plant for every eps tried (0.1 ... 1e-6).
    "design": {"Q": [[10.0, 0.0], [0.0, 10.0]], "R": [[1.0]], "x0": [1.0, 2.0, 1.0, 0.0], "K0": [[1.0, 0.0]]},
}

CATALOGUE: dict[str, dict[str, Any]] = {
    "chow-kokotovic": {**_CHOW_KOKOTOVIC, "name": "chow-kokotovic"},
    "chow-kokotovic-output": {
        **_CHOW_KOKOTOVIC,
        "name": "chow-kokotovic-output",
        "description": "Section 7.1 plant with output q = C x, C = [[1, 1, 0, 0], [0, 0, 1, 1]] (paper Section 7.3)",
        "C": [[1.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 1.0]],
    },
    "network25": network25_model(),
}


def _wrap(exc: SptoolboxError, where: str) -> ModelFileError:
    return ModelFileError(f"{where}: {exc}")


def parse_model(
    data: dict[str, Any], *, source: str = "<dict>", eps: float | None = None, min_gap: float | None = None
) -> Plant | NetworkPlant:
    """Build a :class:`Plant` from the dictionary form of a model file.

    Parameters
    ----------
    data : dict
        Parsed TOML/JSON content.
    source : str
        Used in error messages.
    eps : float, optional
        Replace the file's eps (explicit SP plants) or the eps used for scaling (LTI plants).
    min_gap : float, optional
        ``kind = "lti"`` only: replace the file's ``min_gap``, the smallest eigenvalue gap
        ``|lambda_(r+1)| / |lambda_r|`` :func:`~sptoolbox.models.decompose` accepts (its default when neither
        gives one). Refused for the other kinds, which have no split to check.

    Returns
    -------
    Plant or NetworkPlant
        A :class:`NetworkPlant` for ``kind = "clustered_network"``.

    Raises
    ------
    ModelFileError
        Missing, unknown or malformed keys; the message starts with ``source``.
    """
    if not isinstance(data, dict):
        raise ModelFileError(f"{source}: a model file must hold a table/object at the top level")
    kind = data.get("kind")
    if kind is None:
        raise ModelFileError(
            f"{source}: missing key 'kind'; expected one of 'singularly_perturbed', 'lti', 'clustered_network'"
        )
    if min_gap is not None and kind != "lti":
        raise ModelFileError(
            f"{source}: min_gap applies to kind 'lti' files (the eigenvalue gap of the slow/fast split of A); "
            f"this file is kind {kind!r}"
        )
    if kind == "clustered_network":
        return parse_network(data, source=source, eps=eps)
    if not isinstance(kind, str) or kind not in _OPTIONAL:
        raise ModelFileError(
            f"{source}: unknown kind {kind!r}; expected one of 'singularly_perturbed', 'lti', 'clustered_network'"
        )
    required = _SP_KEYS if kind == "singularly_perturbed" else _LTI_KEYS
    allowed = required | _COMMON | _OPTIONAL[kind]
    design_raw = check_model_table(data, source, kind, allowed, required, Design.KEYS)
    name = data.get("name") or Path(source).stem
    try:
        decomposition = None
        if kind == "singularly_perturbed":
            file_eps = check_eps(data["eps"])
            system = SingularlyPerturbedSystem(
                **{k: data[k] for k in ("A11", "A12", "A21", "A22", "B1", "B2")},
                eps=file_eps if eps is None else check_eps(eps),
                C=data.get("C"),
            )
            design = Design.build(system.n_slow, system.n_states, system.n_inputs, **design_raw)
        else:
            if ("n_slow" in data) == ("T" in data):
                raise ModelError("kind 'lti' needs exactly one of n_slow (an integer) or T (a matrix)")
            n_slow = data.get("n_slow")
            if n_slow is not None and (isinstance(n_slow, bool) or not isinstance(n_slow, int)):
                raise ModelError(f"n_slow must be an integer; found {n_slow!r}")
            scale_eps = eps if eps is not None else data.get("eps")
            gap = _min_gap(min_gap if min_gap is not None else data.get("min_gap"))
            decomposition = decompose(
                as_matrix(data["A"], "A"),
                as_matrix(data["B"], "B"),
                n_slow=n_slow,
                T=data.get("T"),
                G=data.get("G"),
                C=data.get("C"),
                eps=scale_eps,
                **gap,
            )
            system = decomposition.system
            design = _design_in_sp_coordinates(design_raw, decomposition, system)
    except ModelFileError:
        raise
    except SptoolboxError as exc:
        raise _wrap(exc, source) from None
    return Plant(
        system=system,
        design=design,
        name=name,
        kind=kind,
        decomposition=decomposition,
        source=source,
        description=data.get("description", ""),
        raw=dict(data),
        **_names(data, system, source),
        **_area_table(data, system, source),
    )


def _area_table(data: dict[str, Any], system: SingularlyPerturbedSystem, source: str) -> dict[str, Any]:
    """The optional ``areas`` of an LTI file (it needs ``T``: the areas' slow states are rows of T)."""
    if "areas" not in data:
        return {}
    if "T" not in data:
        raise ModelFileError(f"{source}: areas needs T: each area's slow states are rows of T")
    return {"areas": check_areas(data["areas"], n_slow=system.n_slow, n_inputs=system.n_inputs, source=source,
                                 n_states=system.n_states)}


def _names(data: dict[str, Any], system: SingularlyPerturbedSystem, source: str) -> dict[str, Any]:
    """The optional ``state_names``, ``input_names`` and ``slow_names`` of a model file, checked against the plant."""
    if "slow_names" in data and "T" not in data:
        raise ModelFileError(
            f"{source}: slow_names needs T: with n_slow the slow state y = T x is a basis sptoolbox chooses, so it "
            "has no names of yours (remove slow_names, or give T)"
        )
    sizes = {"state_names": (system.n_states, "state"), "input_names": (system.n_inputs, "input"),
             "slow_names": (system.n_slow, "slow state (row of T)")}
    return {key: check_names(data[key], key, *sizes[key], source) for key in sizes if key in data}


def _min_gap(value: Any) -> dict[str, float]:
    """``{"min_gap": value}`` for :func:`decompose` (checked: a finite number > 0), or ``{}`` for its default."""
    if value is None:
        return {}
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ModelError(f"min_gap must be a number > 0; found {value!r} of type {type(value).__name__}")
    if not math.isfinite(float(value)) or value <= 0:
        raise ModelError(f"min_gap must be a finite number > 0; found {value!r}")
    return {"min_gap": float(value)}


def _design_in_sp_coordinates(raw: dict[str, Any], dec: Any, system: SingularlyPerturbedSystem) -> Design:
    """Design values of an LTI file are given for the original state x; map them to [y; z]."""
    values = dict(raw)
    Tcal = dec.transform
    Tinv = np.linalg.inv(Tcal)
    n = system.n_states
    # Validate in the original coordinates first so messages refer to what the user wrote.
    Design.build(system.n_slow, n, system.n_inputs, **values)
    if values.get("x0") is not None:
        values["x0"] = Tcal @ np.asarray(values["x0"], dtype=float).ravel()
    if values.get("Q_full") is not None:
        Qf = np.asarray(values["Q_full"], dtype=float)
        Qf = Qf * np.eye(n) if Qf.ndim == 0 else Qf
        values["Q_full"] = Tinv.T @ Qf @ Tinv
    if values.get("K0_full") is not None:
        values["K0_full"] = np.asarray(values["K0_full"], dtype=float) @ Tinv
    return Design.build(system.n_slow, n, system.n_inputs, **values)


def load_model(
    source: str | os.PathLike[str], *, eps: float | None = None, min_gap: float | None = None
) -> Plant | NetworkPlant:
    """Load a plant from a built-in name or a ``.toml`` / ``.json`` model file.

    Parameters
    ----------
    source : str or path
        A catalogue name (``chow-kokotovic``, ``chow-kokotovic-output``) or a file path.
    eps : float, optional
        Override the file's eps.
    min_gap : float, optional
        Override the ``min_gap`` of a ``kind = "lti"`` file (a number > 0): the smallest eigenvalue gap
        ``|lambda_(r+1)| / |lambda_r|`` at which :func:`~sptoolbox.models.decompose` accepts the split. Without
        either, ``decompose``'s default. Refused for the other kinds.

    Returns
    -------
    Plant

    Examples
    --------
    >>> plant = load_model("chow-kokotovic")
    >>> plant.system.eps, plant.system.n_slow
    (0.01, 2)
    """
    if not isinstance(source, str | os.PathLike):
        raise ModelFileError(
            f"load_model takes a built-in name or a model-file path; found a {type(source).__name__} (for a "
            "python-control StateSpace or matrices, use sptoolbox.models.decompose(sys, T=...) or parse_model(dict))"
        )
    key = str(source)
    if key in CATALOGUE:
        return parse_model(CATALOGUE[key], source=f"builtin:{key}", eps=eps, min_gap=min_gap)
    path = Path(key)
    missing = f"no such file or built-in example (built-ins: {', '.join(sorted(CATALOGUE))})"
    # A regular file of bounded size (a FIFO, a device or a directory is refused before it is opened)
    check_readable(path, what="model file", error=ModelFileError, missing=missing,
                   expected="a .toml or .json model file")
    suffix = path.suffix.lower()
    # The extension first: an empty or binary file of another kind (data.csv, K.npz) is not a model file at all.
    if suffix not in (".toml", ".json"):
        raise ModelFileError(f"{key}: unknown model-file extension {suffix!r}; expected .toml or .json")
    text = read_text(path, what="model file", error=ModelFileError, missing=missing)
    if not text.strip():
        raise ModelFileError(f"{key}: the file is empty; expected a {suffix} model")
    if suffix == ".toml":
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ModelFileError(f"{key}: not valid TOML ({exc})") from None
        except RecursionError:
            raise ModelFileError(f"{key}: not valid TOML: nested too deeply to read") from None
        except ValueError as exc:  # Python's cap on integer literals (4300 digits)
            raise ModelFileError(f"{key}: cannot read a number in it ({str(exc).split(';')[0]}); write it as a "
                                 "float such as 1e300, or smaller") from None
    else:
        data = loads_json(text, source=key, error=ModelFileError)
    try:
        return parse_model(data, source=key, eps=eps, min_gap=min_gap)
    except RecursionError:
        raise ModelFileError(f"{key}: nested too deeply to be a model") from None


def model_to_dict(plant: Plant | NetworkPlant) -> dict[str, Any]:
    """Dictionary (file) form of a plant; LTI plants keep the form they were read in."""
    if isinstance(plant, NetworkPlant):
        return network_to_dict(plant)
    if plant.kind == "lti" and plant.raw:
        return {k: v for k, v in plant.raw.items()}
    s = plant.system
    out: dict[str, Any] = {"kind": "singularly_perturbed", "name": plant.name}
    if plant.description:
        out["description"] = plant.description
    for key in ("state_names", "input_names"):
        if getattr(plant, key) is not None:
            out[key] = list(getattr(plant, key))
    out["eps"] = s.eps
    for key in ("A11", "A12", "A21", "A22", "B1", "B2"):
        out[key] = getattr(s, key).tolist()
    if s.C is not None:
        out["C"] = s.C.tolist()
    design = plant.design.to_dict()
    if design:
        out["design"] = design
    return out


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        v = float(value)
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(value, str):
        return json.dumps(value)  # a JSON string is a valid TOML basic string
    if isinstance(value, list | tuple | np.ndarray):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise ModelFileError(f"cannot write a value of type {type(value).__name__} to TOML")


def dumps_toml(data: dict[str, Any]) -> str:
    """Serialize a model dictionary (scalars, strings, nested lists, one level of tables) as TOML."""
    lines = []
    tables = []
    arrays = []
    for key, value in data.items():
        if isinstance(value, dict):
            tables.append((key, value))
        elif isinstance(value, list | tuple) and value and all(isinstance(v, dict) for v in value):
            arrays.append((key, value))
        else:
            lines.append(f"{key} = {_toml_value(value)}")
    for key, table in tables:
        lines.append("")
        lines.append(f"[{key}]")
        for k, v in table.items():
            lines.append(f"{k} = {_toml_value(v)}")
    for key, rows in arrays:  # arrays of tables ([[key]]), e.g. the areas of a power-system import
        for row in rows:
            lines.append("")
            lines.append(f"[[{key}]]")
            for k, v in row.items():
                lines.append(f"{k} = {_toml_value(v)}")
    return "\n".join(lines) + "\n"


def atomic_write_text(path: Path, text: str, *, overwrite: bool) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename, so nothing half-written remains."""
    write_atomic(path, text.encode("utf-8"), overwrite=overwrite, error=ModelFileError,
                 exists_message=f"{path}: exists; refusing to overwrite it (pass overwrite=True, or --force)")


def save_model(plant: Plant | NetworkPlant, path: str | os.PathLike[str], *, overwrite: bool = False) -> None:
    """Write ``plant`` as TOML or JSON (by the extension of ``path``), atomically.

    Raises
    ------
    ModelFileError
        Unknown extension, or the file exists and ``overwrite`` is false.
    """
    p = Path(path)
    data = model_to_dict(plant)
    suffix = p.suffix.lower()
    if suffix == ".toml":
        text = dumps_toml(data)
    elif suffix == ".json":
        text = json.dumps(data, indent=2) + "\n"
    else:
        raise ModelFileError(f"{p}: unknown model-file extension {suffix!r}; expected .toml or .json")
    atomic_write_text(p, text, overwrite=overwrite)
