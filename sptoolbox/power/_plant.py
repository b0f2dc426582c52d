"""A grid plant on its coherent areas: the model file that every command reads (docs/power.md#andes).

State ``x`` as the linearization gives it; slow state ``y = T x`` the areas' centre-of-inertia angles and speeds
(area-major); one input per area, back-projected to the area's machines in proportion to their inertia
(``B = B_machines P``); design ``Q = I (x) diag(1, omega_s^2)`` (angles in rad, speeds in rad/s), ``R = I`` and a
decentralized stabilizing ``K0``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._core._checks import is_hurwitz, unstable_modes
from ..errors import AssumptionError, ModelError
from ._areas import PowerAreas, back_projection, coherent_areas, coi_map, coi_names
from ._swing import SwingNetwork

__all__ = ["PowerPlant", "area_plant", "from_andes", "initial_area_gain", "slow_model_blockers"]

#: Scales tried for the decentralized initial gain (module docstring of :func:`initial_area_gain`), in order.
K0_SCALES = (1.0, 0.3, 3.0, 0.1, 10.0, 0.03, 30.0)


@dataclass(frozen=True, eq=False)
class PowerPlant:
    """A linearized grid on its coherent areas, ready to be written as a ``kind = "lti"`` model file.

    Attributes
    ----------
    name, description : str
    A : ndarray of shape (N, N)
    B : ndarray of shape (N, r)
        One input per area: ``machine_B @ P``.
    T : ndarray of shape (2 r, N)
        Area-major centre-of-inertia angle and speed rows.
    K0 : ndarray of shape (r, 2 r)
        Decentralized stabilizing initial gain on ``y``.
    Q, R : ndarray
        ``Q = I_r (x) diag(1, omega_s^2)`` (2r x 2r): each area's angle and its rate ``omega_s omega`` (rad/s)
        weighted alike; ``R = I`` (r x r, per unit power on the system base).
    areas : PowerAreas or None
        The coherency result (``None`` when the areas were given).
    area_machines : tuple of tuples of int
    machine_names : tuple of str
    M : ndarray of shape (n,)
        Inertias.
    machine_B : ndarray of shape (N, n_u)
        Per-machine inputs, machine ``input_machines[k]`` in column ``k``.
    input_machines : tuple of int
    P : ndarray of shape (n_u, r)
        Back-projection of the area inputs onto the machine inputs.
    state_names, slow_names, input_names : tuple of str
    network : SwingNetwork
        The swing structure read from ``A`` (``K``, ``D``, ``omega_s``).
    delta_index, omega_index : ndarray of int, shape (n,)
        Positions of the machines' angles and speeds in the state.
    min_gap : float or None
        Written to the file when set.
    """

    name: str
    description: str
    A: np.ndarray
    B: np.ndarray
    T: np.ndarray
    K0: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    areas: PowerAreas | None
    area_machines: tuple[tuple[int, ...], ...]
    machine_names: tuple[str, ...]
    M: np.ndarray
    machine_B: np.ndarray
    input_machines: tuple[int, ...]
    P: np.ndarray
    state_names: tuple[str, ...]
    slow_names: tuple[str, ...]
    input_names: tuple[str, ...]
    network: SwingNetwork
    delta_index: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    omega_index: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    min_gap: float | None = None
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def n_areas(self) -> int:
        """Number of areas r."""
        return len(self.area_machines)

    def area_power(self) -> np.ndarray:
        """Each area's electrical power output deviation as rows on ``x``: ``w_a = power[a] @ x``.

        From the swing rows ``M_i omega_i' = -Delta Pe_i - D_i omega_i + u_i``: ``Delta Pe_i = -(M_i A[omega_i, :]
        + D_i e_(omega_i)) x`` (the input excluded), summed over all the area's machines (with an input or not).
        Then ``M_a omega_a' = u_a - w_a - sum_i D_i omega_i``, i.e. ``- D_a omega_a`` when ``D_i / M_i`` is the
        same in the area (the import's ``D = 0.5 M``): the area's centre of inertia follows a model of its own in
        its angle, speed, input and ``w_a``, the tie line's pull being measured in ``w_a``.

        Returns
        -------
        ndarray of shape (r, N)
        """
        rows = np.zeros((self.n_areas, self.A.shape[0]))
        for a, members in enumerate(self.area_machines):
            for i in members:
                w = int(self.omega_index[i])
                rows[a] -= self.M[i] * self.A[w]
                rows[a, w] -= self.network.D[i]
        return rows

    def to_dict(self) -> dict[str, Any]:
        """The model-file form (``kind = "lti"``; see docs/models.md#areas for ``areas``)."""
        out: dict[str, Any] = {
            "kind": "lti",
            "name": self.name,
            "description": self.description,
            "state_names": list(self.state_names),
            "input_names": list(self.input_names),
            "slow_names": list(self.slow_names),
            "A": self.A.tolist(),
            "B": self.B.tolist(),
            "T": self.T.tolist(),
        }
        if self.min_gap is not None:
            out["min_gap"] = float(self.min_gap)
        out["design"] = {"Q": self.Q.tolist(), "R": self.R.tolist(), "K0": self.K0.tolist()}
        # Each area's electrical power output (a local PMU measurement) as a row on x: with it an area's own
        # signals follow a model of their own (area_power), so a decentralized design can learn from them.
        power = self.area_power() if self.omega_index.size else None
        out["areas"] = [
            {"name": f"area{a + 1}", "machines": [self.machine_names[i] for i in members],
             "slow": [2 * a, 2 * a + 1], "inputs": [a],
             **({} if power is None else {"power": power[a].tolist()})}
            for a, members in enumerate(self.area_machines)
        ]
        return out

    def model(self, *, source: str | None = None) -> Any:
        """The model file read back as every command reads it (:func:`sptoolbox.models.parse_model`).

        Raises
        ------
        ModelFileError
            The centre-of-inertia states are not the slow states of ``A`` (the split check); when other states
            (controllers, fluxes) have modes as slow as the areas' swing, the message names them
            (:func:`slow_model_blockers`).
        """
        from ..models import parse_model

        try:
            return parse_model(self.to_dict(), source=source or self.name)
        except ModelError as exc:  # the file reader reports a failed split as a ModelFileError
            text = str(exc)
            if "split given by T" not in text and "fast block" not in text:
                raise
            blockers = slow_model_blockers(self)
            if blockers:
                raise type(exc)(f"{text.split('; choose T (the slow states) again')[0]}; {blockers}") from None
            raise type(exc)(_import_advice(text, self)) from None

    def closed_loop(self, K: Any) -> np.ndarray:
        """``A - B K T`` for a gain ``K`` of shape (r, 2 r) on the area coordinates."""
        return self.A - self.B @ np.asarray(K, dtype=float) @ self.T

    def inter_area_mode(self, K: Any = None) -> complex:
        """The inter-area mode of the open loop (``K`` None) or of ``A - B K T``: upper half-plane eigenvalue.

        The oscillatory mode whose areas' angles swing most against each other: the largest
        ``||y_d - mean(y_d)|| / ||v||`` over eigenvectors ``v``, ``y_d`` the centre-of-inertia angle rows of
        ``T v`` and the mean weighted by the areas' inertias (the common motion of all areas is not inter-area).
        """
        A = self.A if K is None else self.closed_loop(K)
        lam, V = np.linalg.eig(A)
        M_area = np.array([self.M[list(g)].sum() for g in self.area_machines])
        ang = (self.T @ V)[0::2]
        common = (M_area @ ang) / M_area.sum()
        score = np.linalg.norm(ang - common[None, :], axis=0) / np.linalg.norm(V, axis=0)
        score[lam.imag <= 1e-9 * max(1.0, float(np.abs(lam).max()))] = -1.0
        if score.max() < 0:
            raise ModelError("the plant has no oscillatory mode: no inter-area mode to report")
        return complex(lam[int(np.argmax(score))])


def _import_advice(text: str, plant: PowerPlant) -> str:
    """A split refusal of the file reader, with the advice put in the import's terms (areas, damping, min_gap)."""
    how = {"chosen": f"{plant.n_areas} areas, the number at the largest gap of M^-1 K",
           "count": f"the {plant.n_areas} areas slow coherency found"}.get(
        str(plant.info.get("areas_from")), f"the {plant.n_areas} areas given")
    if "is not Hurwitz" in text:
        return (text.split(": Assumption 2 fails")[0] + f": Assumption 2 fails for the centres of inertia of {how} "
                "(undamped or unstable local modes); give the machines damping (--damping D > 0, e.g. 0.5) or "
                "choose other areas (--areas)")
    head = text.split("; choose T (the slow states) again")[0]
    weaker = "" if "inverts" in text else ", or accept a weaker split (--min-gap)"
    return f"{head} with {how}; choose another number of areas or other areas (--areas){weaker}"


def slow_model_blockers(plant: PowerPlant, top: int = 4) -> str:
    """Which non-swing states own the modes slower than the slowest swing oscillation (empty if none).

    The centre-of-inertia model's fastest mode (the inter-area swing) sets the scale; modes of ``A`` slower than
    it whose participation is mostly outside the machines' angles and speeds (governors, exciters, fluxes) keep
    centre-of-inertia states from being the slow states of the model.
    """
    import scipy.linalg as sla

    lam, W = np.linalg.eig(plant.A)
    try:
        part = np.abs(W * np.linalg.inv(W).T)
        Tcal = np.vstack([plant.T, sla.null_space(plant.T).T])
        Ah = Tcal @ plant.A @ np.linalg.inv(Tcal)
        r = plant.T.shape[0]
        As = Ah[:r, :r] - Ah[:r, r:] @ np.linalg.solve(Ah[r:, r:], Ah[r:, :r])
    except np.linalg.LinAlgError:
        return ""
    part = part / np.maximum(part.sum(axis=0, keepdims=True), 1e-300)
    swing = np.zeros(plant.A.shape[0], dtype=bool)
    swing[np.flatnonzero(np.abs(plant.T).sum(axis=0))] = True
    on_swing = part[swing].sum(axis=0)
    # The centre-of-inertia model's fastest mode: the inter-area swing it is meant to hold.
    w = float(np.max(np.abs(np.linalg.eigvals(As))))
    slow = (np.abs(lam) < w) & (on_swing < 0.5) & (np.abs(lam) > 1e-9 * max(1.0, w))
    if not np.any(slow):
        return ""
    weight: dict[str, float] = {}
    for i in np.flatnonzero(~swing):
        # "LL_x TGOV1 3" -> "TGOV1 LL_x": the model and the variable, over all its devices.
        parts = plant.state_names[i].split()
        key = f"{parts[1]} {parts[0]}" if len(parts) >= 2 else plant.state_names[i]
        weight[key] = weight.get(key, 0.0) + float(part[i, slow].sum())
    names = [k for k, _ in sorted(weight.items(), key=lambda kv: -kv[1])[:top]]
    return (f"{int(np.count_nonzero(slow))} modes slower than the areas' swing ({w:.3g} rad/s) "
            f"belong mostly to other states ({', '.join(names)}): the controllers' and fluxes' own dynamics are "
            "as slow as the areas' swing, so centre-of-inertia states are not this model's slow states; the "
            "classical machines (--machines classical) give the swing model slow coherency is defined on")


def initial_area_gain(A: np.ndarray, B: np.ndarray, T: np.ndarray, M_area: np.ndarray, omega_s: float, *,
                      state_names: Sequence[str] | None = None, advice: str = "") -> np.ndarray:
    """A decentralized initial gain on the areas' centre-of-inertia coordinates that stabilizes ``A - B K0 T``.

    Each area feeds back its own angle and speed, ``u_a = -(k_d delta_a + k_w omega_a)`` with ``k_w = s M_a``
    and ``k_d = 0.1 s M_a / omega_s`` (for a power injection: the area's centre of inertia then decays at
    ``s / 2`` and its angle returns at about ``0.3 sqrt(s)`` rad/s). No LQR: learning should not start at the
    answer. The scales ``s`` of :data:`K0_SCALES` are tried in order.

    Raises
    ------
    AssumptionError
        None of them stabilizes the plant: its unstable modes are named (not reachable from the areas' inputs
        through their centres of inertia, e.g. an unstable exciter mode).
    """
    r = M_area.size
    base = np.zeros((r, 2 * r))
    for a in range(r):
        base[a, 2 * a] = 0.1 * M_area[a] / omega_s
        base[a, 2 * a + 1] = M_area[a]
    for s in K0_SCALES:
        K0 = s * base
        if is_hurwitz(A - B @ K0 @ T):
            return K0
    Acl = A - B @ base @ T
    lam = np.linalg.eigvals(Acl)
    where = _mode_states(Acl, state_names) if state_names is not None else ""
    raise AssumptionError(
        f"no decentralized centre-of-inertia feedback of the areas stabilizes this plant (scales {K0_SCALES} of "
        f"u_a = -M_a (0.1 delta_a / omega_s + omega_a) tried; at scale 1 the closed loop has {unstable_modes(lam)}"
        f"{where}): the areas' inputs do not reach these modes through their centres of inertia"
        + (f"; {advice}" if advice else "")
    )


def _mode_states(A: np.ndarray, state_names: Sequence[str], top: int = 2) -> str:
    """``, mostly in <states>`` for the rightmost mode of ``A`` (by participation), or ``""``."""
    lam, V = np.linalg.eig(A)
    k = int(np.argmax(lam.real))
    try:
        W = np.linalg.inv(V)
    except np.linalg.LinAlgError:
        return ""
    part = np.abs(V[:, k] * W[k])
    idx = np.argsort(-part)[:top]
    return f", the rightmost ({lam[k].real:.4g}) mostly in {' and '.join(state_names[i] for i in idx)}"


def area_plant(
    A: Any,
    machine_B: Any,
    network: SwingNetwork,
    areas: PowerAreas | Sequence[Sequence[int]],
    *,
    delta_index: Sequence[int],
    omega_index: Sequence[int],
    input_machines: Sequence[int] | None = None,
    state_names: Sequence[str] | None = None,
    name: str = "grid",
    description: str = "",
    min_gap: float | None = None,
    input_weight: float = 1.0,
    K0: Any = None,
    info: dict[str, Any] | None = None,
) -> PowerPlant:
    """Put a linearized grid on given areas: ``T`` (centres of inertia), area inputs, ``Q``, ``R``, ``K0``.

    ``Q = I_r (x) diag(1, omega_s^2)``: per area ``delta_a^2 + (omega_s omega_a)^2``, the angle and its rate in
    rad/s weighted alike (with speeds in per unit, ``Q = I`` would leave them almost free and the learned gain
    would barely damp the inter-area mode); ``R = I``.

    Parameters
    ----------
    A : array_like of shape (N, N)
    machine_B : array_like of shape (N, n_u)
        Per-machine inputs.
    network : SwingNetwork
        Inertias and names of the machines (``network.M``, ``network.names``).
    areas : PowerAreas or sequence of sequences of int
        Machine indices per area.
    delta_index, omega_index : sequence of int
        Positions of the machines' angles and speeds in the state.
    input_machines : sequence of int, optional
        The machine of each column of ``machine_B`` (default: column ``i`` is machine ``i``).
    state_names : sequence of str, optional
    name, description : str
    min_gap : float, optional
        Written to the model file (the split check's smallest accepted ratio).
    input_weight : float
        ``R = input_weight I``: smaller spends more power on the areas' inputs (more inter-area damping).
    K0 : array_like of shape (r, 2 r), optional
        Your own initial gain on the areas' coordinates, instead of the decentralized search; checked to
        stabilize ``A - B K0 T``.
    info : dict, optional
        Kept on the result (where the plant came from).

    Returns
    -------
    PowerPlant

    Raises
    ------
    ModelError
        An area has no machine with an input.
    AssumptionError
        No decentralized initial gain stabilizes the plant (:func:`initial_area_gain`).
    """
    A = np.asarray(A, dtype=float)
    Bm = np.asarray(machine_B, dtype=float)
    groups = areas.areas if isinstance(areas, PowerAreas) else tuple(tuple(int(i) for i in g) for g in areas)
    M = network.M
    n_states = A.shape[0]
    T = coi_map(M, groups, delta_index=delta_index, omega_index=omega_index, n_states=n_states)
    inputs = tuple(range(Bm.shape[1])) if input_machines is None else tuple(int(i) for i in input_machines)
    if len(inputs) != Bm.shape[1]:
        raise ModelError(f"input_machines needs one machine per column of machine_B, {Bm.shape[1]}")
    # Back-projection over the machines that have an input, by inertia within the area.
    P = np.zeros((len(inputs), len(groups)))
    for a, members in enumerate(groups):
        cols = [k for k, i in enumerate(inputs) if i in members]
        if not cols:
            raise ModelError(
                f"area {a + 1} ({', '.join(network.names[i] for i in members)}) has no machine with an input: its "
                "coordinator could not act; choose other inputs or areas"
            )
        P[cols, a] = back_projection(M[[inputs[k] for k in cols]], [list(range(len(cols)))])[:, 0]
    B = Bm @ P
    M_area = np.array([M[list(g)].sum() for g in groups])
    if K0 is None:
        K0 = initial_area_gain(A, B, T, M_area, network.omega_s, state_names=state_names,
                               advice=str((info or {}).get("k0_advice", "")))
    else:
        from .._core._matrices import as_matrix, check_shape

        K0 = as_matrix(K0, "K0")
        check_shape(K0, (len(groups), 2 * len(groups)), "K0", "one row per area, two columns per area")
        if not is_hurwitz(A - B @ K0 @ T):
            raise AssumptionError(f"the given K0 does not stabilize the plant: A - B K0 T has "
                                  f"{unstable_modes(np.linalg.eigvals(A - B @ K0 @ T))}")
    r = len(groups)
    # Speeds weighted in rad/s (omega_s omega is the angle's rate): delta^2 + (delta')^2 per area.
    Q = np.kron(np.eye(r), np.diag([1.0, network.omega_s**2]))
    names = tuple(state_names) if state_names is not None else tuple(f"x{i + 1}" for i in range(n_states))
    return PowerPlant(
        name=name, description=description, A=A, B=B, T=T, K0=K0, Q=Q, R=_positive(input_weight) * np.eye(r),
        areas=areas if isinstance(areas, PowerAreas) else None, area_machines=groups,
        machine_names=network.names, M=M, machine_B=Bm, input_machines=inputs, P=P,
        state_names=names, slow_names=coi_names(r), input_names=tuple(f"u area{a + 1}" for a in range(r)),
        network=network, delta_index=np.asarray(delta_index, dtype=int), omega_index=np.asarray(omega_index, dtype=int),
        min_gap=min_gap, info=dict(info or {}),
    )


def _positive(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating) or not (
            np.isfinite(value) and value > 0):
        raise ModelError(f"input_weight must be a finite number > 0; found {value!r}")
    return float(value)


def _given_areas(areas: Sequence[Sequence[Any]], names: tuple[str, ...]) -> tuple[tuple[int, ...], ...]:
    where = {g: i for i, g in enumerate(names)}
    out = []
    for group in areas:
        idx = []
        for g in group:
            if isinstance(g, str):
                if g not in where:
                    raise ModelError(f"unknown machine {g!r} in the areas; the machines are {', '.join(names)}")
                idx.append(where[g])
            elif isinstance(g, int | np.integer) and 0 <= int(g) < len(names):
                idx.append(int(g))
            else:
                raise ModelError(f"{g!r} in the areas is neither a machine name nor an index below {len(names)}")
        out.append(tuple(sorted(idx)))
    flat = [i for g in out for i in g]
    missing = [names[i] for i in range(len(names)) if i not in flat]
    twice = sorted({names[i] for i in flat if flat.count(i) > 1})
    if missing or twice:
        raise ModelError(
            "the areas must hold every machine exactly once; "
            + "; ".join(x for x in (f"in no area: {', '.join(missing)}" if missing else "",
                                    f"in two areas: {', '.join(twice)}" if twice else "") if x))
    return tuple(out)


def from_andes(
    case: str,
    *,
    areas: int | Sequence[Sequence[Any]] | None = None,
    inputs: str = "power",
    machines: str = "classical",
    damping: float | None = 0.5,
    method: str = "chow",
    addfile: str | None = None,
    min_gap: float | None = None,
    input_weight: float = 1.0,
    K0: Any = None,
) -> PowerPlant:
    """Load an ANDES case, linearize it and put it on its coherent areas.

    Parameters
    ----------
    case : str
        ``kundur``, ``ieee14``, ``ieee39``, ``npcc`` (:data:`~sptoolbox.power.ANDES_CASES`) or an ANDES case file.
    areas : int or sequence of sequences, optional
        The number of areas (found by slow coherency), or the areas themselves (machine names or indices).
        Default: the number at the largest gap of the spectrum of ``M^-1 K``.
    inputs : {"power", "governor", "exciter"}
        Where each machine's input enters (governor and exciter need ``machines="full"``).
    machines : {"classical", "full"}
        ANDES's classical machine model for every machine (no controllers), or the case's own models.
    damping : float or None
        Classical machines: ``D_i = damping * M_i`` (1/s); ``None`` keeps the case's ``D``.
    method : {"chow", "kmeans"}
        Coherency method.
    addfile : str, optional
        The ``.dyr`` file of a ``.raw`` case.
    min_gap : float, optional
        Written to the model file.
    input_weight : float
        The design's ``R = input_weight I`` (``Q`` weights each area's angle in rad and its rate in rad/s).
    K0 : array_like of shape (r, 2 r), optional
        Your own stabilizing initial gain on the areas' coordinates (default: a decentralized search).

    Returns
    -------
    PowerPlant
        ``plant.to_dict()`` is the model file; ``plant.areas`` the coherency result.

    Raises
    ------
    MissingExtraError
        ANDES is not installed (``pip install 'sptoolbox[power]'``).
    ModelError, AssumptionError
        Unknown case, unreadable file, non-converging power flow, unknown inputs, too many areas, no stabilizing
        initial gain.
    """
    from ._andes import linearize_andes

    lin = linearize_andes(case, inputs=inputs, machines=machines, damping=damping, addfile=addfile)
    net = SwingNetwork.from_state_matrix(lin.A, lin.M, delta_index=lin.delta_index, omega_index=lin.omega_index,
                                         names=lin.machine_names)
    n = net.n_machines
    if isinstance(areas, int | np.integer) and not isinstance(areas, bool) and areas > n:
        raise ModelError(f"{areas} areas asked for, but case {case!r} has only {n} machines")
    if isinstance(areas, int | np.integer) and not isinstance(areas, bool) and areas == n or (
            areas is not None and not isinstance(areas, int | np.integer) and len(areas) >= n):
        raise ModelError(
            f"{n} areas of {n} machines make every machine its own area: no local (fast) swing is left for a "
            f"reduced design; choose from 2 to {n - 1} areas")
    if areas is None or (isinstance(areas, int | np.integer) and not isinstance(areas, bool)):
        found: PowerAreas | tuple[tuple[int, ...], ...] = coherent_areas(net, areas, method=method)
    else:
        found = _given_areas(areas, net.names)
    groups = found.areas if isinstance(found, PowerAreas) else found
    damping_note = (f"D = {damping:g} M" if machines == "classical" and damping is not None else "the case's D")
    description = (
        f"ANDES case {case}, {machines} machines ({damping_note}), {inputs} inputs back-projected by inertia; "
        f"{len(groups)} coherent areas: " + "; ".join("{" + ", ".join(net.names[i] for i in g) + "}" for g in groups)
    )
    # Only the advice that applies to this import (what was asked for is not suggested again).
    advice = []
    if machines == "full":
        # The one combination that holds on every stock case; other input kinds on a full model are untested here.
        advice.append("the classical machines with power inputs (--machines classical --inputs power)")
    elif damping is None:
        advice.append("damping for the classical machines (--damping D > 0, e.g. 0.5; you kept the case's D)")
    advice.append("your own stabilizing K0 (from_andes(..., K0=...) in Python)")
    # The machines' angles and speeds named after the machines, as --areas and the areas table name them.
    names = list(lin.state_names)
    for i, g in enumerate(net.names):
        names[lin.delta_index[i]], names[lin.omega_index[i]] = f"delta {g}", f"omega {g}"
    return area_plant(
        lin.A, lin.machine_B, net, found, delta_index=lin.delta_index, omega_index=lin.omega_index,
        input_machines=lin.input_machines, state_names=names,
        name=Path(case).stem if ("/" in case or "." in case) else case,
        description=description, min_gap=min_gap, input_weight=input_weight, K0=K0,
        info={"case": case, "machines": machines, "inputs": inputs, "damping": damping,
              "pflow_iterations": lin.pflow_iterations, "method": method,
              "areas_from": "chosen" if areas is None else "count" if isinstance(areas, int | np.integer) else "given",
              "k0_advice": "try " + "; or ".join(advice)},
    )
