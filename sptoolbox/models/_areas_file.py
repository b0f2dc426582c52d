"""The ``areas`` of a ``kind = "lti"`` model file: which machines, slow states and inputs make up each area.

A power-system import (``sptoolbox import-andes``) writes one table per coherent area::

    [[areas]]
    name = "area1"
    machines = ["GENROU_1", "GENROU_2"]   # informative: the machines the area's input reaches
    slow = [0, 1]                         # rows of T measured by the area's coordinator (0-based)
    inputs = [0]                          # columns of B the area's coordinator drives (0-based)
    power = [...]                         # optional: n floats, a row on x

``power`` (optional) is the area's electrical power output deviation ``w_a = power . x`` (the sum of its
machines' ``Delta Pe_i``), measured by the area's own PMUs: the rest of the grid acts on the area's centre of
inertia through it (``M_a omega_a' = u_a - w_a - D_a omega_a`` for the swing model), so an area that measures it
has a model of its own in ``(y_a, u_a, w_a)``. It is a row on the full state, like a row of ``T``, for the
simulation to record; a learner sees only the recorded signal.

The ``slow`` rows and the ``inputs`` of the areas must each partition their range: the decentralized design
learns one gain block per area, on the area's own slow states and inputs.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

from ..errors import ModelFileError

__all__ = ["Area", "check_areas"]


class Area(NamedTuple):
    """One area of a model file: its name, machines, slow-state rows and input columns (0-based).

    ``power`` (n floats, or None when the file has none) is the row on the full state ``x`` giving the area's
    electrical power output deviation ``w_a = power . x``.
    """

    name: str
    machines: tuple[str, ...]
    slow: tuple[int, ...]
    inputs: tuple[int, ...]
    power: tuple[float, ...] | None = None


def _indices(value: Any, key: str, where: str) -> tuple[int, ...]:
    if not isinstance(value, list | tuple) or not value or not all(
        isinstance(i, int) and not isinstance(i, bool) for i in value
    ):
        raise ModelFileError(f"{where}: {key} must be a non-empty list of 0-based integer indices; found {value!r}")
    return tuple(int(i) for i in value)


def _finite(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _power_row(value: Any, n_states: int | None, where: str) -> tuple[float, ...]:
    """An area's ``power`` row: ``n_states`` finite numbers (a row on ``x``)."""
    if isinstance(value, list | tuple) and value and all(_finite(v) for v in value) and (
            n_states is None or len(value) == n_states):
        if not any(float(v) != 0.0 for v in value):
            raise ModelFileError(f"{where}: power is all zeros: the area's power output would be the constant 0 "
                                 "(give its row, or leave power out)")
        return tuple(float(v) for v in value)
    size = "n" if n_states is None else str(n_states)
    if not isinstance(value, list | tuple):
        found = repr(value)
    else:
        bad = [v for v in value if not _finite(v)]
        found = f"{len(value)} entries" + (f", one of them {bad[0]!r}" if bad else "")
    raise ModelFileError(
        f"{where}: power must be a list of {size} finite numbers (a row on the state x, w_a = power . x); found {found}"
    )


def check_areas(value: Any, *, n_slow: int, n_inputs: int, source: str,
                n_states: int | None = None) -> tuple[Area, ...]:
    """The ``areas`` key checked: a list of tables ``{name, machines, slow, inputs, power}`` partitioning slow
    states (``0 .. n_slow - 1``) and inputs (``0 .. n_inputs - 1``); ``power``, when given, ``n_states`` finite
    numbers.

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
        unknown = sorted(set(raw) - {"name", "machines", "slow", "inputs", "power"})
        missing = sorted({"slow", "inputs"} - set(raw))
        if unknown or missing:
            raise ModelFileError(
                f"{where}: " + (f"unknown key {unknown[0]!r}" if unknown else f"missing key {missing[0]!r}")
                + "; expected name (optional), machines (optional), slow, inputs, power (optional)"
            )
        name = raw.get("name", f"area{k + 1}")
        machines = raw.get("machines", [])
        if not isinstance(name, str) or not name:
            raise ModelFileError(f"{where}: name must be a non-empty string; found {name!r}")
        if not isinstance(machines, list | tuple) or not all(isinstance(s, str) and s for s in machines):
            raise ModelFileError(f"{where}: machines must be a list of machine names (strings); found {machines!r}")
        power = _power_row(raw["power"], n_states, where) if "power" in raw else None
        out.append(Area(name, tuple(machines), _indices(raw["slow"], "slow", where),
                        _indices(raw["inputs"], "inputs", where), power))
    for key, size, what in (("slow", n_slow, "slow states (rows of T)"), ("inputs", n_inputs, "inputs")):
        # An index out of range or repeated is the fault of one area: name it.
        seen_at: dict[int, int] = {}
        for k, a in enumerate(out):
            for i in getattr(a, key):
                if not 0 <= i < size:
                    raise ModelFileError(f"{source}: areas[{k}]: {key} index {i} is out of range; expected 0 .. "
                                         f"{size - 1} ({size} {what})")
                if i in seen_at:
                    raise ModelFileError(f"{source}: areas[{k}]: {key} index {i} is also in areas[{seen_at[i]}]; "
                                         f"each of the {what} belongs to one area")
                seen_at[i] = k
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
