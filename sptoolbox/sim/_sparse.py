"""Exact simulation of a sparse plant that records only ``y = C x``: no dense ``n x n`` matrix is ever formed.

Under ``u = -K0 C x + H w`` the closed loop ``Acl = A - B K0 C`` is sparse (``B K0 C`` has as many nonzeros as the
measurement couples states: one block per pair of clusters for a network's averages). With ``W = -Acl`` and the
exosystem ``w' = S w`` of the sum of sinusoids, the state is exactly

    x(t) = Pi w(t) + exp(-W t) z0,        z0 = x(0) - Pi w(0),

where ``Pi`` (``Acl Pi - Pi S = -B H``) is the steady-state response to the exploration. Both terms are computed
from one real sparse LU of ``W``:

- ``Pi``: for a sinusoid ``h sin(w t + phi)`` on input ``j`` its columns are ``h Re X``, ``h Im X`` with
  ``X = (W + i w I)^-1 b_j``. One Arnoldi process per input channel on ``W^-1`` (all channels in lockstep, one
  multi-right-hand-side solve per step) spans ``W^-1 b_j, W^-2 b_j, ...``; every frequency's shifted system is then
  a small least-squares problem in that one space with an exact residual norm (see :func:`_steady_state`). A
  sinusoid that would need more than :data:`_ARNOLDI_MAX` steps is solved directly with a complex sparse LU of
  ``W + i w I``. Every column is checked by its residual; a mode at 0 (``W`` singular, e.g. an uncontrolled
  consensus mode) sends every sinusoid to the direct solve.
- the transient, ``C exp(-W t) z0`` at the samples: from the shift-invert Krylov space of ``W^-1`` on ``z0``
  (Arnoldi, ``m`` vectors), ``exp(-W t) z0 ~ |z0| V exp(-t G) e1`` with ``G = H^-1`` (``H`` the Hessenberg matrix;
  a tiny shift ``W + sigma I`` when ``W`` is singular). Its defect ``r(t)`` (how far it is from solving the ODE)
  is known in closed form from the Arnoldi relation, and its integral bounds the error for a dissipative loop
  (:class:`_KrylovTransient`). The space grows until that bound over the record is below 1e-11 of the signal.
  Fast modes the space does not resolve keep the bound up early on: the samples of that boundary layer come from
  :func:`scipy.sparse.linalg.expm_multiply` on the sparse ``Acl``, and a second space restarts on the exact
  state at its end and must meet the bound to the end of the record, or ``ComputationError`` is raised.

Accuracy is checked per run: residuals for ``Pi``, the defect bound for the transient, and a refusal near
resonance, where the two parts cancel by more than 1e3 (each is accurate relative to its own size only). At
10,000 states, 100 inputs and 200 sinusoids this takes about 2.5 s and a few hundred MB.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import ComputationError
from ..models import SparseLTISystem
from ..models._sparse_linalg import chunked_solve
from ._measured import _exostate

__all__ = ["simulate_sparse"]

_BLOWUP = 1e12
# Steady state: the most Arnoldi steps per channel, the memory of the per-channel bases (bytes), how often the
# shifted least-squares problems are checked, and their relative residual accepted as converged.
_ARNOLDI_MAX = 64
_ARNOLDI_BYTES = 400e6
_ARNOLDI_CHECK = 4
_ARNOLDI_TOL = 1e-13
# Relative residual of a steady-state column accepted in the final check.
_RESIDUAL_TOL = 1e-9  # as the dense path's Sylvester solve (relative to the input column)
# The transient's Krylov space grows by _KRYLOV_STEP vectors up to _KRYLOV_MAX, until its error bound is below
# _KRYLOV_TOL of the measured signal's size.
_KRYLOV_STEP, _KRYLOV_MAX = 16, 192
_KRYLOV_TOL = 1e-11
# Samples per expm_multiply call in the boundary layer (bounds memory at this many n-vectors), and the largest
# ||Acl||_1 t it is allowed (its cost in sparse products grows like that).
_EXPM_CHUNK = 256
_EXPM_BUDGET = 2e5
# Largest cancellation between the steady-state and transient parts of y accepted (near resonance).
_CANCELLATION_MAX = 1e3

# Condition number of W + sigma I above which the LU is treated as singular (a marginal mode at 0).
_SINGULAR_COND = 1e12


class _ShiftedLU:
    """Sparse LU of ``W + sigma I`` and an estimate of its 1-norm condition number (``inf`` when singular)."""

    def __init__(self, W: sp.csc_array, sigma: float) -> None:
        self.sigma = sigma
        n = W.shape[0]
        Ws = sp.csc_array(W + sigma * sp.eye_array(n, format="csc"))
        try:
            self.lu = spla.splu(Ws)
        except RuntimeError:  # "Factor is exactly singular"
            self.lu, self.cond = None, float("inf")
            return
        inverse = spla.LinearOperator((n, n), matvec=self.lu.solve, rmatvec=lambda x: self.lu.solve(x, trans="T"),
                                      dtype=float)
        with np.errstate(over="ignore", invalid="ignore"):
            est = float(spla.onenormest(inverse))
        self.cond = _norm1(Ws) * est if np.isfinite(est) else float("inf")

    @property
    def singular(self) -> bool:
        return not self.cond <= _SINGULAR_COND

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        return chunked_solve(self.lu, rhs)


def _steady_state(
    W: sp.csc_array, B: np.ndarray, freq: np.ndarray, channel: np.ndarray
) -> tuple[np.ndarray, _ShiftedLU, dict[str, Any]]:
    """``X[:, i] = (W + i w_i I)^-1 B[:, channel_i]`` for every sinusoid ``i`` (complex, n x n_sinusoids).

    One Arnoldi process per input channel on ``W^-1`` (all channels in lockstep: one multi-right-hand-side solve
    per step), ``W^-1 V_k = V_(k+1) H_k``. For a sinusoid of frequency ``w`` on that channel,
    ``x = W^-1 V_k y = V_(k+1) H_k y`` has the residual ``(W + i w I) x - b = V_(k+1) ([I; 0] + i w H_k) y - beta v_1``,
    so the best ``y`` is a (k+1) x k least-squares problem and its residual norm is exact: the shifted systems of
    every frequency share the one space. A sinusoid not converged when the space stops growing (its predicted
    steps exceed :data:`_ARNOLDI_MAX`, or the memory cap) gets a complex sparse LU of its own.

    Returns ``X``, the LU of ``W`` (reused for the transient) and what it did.
    """
    n, _ = B.shape
    lu = _ShiftedLU(W, 0.0)
    q = freq.size
    info: dict[str, Any] = {"arnoldi_steps": 0, "direct": 0, "singular": lu.singular}
    X = np.full((n, q), np.nan + 0j)
    if q == 0:
        return X, lu, info
    if lu.singular:
        # A mode at 0 (e.g. an uncontrolled consensus mode): every sinusoid is solved directly, and a zero
        # frequency, which resonates, fails the residual check.
        return _direct(W, B, freq, channel, X, np.arange(q), info), lu, info
    used, ci = np.unique(channel, return_inverse=True)  # channels that carry sinusoids; sinusoid -> its channel
    Bc = B[:, used]
    beta = np.linalg.norm(Bc, axis=0)
    X[:, beta[ci] == 0] = 0.0  # no input on that channel: no response
    c = used.size
    m_max = int(min(_ARNOLDI_MAX, n - 1, max(1, _ARNOLDI_BYTES // (8 * n * c) - 1)))
    V = np.empty((m_max + 1, n, c))
    V[0] = Bc / np.where(beta > 0, beta, 1.0)
    H = np.zeros((c, m_max + 1, m_max))
    todo = np.flatnonzero(beta[ci] > 0)
    history: list[np.ndarray] = []  # relative residuals of the open sinusoids at each check
    k = 0
    for j in range(m_max):
        w = lu.solve(V[j])
        for _ in range(2):  # classical Gram-Schmidt, twice, channel by channel
            h = np.einsum("knc,nc->ck", V[: j + 1], w)
            w -= np.einsum("knc,ck->nc", V[: j + 1], h)
            H[:, : j + 1, j] += h
        norm = np.linalg.norm(w, axis=0)
        H[:, j + 1, j] = norm
        # An invariant space (norm 0) is exact; the zero vector it appends changes nothing.
        V[j + 1] = w / np.where(norm > 0, norm, 1.0)
        k = j + 1
        if k % _ARNOLDI_CHECK and k < m_max:
            continue
        res, Y = _shifted_least_squares(H[ci[todo], : k + 1, :k], freq[todo], k)
        done = res <= _ARNOLDI_TOL
        for i, s_ in enumerate(todo[done]):  # x = V_(k+1) H_k y, scaled back by beta
            X[:, s_] = beta[ci[s_]] * (np.einsum("kn,k->n", V[: k + 1, :, ci[s_]], H[ci[s_], : k + 1, :k] @ Y[done][i]))
        history = [h_[~done] for h_ in history] + [res[~done]]
        todo = todo[~done]
        if todo.size == 0 or not _worth_growing(history, k, m_max):
            break
    info["arnoldi_steps"] = k
    return _direct(W, B, freq, channel, X, todo, info), lu, info


def _shifted_least_squares(Hs: np.ndarray, w: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Solve ``min ||([I; 0] + i w H) y - e1||`` for a stack of (k+1) x k Hessenbergs ``Hs`` and frequencies ``w``.

    Returns the relative residual norms (shape (s,)) and the solutions (s, k).
    """
    A = 1j * w[:, None, None] * Hs
    A[:, np.arange(k), np.arange(k)] += 1.0
    Qs, Rs = np.linalg.qr(A, mode="complete")
    rhs = np.conj(Qs[:, 0, :])  # Q^H e1
    Y = np.linalg.solve(Rs[:, :k, :k], rhs[:, :k, None])[..., 0]
    return np.abs(rhs[:, k]), Y


