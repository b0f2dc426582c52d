"""Exact simulation that records only the measured signal: states are propagated interval by interval.

The sample-by-sample recursion of :func:`sptoolbox.sim.simulate` costs one ``n x n`` matrix-vector product per
sample. When only ``y = C x`` (``p << n`` rows) is wanted, as for the reduced network designs, the state is needed
at the interval boundaries only:

    x(t_i + T)      = Phi_T x(t_i) + Gamma_T w(t_i)                       (one product per interval)
    y(t_i + j dt)   = (C Phi_j) x(t_i) + (C Gamma_j) w(t_i),  j < substeps (one GEMM for all intervals)

with ``Phi_j = expm(Acl j dt)``. ``C Phi_j`` follows from ``C Phi_(j-1) Phi_dt`` (``p x n`` rows), and
``C Gamma_j = sum_(l<j) (C Phi_l) Gamma_dt E^(j-1-l)`` with ``E = expm(S dt)``, the exosystem's rotation, applied
pair by pair. Everything stays exact: the only approximation is round-off, and the states between boundaries are
never formed. For ``n = 1000``, 10 substeps and ``p = 20`` this is about ten times less work.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..errors import ComputationError

__all__ = ["propagate_measured"]

_BLOWUP = 1e12
# Intervals handled at once when reconstructing the samples inside the intervals (bounds memory).
_CHUNK = 4096


def _rotate_pairs(R: np.ndarray, c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """``R E`` for the block-diagonal rotation ``E`` with blocks ``[[c, s], [-s, c]]`` (one per sinusoid)."""
    a, b = R[..., 0::2], R[..., 1::2]
    out = np.empty_like(R)
    out[..., 0::2] = a * c - b * s
    out[..., 1::2] = a * s + b * c
    return out


def _exostate(freq: np.ndarray, phase: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Interleaved exosystem state ``[sin, cos]`` per sinusoid at ``times``, shape (len(times), 2 m k)."""
    theta = times[:, None] * freq + phase
    w = np.empty((times.size, 2 * freq.size))
    w[:, 0::2] = np.sin(theta)
    w[:, 1::2] = np.cos(theta)
    return w


def propagate_measured(
    discretize: Callable[[float], tuple[np.ndarray, np.ndarray]],
    C: np.ndarray,
    H: np.ndarray,
    freq: np.ndarray,
    phase: np.ndarray,
    x_start: np.ndarray,
    t: np.ndarray,
    *,
    interval: float,
    substeps: int,
    n_intervals: int,
    scale: float,
    blew_up: Callable[[str], ComputationError],
) -> tuple[np.ndarray, np.ndarray]:
    """Measured signal and exploration at every sample, propagating the state only at interval boundaries.

    Parameters
    ----------
    discretize : callable
        ``h -> (Phi_h, Gamma_h)``, the exact discretization of ``[[Acl, B H], [0, S]]`` over a step ``h``.
    C : ndarray of shape (p, n)
        Measurement.
    H : ndarray of shape (m, 2 m k)
        Exploration output map, ``e = H w``.
    freq, phase : ndarray of shape (m k,)
        Sinusoid frequencies and phases, in the exosystem's pair order.
    x_start : ndarray of shape (n,)
        State at ``t[0]``.
    t : ndarray of shape (n_intervals substeps + 1,)
        Sample times (uniform, step ``interval / substeps``).
    interval, substeps, n_intervals
        The sampling grid.
    scale : float
        Size of the initial state and drive; a boundary state ``_BLOWUP`` times larger is a blow-up.
    blew_up : callable
        Builds the error raised on a blow-up from a phrase saying when.

    Returns
    -------
    Y : ndarray of shape (n_samples, p)
        Noise-free ``C x`` at every sample.
    E : ndarray of shape (n_samples, m)
        Exploration ``e = H w`` at every sample.
    """
    n = x_start.size
    p = C.shape[0]
    q = 2 * freq.size
    dt = interval / substeps
    Phi_dt, Gamma_dt = discretize(dt)
    Phi_T, Gamma_T = discretize(interval)

    # C Phi_j and C Gamma_j, j = 0 .. substeps - 1 (C Phi_0 = C, C Gamma_0 = 0).
    CPhi = np.empty((substeps, p, n))
    CPhi[0] = C
    for j in range(1, substeps):
        CPhi[j] = CPhi[j - 1] @ Phi_dt
    R = CPhi @ Gamma_dt  # R[l] = (C Phi_l) Gamma_dt, (substeps, p, q)
    CGamma = np.zeros((substeps, p, q))
    for j in range(1, substeps):
        # C Gamma_j = C Gamma_(j-1) E + R_(j-1): the earlier terms are rotated by one more step.
        CGamma[j] = _rotate_pairs(CGamma[j - 1], np.cos(freq * dt), np.sin(freq * dt)) + R[j - 1]

    t_bound = t[::substeps]  # n_intervals + 1 boundary times
    W_b = _exostate(freq, phase, t_bound)  # (n_intervals + 1, q)
    G_b = W_b[:-1] @ Gamma_T.T  # forcing of each interval, (n_intervals, n)
    X_b = np.empty((n_intervals + 1, n))
    X_b[0] = x_start
    PhiT_T = Phi_T.T
    limit = _BLOWUP * scale
    with np.errstate(over="ignore", invalid="ignore"):
        for i in range(n_intervals):
            nxt = X_b[i] @ PhiT_T
            nxt += G_b[i]
            X_b[i + 1] = nxt
            if i % 256 == 255 and not (np.all(np.isfinite(nxt)) and np.max(np.abs(nxt)) <= limit):
                raise blew_up(f"by t = {t_bound[i + 1]:.6g} s (|x| > {_BLOWUP:.0e} x initial scale {scale:.3g})")
        block = np.abs(X_b)
        bad = ~np.isfinite(block).all(axis=1) | (block.max(axis=1) > limit)
        if np.any(bad):
            k = int(np.flatnonzero(bad)[0])
            raise blew_up(f"by t = {t_bound[k]:.6g} s (|x| > {_BLOWUP:.0e} x initial scale {scale:.3g})")

    n_samples = t.size
    Y = np.empty((n_samples, p))
    Y[-1] = C @ X_b[-1]
    for lo in range(0, n_intervals, _CHUNK):
        hi = min(lo + _CHUNK, n_intervals)
        for j in range(substeps):
            # Samples lo*substeps + j, (lo+1)*substeps + j, ...: one GEMM each for the state and the forcing part.
            Y[lo * substeps + j : hi * substeps : substeps] = X_b[lo:hi] @ CPhi[j].T + W_b[lo:hi] @ CGamma[j].T
    # e = H w needs the sines only (H is zero on the cosine entries).
    E = np.empty((n_samples, H.shape[0]))
    H_sin = H[:, 0::2].T
    for lo in range(0, n_samples, _CHUNK * substeps):
        hi = min(lo + _CHUNK * substeps, n_samples)
        E[lo:hi] = np.sin(t[lo:hi, None] * freq + phase) @ H_sin
    return Y, E
