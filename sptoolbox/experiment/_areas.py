"""The decentralized learner of an SP / LTI plant with ``areas`` (a power-system import): one slow learner per area.

Each area's coordinator measures its own rows ``slow`` of ``y = T x`` and drives its own columns ``inputs`` of
``u``; it learns its gain block ``K_a`` from those signals alone (:class:`~sptoolbox.learn.SlowStateADP` on the
area's columns, with the area's blocks of ``Q``, ``R`` and of the design ``K0``). The exploration is the slow
learner's (one trajectory of the full plant under ``u = -K0 y + e(t)``); the gain is the block-diagonal
``K`` (m x r) and is judged on the full plant. As everywhere, the model generates the data and judges the gain;
the learners get the trajectory's columns and the weights, never the model.

An area's own signals follow an LTI model of their own only when the other areas barely act on it: a strong
coupling through states the area does not measure (a tie line between two coherent areas, say) leaves its data
far from any model in ``(y_a, u_a)``, and the area's iteration then fails (its first ``P_0`` indefinite).

Unless the area measures that coupling. When every area of the file has a ``power`` row (its electrical power
output ``w_a = power_a . x``, a local PMU measurement; the power import writes it), the simulation records
``w_a`` too and area ``a``'s learner gets it as a measured exogenous signal: ``M_a omega_a' = u_a - w_a -
D_a omega_a`` is a model of the area's own, ``y_a' = F_a y_a + G_a u_a + H_a w_a``, and the learned ``K_a`` is
the LQR gain of ``(F_a, G_a)`` with the area's weights (the tie flow a measured disturbance, as in AGC). The
model-based reference is then that per-area LQR (:func:`area_models`), besides the best block-diagonal gain and
the centralized Kbar.
"""

from __future__ import annotations

import re
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla

from .._core._warn import warn
from ..errors import ConvergenceError, ModelError, WeakSeparationWarning
from ..learn import GainUncertainty, IterationRecord, SlowStateADP
from ..models import Plant
from ..models._split import _moduli, slow_mode_mismatch
from ..sim import Trajectory
from ._run import Verdict
from ._settings import LearningSettings
from ._sp import SP_SPECS, judge_sp
from ._spec import LearnerSpec, Setup
from ._steps import closed_loop_margin, require_stabilizing

__all__ = ["AREA_SPECS", "AreaLearners", "AreaTrajectory", "area_coupling", "area_mask", "area_models",
           "best_area_gain", "judge_areas", "measures_power"]

#: What ``reference.K`` of a decentralized area run is (``reference.what`` of ``learn --json``).
AREA_REFERENCE_WHAT = "per-area diagonal blocks of Kbar"
#: ... when every area measures its electrical power output.
AREA_POWER_REFERENCE_WHAT = "per-area LQR of each area's own model, tie flow as a measured disturbance"
#: Above this relative residual an area's power row does not make its model its own (warned; ~1e-15 when exact).
AREA_MODEL_WARN = 1e-6


def measures_power(areas: Sequence[Any] | None) -> bool:
    """Whether every area has a ``power`` row (then each area's learner gets its measured power output)."""
    return bool(areas) and all(getattr(a, "power", None) is not None for a in areas)


@dataclass(frozen=True, eq=False)
class AreaTrajectory(Trajectory):
    """A simulated record with each area's measured electrical power output.

    Attributes
    ----------
    w : ndarray of shape (n_samples, n_areas)
        Column ``a``: ``w_a = power_a . x`` along the trajectory (what area ``a``'s PMUs read).
    """

    w: np.ndarray | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.w is not None:
            w = np.array(self.w, dtype=float)
            if w.ndim != 2 or w.shape[0] != self.t.shape[0]:
                raise ModelError(f"w must have shape ({self.t.shape[0]}, n_areas); got {w.shape}")
            w.setflags(write=False)
            object.__setattr__(self, "w", w)