def _worth_growing(history: list[np.ndarray], k: int, m_max: int) -> bool:
    """Whether some open sinusoid should converge within ``m_max`` steps at its recent rate (else: direct)."""
    if len(history) < 2:
        return True
    now, before = history[-1], history[-2]
    rate = (now / np.maximum(before, np.finfo(float).tiny)) ** (1.0 / _ARNOLDI_CHECK)
    with np.errstate(divide="ignore", invalid="ignore"):
        steps = np.where(rate < 1, np.log(_ARNOLDI_TOL / now) / np.log(rate), np.inf)
    return bool(np.any(k + steps <= m_max))


def _direct(
    W: sp.csc_array, B: np.ndarray, freq: np.ndarray, channel: np.ndarray, X: np.ndarray, todo: np.ndarray,
    info: dict[str, Any],
) -> np.ndarray:
    """Solve the sinusoids ``todo`` directly (one complex LU per distinct frequency), then check every column."""
    n = W.shape[0]
    for w in np.unique(freq[todo]):
        sel = todo[freq[todo] == w]
        try:
            lu_w = spla.splu(sp.csc_array(W + 1j * w * sp.eye_array(n, format="csc")))
        except RuntimeError:
            raise ComputationError(
                f"the closed loop resonates with the exploration frequency {w:.6g} rad/s (W + i w I is singular)"
            ) from None
        X[:, sel] = chunked_solve(lu_w, B[:, channel[sel]].astype(complex))
        info["direct"] += sel.size
    residual = (W @ X + X * (1j * freq)) - B[:, channel]
    scale = np.maximum(np.abs(B[:, channel]).max(axis=0), np.finfo(float).tiny)
    worst = float(np.max(np.abs(residual).max(axis=0) / scale))
    info["residual"] = worst
    if not worst <= _RESIDUAL_TOL:
        raise ComputationError(
            f"the steady-state response to the exploration is not accurate (relative residual {worst:.3g}): the "
            "closed loop is nearly resonant with an exploration frequency"
        )
    return X


