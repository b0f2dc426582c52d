"""Design weights attached to a plant (the ``[design]`` table of a model file)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .._core._checks import check_length
from ..errors import ModelError
from ._checks import as_matrix, as_vector, check_shape, weight_matrix
from ._decompose import SPDecomposition
from ._sp import SingularlyPerturbedSystem

__all__ = ["Design", "Plant"]


#: The largest initial-state entry a design accepts: x0 x0' and the costs x0' P x0 stay far from overflow.
X0_LIMIT = 1e100


@dataclass(frozen=True, eq=False)
class Design:
    """LQR design weights and initial data for an SP plant (coordinates ``[y; z]``).

    Attributes
    ----------
    Q : ndarray of shape (r, r)
        Slow-state weight (PSD).
    R : ndarray of shape (m, m)
        Input weight (PD).
    x0 : ndarray of shape (n,) or None
        Initial state; ``None`` means costs are expected values over ``x0 ~ N(0, I)`` in the model file's
        coordinates (see :attr:`Plant.initial_covariance`).
    K0 : ndarray of shape (m, r) or None
        Initial stabilizing slow-state gain (for learning).
    Q_full : ndarray of shape (n, n)
        Full-state weight; defaults to ``T' Q T`` (no weight on z).
    R_full : ndarray of shape (m, m)
        Full-state input weight; defaults to ``R``.
    K0_full : ndarray of shape (m, n) or None
        Initial stabilizing full-state gain.
    defaults : tuple of str
        Names of the fields that took their default value (so reports can say so).
    """

    Q: np.ndarray
    R: np.ndarray
    x0: np.ndarray | None
    K0: np.ndarray | None
    Q_full: np.ndarray
    R_full: np.ndarray
    K0_full: np.ndarray | None
    defaults: tuple[str, ...] = ()

    KEYS: ClassVar[tuple[str, ...]] = ("Q", "R", "x0", "K0", "Q_full", "R_full", "K0_full")

    @classmethod
    def build(cls, n_slow: int, n_states: int, n_inputs: int, **values: Any) -> Design:
        """Validate raw design values (scalars, nested lists or arrays) against the plant sizes."""
        r, n, m = n_slow, n_states, n_inputs
        allowed = set(cls.KEYS)
        unknown = sorted(set(values) - allowed)
        if unknown:
            raise ModelError(f"unknown design key(s) {unknown}; expected some of {sorted(allowed)}")
        defaults = []
        if values.get("Q") is None:
            defaults.append("Q")
        Q = weight_matrix(
            values.get("Q", 1.0) if values.get("Q") is not None else 1.0, r, "Q", definite=False
        )
        if values.get("R") is None:
            defaults.append("R")
        R = weight_matrix(values.get("R") if values.get("R") is not None else 1.0, m, "R", definite=True)
        x0 = values.get("x0")
        if x0 is not None:
            x0 = as_vector(x0, "x0")
            check_length(x0, n, "x0")
            if float(np.max(np.abs(x0), initial=0.0)) > X0_LIMIT:
                # (x0 x0' and the costs x0' P x0 would overflow, reading as "inf": unstable, or "nan")
                raise ModelError(f"x0 entries must be at most {X0_LIMIT:g} in size (found {np.max(np.abs(x0)):.3g}); "
                                 "the cost scales as |x0|^2, so scale x0 down and the cost up")
        K0 = values.get("K0")
        if K0 is not None:
            K0 = as_matrix(K0, "K0")
            check_shape(K0, (m, r), "K0", "inputs by slow states")
        if values.get("Q_full") is None:
            defaults.append("Q_full")
            T = np.hstack([np.eye(r), np.zeros((r, n - r))])
            Q_full = weight_matrix(T.T @ Q @ T, n, "Q_full", definite=False)
        else:
            Q_full = weight_matrix(values["Q_full"], n, "Q_full", definite=False)
        if values.get("R_full") is None:
            defaults.append("R_full")
            R_full = R
        else:
            R_full = weight_matrix(values["R_full"], m, "R_full", definite=True)
        K0_full = values.get("K0_full")
        if K0_full is not None:
            K0_full = as_matrix(K0_full, "K0_full")
            check_shape(K0_full, (m, n), "K0_full", "inputs by states")
        return cls(
            Q=Q, R=R, x0=x0, K0=K0, Q_full=Q_full, R_full=R_full, K0_full=K0_full, defaults=tuple(defaults)
        )

    def to_dict(self, *, include_defaults: bool = False) -> dict[str, Any]:
        """Nested-list form of the fields (``None`` fields and, by default, defaulted fields omitted)."""
        out: dict[str, Any] = {}
        for f in self.KEYS:
            val = getattr(self, f)
            if val is None or (f in self.defaults and not include_defaults):
                continue
            out[f] = np.asarray(val).tolist()
        return out


@dataclass(frozen=True, eq=False)
class Plant:
    """A plant as read from a model file or the catalogue: SP system plus design.

    Attributes
    ----------
    system : SingularlyPerturbedSystem
        The plant in SP coordinates ``[y; z]``.
    design : Design
        Weights, in the same coordinates.
    name : str
        Catalogue name or file stem.
    kind : str
        ``"singularly_perturbed"`` or ``"lti"``.
    decomposition : SPDecomposition or None
        For ``kind = "lti"``: how the original ``x`` maps to ``[y; z]``.
    source : str
        Where the plant came from (path or ``builtin:<name>``).
    description : str
    raw : dict
        The file's content as read.
    state_names : tuple of str or None
        One name per state of the model file (``x`` for ``kind = "lti"``, ``[y; z]`` otherwise), if it gave them.
    input_names : tuple of str or None
        One name per input, if the file gave them.
    slow_names : tuple of str or None
        One name per slow state ``y = T x`` (``kind = "lti"`` with ``T`` only), if the file gave them.
    areas : tuple of Area or None
        ``kind = "lti"`` with ``T`` only: the file's areas (name, machines, slow-state rows, input columns; see
        :mod:`sptoolbox.models._areas_file`), which the decentralized design learns one gain block for.
    """

    system: SingularlyPerturbedSystem
    design: Design
    name: str
    kind: str = "singularly_perturbed"
    decomposition: SPDecomposition | None = None
    source: str = ""
    description: str = ""
    raw: dict[str, Any] = dataclasses.field(default_factory=dict, repr=False)
    state_names: tuple[str, ...] | None = None
    input_names: tuple[str, ...] | None = None
    slow_names: tuple[str, ...] | None = None
    areas: tuple[Any, ...] | None = None

    @property
    def names(self) -> dict[str, list[str]]:
        """Names of the states, inputs and slow states, the file's or the defaults.

        The defaults are those of the data files: ``x1..xn``, ``u1..um``, ``y1..yr``. The slow states of an
        explicit SP plant are its first ``r`` states, so they take the first ``r`` state names.

        Returns
        -------
        dict
            ``states`` (n names), ``inputs`` (m), ``slow`` (r).
        """
        s = self.system
        states = list(self.state_names or (f"x{i + 1}" for i in range(s.n_states)))
        if self.slow_names is not None:
            slow = list(self.slow_names)
        elif self.decomposition is None and self.state_names is not None:
            slow = states[: s.n_slow]
        else:
            slow = [f"y{i + 1}" for i in range(s.n_slow)]
        inputs = list(self.input_names or (f"u{i + 1}" for i in range(s.n_inputs)))
        return {"states": states, "inputs": inputs, "slow": slow}

    @property
    def has_names(self) -> bool:
        """Whether the model file named any of its states, inputs or slow states."""
        return any(v is not None for v in (self.state_names, self.input_names, self.slow_names))

    @property
    def transform(self) -> np.ndarray:
        """``[T; G]`` mapping the original state to ``[y; z]`` (identity for explicit SP plants)."""
        if self.decomposition is None:
            return np.eye(self.system.n_states)
        return self.decomposition.transform

    @property
    def state_coordinates(self) -> str:
        """The coordinates of the model file's state: ``"x"`` for ``kind = "lti"``, ``"[y; z]"`` otherwise."""
        return "[y; z]" if self.decomposition is None else "x"

    @property
    def initial_covariance(self) -> np.ndarray | None:
        """Covariance on ``[y; z]`` of the random initial state of every cost; ``None`` when the design has ``x0``.

        Costs without ``x0`` are expected values over ``x0 ~ N(0, I)`` in the model file's coordinates: for
        ``kind = "lti"`` that is the original state ``x``, so ``[y; z] = Tcal x`` has covariance ``Tcal Tcal'``
        (``Tcal = [T; G]``); for an explicit SP plant it is the identity. Pass it as ``S0`` to the cost
        functions of :mod:`sptoolbox.reference` beside ``x0=plant.design.x0``.

        Returns
        -------
        ndarray of shape (n, n) or None
        """
        if self.design.x0 is not None:
            return None
        Tcal = self.transform
        return Tcal @ Tcal.T

    @property
    def cost_convention(self) -> str:
        """How the costs of this plant treat the initial state, in words (the ``J_convention`` of the outputs)."""
        if self.design.x0 is not None:
            return f"from the model file's x0 (in its coordinates {self.state_coordinates})"
        return f"expected over x0 ~ N(0, I) in the model file's coordinates {self.state_coordinates}"

    def gain_to_original(self, K_full: np.ndarray) -> np.ndarray:
        """Express a full-state gain on ``[y; z]`` as a gain on the original state ``x`` (``K_x = K Tcal``)."""
        return np.asarray(K_full) @ self.transform

    def gain_from_original(self, K_x: np.ndarray) -> np.ndarray:
        """Express a full-state gain on the original state ``x`` as a gain on ``[y; z]`` (``K = K_x Tcal^-1``)."""
        return np.linalg.solve(self.transform.T, np.asarray(K_x, dtype=float).T).T

    def with_eps(self, eps: float) -> Plant:
        """The same plant and design with the system's eps replaced."""
        return dataclasses.replace(self, system=self.system.with_eps(eps))