def area_models(plant: Plant) -> list[dict[str, Any]]:
    """Each area's own model from its rows of ``T`` and its ``power`` row: ``y_a' = F_a y_a + G_a u_a + H_a w_a``.

    ``(F_a, H_a)`` by least squares of ``T_a A`` onto the rows ``[T_a; power_a]``, ``G_a = T_a B[:, inputs_a]``;
    the residual (relative, over ``[T_a A, T_a B]`` with the other areas' input columns counted as misfit) is about
    round-off when the area's model is exact (the swing model with ``D_i / M_i`` uniform in the area). ``K`` is
    the LQR gain of ``(F_a, G_a)`` with the area's blocks ``Q_a``, ``R_a`` of the design: what area ``a``'s
    learner converges to on exact data.

    Parameters
    ----------
    plant : Plant
        With ``areas`` that all have ``power``.

    Returns
    -------
    list of dict
        Per area: ``name``, ``F`` (r_a, r_a), ``G`` (r_a, m_a), ``H`` (r_a, 1), ``residual`` (float), ``K``
        (m_a, r_a), ``P`` (r_a, r_a).
    """
    s, d = plant.system, plant.design
    full = s.full()
    A, B, T = full.A, full.B, s.T  # on [y; z] = Tcal x
    Q, R = np.asarray(d.Q, dtype=float), np.asarray(d.R, dtype=float)
    Tcal = plant.transform
    out = []
    for a in plant.areas:
        rows, cols = list(a.slow), list(a.inputs)
        others = [j for j in range(B.shape[1]) if j not in cols]
        Ta = T[rows]
        power = np.linalg.solve(Tcal.T, np.asarray(a.power, dtype=float))  # the row on x, carried to [y; z]
        Z = np.vstack([Ta, power[None, :]])
        C = np.linalg.lstsq(Z.T, (Ta @ A).T, rcond=None)[0].T  # (r_a, r_a + 1)
        misfit = np.hstack([C @ Z - Ta @ A, Ta @ B[:, others]])
        residual = float(np.linalg.norm(misfit) / max(np.linalg.norm(np.hstack([Ta @ A, Ta @ B])), 1e-300))
        F, H, G = C[:, : len(rows)], C[:, len(rows):], Ta @ B[:, cols]
        Qa, Ra = Q[np.ix_(rows, rows)], R[np.ix_(cols, cols)]
        P = sla.solve_continuous_are(F, G, Qa, Ra)
        out.append({"name": a.name, "F": F, "G": G, "H": H, "residual": residual, "K": np.linalg.solve(Ra, G.T @ P),
                    "P": P})
    return out


def area_mask(areas: Sequence[Any], m: int, r: int) -> np.ndarray:
    """Boolean (m, r) mask of the entries a decentralized gain may use: ``inputs_a`` x ``slow_a`` of each area."""
    mask = np.zeros((m, r), dtype=bool)
    for a in areas:
        mask[np.ix_(list(a.inputs), list(a.slow))] = True
    return mask


