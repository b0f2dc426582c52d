"""All model-based references of a plant at once (what ``sptoolbox reference`` prints)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._core._json import json_number as _num
from ..models import Plant
from ._costs import cost_of_gain, slow_gain_cost, slow_to_full_gain
from ._designs import (
    CompositeSolution,
    GainPerturbation,
    composite_control,
    full_lqr,
    gain_perturbation,
    slow_lqr,
)
from ._lqr import LQRSolution

__all__ = ["MAX_FULL_STATES", "ReferenceSummary", "reference_summary", "network_reference_summary", "eigs_to_list"]


def eigs_to_list(values: np.ndarray) -> list[list[float]]:
    """Eigenvalues as ``[re, im]`` pairs sorted by real part (JSON has no complex numbers)."""
    vals = sorted(np.asarray(values, dtype=complex).ravel(), key=lambda z: (z.real, z.imag))
    return [[float(z.real), float(z.imag)] for z in vals]


@dataclass(frozen=True, eq=False)
class ReferenceSummary:
    """Ground truth for a plant: the designs learned gains are judged against.

    Attributes
    ----------
    plant : Plant
    slow : LQRSolution
        Kbar, Pbar, Jbar (``Jbar = y0' Pbar y0``; without ``x0``, ``trace(T S0 T' Pbar)`` with
        ``S0 = plant.initial_covariance``).
    J_slow_on_full : float
        Cost of ``u = -Kbar y`` on the full plant with the slow weights ``T'QT``
        (docs/theory/singular-perturbation.md#references).
    J_slow_on_full_Qfull : float
        The same gain's cost with the full-state weights ``Q_full``, ``R_full``.
    full : LQRSolution or None
        Full-order optimum with ``Q_full``, ``R_full`` (gain on ``[y; z]``); ``None`` when the full-order
        references were skipped (``full_order_skipped`` says why).
    composite : CompositeSolution or None
    J_composite : float
        Cost of the composite controller with ``Q_full``, ``R_full`` (``nan`` when skipped).
    perturbation : GainPerturbation or None
        First-order ``dK`` and the exact-slow-model gain (``None`` when the Chang decoupling
        does not converge at this eps).
    full_order_skipped : str or None
        Why the full LQR and the composite controller were not computed (the plant has more states than
        ``max_full_states``); ``None`` when they were.

    Every cost is from the design's ``x0`` or, without one, the expectation over ``x0 ~ N(0, I)`` in the model
    file's coordinates (the original ``x`` of a ``kind = "lti"`` file: ``[y; z]`` has covariance
    ``Tcal Tcal'``); :attr:`Plant.cost_convention` says which.
    """

    plant: Plant
    slow: LQRSolution
    J_slow_on_full: float
    J_slow_on_full_Qfull: float
    full: LQRSolution | None
    composite: CompositeSolution | None
    J_composite: float
    perturbation: GainPerturbation | None
    full_order_skipped: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary; the keys are documented in docs/cli.md."""
        p = self.plant
        s = p.system
        x_coords = p.decomposition is not None

        def full_gain(K: np.ndarray) -> list[list[float]]:
            return (p.gain_to_original(K) if x_coords else K).tolist()

        out: dict[str, Any] = {
            "system": p.name,
            "source": p.source,
            "kind": p.kind,
            "eps": s.eps,
            "n_slow": s.n_slow,
            "n_fast": s.n_fast,
            "n_inputs": s.n_inputs,
            "state_coordinates": p.state_coordinates,
            "x0": None if p.design.x0 is None else (p.decomposition.to_original(p.design.x0) if x_coords
                                                     else p.design.x0).tolist(),
            "cost_initial_state": "x0" if p.design.x0 is not None else "expected over x0 ~ N(0, I)",
            "J_convention": p.cost_convention,
            "names": p.names,
            "design_defaults": list(p.design.defaults),
            "As": s.slow().A.tolist(),
            "Bs": s.slow().B.tolist(),
            "K_slow": self.slow.K.tolist(),
            "P_slow": self.slow.P.tolist(),
            "J_slow": self.slow.J,
            "J_slow_on_full": _num(self.J_slow_on_full),
            "J_slow_on_full_Qfull": _num(self.J_slow_on_full_Qfull),
            "K_full": None if self.full is None else full_gain(self.full.K),
            "J_full": None if self.full is None else self.full.J,
            "K_composite": None if self.composite is None else full_gain(self.composite.K),
            "K_composite_fast": None if self.composite is None else self.composite.Kf.tolist(),
            "J_composite": _num(self.J_composite),
            "full_order_skipped": self.full_order_skipped,
            "eig_slow": eigs_to_list(np.linalg.eigvals(s.slow().A)),
            "eig_fast": eigs_to_list(np.linalg.eigvals(s.A22) / s.eps),
            "poles_slow_closed_loop": eigs_to_list(self.slow.poles),
        }
        if self.perturbation is not None:
            out["dK_first_order"] = self.perturbation.dK.tolist()
            out["K_exact_slow"] = self.perturbation.K_exact.tolist()
        if x_coords:
            out["T"] = p.decomposition.T.tolist()
            out["eps_estimate"] = p.decomposition.eps_estimate
        return out


# Above this many states the full-order references (the full LQR and the composite controller: Riccati equations
# on 2n x 2n pencils, O(n^3) each) take minutes: 65 s for 802 states on a 2-core machine, against 7 s for 402.
MAX_FULL_STATES = 500


def reference_summary(plant: Plant, *, max_full_states: int | None = MAX_FULL_STATES,
                      progress: Callable[[str], None] | None = None) -> ReferenceSummary:
    """Compute every model-based reference for ``plant`` (slow, full, composite, dK).

    Parameters
    ----------
    plant : Plant
        From :func:`sptoolbox.models.load_model` or the catalogue.
    max_full_states : int or None, default 500
        Skip the full-order references (full LQR, composite controller) on plants with more states, saying so
        in ``full_order_skipped``; ``None`` computes them at any size.
    progress : callable, optional
        Called with one line before each step that takes long on a large plant (``sptoolbox reference`` prints
        them on stderr).

    Returns
    -------
    ReferenceSummary
        Costs from the design's ``x0`` or expected over ``x0 ~ N(0, I)`` in the model file's coordinates
        (``x`` for ``kind = "lti"``); full-state gains in :meth:`ReferenceSummary.to_dict` on the same
        coordinates.
    """
    from ..errors import ComputationError, ModelError

    if not isinstance(plant, Plant):
        hint = f" (load it first: load_model({plant!r}))" if isinstance(plant, str) else ""
        raise ModelError(f"reference_summary takes a Plant from sptoolbox.models.load_model; got "
                         f"{type(plant).__name__}{hint}" + ("; a clustered network has network_reference_summary"
                                                             if hasattr(plant, "network") else ""))
    s, d = plant.system, plant.design
    x0, S0 = d.x0, plant.initial_covariance  # one of the two is None
    y0 = None if x0 is None else s.T @ x0
    S0_y = None if S0 is None else s.T @ S0 @ s.T.T
    if max_full_states is not None and (isinstance(max_full_states, bool) or not isinstance(max_full_states, int)
                                        or max_full_states < 1):
        raise ModelError(f"max_full_states must be a positive integer or None; got {max_full_states!r}")
    n = s.n_states

    def say(text: str) -> None:
        if progress is not None:
            progress(text)

    slow = slow_lqr(s, d.Q, d.R, y0=y0, S0=S0_y)
    say(f"the cost of Kbar on the full plant ({n} states: Lyapunov equations)")
    J_sf = slow_gain_cost(s, slow.K, d.Q, d.R, x0=x0, S0=S0)
    J_sf_full = cost_of_gain(s, slow_to_full_gain(s, slow.K), d.Q_full, d.R_full, x0=x0, S0=S0)
    skipped = None
    full = comp = None
    J_c = float("nan")
    if max_full_states is not None and n > max_full_states:
        skipped = (f"{n} states > max_full_states = {max_full_states}: the full LQR and the composite controller "
                   f"(Riccati equations of size {2 * n}) were not computed; raise the limit to compute them "
                   "(`sptoolbox reference --max-full-states N`), which takes minutes at this size")
    else:
        say(f"the full LQR ({n} states: a Riccati equation of size {2 * n})")
        full = full_lqr(s, d.Q_full, d.R_full, x0=x0, S0=S0)
        say(f"the composite controller (a fast Riccati equation of size {2 * s.n_fast})")
        comp = composite_control(s, d.Q_full, d.R_full)
        J_c = cost_of_gain(s, comp.K, d.Q_full, d.R_full, x0=x0, S0=S0)
    say("the first-order gain perturbation (Chang decoupling)")
    try:
        pert = gain_perturbation(s, d.Q, d.R)
    except ComputationError:
        pert = None
    return ReferenceSummary(
        plant=plant,
        slow=slow,
        J_slow_on_full=J_sf,
        J_slow_on_full_Qfull=J_sf_full,
        full=full,
        composite=comp,
        J_composite=J_c,
        perturbation=pert,
        full_order_skipped=skipped,
    )


def network_reference_summary(plant: Any) -> dict[str, Any]:
    """Model-based references of a clustered network, JSON-ready (what ``sptoolbox reference`` prints).

    Keys: ``slow_eigenvalues`` (the r s slowest eigenvalues of A, zero mode included, as the paper counts them),
    ``eps`` (and both estimates), ``K_central`` / ``J_central`` (aggregate slow-model LQR and its cost on the full
    network), ``K_decentral`` (per-cluster decoupled Kbar^alpha) / ``J_decentral``, and the closed-loop slow poles
    of the centralized design (paper Section 7.1 quotes them for Q = 10 I).
    """
    from ._network import central_reference, decentral_gain_cost, decentral_reference, reduced_gain_cost

    net, d = plant.network, plant.design
    central = central_reference(net, d.Q, d.R)
    dec = decentral_reference(net, list(d.Q_cluster), list(d.R_cluster))
    return {
        "system": plant.name,
        "source": plant.source,
        "kind": plant.kind,
        "n_agents": net.n_agents,
        "n_clusters": net.n_clusters,
        "state_dim": net.state_dim,
        "cluster_sizes": list(net.cluster_sizes),
        "eps": net.eps,
        "eps_coupling": net.eps_coupling,
        "eps_spectral": net.eps_spectral,
        "slow_eigenvalues": eigs_to_list(net.slow_eigenvalues()),
        "As": central.As.tolist(),
        "Bs": central.Bs.tolist(),
        "K_central": central.K.tolist(),
        "J_central": _num(reduced_gain_cost(net, central.K, d.Q, d.R, x0=d.x0)),
        "poles_central_slow": eigs_to_list(central.poles),
        "K_decentral": [np.asarray(k).tolist() for k in dec.K],
        "J_decentral": _num(decentral_gain_cost(net, list(dec.K), list(d.Q_cluster), list(d.R_cluster),
                                                x0=d.x0).J),
        "cost_initial_state": "x0" if d.x0 is not None else "expected over x0 ~ N(0, I)",
        "J_convention": "from the model file's x0 (in its coordinates x)" if d.x0 is not None
        else "expected over x0 ~ N(0, I) in the model file's coordinates x",
        "design_defaults": list(d.defaults),
    }
