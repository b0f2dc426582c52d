"""Bring a grid model in from ANDES: power flow, linearization, machines, inputs (docs/power.md#andes).

ANDES (the ``andes`` package, the optional extra ``power``) is imported inside the functions that need it. Its
EIG routine gives the state matrix ``As = Tf^-1 (f_x - f_y g_y^-1 g_x)`` of the whole differential-algebraic
model at the power-flow point; the imported ``A`` is that matrix, unchanged. Input matrices are reduced the
same way: a reference ``u`` that enters the algebraic equations as ``g_u`` gives ``B = -Tf^-1 f_y g_y^-1 g_u``.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import AssumptionError, MissingExtraError, ModelError

__all__ = ["ANDES_CASES", "INPUT_KINDS", "MACHINE_MODELS", "AndesLinearization",
           "linearize_andes"]

#: Case names and the ANDES stock files they load (a case file path works too).
ANDES_CASES: dict[str, tuple[str, str | None]] = {
    "kundur": ("kundur/kundur_full.xlsx", None),
    "ieee14": ("ieee14/ieee14_full.xlsx", None),
    "ieee39": ("ieee39/ieee39_full.xlsx", None),
    "npcc": ("npcc/npcc.raw", "npcc/npcc_full.dyr"),
}
#: Where a machine's input enters: a power injection on its speed equation, its turbine governor's auxiliary
#: power reference ``paux`` or its exciter's voltage reference ``vref``.
INPUT_KINDS = ("power", "governor", "exciter")
#: ``"classical"``: every machine replaced by ANDES's classical model (GENCLS: constant voltage behind x'd) and
#: every controller dropped; ``"full"``: the case's own models.
MACHINE_MODELS = ("classical", "full")
#: ANDES groups kept by the classical conversion: the network and its power flow, nothing dynamic.
_STATIC_GROUPS = {"ACNode", "ACLine", "ACShort", "StaticLoad", "StaticGen", "StaticShunt", "Collection"}
_INPUT_GROUP = {"governor": ("TurbineGov", "paux"), "exciter": ("Exciter", "vref")}




def _andes() -> Any:
    try:
        import andes
    except ImportError:
        raise MissingExtraError(
            "ANDES is not installed: the power-system import needs the optional extra, pip install 'sptoolbox[power]'"
        ) from None
    andes.config_logger(stream_level=50)
    return andes


@dataclass(frozen=True, eq=False)
class AndesLinearization:
    """A case linearized by ANDES at its power-flow point.

    Attributes
    ----------
    case : str
        The case name or file.
    machines : str
        ``"classical"`` or ``"full"``.
    A : ndarray of shape (N, N)
        ANDES's state matrix ``As``.
    state_names : tuple of str
        ANDES's state names (``"delta GENCLS 1"``, ...).
    machine_names : tuple of str
        One per synchronous machine.
    M, D : ndarray of shape (n,)
        Inertias ``2 H`` and damping on the system base (``M omega' = ... - D omega``, speeds in per unit).
    delta_index, omega_index : ndarray of int, shape (n,)
        Positions of the machines' angles and speeds in the state.
    omega_s : float
        ``2 pi f0``: the angle rows are ``delta' = omega_s omega``.
    machine_B : ndarray of shape (N, n_inputs)
        Input matrix of the chosen inputs, one column per machine that has one.
    input_machines : tuple of int
        The machine of each column of ``machine_B``.
    inputs : str
        The input kind.
    pflow_iterations : int
    reducible : bool
        Whether governor and exciter inputs can be reduced for this case (no zero-time-constant states or
        eliminated algebraic variables in ANDES's EIG).
    """

    case: str
    machines: str
    A: np.ndarray
    state_names: tuple[str, ...]
    machine_names: tuple[str, ...]
    M: np.ndarray
    D: np.ndarray
    delta_index: np.ndarray
    omega_index: np.ndarray
    omega_s: float
    machine_B: np.ndarray
    input_machines: tuple[int, ...]
    inputs: str
    pflow_iterations: int
    reducible: bool = True


def _case_files(case: str, andes: Any) -> tuple[str, str | None]:
    if case in ANDES_CASES:
        main, add = ANDES_CASES[case]
        return andes.get_case(main), (andes.get_case(add) if add else None)
    path = Path(case)
    if path.is_dir():
        raise ModelError(
            f"{case} is a directory; expected an ANDES case file or one of {', '.join(sorted(ANDES_CASES))}")
    if path.suffix.lower() in (".xlsx", ".json", ".raw", ".m", ".xlsm") or os.sep in case:
        if not path.is_file():
            raise ModelError(f"no such ANDES case file: {case}")
        return str(path), None
    raise ModelError(
        f"unknown ANDES case {case!r}; expected one of {', '.join(sorted(ANDES_CASES))} or a case file "
        "(.xlsx, .json, .raw with --addfile for its .dyr)"
    )


def _load(andes: Any, main: str, add: str | None, case: str) -> Any:
    kwargs: dict[str, Any] = {"setup": True, "no_output": True, "default_config": True}
    if add:
        kwargs["addfile"] = add
    sink = io.StringIO()
    try:
        # ANDES prints to the terminal and raises pandas' deprecation warnings of its own: none is the user's.
        with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ss = andes.load(main, **kwargs)
    except Exception as exc:  # ANDES raises many kinds for a bad file
        extra = f" with dynamic data {add}" if add else ""
        raise ModelError(f"ANDES could not read case {case!r}{extra}: {type(exc).__name__}: {exc}".splitlines()[0]
                         ) from None
    if ss is None:
        extra = f" with dynamic data {add}" if add else ""
        raise ModelError(f"ANDES could not read case {case!r}{extra} (andes.load returned nothing; is it an ANDES "
                         "case?)")
    return ss


def _classical(andes: Any, ss: Any, damping: float | None) -> Any:
    """A new ANDES system: the network of ``ss`` with every synchronous machine as GENCLS, no controllers."""
    data: dict[str, list[dict[str, Any]]] = {}
    for name, model in ss.models.items():
        if model.n and model.group in _STATIC_GROUPS:
            cols = model.as_dict(vin=True)
            data[name] = [{k: _plain(cols[k][i]) for k in cols if k != "uid"} for i in range(model.n)]
    gens = []
    for _, model in _machine_models(ss):
        cols = model.as_dict(vin=True)
        for i in range(model.n):
            row = {k: _plain(cols[k][i]) for k in ("idx", "u", "name", "bus", "gen", "Sn", "Vn", "fn", "M", "D",
                                                    "ra", "xd1")}
            if damping is not None:
                row["D"] = float(damping) * float(row["M"])
            gens.append(row)
    data["GENCLS"] = gens
    with tempfile.TemporaryDirectory(prefix="sptoolbox-andes-") as tmp:
        path = Path(tmp) / "classical.json"
        path.write_text(json.dumps(data))
        return _load(andes, str(path), None, "classical conversion")


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    return value


def _machine_models(ss: Any) -> list[tuple[str, Any]]:
    return [(name, m) for name, m in ss.models.items() if m.n and m.group == "SynGen"]


def _dense(matrix: Any) -> np.ndarray:
    import kvxopt

    return np.array(kvxopt.matrix(matrix), dtype=float)


def _reducible(ss: Any) -> bool:
    dae, eig = ss.dae, ss.EIG
    return not (len(eig.x_name) != dae.n or len(eig.zstate_idx) or len(eig.dead_algeb_idx))


def _reduced_inputs(ss: Any, A: np.ndarray, rows: list[int], kind: str) -> np.ndarray:
    """``B = -Tf^-1 f_y g_y^-1 g_u`` for inputs entering the algebraic equations ``rows`` with coefficient 1."""
    dae = ss.dae
    if not _reducible(ss):
        raise ModelError(
            f"{kind} inputs need a model without zero-time-constant states or eliminated algebraic variables; this "
            "case has some (use --inputs power)"
        )
    fx, fy, gx, gy = (_dense(m) for m in (dae.fx, dae.fy, dae.gx, dae.gy))
    Tf = np.asarray(dae.Tf, dtype=float).ravel()
    # The same reduction as ANDES's own state matrix, checked: a B on another footing would be meaningless.
    As = (fx - fy @ np.linalg.solve(gy, gx)) / Tf[:, None]
    if np.abs(As - A).max() > 1e-8 * max(1.0, np.abs(A).max()):
        raise ModelError(f"cannot reduce {kind} inputs consistently with ANDES's state matrix for this case")
    gu = np.zeros((gy.shape[0], len(rows)))
    gu[rows, np.arange(len(rows))] = 1.0
    return -(fy @ np.linalg.solve(gy, gu)) / Tf[:, None]


def linearize_andes(
    case: str,
    *,
    inputs: str = "power",
    machines: str = "classical",
    damping: float | None = 0.5,
    addfile: str | None = None,
) -> AndesLinearization:
    """Load an ANDES case, run its power flow and linearize it.

    Parameters
    ----------
    case : str
        A name of :data:`ANDES_CASES` or a case file.
    inputs : {"power", "governor", "exciter"}
        Where each machine's input enters (:data:`INPUT_KINDS`); governor and exciter inputs need
        ``machines="full"``.
    machines : {"classical", "full"}
        See :data:`MACHINE_MODELS`.
    damping : float or None
        Classical machines only: ``D_i = damping * M_i`` (1/s). The classical model has no damper windings,
        which give the full model most of its swing damping; 0.5 is the NPCC equivalents' own ratio, and makes
        every swing mode decay at 0.25 1/s. ``None`` keeps the case's ``D`` (zero in most stock cases: undamped
        swing modes).
    addfile : str, optional
        A PSS/E ``.dyr`` file for a ``.raw`` case.

    Returns
    -------
    AndesLinearization

    Raises
    ------
    MissingExtraError
        ANDES is not installed.
    ModelError
        Unknown case, unreadable file, unknown input kind, inputs the case does not have.
    AssumptionError
        The power flow does not converge.
    """
    if inputs not in INPUT_KINDS:
        raise ModelError(f"unknown input kind {inputs!r}; expected one of {', '.join(INPUT_KINDS)}")
    if machines not in MACHINE_MODELS:
        raise ModelError(f"unknown machine model {machines!r}; expected one of {', '.join(MACHINE_MODELS)}")
    if inputs != "power" and machines == "classical":
        raise ModelError(
            f"{inputs} inputs need the case's controllers, which the classical model drops; use machines='full' "
            "(--machines full) or inputs='power'"
        )
    if damping is not None and not (isinstance(damping, int | float) and np.isfinite(damping) and damping >= 0):
        raise ModelError(f"damping must be a finite number >= 0 (1/s); found {damping!r}")
    andes = _andes()
    main, add = _case_files(case, andes)
    if addfile is not None:
        if not Path(addfile).is_file():
            raise ModelError(f"no such dynamic data file: {addfile}")
        add = addfile
    ss = _load(andes, main, add, case)
    if not _machine_models(ss):
        hint = ""
        if main.lower().endswith(".raw") and add is None:
            hint = "; a .raw case holds the power flow only: give its dynamic data with --addfile FILE.dyr"
        elif main.lower().endswith(".json") and '"kind"' in Path(main).read_text(errors="replace")[:2000]:
            hint = "; this looks like a sptoolbox model file, not an ANDES case"
        raise ModelError(f"case {case!r} has no synchronous machines (no SynGen model): nothing to linearize{hint}")
    if machines == "classical":
        ss = _classical(andes, ss, damping)
    sink = io.StringIO()
    with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
        ss.PFlow.run()
    if not ss.PFlow.converged:
        raise AssumptionError(
            f"the power flow of case {case!r} did not converge ({ss.PFlow.niter} iterations, mismatch "
            f"{float(ss.PFlow.mis[-1]) if len(ss.PFlow.mis) else float('nan'):.3g}): no operating point to "
            "linearize at; check the case's dispatch and voltages"
        )
    with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
        ss.EIG.run()
    A = np.array(ss.EIG.As, dtype=float)
    state_names = tuple(str(s) for s in ss.EIG.x_name)
    position = {name: i for i, name in enumerate(state_names)}
    names, M, D, d_idx, w_idx, syn_ids = [], [], [], [], [], []
    for _, model in _machine_models(ss):
        for i in range(model.n):
            # ANDES's own name of the state at each address (EIG drops states only where it reduces the model).
            dn, wn = ss.dae.x_name[model.delta.a[i]], ss.dae.x_name[model.omega.a[i]]
            if dn not in position or wn not in position:
                raise ModelError(f"ANDES eliminated the angle or speed of machine {model.name.v[i]} from the state")
            names.append(str(model.name.v[i]))
            M.append(float(model.M.v[i]))
            D.append(float(model.D.v[i]))
            d_idx.append(position[dn])
            w_idx.append(position[wn])
            syn_ids.append(model.idx.v[i])
    M_ = np.asarray(M)
    w_ = np.asarray(w_idx)
    f0 = float(getattr(ss.config, "freq", 60.0))
    if inputs == "power":
        B = np.zeros((A.shape[0], len(names)))
        B[w_, np.arange(len(names))] = 1.0 / M_
        input_machines = tuple(range(len(names)))
    else:
        group, var = _INPUT_GROUP[inputs]
        rows, input_machines_l = [], []
        where = {s: k for k, s in enumerate(syn_ids)}
        for _, model in ss.models.items():
            if not model.n or model.group != group:
                continue
            for i in range(model.n):
                if model.u.v[i] and model.syn.v[i] in where:
                    rows.append(int(getattr(model, var).a[i]))
                    input_machines_l.append(where[model.syn.v[i]])
        if not rows:
            raise ModelError(f"case {case!r} has no {group} model: no {inputs} inputs (use --inputs power)")
        order = np.argsort(input_machines_l, kind="stable")
        rows = [rows[k] for k in order]
        input_machines = tuple(int(input_machines_l[k]) for k in order)
        B = _reduced_inputs(ss, A, rows, inputs)
    return AndesLinearization(
        case=case,
        machines=machines,
        A=A,
        state_names=state_names,
        machine_names=tuple(names),
        M=M_,
        D=np.asarray(D),
        delta_index=np.asarray(d_idx),
        omega_index=w_,
        omega_s=2 * np.pi * f0,
        machine_B=B,
        input_machines=input_machines,
        inputs=inputs,
        pflow_iterations=int(ss.PFlow.niter),
        reducible=_reducible(ss),
    )