class AreaLearners:
    """One :class:`~sptoolbox.learn.SlowStateADP` per area, each fed the area's own columns; the gains assembled.

    Not a second learner: every area runs the one Kleinman core on ``y[:, slow_a]`` and ``u[:, inputs_a]`` with
    its blocks of the weights. The attributes mirror those of :class:`~sptoolbox.learn.DecentralizedClusterADP`,
    so that a :class:`~sptoolbox.experiment.LearningRun` reports either the same way.

    Parameters
    ----------
    areas : sequence
        Objects with ``name``, ``slow`` (indices into the columns of ``y``) and ``inputs`` (columns of ``u``), the
        index sets partitioning their ranges (the :class:`~sptoolbox.models.Plant` ``areas``).
    Q : ndarray of shape (r, r)
    R : ndarray of shape (m, m)
    K0 : ndarray of shape (m, r)
        Only its diagonal blocks are used (area ``a``'s initial gain is ``K0[inputs_a, slow_a]``).
    tol, max_iter, discard, interval
        As in :class:`~sptoolbox.learn.OffPolicyADP`, shared by the areas.
    signal_names : sequence of str, optional
        Names of the columns of ``y`` (for :meth:`summary`'s ``measures``); default ``y1 .. yr``.

    Attributes
    ----------
    K_ : ndarray of shape (m, r)
        The block-diagonal gain (zero outside the areas' blocks).
    gains_ : list of ndarray
        ``K_a`` of shape (len(inputs_a), len(slow_a)) per area.
    estimators_ : list of SlowStateADP
        The fitted per-area learners.
    P_ : ndarray of shape (r, r)
        The areas' ``P_a`` placed on their slow rows and columns.
    history_ : list of list of IterationRecord
    n_iter_, n_iter_per_area_, converged_, n_samples_, unknowns_, rank_, condition_, residual_
        Largest iteration count, each area's, all converged, intervals, the largest area's unknowns, smallest rank,
        largest condition number, largest final relative residual.
    """

    def __init__(self, *, areas: Sequence[Any], Q: Any, R: Any, K0: Any, tol: float = 1e-8, max_iter: int = 50,
                 discard: float = 0.0, interval: float | None = None,
                 signal_names: Sequence[str] | None = None) -> None:
        self.areas = areas
        self.Q, self.R, self.K0 = Q, R, K0
        self.tol, self.max_iter, self.discard, self.interval = tol, max_iter, discard, interval
        self.signal_names = signal_names

    def fit(self, trajectory: Trajectory, w: Any = None) -> AreaLearners:
        """Learn every area's block from its own columns of ``trajectory.y`` and ``trajectory.u``.

        Parameters
        ----------
        trajectory : Trajectory
            ``t`` (N,), ``y`` (N, r), ``u`` (N, m).
        w : array_like of shape (N, n_areas), optional
            Column ``a``: area ``a``'s measured electrical power output, given to its learner as a measured
            exogenous signal (:meth:`~sptoolbox.learn.OffPolicyADP.fit`). Default: the areas measure only ``y``.

        Returns
        -------
        self

        Raises
        ------
        ConvergenceError
            An area's iteration failed; the message names the area.
        """
        start = time.perf_counter()
        Q, R, K0 = (np.asarray(v, dtype=float) for v in (self.Q, self.R, self.K0))
        m, r = K0.shape
        W = None if w is None else np.asarray(w, dtype=float)
        if W is not None and (W.ndim != 2 or W.shape[1] != len(self.areas)):
            raise ModelError(f"w needs one column per area ({len(self.areas)}); got shape {W.shape}")
        ests = []
        for k, a in enumerate(self.areas):
            rows, cols = list(a.slow), list(a.inputs)
            sub = Trajectory(t=trajectory.t, u=trajectory.u[:, cols], y=trajectory.y[:, rows],
                             interval=trajectory.interval)
            est = SlowStateADP(Q=Q[np.ix_(rows, rows)], R=R[np.ix_(cols, cols)], K0=K0[np.ix_(cols, rows)],
                               tol=self.tol, max_iter=self.max_iter, discard=self.discard, interval=self.interval)
            try:
                ests.append(est.fit(sub, w=None if W is None else W[:, k : k + 1]))
            except ConvergenceError as exc:
                raise ConvergenceError(f"area {a.name}: {str(exc).splitlines()[0]}", exc.history) from None
        self.estimators_ = ests
        self.measures_power_ = W is not None
        self.gains_ = [e.K_ for e in ests]
        K, P = np.zeros((m, r)), np.zeros((r, r))
        for a, e in zip(self.areas, ests, strict=True):
            K[np.ix_(list(a.inputs), list(a.slow))] = e.K_
            P[np.ix_(list(a.slow), list(a.slow))] = e.P_
        self.K_, self.P_ = K, P
        self.history_: list[list[IterationRecord]] = [e.history_ for e in ests]
        self.n_iter_per_area_ = [int(e.n_iter_) for e in ests]
        self.n_iter_ = max(self.n_iter_per_area_)
        self.converged_ = all(e.converged_ for e in ests)
        self.n_samples_ = ests[0].n_samples_
        self.unknowns_ = max(e.unknowns_ for e in ests)
        self.rank_ = min(e.rank_ for e in ests)
        self.residual_ = max(e.residual_ for e in ests)
        self.exploration_time_ = ests[0].exploration_time_
        self.interval_ = ests[0].interval_
        self.learn_time_ = time.perf_counter() - start
        return self

    @property
    def condition_(self) -> float:
        """Largest condition number over the areas."""
        return max(e.condition_ for e in self.estimators_)

    def uncertainty(self, n_blocks: int = 8) -> GainUncertainty:
        """Each area's block jackknife, combined as for the clusters of a network: errors add in quadrature.

        Returns
        -------
        GainUncertainty
            ``K_rel = sqrt(sum_a se_a^2) / ||K||``; per-block values are the worst area's.
        """
        parts = [e.uncertainty(n_blocks=n_blocks) for e in self.estimators_]
        norm_K = float(np.linalg.norm(self.K_)) or 1.0
        se = [p.K_rel * (float(np.linalg.norm(K)) or 1.0) for p, K in zip(parts, self.gains_, strict=True)]
        failed = tuple(f"area {a.name} {msg}" for a, p in zip(self.areas, parts, strict=True) for msg in p.failed)
        n_done = min(len(p.block_K_rel) for p in parts)
        return GainUncertainty(K_rel=float(np.sqrt(np.sum(np.square(se)))) / norm_K,
                               block_K_rel_max=max(p.block_K_rel_max for p in parts),
                               n_blocks=min(p.n_blocks for p in parts),
                               block_K_rel=tuple(max(p.block_K_rel[b] for p in parts) for b in range(n_done)),
                               failed=failed)

    def measures(self, area: Any) -> list[str]:
        """What ``area``'s learner was fed: the names of its rows of ``y`` (the area's own name dropped from
        them), then ``"power"`` when it measured its electrical power output."""
        names = list(self.signal_names) if self.signal_names is not None else None
        out = []
        for i in area.slow:
            name = names[i] if names is not None else f"y{i + 1}"
            out.append(name.removesuffix(f" {area.name}"))
        return out + (["power"] if getattr(self, "measures_power_", False) else [])

    def summary(self) -> list[dict[str, Any]]:
        """Per area: ``name``, ``slow``, ``inputs``, ``measures``, ``K``, ``iterations``, ``converged``,
        ``residual``."""
        return [{"name": a.name, "slow": [int(i) for i in a.slow], "inputs": [int(i) for i in a.inputs],
                 "measures": self.measures(a), "K": e.K_.tolist(), "iterations": int(e.n_iter_),
                 "converged": bool(e.converged_), "residual": float(e.residual_)}
                for a, e in zip(self.areas, self.estimators_, strict=True)]


