"""Model-based reference designs: slow LQR, full LQR, composite control, first-order dK."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla

from ..models import SingularlyPerturbedSystem
from ..models._checks import weight_matrix
from ._lqr import LQRSolution, lqr

__all__ = [
    "slow_lqr",
    "full_lqr",
    "CompositeSolution",
    "composite_control",
    "GainPerturbation",
    "gain_perturbation",
    "low_frequency_slow_model",
    "low_frequency_gain",
]


def slow_lqr(
    system: SingularlyPerturbedSystem, Q: Any, R: Any, *, y0: Any = None, S0: Any = None
) -> LQRSolution:
    """Ideal reduced design: LQR on the slow model ``(As, Bs)`` (the paper's Section 3).

    Parameters
    ----------
    system : SingularlyPerturbedSystem
    Q : float or array_like of shape (r, r)
    R : float or array_like of shape (m, m)
    y0 : array_like of shape (r,), optional
        For ``Jbar = y0' Pbar y0``; without it ``Jbar = trace(Pbar)``.
    S0 : array_like of shape (r, r), optional
        Covariance of a random ``y0``: ``Jbar = trace(S0 Pbar)`` (e.g. ``T Tcal Tcal' T'`` for
        ``x0 ~ N(0, I)`` in the coordinates of a ``kind = "lti"`` file). Not together with ``y0``.

    Returns
    -------
    LQRSolution
        ``K`` is Kbar (m, r), ``P`` is Pbar (r, r), ``J`` is Jbar.

    Examples
    --------
    >>> from sptoolbox.models import load_model
    >>> plant = load_model("chow-kokotovic")
    >>> sol = slow_lqr(plant.system, plant.design.Q, plant.design.R, y0=[1.0, 2.0])
    >>> np.round(sol.K, 4), round(sol.J, 4)
    (array([[3.1623, 1.9962]]), 7.295)
    """
    slow = system.slow()
    Q_ = weight_matrix(Q, system.n_slow, "Q", definite=False)
    R_ = weight_matrix(R, system.n_inputs, "R", definite=True)
    return lqr(slow.A, slow.B, Q_, R_, x0=y0, S0=S0, name="the slow model (As, Bs)")


def full_lqr(
    system: SingularlyPerturbedSystem, Q_full: Any, R: Any, *, x0: Any = None, S0: Any = None
) -> LQRSolution:
    """Full-order optimum: LQR on the full plant ``(A, B)`` with weight ``Q_full``.

    Parameters
    ----------
    system : SingularlyPerturbedSystem
    Q_full : float or array_like of shape (n, n)
    R : float or array_like of shape (m, m)
    x0 : array_like of shape (n,), optional
        For ``J = x0' P x0``; without it (and ``S0``) ``J = trace(P)``.
    S0 : array_like of shape (n, n), optional
        Covariance of a random ``x0`` on ``[y; z]``: ``J = trace(S0 P)`` (``Plant.initial_covariance``).

    Returns
    -------
    LQRSolution
        ``K`` of shape (m, n) acting on ``[y; z]``.
    """
    full = system.full()
    Q_ = weight_matrix(Q_full, system.n_states, "Q_full", definite=False)
    R_ = weight_matrix(R, system.n_inputs, "R", definite=True)
    return lqr(full.A, full.B, Q_, R_, x0=x0, S0=S0, name="the full plant (A, B)")


@dataclass(frozen=True)
class CompositeSolution:
    """Chow-Kokotovic (1976) composite near-optimal controller ``u = -K [y; z]``.

    Attributes
    ----------
    K : ndarray of shape (m, n)
        ``Kc = [(I - Kf A22^-1 B2) Ks + Kf A22^-1 A21, Kf]``.
    Ks : ndarray of shape (m, r)
        Slow gain (slow ARE including the cross terms of the quasi-steady z).
    Kf : ndarray of shape (m, n - r)
        Fast gain (fast ARE on ``(A22, B2, Qz, R)``); zero when ``Qz = 0``.
    slow : LQRSolution
        The slow ARE solution.
    """

    K: np.ndarray
    Ks: np.ndarray
    Kf: np.ndarray
    slow: LQRSolution


def composite_control(system: SingularlyPerturbedSystem, Q_full: Any, R: Any) -> CompositeSolution:
    """Composite controller of Chow & Kokotovic (1976), docs/theory/singular-perturbation.md#composite.

    The slow problem substitutes the quasi-steady state ``z_s = -A22^-1 (A21 y + B2 u)`` into
    the cost ``x' Q_full x + u' R u``, which gives a slow LQR with cross term. The fast problem is
    the LQR of the boundary layer with weight ``Qz`` (the z block of ``Q_full``). With ``Qz = 0``
    (the paper's y-only cost, ``Q_full = T' Q T``) the fast gain is zero and the composite
    controller equals the slow one. Its cost is within O(eps^2) of the full optimum.

    Parameters
    ----------
    system : SingularlyPerturbedSystem
    Q_full : float or array_like of shape (n, n)
    R : float or array_like of shape (m, m)

    Returns
    -------
    CompositeSolution
    """
    r, n, m = system.n_slow, system.n_states, system.n_inputs
    Qf = weight_matrix(Q_full, n, "Q_full", definite=False)
    R_ = weight_matrix(R, m, "R", definite=True)
    A21, A22, B2 = system.A21, system.A22, system.B2
    X = np.linalg.solve(A22, np.hstack([A21, B2]))
    # x = [y; z_s] = Mx y + Mu u on the slow manifold
    Mx = np.vstack([np.eye(r), -X[:, :r]])
    Mu = np.vstack([np.zeros((r, m)), -X[:, r:]])
    Qs = Mx.T @ Qf @ Mx
    Ns = Mx.T @ Qf @ Mu
    Rs = R_ + Mu.T @ Qf @ Mu
    slow = system.slow()
    slow_sol = lqr(
        slow.A,
        slow.B,
        0.5 * (Qs + Qs.T),
        0.5 * (Rs + Rs.T),
        Ns if np.any(Ns) else None,
        name="the composite slow problem (As, Bs)",
    )
    Ks = slow_sol.K
    Qz = Qf[r:, r:]
    if np.allclose(Qz, 0):
        Kf = np.zeros((m, n - r))  # no weight on z: the boundary layer is left alone (it is stable)
    else:
        # The fast ARE needs only detectability of (Qz, A22): A22 is Hurwitz, so it always holds.
        Pf = sla.solve_continuous_are(A22, B2, Qz, R_)
        Kf = np.linalg.solve(R_, B2.T @ Pf)
    iA22 = np.linalg.inv(A22)
    K_y = (np.eye(m) - Kf @ iA22 @ B2) @ Ks + Kf @ iA22 @ A21
    return CompositeSolution(K=np.hstack([K_y, Kf]), Ks=Ks, Kf=Kf, slow=slow_sol)


@dataclass(frozen=True)
class GainPerturbation:
    """First-order sensitivity of the slow LQR gain to eps (docs/theory/singular-perturbation.md#theorem-2).

    Attributes
    ----------
    dK : ndarray of shape (m, r)
        Predicted ``K(eps) - Kbar`` to first order.
    dP : ndarray of shape (r, r)
    dA, dB : ndarray
        ``As(eps) - As`` and ``Bs(eps) - Bs`` from the exact (Chang) slow model.
    K_exact : ndarray of shape (m, r)
        LQR gain of the exact slow model ``(As(eps), Bs(eps))``.
    """

    dK: np.ndarray
    dP: np.ndarray
    dA: np.ndarray
    dB: np.ndarray
    K_exact: np.ndarray


def gain_perturbation(system: SingularlyPerturbedSystem, Q: Any, R: Any) -> GainPerturbation:
    """First-order gain perturbation ``dK`` of Theorem 2 (``K = Kbar + O(eps)``).

    With ``dA = As(eps) - As``, ``dB = Bs(eps) - Bs``, ``Ac = As - Bs Kbar``, ``dP`` solves
    ``Ac' dP + dP Ac + He(Pbar dA) - He(Pbar dB Kbar) = 0`` and ``dK = R^-1 (dB' Pbar + Bs' dP)``.

    Parameters
    ----------
    system : SingularlyPerturbedSystem
    Q : float or array_like of shape (r, r)
    R : float or array_like of shape (m, m)

    Returns
    -------
    GainPerturbation
    """
    R_ = weight_matrix(R, system.n_inputs, "R", definite=True)
    Q_ = weight_matrix(Q, system.n_slow, "Q", definite=False)
    ideal = slow_lqr(system, Q_, R_)
    slow = system.slow()
    exact = system.exact_slow()
    dA = exact.A - slow.A
    dB = exact.B - slow.B
    Pbar, Kbar = ideal.P, ideal.K
    Ac = slow.A - slow.B @ Kbar
    M = Pbar @ dA - Pbar @ dB @ Kbar
    dP = sla.solve_continuous_lyapunov(Ac.T, -(M + M.T))
    dK = np.linalg.solve(R_, dB.T @ Pbar + slow.B.T @ dP)
    K_exact = lqr(exact.A, exact.B, Q_, R_, name="the exact slow model (As(eps), Bs(eps))").K
    return GainPerturbation(dK=dK, dP=dP, dA=dA, dB=dB, K_exact=K_exact)


def low_frequency_slow_model(system: SingularlyPerturbedSystem) -> Any:
    """The slow model that the slow state of the full plant obeys at frequencies far below the fast modes.

    A slow-state learner fits the measured ``y`` and ``u``, not the exact slow subsystem of Chang's decoupling,
    whose state mixes ``y`` with the fast states. Solving ``eps z' = A21 y + A22 z + B2 u`` for ``z`` gives
    ``z = zbar + eps A22^-1 z'`` with the quasi-steady state ``zbar = -A22^-1 (A21 y + B2 u)``; to first order,
    ``z' = -A22^-1 (A21 y' + B2 u')``. Dropping the input-rate term (of size ``eps omega`` for an exploration of
    frequency ``omega``), the slow state obeys

    ``M y' = As y + Bs u``,  ``M = I + eps A12 A22^-2 A21``,

    which is the reduced model ``(As, Bs)`` at ``omega = 0`` (where ``z = zbar`` exactly) and differs from it by
    ``O(eps)`` otherwise. See docs/atlas.md#why-the-learned-gain-is-not-keps.

    Parameters
    ----------
    system : SingularlyPerturbedSystem or Plant

    Returns
    -------
    LTISystem
        ``(M^-1 As, M^-1 Bs)``, shape (r, r) and (r, m).

    Raises
    ------
    AssumptionError
        ``eps A12 A22^-2 A21`` has spectral radius 1 or more: eps far too large for a first-order expansion.
    ModelError
        ``system`` is neither a SingularlyPerturbedSystem nor a Plant of one.
    """
    from ..errors import AssumptionError
    from ..models import LTISystem

    system = _sp_system(system, "low_frequency_slow_model")
    slow = system.slow()
    iA22 = np.linalg.inv(system.A22)
    D = system.eps * system.A12 @ iA22 @ iA22 @ system.A21
    rho = float(np.max(np.abs(np.linalg.eigvals(D)))) if D.size else 0.0
    if not rho < 1.0:
        # M = I + D is then singular or far from I: the first-order expansion in eps says nothing
        raise AssumptionError(f"the low-frequency slow model needs I + eps A12 A22^-2 A21 near I; the correction "
                              f"has spectral radius {rho:.3g} >= 1 at eps = {system.eps:g}: eps is far too large for "
                              "a first-order expansion")
    M = np.eye(system.n_slow) + D
    return LTISystem(A=np.linalg.solve(M, slow.A), B=np.linalg.solve(M, slow.B))


def _sp_system(system: Any, what: str) -> SingularlyPerturbedSystem:
    """A SingularlyPerturbedSystem, or the one of a Plant; anything else is a ModelError naming ``what``."""
    from ..errors import ModelError

    if isinstance(system, SingularlyPerturbedSystem):
        return system
    inner = getattr(system, "system", None)
    if isinstance(inner, SingularlyPerturbedSystem):
        return inner
    raise ModelError(f"{what} takes a SingularlyPerturbedSystem (or a Plant of one, from load_model); got "
                     f"{type(system).__name__}")


def low_frequency_gain(system: SingularlyPerturbedSystem, Q: Any, R: Any) -> np.ndarray:
    """LQR gain of :func:`low_frequency_slow_model` with the slow-state weights ``Q``, ``R``: shape (m, r).

    The gain a slow-state learner converges to when its exploration stays far below the fast modes, to first
    order in eps (the atlas compares the learned gain with it, with ``Kbar`` and with ``K(eps)``).
    """
    system = _sp_system(system, "low_frequency_gain")
    R_ = weight_matrix(R, system.n_inputs, "R", definite=True)
    Q_ = weight_matrix(Q, system.n_slow, "Q", definite=False)
    model = low_frequency_slow_model(system)
    return lqr(model.A, model.B, Q_, R_, name="the low-frequency slow model").K
