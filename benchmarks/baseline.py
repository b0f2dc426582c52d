"""A paper-style, straightforward off-policy ADP implementation: the yardstick of the toolbox's speed.

What the paper (and Jiang & Jiang 2012) describe, implemented directly:

- data: one augmented ODE ``[x; x⊗x; x⊗u]`` integrated with fixed-step RK4 (the Kronecker integrands are
  integrated alongside the plant), sampled at the interval boundaries, so ``I_xx`` and ``I_xu`` are differences
  of the running integrals and ``delta_xx`` a difference of ``x⊗x``;
- unknowns: the full ``vec P_k`` (``n^2``, no symmetric parametrization) and ``vec K_(k+1)`` (``n m``);
- each iteration forms ``Theta_k = [delta_xx, -2 I_xx (I ⊗ K_k' R) - 2 I_xu (I ⊗ R)]`` and
  ``Xi_k = -I_xx vec(Q + K_k' R K_k)`` over all intervals and solves ``Theta_k theta = Xi_k`` with
  ``numpy.linalg.lstsq`` (SVD; ``Theta_k`` is rank deficient by construction, since the columns of ``x_i x_j``
  and ``x_j x_i`` coincide, and the minimum-norm solution gives a symmetric ``P_k``).

Nothing here uses the toolbox's learners: only the exploration signal design and the network are shared, so
both implementations run on the same data sizes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._harness import Problem, case

__all__ = ["BaselineData", "BaselineFit", "baseline_learn", "baseline_simulate"]


@dataclass(frozen=True, eq=False)
class BaselineData:
    """Interval data of the baseline: ``delta_xx`` (N, n^2), ``I_xx`` (N, n^2), ``I_xu`` (N, n m)."""

    delta_xx: np.ndarray
    I_xx: np.ndarray
    I_xu: np.ndarray
    x: np.ndarray  # state at the interval boundaries, (N + 1, n)


@dataclass(eq=False)
class BaselineFit:
    """Result of :func:`baseline_learn`, with the attribute names of the toolbox learners."""

    K_: np.ndarray
    P_: np.ndarray
    n_iter_: int
    converged_: bool
    n_samples_: int
    unknowns_: int
    history_: list[dict[str, float]] = field(default_factory=list)


def baseline_simulate(
    A: np.ndarray,
    B: np.ndarray,
    K0: np.ndarray,
    exploration: Any,
    x0: np.ndarray,
    *,
    n_intervals: int,
    interval: float,
    substeps: int,
) -> BaselineData:
    """Integrate the augmented ODE ``s = [x, x⊗x, x⊗u]`` under ``u = -K0 x + e(t)`` with fixed-step RK4.

    Parameters
    ----------
    A, B : ndarray of shape (n, n), (n, m)
    K0 : ndarray of shape (m, n)
        Behaviour gain.
    exploration : sptoolbox.sim.SumOfSinusoids
        ``e(t)``; evaluated at every RK4 stage as ``sum_j a_ij sin(w_ij t + phi_ij)``.
    x0 : ndarray of shape (n,)
    n_intervals, interval, substeps : int, float, int
        ``substeps`` RK4 steps per learning interval.

    Returns
    -------
    BaselineData
    """
    n, m = B.shape
    freq, amp, phase = exploration.frequencies, exploration.amplitudes, exploration.phases
    Acl = A - B @ K0

    def rhs(t: float, s: np.ndarray) -> np.ndarray:
        x = s[:n]
        e = np.sum(amp * np.sin(freq * t + phase), axis=1)
        u = -K0 @ x + e
        # x⊗x and x⊗u as outer products, raveled row-major: the same vectors as np.kron (which takes 30 us
        # per 25 x 25 product here against 6 us: the baseline is straightforward, not deliberately slow).
        return np.concatenate([Acl @ x + B @ e, np.outer(x, x).ravel(), np.outer(x, u).ravel()])

    h = interval / substeps
    s = np.concatenate([np.asarray(x0, dtype=float), np.zeros(n * n + n * m)])
    boundary = np.empty((n_intervals + 1, s.size))
    boundary[0] = s
    t = 0.0
    for i in range(n_intervals):
        for _ in range(substeps):
            k1 = rhs(t, s)
            k2 = rhs(t + h / 2, s + h / 2 * k1)
            k3 = rhs(t + h / 2, s + h / 2 * k2)
            k4 = rhs(t + h, s + h * k3)
            s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            t += h
        boundary[i + 1] = s
    x = boundary[:, :n]
    xx = np.einsum("ka,kb->kab", x, x).reshape(n_intervals + 1, n * n)
    integrals = np.diff(boundary[:, n:], axis=0)
    return BaselineData(delta_xx=np.diff(xx, axis=0), I_xx=integrals[:, : n * n], I_xu=integrals[:, n * n :], x=x)


def baseline_learn(
    data: BaselineData, Q: np.ndarray, R: np.ndarray, K0: np.ndarray, *, tol: float = 1e-8, max_iter: int = 50
) -> BaselineFit:
    """Off-policy Kleinman iteration with ``n^2 + n m`` unknowns and a full least-squares solve per iteration.

    Stops when ``||P_k - P_(k-1)||_F < tol`` (the toolbox's rule, minus its ``||dK|| < tol`` shortcut) or after
    ``max_iter`` iterations (then ``converged_`` is False; no exception: it is a yardstick).

    Parameters
    ----------
    data : BaselineData
    Q : ndarray of shape (n, n)
    R : ndarray of shape (m, m)
    K0 : ndarray of shape (m, n)
        Stabilizing initial gain.
    tol : float
    max_iter : int

    Returns
    -------
    BaselineFit
    """
    N = data.delta_xx.shape[0]
    n = K0.shape[1]
    m = K0.shape[0]
    K = np.array(K0, dtype=float)
    I_n = np.eye(n)
    IxuR = data.I_xu @ np.kron(I_n, R)  # fixed across iterations
    P_prev = None
    history: list[dict[str, float]] = []
    converged = False
    P = np.zeros((n, n))
    for _ in range(max_iter):
        Theta = np.hstack([data.delta_xx, -2.0 * data.I_xx @ np.kron(I_n, K.T @ R) - 2.0 * IxuR])
        Xi = -data.I_xx @ (Q + K.T @ R @ K).reshape(-1, order="F")
        theta = np.linalg.lstsq(Theta, Xi, rcond=None)[0]
        P = theta[: n * n].reshape((n, n), order="F")
        K = theta[n * n :].reshape((m, n), order="F")
        dP = float(np.linalg.norm(P - P_prev)) if P_prev is not None else float("nan")
        history.append({"dP": dP})
        if P_prev is not None and dP < tol:
            converged = True
            break
        P_prev = P
    return BaselineFit(K_=K, P_=P, n_iter_=len(history), converged_=converged, n_samples_=N,
                       unknowns_=n * n + n * m, history_=history)


@case("baseline_network25_full", skip_quick="paper-style baseline: about 10 s per run; skipped by --quick",
      baseline_of="network25_full")
def baseline_network25_full(quick: bool) -> Problem:
    """Paper-style baseline on the network25_full data sizes: RK4 augmented ODE, n^2 unknowns, lstsq."""
    from .networks import FULL_TOL, network_full_setup

    st = network_full_setup()

    def run_simulation() -> BaselineData:
        return baseline_simulate(st["A"], st["B"], st["K0"], st["exploration"], st["x0"],
                                 n_intervals=st["n_intervals"], interval=st["interval"], substeps=st["substeps"])

    def learn(data: BaselineData) -> BaselineFit:
        return baseline_learn(data, st["Q"], st["R"], st["K0"], tol=FULL_TOL)

    return Problem(
        simulate=run_simulation,
        learn=learn,
        reference_K=st["K_ref"],
        certify=None,
        reference="full LQR of (A, I, 10 I, I) by scipy.linalg.solve_continuous_are",
        notes=[f"same network, exploration, x0, K0, {st['n_intervals']} intervals and stopping tol ({FULL_TOL:g}) "
               f"as network25_full; RK4 with {st['substeps']} steps per interval; no certify phase"],
    )
