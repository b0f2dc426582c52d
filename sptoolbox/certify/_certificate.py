"""The :class:`Certificate` result: what a gain provably does on the full eps-plant."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._cost import CostBound
from ._decay import DecayRate
from ._eps_bar import EpsBar
from ._format import eigs, fmt, jsonable
from ._khalil import KhalilBound
from ._lmi_common import MARGIN
from ._pencil import EpsStar
from ._weights import Weights

__all__ = ["Certificate"]


@dataclass(frozen=True, eq=False)
class Certificate:
    """What a gain provably does on the full plant.

    Attributes
    ----------
    eps : float
        The plant's eps the verdict is about.
    n_slow, n_fast, n_inputs : int
    gain_kind : str
        ``"slow"`` (``u = -K y``) or ``"full"`` (``u = -K [y; z]``).
    K : ndarray of shape (m, r) or (m, n)
        The gain on ``y`` (slow) or ``[y; z]`` (full).
    K_full : ndarray of shape (m, n)
        The same gain on ``[y; z]``.
    stable : bool or None
        Verdict at ``eps``: ``True`` only with a re-checked Lyapunov certificate that the eigenvalues
        confirm (the decay-rate one at eps, or the eps_bar cover when it holds eps), ``False`` only when the
        LMI is infeasible and an eigenvalue has Re >= 0, ``None`` otherwise (solver failure, inaccurate answer,
        disagreement): see ``status``.
    status : str
        Status of the stability certificate: ``"optimal"`` (LMI), ``"solved"`` (Lyapunov equation),
        ``"infeasible"``, ``"marginal"``, ``"optimal_inaccurate"``, ``"infeasible_inaccurate"``,
        ``"unverified"``, ``"time_limit"``, ``"solver_failed"``, ``"inconsistent"`` (certificate and
        eigenvalues disagree) or ``"eps_bar"`` (the decay-rate certificate at eps failed, but the re-checked
        eps_bar cover holds eps and the eigenvalues agree: stable).
    method : str
        ``"lmi"`` (decay-rate LMI) or ``"lyapunov-equation"`` (fallback for large n or ``lmi=False``).
    solver : str
    eigenvalues : ndarray of shape (n,)
        Closed-loop eigenvalues at ``eps`` (the cross-check).
    max_real_eig : float
    stable_eigenvalues : bool or None
        The eigenvalue verdict alone (``None`` within round-off of the axis).
    decay : DecayRate
    eps_star_result : EpsStar
    eps_bar_result : EpsBar or None
    cost_bound_result : CostBound or None
        Minimized bound at ``eps``: ``J(x0; eps) <= value`` at this eps only. Its Lyapunov certificate holds for
        every eps' in (0, eps] (or (a, eps] on a later piece [a, b] of the eps_bar cover), with a bound
        ``x0' E_eps' P_eps' x0`` that depends on eps'; the uniform bound is ``cost_bound_interval_result``.
    cost_bound_interval_result : CostBound or None
        Sup of the bound over (0, eps_bar_lmi] (minimized on each piece of the cover).
    khalil : KhalilBound
    J_on_full : float
        Exact cost of the gain on the full plant at ``eps`` (``inf`` when unstable).
    J_slow : float or None
        Jbar of the slow LQR with the same Q, R.
    J_full : float or None
        Full-order LQR optimum with ``Q_full``, R.
    weights : Weights
    system_name : str or None
    notes : tuple of str
    seconds : float
    margin : float
        Strictness margin imposed in the LMIs.
    timings : dict
        Seconds per problem.
    transform : ndarray of shape (n, n) or None
        ``Tcal = [T; G]`` when the gains are reported on the original ``x`` of a ``kind = "lti"`` plant
        (``certify(..., in_x=True)``): :meth:`to_dict` then gives ``K`` (full) and ``K_full`` as ``K Tcal``.
    """

    eps: float
    n_slow: int
    n_fast: int
    n_inputs: int
    gain_kind: str
    K: np.ndarray
    K_full: np.ndarray
    stable: bool | None
    status: str
    method: str
    solver: str
    eigenvalues: np.ndarray
    max_real_eig: float
    stable_eigenvalues: bool | None
    decay: DecayRate
    eps_star_result: EpsStar
    eps_bar_result: EpsBar | None
    cost_bound_result: CostBound | None
    cost_bound_interval_result: CostBound | None
    khalil: KhalilBound
    J_on_full: float
    J_slow: float | None
    J_full: float | None
    weights: Weights
    system_name: str | None = None
    notes: tuple[str, ...] = ()
    seconds: float = 0.0
    margin: float = MARGIN
    timings: dict[str, float] = field(default_factory=dict)
    transform: np.ndarray | None = None

    @property
    def state_coordinates(self) -> str:
        """Coordinates of the reported full-state gains: ``"x"`` (the model file's) or ``"[y; z]"``."""
        return "[y; z]" if self.transform is None else "x"

    # ------------------------------------------------------------------ headline numbers
    @property
    def decay_rate(self) -> float | None:
        """Certified decay rate alpha at ``eps`` (``None`` without a certificate)."""
        return self.decay.value

    @property
    def eps_star(self) -> float | None:
        """Stability bound: Hurwitz for every eps in (0, eps_star)."""
        return self.eps_star_result.value

    @property
    def eps_star_method(self) -> str:
        """How ``eps_star`` was obtained."""
        return self.eps_star_result.method

    @property
    def eps_bar_lmi(self) -> float | None:
        """LMI bound: Hurwitz proven for every eps in (0, eps_bar_lmi]."""
        return None if self.eps_bar_result is None else self.eps_bar_result.value

    @property
    def J_bound(self) -> float | None:
        """Guaranteed-cost bound at ``eps`` (at this eps only; the uniform one is :attr:`J_bound_uniform`)."""
        return None if self.cost_bound_result is None else self.cost_bound_result.value

    @property
    def J_bound_uniform(self) -> float | None:
        """A cost bound that holds for every eps' in (0, eps_bar_lmi] at once (the sup over the cover)."""
        cbi = self.cost_bound_interval_result
        return None if cbi is None else cbi.value

    @property
    def eps_khalil(self) -> float | None:
        """Khalil's composite-Lyapunov bound (conservative)."""
        return self.khalil.value

    @property
    def suboptimality_vs_Jbar(self) -> float | None:
        """``(J_on_full - Jbar) / Jbar``."""
        return _rel(self.J_on_full, self.J_slow)

    @property
    def suboptimality_vs_full(self) -> float | None:
        """``(J_on_full - J_full) / J_full``."""
        return _rel(self.J_on_full, self.J_full)

    @property
    def proven(self) -> list[dict[str, Any]]:
        """Each claim with its eps range, method, margin and whether it was re-checked numerically."""
        out: list[dict[str, Any]] = []
        d = self.decay
        if self.stable is True:
            out.append(
                {
                    "claim": f"Acl(eps) is Hurwitz with decay rate >= {d.value:.6g} (V = x'Px, V' <= -2 alpha V)",
                    "eps_range": [self.eps, self.eps],
                    "method": self.method,
                    "margin": _margin_text(self.method, self.margin),
                    "verified": bool(d.check.get("verified")),
                }
            )
        elif self.stable is False:
            out.append(
                {
                    "claim": f"Acl(eps) is not Hurwitz (max Re eig = {self.max_real_eig:.6g}); "
                    "no quadratic Lyapunov function exists",
                    "eps_range": [self.eps, self.eps],
                    "method": f"eigenvalues + {self.method} infeasible",
                    "margin": None,
                    "verified": True,
                }
            )
        es = self.eps_star_result
        if es.value is not None and es.exact:
            open_end = "every eps > 0" if np.isinf(es.value) else f"every eps in (0, {es.value:.6g})"
            out.append(
                {
                    "claim": f"Acl(eps) is Hurwitz for {open_end}"
                    if es.value > 0
                    else "Acl(eps) is not stable for any small eps (validity condition fails)",
                    "eps_range": [0.0, es.value],
                    "method": es.method,
                    "margin": None,
                    "verified": bool(es.check.get("consistent", True)),
                }
            )
        eb = self.eps_bar_result
        if eb is not None and eb.value is not None:
            k = len(eb.pieces)
            how = "one common structured Lyapunov function" if k == 1 else f"{k} structured Lyapunov functions"
            out.append(
                {
                    "claim": f"Acl(eps) is Hurwitz for every eps in (0, {eb.value:.6g}] ({how}, GDB 1998 LMIs; "
                    + ", ".join(f"[{p.lower:.6g}, {p.upper:.6g}]" for p in eb.pieces)
                    + ")",
                    "eps_range": [0.0, eb.value],
                    "method": "lmi-gdb1998" if k == 1 else "lmi-gdb1998-cover",
                    "margin": _margin_text("lmi", self.margin),
                    "verified": eb.verified,
                }
            )
        cb = self.cost_bound_result
        if cb is not None and cb.value is not None:
            out.append(
                {
                    "claim": f"J(x0; eps') <= x0' E P_eps' x0 for every eps' in ({cb.lower:.6g}, {cb.interval:.6g}]; "
                    f"at eps = {self.eps:g} the bound is {cb.value:.6g}",
                    "eps_range": [cb.lower, cb.interval],
                    "method": "lmi-guaranteed-cost",
                    "margin": f"strict inequalities with margin {self.margin:g} * max(1, ||W||)",
                    "verified": bool(cb.check.get("verified")),
                }
            )
        cbi = self.cost_bound_interval_result
        if cbi is not None and cbi.value is not None and eb is not None and eb.value is not None:
            out.append(
                {
                    "claim": f"J(x0; eps') <= {cbi.value:.6g} for every eps' in (0, {eb.value:.6g}] (the sup of the "
                    "guaranteed-cost bound over the eps_bar cover)",
                    "eps_range": [0.0, eb.value],
                    "method": "lmi-guaranteed-cost-sup",
                    "margin": f"strict inequalities with margin {self.margin:g} * max(1, ||W||)",
                    "verified": bool(cbi.check.get("verified", cbi.status == "optimal")),
                }
            )
        kb = self.khalil
        if kb.value is not None:
            out.append(
                {
                    "claim": f"Acl(eps) is Hurwitz for every eps in (0, {kb.value:.6g}) (Khalil, conservative)",
                    "eps_range": [0.0, kb.value],
                    "method": "khalil-composite-lyapunov",
                    "margin": None,
                    "verified": True,
                }
            )
        return out

    # ------------------------------------------------------------------ output
    def to_dict(self, *, matrices: bool = True) -> dict[str, Any]:
        """JSON-ready dictionary (``inf``/``nan`` as strings). Keys are documented in docs/certify.md.

        Parameters
        ----------
        matrices : bool
            Include the Lyapunov matrices (``P`` and the eps-interval blocks).
        """
        es, eb, d = self.eps_star_result, self.eps_bar_result, self.decay
        cb, cbi = self.cost_bound_result, self.cost_bound_interval_result
        frac = None
        if eb is not None and eb.value is not None and es.value is not None and es.exact and np.isfinite(es.value):
            frac = eb.value / es.value
        out: dict[str, Any] = {
            "system": self.system_name,
            "eps": self.eps,
            "n_slow": self.n_slow,
            "n_fast": self.n_fast,
            "n_inputs": self.n_inputs,
            "gain_kind": self.gain_kind,
            "K": self.K if self.transform is None or self.gain_kind == "slow" else self.K @ self.transform,
            "K_full": self.K_full if self.transform is None else self.K_full @ self.transform,
            "state_coordinates": self.state_coordinates,
            "stable": self.stable,
            "status": self.status,
            "method": self.method,
            "solver": self.solver,
            "decay_rate": d.value,
            "decay_rate_eig": d.alpha_eig,
            "stable_eigenvalues": self.stable_eigenvalues,
            "max_real_eig": self.max_real_eig,
            "eigenvalues": eigs(self.eigenvalues),
            "certificate_check": d.check,
            "decay_rate_steps": len(d.steps),
            "eps_star": es.value,
            "eps_star_method": es.method,
            "eps_star_exact": es.exact,
            "eps_star_valid": es.valid,
            "reduced_max_real": es.reduced_max_real,
            "fast_max_real": es.fast_max_real,
            "eps_star_crossings": es.crossings,
            "eps_star_check": es.check,
            "eps_bar_lmi": None if eb is None else eb.value,
            "eps_bar_method": _eps_bar_method(eb),
            "eps_bar_status": "skipped" if eb is None else eb.status,
            "eps_bar_gdb": None if eb is None else eb.gdb_value,
            "eps_bar_pieces": [] if eb is None else [[p.lower, p.upper] for p in eb.pieces],
            "eps_bar_bracket": None if eb is None else list(eb.bracket),
            "eps_bar_check": [] if eb is None else [p.check for p in eb.pieces],
            "eps_bar_steps": 0 if eb is None else len(eb.steps),
            "eps_bar_fraction_of_eps_star": frac,
            "J_bound": None if cb is None else cb.value,
            "J_bound_status": "skipped" if cb is None else cb.status,
            "J_bound_eps": None if cb is None else self.eps,
            "J_bound_certificate_interval": None if cb is None else [cb.lower, cb.interval],
            # (deprecated name of J_bound_certificate_interval, kept for one release: J_bound itself holds at eps)
            "J_bound_interval": None if cb is None else [cb.lower, cb.interval],
            "J_bound_sup_on_eps_bar": None if cbi is None else cbi.value,
            "J_bound_sup_status": "skipped" if cbi is None else cbi.status,
            "J_on_full": self.J_on_full,
            "J_slow": self.J_slow,
            "J_full": self.J_full,
            "suboptimality_vs_Jbar": self.suboptimality_vs_Jbar,
            "suboptimality_vs_full": self.suboptimality_vs_full,
            "cost_initial_state": self.weights.initial_state,
            "J_convention": self.weights.convention,
            "eps_khalil": self.khalil.value,
            "eps_khalil_note": self.khalil.note,
            "khalil_constants": {k: getattr(self.khalil, k) for k in ("a1", "a2", "b1", "b2", "gamma")},
            "statuses": {
                "decay_rate": d.status,
                "eps_bar": "skipped" if eb is None else eb.status,
                "J_bound": "skipped" if cb is None else cb.status,
                "J_bound_sup": "skipped" if cbi is None else cbi.status,
            },
            "margin": self.margin,
            "proven": self.proven,
            "notes": list(self.notes),
            "seconds": self.seconds,
            "timings": self.timings,
        }
        if matrices:
            out["P"] = d.P
            if eb is not None:
                out["eps_bar_P"] = [
                    {"interval": [p.lower, p.upper], "P1": p.P1, "P2": p.P2, "P3": p.P3} for p in eb.pieces
                ]
        return jsonable(out)

    def __str__(self) -> str:
        es, eb, d = self.eps_star_result, self.eps_bar_result, self.decay
        kind = "u = -K y (slow-state gain)" if self.gain_kind == "slow" else (
            "u = -K [y; z] (full-state gain)" if self.transform is None else "u = -K x (full-state gain)")
        name = f" '{self.system_name}'" if self.system_name else ""
        verdict = {True: "STABLE", False: "UNSTABLE", None: "NO VERDICT"}[self.stable]
        # (False: unstable or on the axis; None: within round-off of the axis, undecided)
        agree = {True: "stable", False: "not stable", None: "undecided"}[self.stable_eigenvalues]
        lines = [
            f"Certificate for {kind} on the full plant{name} at eps = {self.eps:g}",
            f"  verdict           {verdict}  [{self.method}, {self.solver}: {self.status}; eigenvalues say {agree}, "
            f"max Re = {self.max_real_eig:.4g}]",
        ]
        if d.value is not None:
            lines.append(f"  decay rate        {d.value:.5g} certified (eigenvalue bound {d.alpha_eig:.5g})")
        es_txt = fmt(es.value)
        if es.value is not None and es.exact and es.value > 0:
            es_txt += "  (Hurwitz for every eps > 0)" if np.isinf(es.value) else f"  (Hurwitz for every eps < {es_txt})"
        if es.value is not None and not es.exact:
            es_txt += "  (estimate)"
        elif es.value is None:
            es_txt = {"skipped": "not computed", "validity-condition": "undecided (see the note)"}.get(
                es.method, "no crossing found (estimate: stable on the sweep)")
        lines.append(f"  eps* ({es.method}){' ' * max(1, 11 - len(es.method))}{es_txt}")
        if eb is None:
            lines.append("  eps_bar (LMI)     skipped")
        elif eb.value is None:
            lines.append(f"  eps_bar (LMI)     none proven ({eb.status})")
        else:
            frac = ""
            if es.value and es.exact and np.isfinite(es.value):
                frac = f", {100 * eb.value / es.value:.1f} % of eps*"
            k = len(eb.pieces)
            pieces = "" if k == 1 else f" by {k} pieces; single-interval GDB {fmt(eb.gdb_value)}"
            lines.append(
                f"  eps_bar (LMI)     {fmt(eb.value)}  (proven for all eps in (0, {fmt(eb.value)}]{frac}{pieces})"
            )
        lines.append(f"  Khalil bound      {fmt(self.khalil.value)}  (conservative)")
        jb, ju = self.J_bound, self.J_bound_uniform
        bound = ""
        if jb is not None:
            # The bound at eps holds at eps only (it is x0' E_eps' P_eps' x0, a function of eps'); the uniform
            # statement is the sup over the eps_bar cover.
            bound = f"  (guaranteed <= {fmt(jb, 6)} at eps = {self.eps:g}"
            if ju is not None and eb is not None and eb.value is not None:
                bound += f"; <= {fmt(ju, 6)} for every eps' in (0, {fmt(eb.value)}]"
            bound += ")"
        J_txt = "undecided (the loop's stability is; see the notes)" if np.isnan(self.J_on_full) else fmt(
            self.J_on_full, 6)
        lines.append(f"  J on full plant   {J_txt}{bound}")
        if self.J_slow is not None:
            lines.append(f"  vs Jbar           {fmt(self.J_slow, 6)}  ({_pct(self.suboptimality_vs_Jbar)})")
        if self.J_full is not None:
            lines.append(f"  vs full optimum   {fmt(self.J_full, 6)}  ({_pct(self.suboptimality_vs_full)})")
        lines.append(f"  cost initial state {self.weights.convention or self.weights.initial_state}")
        for note in self.notes:
            lines.append(f"  note: {note}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return (
            f"Certificate(stable={self.stable}, status={self.status!r}, eps={self.eps:g}, "
            f"eps_star={fmt(self.eps_star)}, eps_bar_lmi={fmt(self.eps_bar_lmi)}, method={self.method!r})"
        )


def _eps_bar_method(eb: EpsBar | None) -> str:
    if eb is None:
        return "skipped"
    return "lmi-gdb1998-cover" if len(eb.pieces) > 1 else "lmi-gdb1998"


def _rel(J: float, ref: float | None) -> float | None:
    if ref is None or not np.isfinite(ref) or ref == 0:
        return None
    if np.isnan(J):  # (an undecidable loop's cost)
        return None
    return (J - ref) / ref if np.isfinite(J) else float("inf")


def _pct(x: float | None) -> str:
    if x is None:
        return "-"
    return "inf" if not np.isfinite(x) else f"{100 * x:+.3g} %"


def _margin_text(method: str, margin: float) -> str:
    if method == "lmi":
        return (
            f"strictness t >= {margin:g}: scaled P >= I and -He(A_F' P_eps) (- 2 alpha E P_eps) >= t I with ||A_F|| = 1"
        )
    return "Lyapunov equation with right-hand side -I"