def best_area_gain(plant: Plant, K_start: np.ndarray, *, max_iter: int = 500) -> dict[str, Any]:
    """The best block-diagonal (decentralized) gain on ``y`` for the full plant's cost, by L-BFGS-B.

    Minimizes ``J(K) = trace(S X)`` over the entries the areas' mask allows, with ``Acl' X + X Acl + T'(Q +
    K'RK)T = 0``, ``Acl = A - B K T`` on the full plant and ``S`` from the design's ``x0`` (or the initial
    covariance of the cost convention); the gradient is ``2 (R K T - B'X) P T'`` with ``Acl P + P Acl' + S = 0``
    (static output feedback). The answer's cost is recomputed with :func:`~sptoolbox.reference.slow_gain_cost`.

    Parameters
    ----------
    plant : Plant
        With ``areas``.
    K_start : ndarray of shape (m, r)
        A stabilizing block-diagonal start.

    Returns
    -------
    dict
        ``status`` (``"optimal"``, or why not), ``K`` (None unless optimal), ``J``, ``iterations``, ``method``.
    """
    from scipy.optimize import minimize

    from ..reference import slow_gain_cost

    s, d = plant.system, plant.design
    full = s.full()
    A, B, T = full.A, full.B, s.T
    mask = area_mask(plant.areas, s.n_inputs, s.n_slow)
    if d.x0 is not None:
        x0 = np.asarray(d.x0, dtype=float).ravel()
        S = np.outer(x0, x0)
    else:
        S = plant.initial_covariance if plant.initial_covariance is not None else np.eye(A.shape[0])
    Q, R = np.asarray(d.Q, dtype=float), np.asarray(d.R, dtype=float)
    J0 = slow_gain_cost(s, K_start, Q, R, x0=d.x0, S0=plant.initial_covariance)
    if not np.isfinite(J0):
        return {"status": "start_not_stabilizing", "K": None, "J": None, "iterations": 0, "method": "L-BFGS-B"}

    # Entries scaled by the start's (a speed gain is hundreds of times an angle gain): every variable is O(1).
    scale = np.where(np.abs(K_start[mask]) > 0, np.abs(K_start[mask]), 1.0)

    def cost(k: np.ndarray) -> tuple[float, np.ndarray]:
        K = np.zeros(mask.shape)
        K[mask] = k * scale
        Acl = A - B @ K @ T
        if np.max(np.linalg.eigvals(Acl).real) >= 0:
            return 1e6, np.zeros_like(k)  # far above the start (scaled to 1): the line search backs off
        X = sla.solve_continuous_lyapunov(Acl.T, -(T.T @ (Q + K.T @ R @ K) @ T))
        P = sla.solve_continuous_lyapunov(Acl, -S)
        grad = 2.0 * (R @ K @ T - B.T @ X) @ P @ T.T
        return float(np.sum(S * X)) / J0, grad[mask] * scale / J0

    res = minimize(cost, np.ones(scale.size) * np.sign(K_start[mask] + (K_start[mask] == 0)), jac=True,
                   method="L-BFGS-B", options={"maxiter": max_iter, "gtol": 1e-9, "ftol": 1e-15})
    K = np.zeros(mask.shape)
    K[mask] = res.x * scale
    J = slow_gain_cost(s, K, Q, R, x0=d.x0, S0=plant.initial_covariance)
    # Optimal: the (scaled, relative) gradient vanishes; L-BFGS-B's own flag also fails when the line search
    # cannot improve a cost already flat to rounding, which is an optimum too.
    gradient = float(np.max(np.abs(cost(res.x)[1]))) if np.isfinite(J) else float("inf")
    # 1e-5 of the start's cost per unit (scaled) gain: L-BFGS-B's line search stops near there on large plants
    # (NPCC's 96 states: 1.7e-6) although the cost no longer moves in its printed digits.
    ok = bool(np.isfinite(J) and J <= J0 * (1 + 1e-12) and gradient < 1e-5)
    return {"status": "optimal" if ok else f"not_converged: {res.message} (gradient {gradient:.3g})",
            "K": K if ok else None, "J": float(J) if ok else None, "iterations": int(res.nit),
            "method": "L-BFGS-B from the blocks of Kbar (or of K0), full-plant cost"}


