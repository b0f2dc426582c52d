"""What an experiment returns: the :class:`Verdict` of a gain and the :class:`LearningRun` around it."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._core._json import json_number as _num
from ..learn import GainUncertainty, OffPolicyADP
from ..sim import Trajectory
from ._settings import LearningSettings

__all__ = ["Verdict", "LearningRun", "OutputLearningRun", "VERDICT_KEYS"]


@dataclass(frozen=True)
class Verdict:
    """How a learned gain compares with the model-based ground truth: the one shape every judge returns.

    Attributes
    ----------
    reference_K : ndarray of shape (m, d) or None
        The reference gain on the learner's signal (Kbar, the aggregate Kbar, the block-diagonal decoupled
        Kbar^alpha, or the full LQR gain).
    K_rel_gap : float or None
        ``||K - K_ref|| / ||K_ref||`` (Frobenius).
    J_on_full : float or None
        Cost of the learned gain on the full plant; ``inf`` if it does not stabilize.
    J_reference : float or None
        The same cost of the reference gain.
    stable : bool or None
        Whether the learned gain stabilizes the full plant (closed-loop eigenvalues).
    max_real_pole : float or None
        Largest real part of the full closed-loop eigenvalues.
    extra : dict
        Further comparisons; ``structured`` (decentral, small networks): the best block-diagonal gain for the
        full network cost, ``{"status", "K", "J", "K_rel"}``.

    A verdict without a model (learning from recorded data alone) has every field None and ``extra`` empty.
    """

    reference_K: np.ndarray | None = None
    K_rel_gap: float | None = None
    J_on_full: float | None = None
    J_reference: float | None = None
    stable: bool | None = None
    max_real_pole: float | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """The fields as a dict (keys :data:`VERDICT_KEYS`), e.g. for ``LearningRun(**verdict.as_dict())``."""
        return {key: getattr(self, key) for key in VERDICT_KEYS}


#: The keys of :meth:`Verdict.as_dict` (and of the dicts :func:`judge` and :func:`judge_network` return).
VERDICT_KEYS = tuple(f.name for f in dataclasses.fields(Verdict))


@dataclass(frozen=True, eq=False)
class LearningRun:
    """A learned gain together with the data it used and how it compares with the ground truth.

    Attributes
    ----------
    learner : OffPolicyADP
        The fitted learner (``K_``, ``P_``, ``history_``...).
    learner_kind : {"slow", "full", "central", "decentral"}
    trajectory : Trajectory
        The data the learner saw.
    plant : Plant, NetworkPlant or None
        The model used to generate and judge (``None`` when learning from recorded data alone).
    reference_K : ndarray or None
        Kbar (slow learner) or the full LQR gain (full learner).
    K_rel_gap : float or None
        ``||K - K_ref|| / ||K_ref||`` (Frobenius).
    J_on_full : float or None
        Cost of the learned gain on the full plant (slow: weights ``T'QT``; full: ``Q_full``); ``inf`` if it
        does not stabilize.
    J_reference : float or None
        The same cost of the reference gain.
    stable : bool or None
        Whether the learned gain stabilizes the full plant (closed-loop eigenvalues).
    max_real_pole : float or None
        Largest real part of the full closed-loop eigenvalues.
    timings : dict
        ``simulate_s`` and ``learn_s`` in seconds (wall clock); where they ran, ``observe_s``,
        ``uncertainty_s``, ``closed_loop_s`` and ``closed_loop_cpu_s`` (process CPU of the observer loop).
    settings : LearningSettings or None
    exploration : object or None
        The exploration signal used in simulation.
    discard : float
        Seconds of initial data the learner dropped.
    extra : dict
        Further comparisons (e.g. ``structured``: the best decentralized gain for the full network cost).
    uncertainty : GainUncertainty or None
        What the data alone say about the gain (block jackknife, :meth:`~sptoolbox.learn.OffPolicyADP.
        uncertainty`); None when ``settings.uncertainty_blocks`` is None.
    notes : dict
        How the defaults were chosen from the plant's modes (``band``, ``discard``, ``record``); empty when
        every setting was given.
    """

    learner: OffPolicyADP
    learner_kind: str
    trajectory: Trajectory
    plant: Any
    reference_K: np.ndarray | None
    K_rel_gap: float | None
    J_on_full: float | None
    J_reference: float | None
    stable: bool | None
    max_real_pole: float | None
    timings: dict[str, float] = field(default_factory=dict)
    settings: LearningSettings | None = None
    exploration: Any = None
    discard: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)
    uncertainty: GainUncertainty | None = None
    notes: dict[str, str] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary; keys documented in docs/cli.md (``sptoolbox learn --json``)."""
        L = self.learner
        eps = None
        if self.plant is not None:
            eps = self.plant.network.eps if hasattr(self.plant, "network") else self.plant.system.eps
        out: dict[str, Any] = {
            "learner": self.learner_kind,
            "system": None if self.plant is None else self.plant.name,
            "eps": eps,
            "K": L.K_.tolist(),
            "P": L.P_.tolist(),
            "iterations": int(L.n_iter_),
            "converged": bool(L.converged_),
            "samples": int(L.n_samples_),
            # The rank condition needs at least one interval per unknown: the least data that could do.
            "min_samples": int(L.unknowns_),
            "unknowns": int(L.unknowns_),
            "rank": int(L.rank_),
            "condition": float(L.condition_),
            "residual": _num(L.residual_),
            "exploration_time": float(L.exploration_time_),
            "interval": float(L.interval_),
            "discard": float(self.discard),
            "history": _history(L.history_),
            "reference": {"K": None if self.reference_K is None else self.reference_K.tolist(),
                          "J_on_full": _num(self.J_reference),
                          "what": self.extra.get("reference_what", _REFERENCE_WHAT[self.learner_kind])},
            "gap": {"K_rel": _num(self.K_rel_gap)},
            "J_on_full": _num(self.J_on_full),
            "certificate": {"stable": self.stable, "max_real_pole": _num(self.max_real_pole),
                            "method": None if self.stable is None else "eigenvalues of the full closed loop"},
            "timings": {k: float(v) for k, v in self.timings.items()},
        }
        if self.learner_kind == "decentral":
            out["gains"] = [g.tolist() for g in L.gains_]
        if hasattr(L, "summary"):  # the decentralized learner of a plant with areas: one block per area
            out["areas"] = L.summary()
        for key in ("structured", "centralized", "blocks_of_Kbar", "area_models"):
            if key in self.extra:
                out["reference"][key] = self.extra[key]
        if "J_convention" in self.extra:  # whose initial state the costs are over (x0 of the file, or N(0, I))
            out["J_convention"] = self.extra["J_convention"]
        out["uncertainty"] = None if self.uncertainty is None else self.uncertainty.to_dict()
        if self.exploration is not None:
            drawn = [float(b) for b in self.exploration.band]
            designed = None if self.settings is None else self.settings.band
            out["exploration"] = {"band": drawn,  # kept: the range of the drawn frequencies, as before
                                  "band_drawn": drawn,
                                  "band_designed": None if designed is None else [float(b) for b in designed],
                                  "n_per_input": int(self.exploration.n_per_input),
                                  # RMS of e(t) on each input channel: the size of the test signal injected.
                                  "rms_per_input": [float(v) for v in
                                                    np.sqrt(0.5 * np.sum(self.exploration.amplitudes**2, axis=1))],
                                  "seed": None if self.settings is None else self.settings.seed,
                                  "rule": dict(self.notes)}
            if "within_cluster_gain" in self.extra:
                out["exploration"]["within_cluster_gain"] = float(self.extra["within_cluster_gain"])
        return out


def _history(history: list[Any]) -> list[Any]:
    """Per-iteration summaries; a decentralized learner has one history per cluster (a list of lists)."""
    if history and isinstance(history[0], list):
        return [_history(h) for h in history]
    return [{"k": int(h.k), "dP": _num(h.dP), "dK": _num(h.dK), "relative_residual": _num(h.relative_residual),
             "K": h.K.tolist()} for h in history]


_REFERENCE_WHAT = {
    "slow": "Kbar (slow LQR on As, Bs)",
    "full": "full LQR",
    "central": "aggregate Kbar (LQR of the cluster-average slow model)",
    "decentral": "decoupled Kbar^alpha per cluster (block diagonal)",
}


@dataclass(frozen=True, eq=False)
class OutputLearningRun(LearningRun):
    """A :class:`~sptoolbox.experiment.LearningRun` of the output-feedback learner, with the observer's summary.

    Attributes
    ----------
    observer : dict
        What :meth:`to_dict` reports under ``observer`` (keys documented in docs/cli.md).
    closed_loop : ObserverLoop or None
        The learned gain applied to the observer's estimate, ``u = -K T x_hat``, and to the true slow state,
        simulated from the design's ``x0`` (networks without one: :func:`sptoolbox.models.network_initial_state`)
        (:func:`~sptoolbox.experiment.simulate_observer_loop`); None with ``closed_loop=False`` or for an SP plant
        without ``x0``. Reported under ``closed_loop``.
    """

    observer: dict[str, Any] = field(default_factory=dict)
    closed_loop: Any = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary: the keys of ``sptoolbox learn --json`` plus ``observer`` (and ``closed_loop``)."""
        kind = self.learner_kind
        base_kind = {"output": "slow", "output-central": "central", "output-full": "full"}.get(kind, kind)
        out = LearningRun.to_dict(dataclasses.replace(self, learner_kind=base_kind))
        out["learner"] = kind
        out["observer"] = self.observer
        if self.closed_loop is not None:
            out["closed_loop"] = self.closed_loop.to_dict()
        return out
