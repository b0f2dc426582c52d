"""Khalil's composite-Lyapunov bound on eps (Nonlinear Systems, 3rd ed., §11.5, Theorem 11.3).

For the closed loop ``y' = F11 y + F12 z``, ``eps z' = F21 y + F22 z`` put ``h = F22^-1 F21`` and
``w = z + h y`` (distance from the slow manifold). Then ``y' = F0 y + F12 w`` and
``eps w' = F22 w + eps h (F0 y + F12 w)``. With ``V = y' Ps y`` (``F0' Ps + Ps F0 = -I``) and
``W = w' Pf w`` (``F22' Pf + Pf F22 = -I``), Khalil's constants are

    a1 = a2 = 1,  b1 = 2 ||Ps F12||,  b2 = 2 ||Pf h F0||,  gamma = 2 ||Pf h F12||,

and the composite function ``(1 - d) V + d W`` with ``d = b1 / (b1 + b2)`` proves stability for
``eps < eps_d = a1 a2 / (a1 gamma + b1 b2)``. The bound is valid but typically 10-400 times below the
exact eps* (norm bounds on cross terms), so it is reported for teaching and comparison only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ._closed_loop import ClosedLoop

__all__ = ["KhalilBound", "khalil_bound"]


@dataclass(frozen=True)
class KhalilBound:
    """Khalil's eps bound.

    Attributes
    ----------
    value : float or None
        ``eps_d``; ``None`` when ``F0`` or ``F22`` is not Hurwitz (the theorem does not apply).
    a1, a2, b1, b2, gamma : float
        The constants of Theorem 11.3 (``nan`` when not applicable).
    note : str
    """

    value: float | None
    a1: float = float("nan")
    a2: float = float("nan")
    b1: float = float("nan")
    b2: float = float("nan")
    gamma: float = float("nan")
    note: str = "conservative (sufficient only): composite Lyapunov function with norm-bounded cross terms"


def khalil_bound(loop: ClosedLoop) -> KhalilBound:
    """Khalil's composite-Lyapunov bound ``eps_d`` for a closed loop.

    Parameters
    ----------
    loop : ClosedLoop

    Returns
    -------
    KhalilBound
    """
    v = loop.validity()
    if not v["valid"]:
        return KhalilBound(value=None, note="not applicable: F0 or F22 is not Hurwitz")
    r, F = loop.r, loop.AF
    F12, F22 = F[:r, r:], F[r:, r:]
    F0 = loop.reduced()
    h = np.linalg.solve(F22, F[r:, :r])
    Ps = sla.solve_continuous_lyapunov(F0.T, -np.eye(r))
    Pf = sla.solve_continuous_lyapunov(F22.T, -np.eye(F22.shape[0]))
    a1 = a2 = 1.0  # lambda_min of the identity right-hand sides
    b1 = 2.0 * float(np.linalg.norm(Ps @ F12, 2))
    b2 = 2.0 * float(np.linalg.norm(Pf @ h @ F0, 2))
    gamma = 2.0 * float(np.linalg.norm(Pf @ h @ F12, 2))
    denom = a1 * gamma + b1 * b2
    value = float("inf") if denom == 0 else a1 * a2 / denom
    return KhalilBound(value=value, a1=a1, a2=a2, b1=b1, b2=b2, gamma=gamma)