def _norm1(W: sp.csc_array) -> float:
    return float(np.abs(W).sum(axis=0).max(initial=0.0))


class _Arnoldi:
    """Orthonormal basis ``V`` and Hessenberg ``H`` of the Krylov space of ``lu^-1`` on ``z0``, grown on demand."""

    def __init__(self, lu: _ShiftedLU, z0: np.ndarray, m_max: int) -> None:
        self.lu = lu
        self.m_max = min(m_max, z0.size)
        self.V = np.zeros((z0.size, self.m_max + 1))
        self.H = np.zeros((self.m_max + 1, self.m_max))
        self.V[:, 0] = z0 / np.linalg.norm(z0)
        self.m = 0  # columns of H computed
        self.invariant = False

    def extend(self, m: int) -> int:
        """Grow the space to ``m`` vectors (fewer if it becomes invariant or reaches ``m_max``); returns the size."""
        V, H = self.V, self.H
        while self.m < min(m, self.m_max) and not self.invariant:
            j = self.m
            w = self.lu.solve(V[:, j])
            for _ in range(2):  # classical Gram-Schmidt, twice: orthogonal to round-off
                h = V[:, : j + 1].T @ w
                w -= V[:, : j + 1] @ h
                H[: j + 1, j] += h
            H[j + 1, j] = np.linalg.norm(w)
            self.m = j + 1
            if H[j + 1, j] <= 1e-14 * np.linalg.norm(H[: j + 2, j]):
                self.invariant = True  # exp(-W t) z0 lies in the space: the projection is exact
            else:
                V[:, j + 1] = w / H[j + 1, j]
        return self.m