def judge_areas(plant: Plant, K: np.ndarray) -> Verdict:
    """The :class:`Verdict` of a block-diagonal area gain on the full plant.

    The reference ``K`` is the block-diagonal part of Kbar (its per-area blocks), with its cost; when every area
    measures its power (:func:`measures_power`) it is instead each area's LQR gain of its own model
    (:func:`area_models`: what the areas' learners converge to), and ``extra["blocks_of_Kbar"]`` keeps Kbar's
    blocks and their cost, ``extra["area_models"]`` each area's model residual and gain. ``extra`` also holds
    ``centralized`` (Kbar itself and its cost: what the decentralized structure gives up at best),
    ``structured`` (the best block-diagonal gain for the full-plant cost, :func:`best_area_gain`:
    ``status``, ``K``, ``J``, ``K_rel``) and ``J_convention``.
    """
    from ..reference import slow_gain_cost

    s, d = plant.system, plant.design
    K = np.asarray(K, dtype=float)
    mask = area_mask(plant.areas, s.n_inputs, s.n_slow)
    central = judge_sp(plant, "slow", K)  # J_on_full and stability of u = -K y; the reference is Kbar
    Kbar = np.asarray(central.reference_K)
    blocks = np.where(mask, Kbar, 0.0)
    J_blocks = slow_gain_cost(s, blocks, d.Q, d.R, x0=d.x0, S0=plant.initial_covariance)
    extra: dict[str, Any] = {}
    if measures_power(plant.areas):
        models = area_models(plant)
        ref = np.zeros_like(blocks)
        for a, mdl in zip(plant.areas, models, strict=True):
            ref[np.ix_(list(a.inputs), list(a.slow))] = mdl["K"]
        J_ref = slow_gain_cost(s, ref, d.Q, d.R, x0=d.x0, S0=plant.initial_covariance)
        extra["blocks_of_Kbar"] = {"K": blocks.tolist(), "J_on_full": _finite_or_none(J_blocks),
                                   "what": AREA_REFERENCE_WHAT}
        extra["area_models"] = [{"name": mdl["name"], "residual": mdl["residual"], "K": mdl["K"].tolist(),
                                 "what": "least squares of T_a A onto [T_a; power_a]; K = LQR(F_a, G_a, Q_a, R_a)"}
                                for mdl in models]
        what = AREA_POWER_REFERENCE_WHAT
    else:
        ref, J_ref, what = blocks, J_blocks, AREA_REFERENCE_WHAT
    full = s.full()
    stable, max_re = closed_loop_margin(full.A - full.B @ K @ s.T)
    # The structured optimum starts from Kbar's blocks (whatever the reference), else from the diagonal of K0.
    start = blocks if np.isfinite(J_blocks) else np.where(mask, np.asarray(d.K0 if d.K0 is not None else blocks),
                                                          0.0)
    started = time.perf_counter()
    opt = best_area_gain(plant, start)
    structured = {"status": opt["status"], "K": None if opt["K"] is None else opt["K"].tolist(), "J": opt["J"],
                  "seconds": time.perf_counter() - started,  # a search on the full plant: the run's slow part
                  "K_rel": None if opt["K"] is None else float(np.linalg.norm(K - opt["K"])
                                                               / np.linalg.norm(opt["K"])),
                  "method": opt["method"]}
    extra.update({"J_convention": plant.cost_convention, "structured": structured,
                  "centralized": {"K": Kbar.tolist(), "J_on_full": central.J_reference,
                                  "what": "Kbar (slow LQR on As, Bs), centralized: every input sees every slow state"},
                  "reference_what": what})
    return Verdict(reference_K=ref, K_rel_gap=float(np.linalg.norm(K - ref) / np.linalg.norm(ref)),
                   J_on_full=central.J_on_full, J_reference=J_ref, stable=stable, max_real_pole=max_re, extra=extra)


