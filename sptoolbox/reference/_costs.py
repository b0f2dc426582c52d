"""Costs of gains applied to the full eps-plant (docs/theory/singular-perturbation.md#references)."""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.linalg as sla

from .._core._checks import check_length, stability
from ..errors import DimensionError, ModelError
from ..models import SingularlyPerturbedSystem
from ..models._design import X0_LIMIT

__all__ = ["closed_loop", "cost_of_gain", "lti_gain_cost", "slow_gain_cost", "slow_to_full_gain"]


def slow_to_full_gain(system: SingularlyPerturbedSystem, K: Any) -> np.ndarray:
    """Express a slow-state gain ``u = -K y`` as a full-state gain ``K T`` of shape (m, n)."""
    K = np.atleast_2d(np.asarray(K, dtype=float))
    r, m = system.n_slow, system.n_inputs
    if K.shape != (m, r):
        raise DimensionError(
            f"Incompatible dimensions of K; expected {(m, r)} (inputs by slow states) but found {K.shape}"
        )
    if not np.all(np.isfinite(K)):
        raise ModelError("K has a non-finite entry (NaN or inf)")
    return K @ system.T


def closed_loop(system: SingularlyPerturbedSystem, K_full: np.ndarray) -> np.ndarray:
    """Full closed-loop matrix ``A - B K_full`` in original time, shape (n, n)."""
    full = system.full()
    return full.A - full.B @ K_full


def _initial_weight(n: int, x0: Any, S0: Any) -> np.ndarray:
    if x0 is not None and S0 is not None:
        raise DimensionError("give x0 or S0, not both")
    if x0 is not None:
        x0 = np.asarray(x0, dtype=float).ravel()
        check_length(x0, n, "x0")
        if not np.all(np.isfinite(x0)):
            raise ModelError("x0 has a non-finite entry (NaN or inf)")
        # (|x0| ~ 1e200 would make x0 x0' overflow, and the cost read as "inf", i.e. unstable, or "nan")
        if float(np.max(np.abs(x0), initial=0.0)) > _X0_LIMIT:
            raise ModelError(f"x0 is too large for the cost (max |x0_i| = {np.max(np.abs(x0)):.3g}, at most "
                             f"{_X0_LIMIT:g}): the cost scales as |x0|^2, so compute it for x0 / c and multiply by c^2")
        return np.outer(x0, x0)
    if S0 is not None:
        S0 = np.asarray(S0, dtype=float)
        if S0.shape != (n, n):
            raise DimensionError(f"Incompatible dimensions of S0; expected {(n, n)} but found {S0.shape}")
        if not np.all(np.isfinite(S0)):
            raise ModelError("S0 has a non-finite entry (NaN or inf)")
        return S0
    return np.eye(n)


# The largest initial-state entry a cost accepts (the designs' limit): x0 x0' and x0' P x0 stay far from overflow.
_X0_LIMIT = X0_LIMIT


def cost_of_gain(
    system: SingularlyPerturbedSystem,
    K_full: Any,
    Q_full: Any,
    R: Any,
    *,
    x0: Any = None,
    S0: Any = None,
) -> float:
    """Cost of the full-state feedback ``u = -K_full x`` on the full plant.

    ``J = x0' X x0`` where ``Acl' X + X Acl + Q_full + K' R K = 0``; for random ``x0`` with
    covariance ``S0`` (default ``I``), ``J = trace(S0 X)``.

    Parameters
    ----------
    system : SingularlyPerturbedSystem
    K_full : array_like of shape (m, n)
    Q_full : array_like of shape (n, n)
    R : array_like of shape (m, m)
    x0 : array_like of shape (n,), optional
    S0 : array_like of shape (n, n), optional

    Returns
    -------
    float
        The cost; ``inf`` when the closed loop is not Hurwitz, ``nan`` when double precision cannot decide
        whether it is (:class:`~sptoolbox._core._checks.Stability` status ``"unresolved"``).
    """
    full = system.full()
    return lti_gain_cost(full.A, full.B, K_full, Q_full, R, x0=x0, S0=S0)


def lti_gain_cost(A: Any, B: Any, K: Any, Q: Any, R: Any, *, x0: Any = None, S0: Any = None) -> float:
    """Cost of ``u = -K x`` on ``x' = A x + B u``: ``x0' X x0`` (or ``trace(S0 X)``, default ``S0 = I``).

    ``X`` solves ``Acl' X + X Acl + Q + K' R K = 0`` with ``Acl = A - B K``.

    Parameters
    ----------
    A : array_like of shape (n, n)
    B : array_like of shape (n, m)
    K : array_like of shape (m, n)
    Q : array_like of shape (n, n)
    R : array_like of shape (m, m)
    x0 : array_like of shape (n,), optional
    S0 : array_like of shape (n, n), optional

    Returns
    -------
    float
        ``inf`` when ``A - B K`` is not Hurwitz (``nan`` when double precision cannot decide).
    """
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    n, m = B.shape
    K = np.atleast_2d(np.asarray(K, dtype=float))
    if K.shape != (m, n):
        raise DimensionError(f"Incompatible dimensions of K_full; expected {(m, n)} but found {K.shape}")
    if not np.all(np.isfinite(K)):
        raise ModelError("K_full has a non-finite entry (NaN or inf)")
    W = _initial_weight(n, x0, S0)
    Acl = A - B @ K
    verdict = stability(Acl)
    if not verdict.stable:
        # inf: the loop is not stable. NaN: double precision cannot tell (a gain of 1e17 beside a slow mode),
        # so neither a cost nor "does not stabilize" can be claimed (JSON null).
        return float("nan") if verdict.status == "unresolved" else float("inf")
    Qcl = np.asarray(Q, dtype=float) + K.T @ np.asarray(R, dtype=float) @ K
    X = sla.solve_continuous_lyapunov(Acl.T, -Qcl)
    return float(np.sum(W * X))


def slow_gain_cost(
    system: SingularlyPerturbedSystem,
    K: Any,
    Q: Any,
    R: Any,
    *,
    x0: Any = None,
    S0: Any = None,
) -> float:
    """Cost of the slow-state feedback ``u = -K y`` on the full plant (docs/theory/singular-perturbation.md#references).

    Uses the slow weight ``T'(Q + K'RK)T``, i.e. the paper's y-only cost. For a cost with
    weight on ``z``, call :func:`cost_of_gain` with ``slow_to_full_gain(system, K)``.

    Parameters
    ----------
    system : SingularlyPerturbedSystem
    K : array_like of shape (m, r)
    Q : array_like of shape (r, r)
    R : array_like of shape (m, m)
    x0 : array_like of shape (n,), optional
        Without ``x0`` or ``S0`` the cost is the expectation over ``x0 ~ N(0, I)``.
    S0 : array_like of shape (n, n), optional

    Returns
    -------
    float
        ``inf`` when ``u = -K y`` does not stabilize the full plant.

    Examples
    --------
    >>> from sptoolbox.models import load_model
    >>> plant = load_model("chow-kokotovic")
    >>> round(slow_gain_cost(plant.system, [[3.16228, 1.99620]], 10 * np.eye(2), [[1.0]],
    ...                      x0=plant.design.x0), 3)
    7.784
    """
    Kf = slow_to_full_gain(system, K)
    T = system.T
    return cost_of_gain(system, Kf, T.T @ np.asarray(Q, dtype=float) @ T, R, x0=x0, S0=S0)