def _krylov_samples(
    CV: np.ndarray, H: np.ndarray, m: int, sigma: float, beta: float, s0: float, dt: float, n_samples: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The Krylov approximation at ``s = s0 + k dt`` (time since the space's start state), from ``m`` vectors.

    Returns ``C u_m(s)`` (n_samples, p), the last coefficient ``e_m' H_m^-1 c(s)`` that sets the defect (see
    :func:`_transient`), and the Ritz values of ``Acl``. ``c(s) = beta expm(-s G) e1`` with ``G = H_m^-1 - sigma I``.
    """
    Hm = H[:m, :m]
    Hinv = np.linalg.solve(Hm, np.eye(m))
    G = Hinv - sigma * np.eye(m)  # the projection of W
    c = beta * scipy.linalg.expm(-s0 * G)[:, 0]
    E = scipy.linalg.expm(-dt * G)
    out = np.empty((n_samples, CV.shape[0]))
    last = np.empty(n_samples)
    # Samples in blocks: c_(k+j) = E^j c_k with the powers of E formed once per block.
    block = 64
    powers = np.empty((block, m, m))
    powers[0] = np.eye(m)
    for j in range(1, block):
        powers[j] = E @ powers[j - 1]
    CVm = CV[:, :m]
    for lo in range(0, n_samples, block):
        hi = min(lo + block, n_samples)
        cs = powers[: hi - lo] @ c  # (rows, m)
        out[lo:hi] = cs @ CVm.T
        last[lo:hi] = cs @ Hinv[m - 1]
        c = E @ cs[-1]
    return out, last, -np.linalg.eigvals(G)


class _KrylovTransient:
    """``C exp(-W s) z`` from a shift-invert Krylov space on ``z``, with the integral of its defect.

    ``u_m(s) = V_m c(s)`` solves ``u' = -W u + r`` with the defect ``r(s) = -h_(m+1,m) (W + sigma I) v_(m+1)
    e_m' H_m^-1 c(s)`` (from the Arnoldi relation), so the error ``e = u - u_m`` obeys ``e' = -W e - r``, ``e(0) = 0``:
    ``||e(s)|| <= int_0^s ||exp(-(s-q) W)|| ||r(q)|| dq``. For a dissipative loop (``W + W'`` positive
    semidefinite) ``||exp(-tau W)|| <= 1``, and the integral of ``||r||`` bounds the error.
    """

    def __init__(self, Acl: sp.csc_array, lu: _ShiftedLU, C: np.ndarray, z: np.ndarray) -> None:
        self.Acl, self.lu, self.C = Acl, lu, C
        self.beta = float(np.linalg.norm(z))
        self.space = _Arnoldi(lu, z, _KRYLOV_MAX)
        self.m = 0

    def grow(self) -> bool:
        """Add :data:`_KRYLOV_STEP` vectors; ``False`` when the space cannot grow (invariant or full)."""
        m = self.space.extend(self.m + _KRYLOV_STEP)
        grew = m > self.m
        self.m = m
        return grew

    def evaluate(self, s0: float, dt: float, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Samples ``C u_m`` at ``s0 + k dt`` (k < n), the defect norms there, and the Ritz values."""
        sp_, m = self.space, self.m
        CV = np.asarray(self.C @ sp_.V[:, :m])
        Y, last, ritz = _krylov_samples(CV, sp_.H, m, self.lu.sigma, self.beta, s0, dt, n)
        if sp_.invariant:
            return Y, np.zeros(n), ritz
        v_next = sp_.V[:, m]
        Wv = -(self.Acl @ v_next) + self.lu.sigma * v_next
        scale = abs(sp_.H[m, m - 1]) * float(np.linalg.norm(Wv))
        return Y, scale * np.abs(last), ritz


def _cumulative_integral(f: np.ndarray, dt: float) -> np.ndarray:
    """Trapezoid ``int_0^(k dt) f`` on a uniform grid, shape of ``f`` (0 at the first point)."""
    out = np.zeros_like(f)
    if f.size > 1:
        out[1:] = np.cumsum(0.5 * dt * (f[1:] + f[:-1]))
    return out


def _defect_bound(
    run: _KrylovTransient, t_start: float, t: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For a space started at ``t_start``: samples at ``t`` (all ``>= t_start``), and the error bound at each.

    The bound integrates the defect from ``t_start``; the stretch before ``t[0]`` is integrated on its own grid.
    """
    Y, d, ritz = run.evaluate(float(t[0] - t_start), dt, t.size)
    lead = 0.0
    gap = float(t[0] - t_start)
    if gap > 0:
        n_pre = int(np.ceil(gap / dt - 1e-9)) + 1
        h = gap / (n_pre - 1) if n_pre > 1 else 0.0
        _, d_pre, _ = run.evaluate(0.0, h, n_pre)
        lead = float(_cumulative_integral(d_pre, h)[-1])
    return Y, lead + _cumulative_integral(d, dt), ritz


def _transient(
    Acl: sp.csc_array, lu: _ShiftedLU, C: np.ndarray, z0: np.ndarray, t: np.ndarray, y_scale: float,
    info: dict[str, Any],
) -> tuple[np.ndarray, np.ndarray]:
    """``C exp(Acl t) z0`` at the uniform samples ``t`` (absolute times; ``z0`` is the state at ``t = 0``).

    A Krylov space on ``z0`` grows until its error bound (:class:`_KrylovTransient`) over the whole record is below
    :data:`_KRYLOV_TOL` of the signal. Where the fast modes keep it above that, the samples up to the point
    where the rest of the bound is small (the boundary layer) come from the exact sparse exponential, and a second
    space restarts on the exact state there and must meet the bound to the end; otherwise ``ComputationError``.
    """
    n_samples, p = t.size, C.shape[0]
    info["krylov_vectors"] = info["boundary_layer_samples"] = 0
    if float(np.linalg.norm(z0)) == 0.0:
        return np.zeros((n_samples, p)), np.zeros(0, dtype=complex)
    dt = float(t[1] - t[0]) if n_samples > 1 else 1.0
    c_norm = float(np.sqrt(np.max(np.linalg.eigvalsh(C @ C.T))))
    tol = _KRYLOV_TOL * max(y_scale, np.finfo(float).tiny) / max(c_norm, np.finfo(float).tiny)
    info["transient_bound"] = "rigorous" if _dissipative(Acl) else "estimate"

    run = _KrylovTransient(Acl, lu, C, z0)
    restart = n_samples  # first sample whose tail bound is small: where a restart on the exact state would start
    while True:
        grew = run.grow()
        Y, bound, ritz = _defect_bound(run, 0.0, t, dt)
        info["krylov_vectors"] = run.m
        if bound[-1] <= tol:
            return Y, ritz
        ok = np.flatnonzero(bound[-1] - bound <= 0.5 * tol)
        first = int(ok[0]) if ok.size else n_samples
        if first >= 0.9 * restart or not grew:
            restart = min(restart, first)
            break
        restart = first
    if restart >= n_samples:
        raise ComputationError(
            f"the transient's Krylov space ({run.m} vectors) does not resolve the closed loop (error bound "
            f"{bound[-1]:.3g} against {tol:.3g}), e.g. a lightly damped fast mode; simulate it as a dense LTISystem"
        )
    # The boundary layer, exactly; then a space on the exact state at its end.
    cost = _norm1(Acl) * float(t[restart])
    if cost > _EXPM_BUDGET:
        raise ComputationError(
            f"the transient's boundary layer lasts {t[restart]:.3g} s, too stiff for the exact sparse exponential "
            f"(||Acl||_1 t = {cost:.3g} > {_EXPM_BUDGET:.0e}); simulate it as a dense LTISystem"
        )
    Y = np.empty((n_samples, p))
    Y[: restart + 1], z_b = _exact_samples(Acl, C, z0, t[: restart + 1])
    info["boundary_layer_samples"] = restart + 1
    if restart + 1 == n_samples:
        return Y, ritz
    run = _KrylovTransient(Acl, lu, C, z_b)
    while True:
        grew = run.grow()
        Yr, bound, ritz = _defect_bound(run, float(t[restart]), t[restart:], dt)
        info["krylov_vectors"] = max(info["krylov_vectors"], run.m)
        if bound[-1] <= tol:
            Y[restart + 1 :] = Yr[1:]
            return Y, ritz
        if not grew:
            raise ComputationError(
                f"the transient's Krylov space ({run.m} vectors) does not resolve the closed loop after its boundary "
                f"layer (error bound {bound[-1]:.3g} against {tol:.3g}), e.g. a lightly damped fast mode; simulate "
                "it as a dense LTISystem"
            )


def _dissipative(Acl: sp.csc_array) -> bool:
    """Whether ``Acl + Acl'`` is negative semidefinite (to round-off), so that ``||exp(Acl t)|| <= 1``."""
    from ..models._sparse_linalg import negative_eigenvalue_count

    n = Acl.shape[0]
    size = max(_norm1(Acl), np.finfo(float).tiny)
    S = -0.5 * (Acl + Acl.T) + 1e-12 * size * sp.eye_array(n, format="csc")
    return negative_eigenvalue_count(S) == 0


def _exact_samples(
    Acl: sp.csc_array, C: np.ndarray, z0: np.ndarray, t: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``C exp(Acl t_k) z0`` by :func:`scipy.sparse.linalg.expm_multiply`, a chunk of uniform samples at a time.

    Returns the samples and the state at ``t[-1]``.
    """
    out = np.empty((t.size, C.shape[0]))
    z = spla.expm_multiply(Acl, z0, start=0.0, stop=float(t[0]), num=2, endpoint=True)[-1] if t[0] > 0 else z0
    out[0] = C @ z
    lo = 1  # z is the state at t[lo - 1]
    while lo < t.size:
        hi = min(lo + _EXPM_CHUNK, t.size)
        Z = spla.expm_multiply(Acl, z, start=0.0, stop=float(t[hi - 1] - t[lo - 1]), num=hi - lo + 1, endpoint=True)
        out[lo:hi] = Z[1:] @ C.T
        z = Z[-1]
        lo = hi
    return out, z


def simulate_sparse(
    A: sp.csr_array,
    B: np.ndarray,
    K: np.ndarray | None,
    C: np.ndarray,
    H: np.ndarray,
    freq: np.ndarray,
    phase: np.ndarray,
    x0: np.ndarray,
    t: np.ndarray,
    *,
    scale: float,
    blew_up: Callable[[str, float], ComputationError],
) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """Measured signal and exploration at the samples ``t`` of the sparse plant under ``u = -K C x + H w``.

    Parameters
    ----------
    A : sparse array of shape (n, n)
    B : ndarray of shape (n, m)
    K : ndarray of shape (m, p) or None
    C : ndarray of shape (p, n)
    H : ndarray of shape (m, 2 q)
        Exploration output map ``e = H w`` (amplitudes on the sine entries).
    freq, phase : ndarray of shape (q,)
        Sinusoids in the exosystem's order.
    x0 : ndarray of shape (n,)
        State at ``t = 0`` (``t[0]`` may be later: a discarded lead-in).
    t : ndarray of shape (n_samples,)
        Uniform sample times.
    scale : float
        Size of the initial state and drive; a measured signal ``_BLOWUP`` times larger is a blow-up.
    blew_up : callable
        ``(when, max_real_ritz) -> ComputationError``.

    Returns
    -------
    Y : ndarray of shape (n_samples, p)
    E : ndarray of shape (n_samples, m)
    info : dict
        What it did: ``arnoldi_steps`` and ``direct`` solves of the steady state, its worst ``residual``, ``singular``
        (a mode at 0), the closed loop's ``nnz``, the transient's ``krylov_vectors`` and ``boundary_layer_samples``.
    """
    n, m = B.shape
    Acl = SparseLTISystem(A, B).closed_loop(K, C)
    W = sp.csc_array(-Acl)
    q = freq.size
    # The input channel and amplitude of every sinusoid, from H's sine entries.
    sines = H[:, 0::2]  # (m, q)
    channel = np.argmax(np.abs(sines), axis=0) if q else np.zeros(0, dtype=int)
    amp = sines[channel, np.arange(q)] if q else np.zeros(0)
    X, lu, info = _steady_state(W, B, freq, channel)
    if lu.singular:
        # A marginal mode at 0: shift-invert about a tiny positive shift instead (the mode is still resolved first).
        lu = _ShiftedLU(W, np.sqrt(np.finfo(float).eps) * _norm1(W))
        if lu.singular:
            raise ComputationError(
                f"the closed loop A - B K0 C is singular even when shifted (condition number {lu.cond:.3g}); "
                "pass a stabilizing K0"
            )
    info["nnz"] = int(Acl.nnz)
    # Pi in the exosystem's interleaved [sin, cos] order: columns h Re X and h Im X.
    CX = np.asarray(C @ X)  # (p, q) complex
    CPi = np.empty((C.shape[0], 2 * q))
    CPi[:, 0::2] = CX.real * amp
    CPi[:, 1::2] = CX.imag * amp
    w_start = _exostate(freq, phase, np.zeros(1))[0]
    z0 = x0 - (X.real * amp) @ w_start[0::2] - (X.imag * amp) @ w_start[1::2]
    del X
    n_samples = t.size
    Y = np.empty((n_samples, C.shape[0]))
    E = np.empty((n_samples, m))
    H_sin = H[:, 0::2].T
    for lo in range(0, n_samples, 4096):
        hi = min(lo + 4096, n_samples)
        Wk = _exostate(freq, phase, t[lo:hi])
        Y[lo:hi] = Wk @ CPi.T
        E[lo:hi] = Wk[:, 0::2] @ H_sin
    y_scale = max(float(np.abs(Y).max(initial=0.0)), float(np.abs(np.asarray(C @ z0)).max(initial=0.0)))
    with np.errstate(over="ignore", invalid="ignore"):
        Ytr, ritz = _transient(Acl, lu, C, z0, t, y_scale, info)
        Y += Ytr
    limit = _BLOWUP * scale
    bad = ~np.isfinite(Y).all(axis=1) | (np.abs(Y).max(axis=1) > limit * max(1.0, float(np.abs(C).sum(axis=1).max())))
    if np.any(bad):
        k = int(np.flatnonzero(bad)[0])
        spectral = float(np.max(ritz.real)) if ritz.size else float("nan")
        raise blew_up(f"by t = {t[k]:.6g} s (|y| > {_BLOWUP:.0e} x initial scale {scale:.3g})", spectral)
    # Near resonance the steady state and the transient are both large and cancel: each is accurate relative to
    # its own size only, so their sum would lose that many digits. Refuse rather than return it.
    parts = max(y_scale, float(np.abs(Ytr).max(initial=0.0)))
    total = float(np.abs(Y).max(initial=0.0))
    info["cancellation"] = parts / total if total > 0 else 1.0
    if total > 0 and parts > _CANCELLATION_MAX * total:
        raise ComputationError(
            f"the exploration is nearly resonant with a lightly damped closed-loop mode: the steady-state and "
            f"transient parts of y cancel by a factor {parts / total:.3g} (more than {_CANCELLATION_MAX:.0e}), so "
            "the sparse simulation would lose that many digits; move the exploration frequencies away from the mode, "
            "or simulate the plant as a dense LTISystem"
        )
    return Y, E, info