def _finite_or_none(v: float) -> float | None:
    return float(v) if np.isfinite(v) else None


# --- the pipeline steps -------------------------------------------------------------------------------------------

_SLOW = next(spec for spec in SP_SPECS if spec.name == "slow")

#: Above this :func:`area_coupling` mismatch the decentralized learner warns (the areas' own slow blocks miss
#: the coupled slow model's modes by more than 10 %, the threshold of a given T's slow-mode check).
AREA_COUPLING_WARN = 0.1
#: The refusal of a plant whose model file has no areas.
NO_AREAS = "needs areas in the model file (e.g. from sptoolbox import-andes)"


def _prepare(plant: Plant, settings: LearningSettings, options: dict[str, Any]) -> Setup:
    areas = getattr(plant, "areas", None)
    if not areas:
        raise ModelError(f"the decentral learner {NO_AREAS}; {plant.name} has none")
    setup = _SLOW.prepare(plant, settings, options)  # the slow learner's checks, weights and experiment
    weights = setup.parts["weights"]
    s = plant.system
    K0 = np.asarray(weights["K0"], dtype=float)
    K0_blocks = np.where(area_mask(areas, s.n_inputs, s.n_slow), K0, 0.0)
    if np.any(K0_blocks != K0):
        # The areas start from the diagonal blocks of K0 only: Kleinman needs those to stabilize the plant too.
        full = s.full()
        require_stabilizing(full.A - full.B @ K0_blocks @ s.T,
                            subject="the diagonal blocks of K0 stabilize the full plant", message=(
            "the diagonal blocks of K0 (the areas' initial gains) do not stabilize the full plant (max Re eig of "
            "the closed loop {margin:.4g}): give a K0 whose area blocks alone stabilize it"))
    if measures_power(areas):
        # Measured coupling: each area's learner has a model of its own, and Kleinman needs K0's block to
        # stabilize that model (not only the full plant).
        for a, mdl in zip(areas, area_models(plant), strict=True):
            K0_a = K0_blocks[np.ix_(list(a.inputs), list(a.slow))]
            lam = np.linalg.eigvals(mdl["F"] - mdl["G"] @ K0_a)
            if np.max(lam.real) >= 0:
                raise ModelError(f"area {a.name}: its block of K0 does not stabilize the area's own model (max Re "
                                 f"eig {np.max(lam.real):.4g}); give a K0 whose area blocks stabilize each area")
            if mdl["residual"] > AREA_MODEL_WARN:
                warn(f"area {a.name}: its power row leaves {mdl['residual']:.3g} (relative) of T_a A unexplained: "
                     "the area's signals follow its own model only approximately, and the learned gain may be "
                     "off that model's LQR", WeakSeparationWarning)
        setup.parts["areas"] = tuple(areas)
        setup.parts["K0_blocks"] = K0_blocks
        return setup
    with_power = [a.name for a in areas if getattr(a, "power", None) is not None]
    if with_power and len(with_power) < len(areas):
        warn(f"only {', '.join(with_power)} of the areas have a power row; the areas learn from their own angle and "
             f"speed alone, the power rows unused (give every area its power row, or none: missing in "
             f"{', '.join(a.name for a in areas if getattr(a, 'power', None) is None)})", WeakSeparationWarning)
    mismatch, coupled, alone = area_coupling(plant)
    if mismatch > AREA_COUPLING_WARN:
        warn(
            f"the areas are strongly coupled: the slow model's modes ({_moduli(coupled)} rad/s) and those of each "
            f"area alone ({_moduli(alone)}) are {100 * mismatch:.0f} % apart, so an area's own signals hardly "
            "follow a model of their own and the decentralized design from local data may fail or be far from "
            "the best block-diagonal gain; the slow learner (--learner slow) sees all of y",
            WeakSeparationWarning)
    setup.parts["areas"] = tuple(areas)
    setup.parts["K0_blocks"] = K0_blocks
    return setup


