"""Exact simulation of an LTI plant under a behaviour policy ``u = -K0 y + e(t)``.

The plant ``x' = A x + B u`` with ``u = -K0 C x + H w`` and the exosystem ``w' = S w`` of a sum of sinusoids
form the autonomous system

    [x; w]' = [[A - B K0 C, B H], [0, S]] [x; w],

so one step of length ``dt`` is an exact matrix product with ``expm(M dt)``: no step-size error, and stable
for any stiffness (a fast mode ``exp(-dt / eps)`` simply underflows to zero). Because ``S`` is block diagonal
(one rotation per sinusoid), the coupling block of ``expm(M dt)`` splits into independent columns per
sinusoid; it is computed on small augmented matrices, a few sinusoids at a time, rather than on one matrix
of size ``n + 2 m k``. The exosystem state at the sample times is known in closed form (evaluated with the
angle-addition formulas on the uniform grid), so only the plant state is propagated.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
import scipy.linalg

from .._core._checks import check_length
from .._core._sizes import SYLVESTER_MIN_STATES
from ..errors import ComputationError, DimensionError, ModelError
from ..models import LTISystem, SingularlyPerturbedSystem, SparseLTISystem, from_statespace
from ._exploration import SumOfSinusoids, _positive_int
from ._measured import _rotate_pairs, propagate_measured
from ._sparse import simulate_sparse
from ._trajectory import Trajectory

if TYPE_CHECKING:
    import control

__all__ = ["simulate"]

# A state this many times larger than its initial scale means the closed loop is unstable, long before
# float overflow would say so.
_BLOWUP = 1e12
# Samples handled at once: bounds memory at about _CHUNK * 2 m k floats, and an unstable loop is stopped
# within one chunk of its blow-up.
_CHUNK = 2048
# Largest trajectory record (t, x, u, y as float64) simulate will allocate.
_MAX_RECORD_BYTES = 4e9


def simulate(
    system: LTISystem | SingularlyPerturbedSystem | SparseLTISystem | control.StateSpace,
    exploration: SumOfSinusoids | None,
    *,
    n_intervals: int,
    interval: float,
    substeps: int = 10,
    K0: npt.ArrayLike | None = None,
    x0: npt.ArrayLike | None = None,
    measure: str | npt.ArrayLike = "slow",
    noise_std: float = 0.0,
    seed: int | np.random.Generator | None = None,
    discard: float = 0.0,
    record_state: bool = True,
) -> Trajectory:
    """Simulate the plant under ``u = -K0 y_meas + e(t)`` and record a trajectory for learning.

    Parameters
    ----------
    system : LTISystem, SingularlyPerturbedSystem, SparseLTISystem or control.StateSpace
        Continuous-time plant. A singularly perturbed system is simulated in original time through its
        ``full()`` realization, state ``[y; z]``. A :class:`~sptoolbox.models.SparseLTISystem` (e.g. a large
        network's :meth:`~sptoolbox.models.ClusteredNetwork.sparse_system`) is simulated without any dense
        ``n x n`` matrix (``sim/_sparse.py``: steady-state response from one sparse LU, transient from a
        shift-invert Krylov space, exact to round-off like the dense path); it needs ``record_state=False`` and
        ``measure`` as a ``(p, n)`` matrix.
    exploration : SumOfSinusoids or None
        Exploration input ``e(t)`` with ``n_inputs`` channels; ``None`` for none.
    n_intervals : int
        Number of learning intervals to record.
    interval : float
        Length of one learning interval in seconds (stored as ``Trajectory.interval``).
    substeps : int, default 10
        Samples per interval; the sampling period is ``interval / substeps``.
    K0 : array_like of shape (n_inputs, n_measured), optional
        Behaviour feedback gain acting on the noise-free measured signal; open loop when omitted. A 1-D gain
        is accepted for a single input.
    x0 : array_like of shape (n_states,), optional
        Initial state at ``t = 0``; zeros by default.
    measure : {"slow", "full"} or array_like of shape (n_measured, n_states), default "slow"
        The measured signal ``y``: ``"slow"`` is ``y = T x`` (systems with a slow-state map ``T``, i.e.
        singularly perturbed ones), ``"full"`` is ``y = x``, a matrix ``C`` gives ``y = C x``.
    noise_std : float, default 0.0
        Standard deviation of white Gaussian noise added to the recorded ``y`` only. It models sensor noise
        in the logged data: the behaviour policy and the recorded ``u`` use the noise-free signal, which keeps
        the simulation exact.
    seed : int or numpy.random.Generator, optional
        Seed of the measurement noise.
    discard : float, default 0.0
        Seconds simulated before recording starts (not returned), e.g. a few fast time constants so that the
        record starts after the boundary layer. The recorded time stamps are absolute: ``t[0] = discard``.
    record_state : bool, default True
        Record the state ``x`` at every sample. With False the trajectory holds ``t``, ``u`` and ``y`` only, and
        the state is propagated at the interval boundaries alone (``y`` inside an interval follows from the
        boundary state in closed form): for ``n`` states and ``p << n`` measured signals this is about
        ``substeps`` times less work and memory, e.g. for the reduced designs of large networks.

    Returns
    -------
    Trajectory
        ``n_intervals * substeps + 1`` samples with ``t``, ``u`` (n_samples, n_inputs), ``y``
        (n_samples, n_measured), ``x`` (n_samples, n_states; ``None`` with ``record_state=False``) and
        ``interval``.

    Raises
    ------
    DimensionError
        ``K0``, ``x0``, ``measure`` or the exploration do not fit the plant (the message names both shapes).
    ModelError
        Invalid settings, a discrete-time plant, ``measure="slow"`` for a plant without slow states, or a
        ``SparseLTISystem`` with ``record_state=True`` or a string ``measure``.
    ComputationError
        The state blows up: ``K0`` does not stabilize the plant. The message gives the time. For a
        ``SparseLTISystem`` also: the exploration resonates with a closed-loop mode (no steady state).

    Examples
    --------
    First-order plant ``x' = -x + sin(t)``, compared with its closed-form solution:

    >>> import numpy as np
    >>> from sptoolbox.models import LTISystem
    >>> plant = LTISystem(A=[[-1.0]], B=[[1.0]])
    >>> e = SumOfSinusoids(frequencies=[[1.0]], amplitudes=[[1.0]], phases=[[0.0]])
    >>> traj = simulate(plant, e, n_intervals=10, interval=0.5, measure="full")
    >>> traj.n_samples, traj.interval
    (101, 0.5)
    >>> t = traj.t
    >>> exact = (np.sin(t) - np.cos(t) + np.exp(-t)) / 2
    >>> bool(np.max(np.abs(traj.x[:, 0] - exact)) < 1e-12)
    True
    """
    A, B, T = _plant_matrices(system)
    n, m = B.shape
    sparse = isinstance(system, SparseLTISystem)
    if sparse:
        if record_state:
            raise ModelError(
                "a SparseLTISystem is simulated recording the measured signal only: pass record_state=False"
            )
        if isinstance(measure, str):
            raise ModelError(
                f"a SparseLTISystem needs measure as a (p, n) matrix with p << n; got {measure!r}"
            )
    n_intervals = _positive_int("n_intervals", n_intervals)
    substeps = _positive_int("substeps", substeps)
    interval = _nonnegative("interval", interval, strict=True)
    noise_std = _nonnegative("noise_std", noise_std)
    discard = _nonnegative("discard", discard)
    Cm = _measurement(measure, T, n)
    p = Cm.shape[0]

    if K0 is None:
        Acl = None if sparse else A
        K = None
    else:
        K = np.array(K0, dtype=float)
        if K.ndim <= 1 and m == 1:
            K = K.reshape(1, -1)
        if K.shape != (m, p):
            raise DimensionError(
                f"Incompatible dimensions of K0; expected ({m}, {p}) (n_inputs, n_measured) "
                f"but found {K.shape}"
            )
        if not np.all(np.isfinite(K)):
            raise ModelError("K0 has a non-finite entry")
        Acl = None if sparse else A - B @ K @ Cm

    if x0 is None:
        x_start = np.zeros(n)
    else:
        x_start = np.array(x0, dtype=float)
        if x_start.shape == (n, 1):
            x_start = x_start[:, 0]
        check_length(x_start, n, "x0")
        if not np.all(np.isfinite(x_start)):
            raise ModelError("x0 has a non-finite entry")

    if exploration is None:
        freq = phase = np.zeros(0)
        S, H, w0 = np.zeros((0, 0)), np.zeros((m, 0)), np.zeros(0)
        amp = 0.0
    else:
        if not isinstance(exploration, SumOfSinusoids):
            raise ModelError(
                f"exploration must be a SumOfSinusoids (exact simulation needs its exosystem); "
                f"got {type(exploration).__name__}"
            )
        if exploration.n_inputs != m:
            raise DimensionError(
                f"Incompatible dimensions of exploration; expected {m} input channels "
                f"but found {exploration.n_inputs}"
            )
        S, H, w0 = exploration.exosystem()
        freq, phase = exploration.frequencies.ravel(), exploration.phases.ravel()
        amp = float(np.max(np.sum(np.abs(exploration.amplitudes), axis=1)))
    # The size of the initial state and of the drive: a state _BLOWUP times larger is a blow-up.
    scale = max(1.0, float(np.max(np.abs(x_start))), amp)

    def blew_up(when: str, spectral: float | None = None) -> ComputationError:
        # The sparse path passes the rightmost Ritz value of its Krylov space (no dense eigenvalues there).
        if spectral is None:
            spectral = float(np.max(np.linalg.eigvals(Acl).real))
        if spectral < 0:
            # A Hurwitz loop driven by a bounded input stays bounded: this is floating-point overflow (an
            # exploration amplitude or x0 near the limits of double precision), not an unstable behaviour policy.
            return ComputationError(
                f"the simulation overflowed {when} although the closed loop is stable (largest eigenvalue real "
                f"part {spectral:.4g}): the exploration amplitude or x0 (scale {scale:.3g}) is beyond what double "
                "precision can propagate; scale the experiment down"
            )
        who = (
            "the open-loop plant is unstable"
            if K is None
            else "the behaviour policy K0 does not stabilize the plant"
        )
        return ComputationError(
            f"the state blew up {when}: {who} (largest closed-loop eigenvalue real part {spectral:.4g}); "
            "pass a stabilizing K0"
        )

    dt = interval / substeps
    n_samples = n_intervals * substeps + 1
    # t, x, u and y are held in memory: refuse a record that cannot fit rather than fail half-way.
    record_bytes = 8 * n_samples * (1 + (2 * n if record_state else 2 * p) + 2 * m)
    if record_bytes > _MAX_RECORD_BYTES:
        raise ModelError(
            f"a record of {n_samples} samples x {n} states would need about {record_bytes / 1e9:.3g} GB "
            f"(limit {_MAX_RECORD_BYTES / 1e9:g} GB): use fewer intervals, fewer substeps or a shorter discard"
        )
    t = discard + dt * np.arange(n_samples)
    if sparse:
        Y, E, _ = simulate_sparse(A, B, K, Cm, H, freq, phase, x_start, t, scale=scale, blew_up=blew_up)
        return _finish(None, Y, E, K, noise_std, seed, t, interval)
    # An unstable loop may overflow before a check sees it: inf/nan then count as a blow-up, not a warning.
    with np.errstate(over="ignore", invalid="ignore"):
        discretize = _Discretizer(Acl, B @ H, S)
        if discard > 0:
            # One exact step over the whole lead-in: the exponential is exact for any step length.
            Phi_d, Gamma_d = discretize(discard)
            x_start = Phi_d @ x_start + Gamma_d @ w0
            if not (np.all(np.isfinite(x_start)) and np.max(np.abs(x_start)) <= _BLOWUP * scale):
                raise blew_up(f"during the discarded lead-in (by t = {discard:.6g} s)")

        if not record_state:
            Y, E = propagate_measured(
                discretize, Cm, H, freq, phase, x_start, t, interval=interval,
                substeps=substeps, n_intervals=n_intervals, scale=scale, blew_up=blew_up,
            )
            X = None
        else:
            Phi, Gamma = discretize(dt)
            # One product gives both the forcing Gamma w_k and the exploration H w_k of each sample. Its rows are
            # reordered to the [all sines, all cosines] layout of _exostates, which writes contiguous blocks.
            GH = np.hstack([Gamma.T, H.T])
            GH = np.vstack([GH[0::2], GH[1::2]])
            X = np.empty((n_samples, n))
            E = np.empty((n_samples, m))
            X[0] = x_start
            PhiT = Phi.T  # rows are states: X[k + 1] = X[k] @ Phi.T + g_k
            rows = min(_CHUNK, n_samples)
            # Rotations by w j dt, j < rows: with them, w on a chunk of the uniform grid follows from w at its
            # first sample by the angle-addition formulas, a few products instead of one sin/cos per entry.
            angle = np.outer(dt * np.arange(rows), freq)
            cos_off, sin_off = np.cos(angle), np.sin(angle)
            for start in range(0, n_samples, _CHUNK):
                stop = min(start + _CHUNK, n_samples)
                W = _exostates(freq, phase, t[start], cos_off[: stop - start], sin_off[: stop - start])
                F = W @ GH
                E[start:stop] = F[:, n:]
                G = F[:, :n]
                for k in range(start, min(stop, n_samples - 1)):
                    nxt = X[k] @ PhiT
                    nxt += G[k - start]
                    X[k + 1] = nxt
                _check_rows(X, start, min(stop + 1, n_samples), t, scale, blew_up)

    if X is not None:
        Y = X @ Cm.T
    return _finish(X, Y, E, K, noise_std, seed, t, interval)


def _finish(
    X: np.ndarray | None, Y: np.ndarray, E: np.ndarray, K: np.ndarray | None, noise_std: float, seed: Any,
    t: np.ndarray, interval: float,
) -> Trajectory:
    """The trajectory: the input from the noise-free measured signal, then sensor noise on the recorded ``y``."""
    U = E if K is None else E - Y @ K.T
    if noise_std > 0:
        Y = Y + noise_std * np.random.default_rng(seed).standard_normal(Y.shape)
    return Trajectory(t=t, u=U, y=Y, x=X, interval=interval)


def _exostates(
    freq: np.ndarray, phase: np.ndarray, t0: float, cos_off: np.ndarray, sin_off: np.ndarray
) -> np.ndarray:
    """``[sin(theta_j), cos(theta_j)]`` with ``theta_j = w (t0 + j dt) + phi`` for ``j < len(cos_off)``.

    Returns shape (rows, 2 m k): all sines, then all cosines (not the interleaved exosystem order).
    """
    theta = freq * t0 + phase
    s, c = np.sin(theta), np.cos(theta)
    return np.hstack([s * cos_off + c * sin_off, c * cos_off - s * sin_off])


def _check_rows(
    X: np.ndarray, lo: int, hi: int, t: np.ndarray, scale: float, blew_up: Callable[[str], ComputationError]
) -> None:
    block = np.abs(X[lo:hi])
    bad = ~np.isfinite(block).all(axis=1) | (block.max(axis=1, initial=0.0) > _BLOWUP * scale)
    if np.any(bad):
        k = lo + int(np.flatnonzero(bad)[0])
        raise blew_up(f"at t = {t[k]:.6g} s (|x| > {_BLOWUP:.0e} x initial scale {scale:.3g})")


class _Discretizer:
    """Exact discretization ``h -> (Phi_h, Gamma_h)`` of ``[[Acl, B H], [0, S]]`` for any step length ``h``.

    Small plants use :func:`_discretize`. From :data:`SYLVESTER_MIN_STATES` states on, ``Pi`` with
    ``Acl Pi - Pi S = -B H`` (the steady-state response ``x = Pi w`` to the exosystem) gives
    ``Gamma_h = Pi expm(S h) - Phi_h Pi``: exact, since ``x - Pi w`` obeys ``x' = Acl x``. ``S`` is already in real
    Schur form (2 x 2 rotation blocks), so after one real Schur form of ``Acl`` LAPACK ``trsyl`` solves for every
    sinusoid at once. A Sylvester residual above 1e-9 (``Acl`` nearly resonant with an exploration frequency)
    falls back to :func:`_discretize`.
    """

    def __init__(self, Acl: np.ndarray, BH: np.ndarray, S: np.ndarray) -> None:
        self.Acl, self.BH, self.S = Acl, BH, S
        self.Pi: np.ndarray | None = None
        n, q = Acl.shape[0], S.shape[0]
        self.freq = S[np.arange(0, q, 2), np.arange(1, q, 2)]  # S's 2 x 2 blocks [[0, w], [-w, 0]]
        if n >= SYLVESTER_MIN_STATES and q > 0 and np.all(np.isfinite(Acl)):
            self.Pi = _steady_state_map(Acl, BH, S)

    def __call__(self, h: float) -> tuple[np.ndarray, np.ndarray]:
        if self.Pi is None:
            return _discretize(self.Acl, self.BH, self.S, h)
        Phi = scipy.linalg.expm(self.Acl * h)
        PiE = _rotate_pairs(self.Pi, np.cos(self.freq * h), np.sin(self.freq * h))  # Pi expm(S h)
        return Phi, PiE - Phi @ self.Pi


def _steady_state_map(Acl: np.ndarray, BH: np.ndarray, S: np.ndarray) -> np.ndarray | None:
    """``Pi`` with ``Acl Pi - Pi S = -B H``, or ``None`` when the solve is not accurate (near resonance)."""
    T, Z = scipy.linalg.schur(Acl, output="real")
    (trsyl,) = scipy.linalg.get_lapack_funcs(("trsyl",), (T,))
    Y, scale, info = trsyl(T, S, -(Z.T @ BH), trana="N", tranb="N", isgn=-1)
    if info < 0 or not (scale > 0) or not np.all(np.isfinite(Y)):
        return None
    Pi = Z @ (Y / scale)
    residual = np.abs(Acl @ Pi - Pi @ S + BH).max()
    size = max(float(np.abs(BH).max(initial=0.0)), np.finfo(float).tiny)
    return Pi if residual <= 1e-9 * size else None


def _discretize(Acl: np.ndarray, BH: np.ndarray, S: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Blocks of ``expm([[Acl, B H], [0, S]] dt) = [[Phi, Gamma], [0, expm(S dt)]]``.

    Since ``S`` is block diagonal, ``Gamma`` column pair ``j`` depends only on sinusoid ``j``; computing it on
    ``[[Acl, B H_c], [0, S_c]]`` for a few sinusoids ``c`` at a time is exact and costs far less than one
    exponential of size ``n + 2 m k``.
    """
    n = Acl.shape[0]
    Phi = scipy.linalg.expm(Acl * dt)
    q = S.shape[0]
    Gamma = np.empty((n, q))
    # Cost per chunk ~ (n + 2c)^3 for c sinusoids; the total (q / 2c) (n + 2c)^3 is smallest near c = n / 4.
    width = 2 * max(8, n // 4)
    for lo in range(0, q, width):
        hi = min(lo + width, q)
        M = np.zeros((n + hi - lo, n + hi - lo))
        M[:n, :n] = Acl
        M[:n, n:] = BH[:, lo:hi]
        M[n:, n:] = S[lo:hi, lo:hi]
        Gamma[:, lo:hi] = scipy.linalg.expm(M * dt)[:n, n:]
    return Phi, Gamma


def _plant_matrices(system: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """``(A, B, T)`` of a plant in original time; ``T`` is the slow-state map (``None`` if there is none)."""
    if isinstance(system, SingularlyPerturbedSystem):
        full = system.full()
        return full.A, full.B, system.T
    if isinstance(system, LTISystem | SparseLTISystem):
        return system.A, system.B, None
    if type(system).__module__.split(".")[0] == "control":
        # Only a python-control object gets here, so nobody else pays for importing control.
        import control

        if isinstance(system, control.StateSpace):
            lti = from_statespace(system)
            return lti.A, lti.B, None
        raise ModelError(
            f"simulate needs a state-space model; got control.{type(system).__name__} (use control.ss)"
        )
    raise ModelError(
        "system must be an LTISystem, a SingularlyPerturbedSystem or a control.StateSpace; "
        f"got {type(system).__name__}"
    )


def _measurement(measure: Any, T: np.ndarray | None, n: int) -> np.ndarray:
    if isinstance(measure, str):
        if measure == "full":
            return np.eye(n)
        if measure == "slow":
            if T is None:
                raise ModelError(
                    'measure="slow" needs a plant with slow states (a SingularlyPerturbedSystem); '
                    'pass measure="full" or an explicit (p, n) matrix'
                )
            return T
        raise ModelError(f'measure must be "slow", "full" or a (p, n) matrix; got {measure!r}')
    C = np.array(measure, dtype=float)
    if C.ndim != 2 or C.shape[1] != n or C.shape[0] == 0:
        raise DimensionError(
            f"Incompatible dimensions of measure (C); expected (p, {n}) (n_states columns) "
            f"but found {C.shape}"
        )
    if not np.all(np.isfinite(C)):
        raise ModelError("measure (C) has a non-finite entry")
    return C


def _nonnegative(name: str, value: Any, *, strict: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ModelError(f"{name} must be a number; got {value!r}") from None
    if not math.isfinite(v) or v < 0 or (strict and v == 0):
        raise ModelError(f"{name} must be {'positive' if strict else 'non-negative'} and finite; got {v!r}")
    return v
