"""Results of :func:`q_sizing`: one row per q tried, and the range with the evidence for each end."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._format import fmt, jsonable

__all__ = ["QRow", "QSizing"]


@dataclass(frozen=True, eq=False)
class QRow:
    """Evaluation of one q.

    Attributes
    ----------
    q : float
    n_iter : int
        Number of Kleinman steps (gains ``K_0 .. K_n_iter``).
    converged : bool
    theorem3_margin : float or None
        ``min_k [lambda_min(q Q0) - lambda_max(R) ||dK_k||^2]`` (``-inf`` when some ``K_k`` does not
        stabilize the reduced model, so Theorem 3 does not apply); ``None`` without a learning-error model.
    theorem3_matrix_margin : float or None
        ``min_k lambda_min(q Q0 + K_(k+1)' R K_(k+1) - dK_k' R dK_k)`` (the sharper matrix condition).
    theorem3_worst : int or None
        Step k with the smallest margin.
    max_dK : float or None
        ``max_k ||dK_k||_2``.
    eps_stars : list of float or None
        eps* of ``K_0, K_1, ...``.
    min_eps_star : float or None
    weakest : int or None
        Iterate with the smallest eps*.
    all_stable_on_full : bool
        Every iterate stabilizes the full plant at eps (eigenvalues).
    first_unstable : int or None
    K_final : ndarray of shape (m, r)
    note : str
    """

    q: float
    n_iter: int
    converged: bool
    theorem3_margin: float | None
    theorem3_matrix_margin: float | None
    theorem3_worst: int | None
    max_dK: float | None
    eps_stars: list[float | None]
    min_eps_star: float | None
    weakest: int | None
    all_stable_on_full: bool
    first_unstable: int | None
    K_final: np.ndarray
    note: str = ""

    @property
    def theorem3_holds(self) -> bool | None:
        """The sufficient condition holds at every step."""
        return None if self.theorem3_margin is None else bool(self.theorem3_margin > 0)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return jsonable(
            {
                "q": self.q,
                "n_iter": self.n_iter,
                "converged": self.converged,
                "theorem3_holds": self.theorem3_holds,
                "theorem3_margin": self.theorem3_margin,
                "theorem3_matrix_margin": self.theorem3_matrix_margin,
                "theorem3_worst_step": self.theorem3_worst,
                "max_dK": self.max_dK,
                "min_eps_star": self.min_eps_star,
                "weakest_iterate": self.weakest,
                "eps_stars": self.eps_stars,
                "all_stable_on_full": self.all_stable_on_full,
                "first_unstable": self.first_unstable,
                "K_final": self.K_final,
                "note": self.note,
            }
        )


@dataclass(frozen=True, eq=False)
class QSizing:
    """Result of :func:`q_sizing`.

    Attributes
    ----------
    eps : float
    Q0 : ndarray of shape (r, r)
    R : ndarray of shape (m, m)
    K0 : ndarray of shape (m, r)
    rows : tuple of QRow
        The grid (and the refinement points), sorted by q.
    q_low, q_high : float or None
        Ends of the range (``None`` when the condition holds nowhere on the grid).
    q_low_evidence, q_high_evidence : dict
        The rows on either side of each end and the rule applied.
    learning_error : str
        The learning-error model (see the module docstring).
    iterates_model : str
        Which model the iterates were computed on.
    notes : tuple of str
    """

    eps: float
    Q0: np.ndarray
    R: np.ndarray
    K0: np.ndarray
    rows: tuple[QRow, ...]
    q_low: float | None
    q_high: float | None
    q_low_evidence: dict[str, Any]
    q_high_evidence: dict[str, Any]
    learning_error: str
    iterates_model: str
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def range(self) -> tuple[float, float] | None:
        """``(q_low, q_high)`` when non-empty."""
        if self.q_low is None or self.q_high is None or self.q_low > self.q_high:
            return None
        return (self.q_low, self.q_high)

    @property
    def direct_range(self) -> tuple[float, float] | None:
        """Smallest and largest q tried at which every iterate stabilizes the full plant (eigenvalues)."""
        qs = [r.q for r in self.rows if r.all_stable_on_full]
        return (min(qs), max(qs)) if qs else None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (documented in docs/certify.md)."""
        return jsonable(
            {
                "eps": self.eps,
                "Q0": self.Q0,
                "R": self.R,
                "K0": self.K0,
                "q_low": self.q_low,
                "q_high": self.q_high,
                "range": None if self.range is None else list(self.range),
                "direct_range": None if self.direct_range is None else list(self.direct_range),
                "q_low_evidence": self.q_low_evidence,
                "q_high_evidence": self.q_high_evidence,
                "learning_error": self.learning_error,
                "iterates_model": self.iterates_model,
                "rows": [r.to_dict() for r in self.rows],
                "notes": list(self.notes),
            }
        )

    def __str__(self) -> str:
        lines = [f"Q-sizing for Q = q Q0 on the full plant at eps = {self.eps:g}"]
        lines.append(f"  learning error    {self.learning_error}")
        lines.append(f"  iterates          {self.iterates_model}")
        for label, q, evd in (
            ("q_low ", self.q_low, self.q_low_evidence),
            ("q_high", self.q_high, self.q_high_evidence),
        ):
            bind = evd.get("binding")
            tag = {"theorem3": "(Thm 3)", "eps_star": "(eps*)"}.get(bind, "(edge)" if evd.get("at_grid_edge") else "")
            lines.append(f"  {label} {tag:<10} {fmt(q):<10} {evd.get('summary', '')}")
        rng = self.range
        lines.append(f"  range             {'empty' if rng is None else f'[{fmt(rng[0])}, {fmt(rng[1])}]'}")
        d = self.direct_range
        lines.append(
            "  direct check      "
            + (
                "no q tried keeps every iterate stabilizing"
                if d is None
                else f"every iterate stabilizes the full plant for the q tried in [{fmt(d[0])}, {fmt(d[1])}]"
            )
        )
        lines.append("      q        Thm3 margin   max||dK||   min eps*   weakest  all stable")
        for r in self.rows:
            weakest = "-" if r.weakest is None else f"K_{r.weakest}"
            lines.append(
                f"  {r.q:>9.4g}  {fmt(r.theorem3_margin, 4):>12}  {fmt(r.max_dK, 4):>10}  {fmt(r.min_eps_star, 4):>9}"
                f"  {weakest:>7}  {'yes' if r.all_stable_on_full else 'NO'}"
            )
        for note in self.notes:
            lines.append(f"  note: {note}")
        return "\n".join(lines)