def area_coupling(plant: Plant) -> tuple[float, np.ndarray, np.ndarray]:
    """How far the areas' own blocks of the slow model are from the whole: ``(mismatch, coupled, alone)``.

    ``mismatch`` is :func:`~sptoolbox.models._split.slow_mode_mismatch` of the eigenvalues of the slow model
    with every off-area block zeroed (each area alone, ``alone``) against those of the slow model (``coupled``):
    about the coupling's eps for weakly coupled areas, of order 1 when the coupling makes the slow dynamics (the
    inter-area modes of a grid exist only through its tie lines).
    """
    As = plant.system.slow().A
    r = As.shape[0]
    mask = np.zeros((r, r), dtype=bool)
    for area in plant.areas:
        mask[np.ix_(area.slow, area.slow)] = True
    coupled = np.linalg.eigvals(As)
    alone = np.linalg.eigvals(np.where(mask, As, 0.0))
    return slow_mode_mismatch(alone, coupled), coupled, alone


def _simulate(plant: Plant, setup: Setup, exploration: Any, n_record: int,
              settings: LearningSettings) -> Trajectory:
    """The slow learner's experiment; with ``power`` rows, each area's power output recorded along it."""
    traj = _SLOW.simulate(plant, setup, exploration, n_record, settings)
    areas = setup.parts["areas"]
    if not measures_power(areas) or traj.x is None:
        return traj
    # The model generates the measurement (x is the file's state here): w_a = power_a . x, one column per area.
    W = traj.x @ np.array([a.power for a in areas], dtype=float).T
    return AreaTrajectory(t=traj.t, u=traj.u, y=traj.y, x=traj.x, interval=traj.interval, w=W)


def _fit(plant: Plant, setup: Setup, traj: Trajectory, settings: LearningSettings,
         discard: float) -> tuple[Any, None]:
    w = setup.parts["weights"]
    names = plant.names["slow"] if getattr(plant, "has_names", False) else None
    est = AreaLearners(areas=setup.parts["areas"], Q=w["Q"], R=w["R"], K0=setup.parts["K0_blocks"],
                       tol=settings.tol, max_iter=settings.max_iter, discard=discard, interval=settings.interval,
                       signal_names=names)
    power = getattr(traj, "w", None)
    try:
        return est.fit(traj, w=power), None
    except ConvergenceError as exc:
        text = str(exc).splitlines()[0]
        if "is indefinite" not in text or power is not None:
            raise
        mismatch, coupled, alone = area_coupling(plant)
        # The core's generic list of causes (noise, boundary layer, ...) does not apply here: K0 was checked and
        # the data are exact; keep its first part (the area, the iteration, the eigenvalue) and its residual.
        residual = re.search(r"relative residual ([0-9.eE+-]+)", text)
        text = text.split(": either the initial gain")[0] + (
            f" (relative residual {residual.group(1)})" if residual else "")
        raise ConvergenceError(
            f"{text}; K0 was checked to stabilize the plant, so the area's own signals do not follow an LTI model "
            "of their own: the other areas act on it through states it does not measure (e.g. a tie line), too "
            f"strongly for a decentralized design from these data (the slow model's modes {_moduli(coupled)} "
            f"rad/s, each area alone {_moduli(alone)}: {100 * mismatch:.0f} % apart); the slow learner "
            "(--learner slow) sees all of y; with each area's power output in the model file (the power rows "
            "sptoolbox import-andes writes) the areas learn from their own data",
            exc.history) from None


def _judge(plant: Plant, K: np.ndarray) -> Verdict:
    return judge_areas(plant, K)


AREA_SPECS = (
    LearnerSpec(name="decentral", family="sp", kind="decentral",
                description="one slow learner per area of the model file on its own y rows and inputs (and its "
                "power output, when the file has it); judged against the per-area blocks of Kbar (with power: each "
                "area's own LQR)",
                prepare=_prepare, band=_SLOW.band, simulate=_simulate, fit=_fit, judge=_judge),
)
