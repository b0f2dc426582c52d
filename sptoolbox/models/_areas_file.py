"""The ``areas`` of a ``kind = "lti"`` model file: which machines, slow states and inputs make up each area.

A power-system import (``sptoolbox import-andes``) writes one table per coherent area::

    [[areas]]
    name = "area1"
    machines = ["GENROU_1", "GENROU_2"]   # informative: the machines the area's input reaches
    slow = [0, 1]                         # rows of T measured by the area's coordinator (0-based)
    inputs = [0]                          # columns of B the area's coordinator drives (0-based)

The ``slow`` rows and the ``inputs`` of the areas must each partition their range: the decentralized design
learns one gain block per area, on the area's own slow states and inputs.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from ..errors import ModelFileError

__all__ = ["Area", "check_areas"]


class Area(NamedTuple):
    """One area of a model file: its name, machines, slow-state rows and input columns (0-based)."""

    name: str
    machines: tuple[str, ...]
    slow: tuple[int, ...]
    inputs: tuple[int, ...]


def _indices(value: Any, key: str, where: str) -> tuple[int, ...]:
    if not isinstance(value, list | tuple) or not value or not all(
        isinstance(i, int) and not isinstance(i, bool) for i in value
    ):
        raise ModelFileError(f"{where}: {key} must be a non-empty list of 0-based integer indices; found {value!r}")
    return tuple(int(i) for i in value)


def check_areas(value: Any, *, n_slow: int, n_inputs: int, source: str) -> tuple[Area, ...]:
    """The ``areas`` key checked: a list of tables ``{name, machines, slow, inputs}`` partitioning slow states
    (``0 .. n_slow - 1``) and inputs (``0 .. n_inputs - 1``).

    Raises
    ------
    ModelFileError
        One line naming the area and the key at fault.
    """
    if not isinstance(value, list | tuple) or not value:
        raise ModelFileError(
            f"{source}: areas must be a non-empty list of tables with keys name, machines, slow, inputs"
        )
    out = []
    for k, raw in enumerate(value):
        where = f"{source}: areas[{k}]"
        if not isinstance(raw, dict):
            raise ModelFileError(f"{where} must be a table with keys name, machines, slow, inputs")
        unknown = sorted(set(raw) - {"name", "machines", "slow", "inputs"})
        missing = sorted({"slow", "inputs"} - set(raw))
        if unknown or missing:
            raise ModelFileError(
                f"{where}: " + (f"unknown key {unknown[0]!r}" if unknown else f"missing key {missing[0]!r}")
                + "; expected name, machines (optional), slow, inputs"
            )
        name = raw.get("name", f"area{k + 1}")
        machines = raw.get("machines", [])
        if not isinstance(name, str) or not name:
            raise ModelFileError(f"{where}: name must be a non-empty string; found {name!r}")
        if not isinstance(machines, list | tuple) or not all(isinstance(s, str) and s for s in machines):
            raise ModelFileError(f"{where}: machines must be a list of machine names (strings); found {machines!r}")
        out.append(Area(name, tuple(machines), _indices(raw["slow"], "slow", where),
                        _indices(raw["inputs"], "inputs", where)))
    for key, size, what in (("slow", n_slow, "slow states (rows of T)"), ("inputs", n_inputs, "inputs")):
        flat = sorted(i for a in out for i in getattr(a, key))
        if flat != list(range(size)):
            raise ModelFileError(
                f"{source}: the areas' {key} lists must together hold each of the {size} {what} exactly once "
                f"(0 .. {size - 1}); found {flat}"
            )
    names = [a.name for a in out]
    if len(set(names)) != len(names):
        raise ModelFileError(f"{source}: two areas share a name; found {names}")
    seen: dict[str, str] = {}
    for a in out:
        for g in a.machines:
            if g in seen:
                raise ModelFileError(f"{source}: machine {g!r} is in areas {seen[g]!r} and {a.name!r}")
            seen[g] = a.name
    return tuple(out)
