"""The exact stability bound eps* of a closed loop, and an eigenvalue-sweep estimate.

See docs/theory/certificates.md#eps-star.

An eigenvalue of ``Acl(eps) = E_eps^-1 A_F`` reaches the imaginary axis only where two eigenvalues sum
to zero, i.e. where the Lyapunov operator ``X -> Acl X + X Acl'`` is singular. Multiplying by ``E_eps`` on
both sides gives the matrix pencil ``M0 + eps M1`` with ``M0 = A_F (x) D0 + D0 (x) A_F`` and
``M1 = A_F (x) D1 + D1 (x) A_F`` (Feng 1988; Sen & Datta 1993). Two refinements over the textbook form:

* The operator maps symmetric matrices to symmetric matrices and every sum ``lambda_i + lambda_j``
  (``i <= j``) is an eigenvalue of its restriction to them, so the pencil is built on ``vech`` coordinates:
  size ``n(n+1)/2`` instead of ``n^2``, about 8 times cheaper to factor, no loss of crossings.
* ``det(M0 + eps M1)`` has a root of multiplicity ``(n-r)(n-r+1)/2`` at ``eps = 0`` that carries no
  information: the fast-fast rows of ``M0`` vanish. Dividing those rows by eps (legitimate for eps > 0)
  removes it exactly, so no spurious near-zero eigenvalue can pose as eps*.

eps* is then the smallest positive real finite generalized eigenvalue of the deflated pencil, ``inf``
when there is none. It is the stability bound when ``F0`` (``As - Bs K``) and ``F22`` (``A22``) are
Hurwitz: the loop is then stable for small eps and stays so until the first root. Without that
condition the loop is unstable for all small eps and eps* = 0.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sps

from ._closed_loop import ClosedLoop

__all__ = ["EpsStar", "compute_eps_star", "eps_star", "pencil_roots", "MAX_PENCIL_STATES", "MAX_SWEEP_STATES"]

# QZ on the n(n+1)/2 pencil: 0.03 s at n = 20, 0.3 s at 30, 1.3-1.6 s at 40, 6 s at 50 (2 cores). Above the
# limit the eigenvalue sweep (O(n^3) per point) gives an estimate instead.
MAX_PENCIL_STATES = 40
MAX_SWEEP_STATES = 200
# A generalized eigenvalue counts as real when |Im| <= IMAG_RTOL |lambda|. Simple roots come out real to
# ~1e-15; a double root (an eigenvalue touching the axis) splits to ~sqrt(machine eps) = 1e-8.
IMAG_RTOL = 1e-6
# Relative offset at which the eigenvalue cross-check looks below and above eps*.
CHECK_OFFSET = 1e-3


@dataclass(frozen=True)
class EpsStar:
    """Stability bound in eps of a fixed gain.

    Attributes
    ----------
    value : float or None
        ``eps*``: the closed loop is Hurwitz for every eps in (0, eps*). ``inf``: for every eps > 0.
        ``0.0``: unstable for all small eps (validity condition fails). ``None``: not computed.
    method : str
        ``"pencil"`` (exact), ``"eigenvalue-sweep"`` (estimate, may miss narrow windows),
        ``"validity-condition"`` (eps* = 0 because F0 or F22 is not Hurwitz; ``value`` None when double precision
        cannot decide whether they are) or ``"skipped"``.
    exact : bool
        Whether ``value`` is exact (up to floating point) rather than an estimate.
    valid : bool
        ``F0`` and ``F22`` Hurwitz.
    reduced_max_real, fast_max_real : float
        Largest real parts of the eigenvalues of ``F0`` and ``F22``.
    crossings : list of float
        The positive real roots found (the first few), where eigenvalues touch the imaginary axis.
    check : dict
        Eigenvalue cross-check: ``max Re eig Acl`` at ``eps* (1 - 1e-3)`` (must be < 0) and
        ``eps* (1 + 1e-3)`` (>= 0 when the crossing is transversal); ``consistent`` flag.
    seconds : float
    note : str
    """

    value: float | None
    method: str
    exact: bool
    valid: bool
    reduced_max_real: float
    fast_max_real: float
    crossings: list[float] = field(default_factory=list)
    check: dict[str, Any] = field(default_factory=dict)
    seconds: float = 0.0
    note: str = ""


def _vech_operators(n: int) -> tuple[np.ndarray, np.ndarray, sps.csr_matrix, sps.csc_matrix]:
    """Lower-triangle index pairs (column-major), elimination and duplication matrices."""
    J, I = np.triu_indices(n)  # (j, i) with j <= i, ordered by j then i: column-major lower triangle
    N = I.size
    Elim = sps.csr_matrix((np.ones(N), (np.arange(N), I + J * n)), shape=(N, n * n))
    off = I != J
    rows = np.r_[I + J * n, (J + I * n)[off]]
    cols = np.r_[np.arange(N), np.arange(N)[off]]
    Dup = sps.csc_matrix((np.ones(rows.size), (rows, cols)), shape=(n * n, N))
    return I, J, Elim, Dup


def deflated_pencil(AF: np.ndarray, r: int) -> tuple[np.ndarray, np.ndarray]:
    """The symmetric, deflated pencil ``(N0, N1)`` with ``det(N0 + eps N1) = 0`` exactly at the crossings.

    Parameters
    ----------
    AF : ndarray of shape (n, n)
    r : int
        Number of slow states.

    Returns
    -------
    N0, N1 : ndarray of shape (n(n+1)/2, n(n+1)/2)
    """
    n = AF.shape[0]
    d0 = np.r_[np.ones(r), np.zeros(n - r)]
    A = sps.csr_matrix(AF)
    D0, D1 = sps.diags(d0), sps.diags(1.0 - d0)
    # Kronecker products of a dense A with a diagonal D have 2 n^3 non-zeros: never form n^4 dense.
    M0 = sps.kron(D0, A) + sps.kron(A, D0)
    M1 = sps.kron(D1, A) + sps.kron(A, D1)
    I, J, Elim, Dup = _vech_operators(n)
    S0 = (Elim @ M0 @ Dup).toarray()
    S1 = (Elim @ M1 @ Dup).toarray()
    ff = (I >= r) & (J >= r)
    # The fast-fast rows of S0 are zero; those equations carry a factor eps: divide it out.
    S0[ff] = S1[ff]
    S1[ff] = 0.0
    return S0, S1


def pencil_roots(AF: np.ndarray, r: int) -> np.ndarray:
    """Positive real finite roots eps of ``det(M0 + eps M1)``, sorted ascending.

    Parameters
    ----------
    AF : ndarray of shape (n, n)
    r : int

    Returns
    -------
    ndarray of shape (k,)
    """
    N0, N1 = deflated_pencil(AF, r)
    (alpha, beta) = sla.eig(N0, -N1, right=False, homogeneous_eigvals=True)
    alpha, beta = np.asarray(alpha), np.asarray(beta)
    finite = np.abs(beta) > 1e-12 * np.maximum(np.abs(alpha), 1e-300)
    lam = alpha[finite] / beta[finite]
    real = np.abs(lam.imag) <= IMAG_RTOL * np.abs(lam)
    roots = lam.real[real & (lam.real > 0)]
    return np.sort(roots)


def _cross_check(loop: ClosedLoop, value: float) -> dict[str, Any]:
    if not np.isfinite(value) or value <= 0:
        return {}
    below = loop.max_real_eig(value * (1 - CHECK_OFFSET))
    above = loop.max_real_eig(value * (1 + CHECK_OFFSET))
    return {
        "eps_below": value * (1 - CHECK_OFFSET),
        "max_real_eig_below": below,
        "eps_above": value * (1 + CHECK_OFFSET),
        "max_real_eig_above": above,
        "consistent": bool(loop.stability(value * (1 - CHECK_OFFSET)).stable),
        "transversal": bool(above >= 0),
    }


def _sweep(loop: ClosedLoop, eps_lo: float, eps_hi: float, points: int) -> tuple[float | None, str]:
    """First loss of stability on a geometric grid, refined by bisection on eigenvalues."""
    grid = np.geomspace(eps_lo, eps_hi, points)
    prev = None
    for e in grid:
        if not loop.stability(e).stable:
            if prev is None:
                return float(e), f"unstable already at the smallest grid point eps = {e:.3g}"
            lo, hi = prev, float(e)
            for _ in range(60):
                mid = np.sqrt(lo * hi)
                if not loop.stability(mid).stable:
                    hi = mid
                else:
                    lo = mid
                if hi - lo <= 1e-10 * hi:
                    break
            return float(0.5 * (lo + hi)), ""
        prev = float(e)
    return None, f"stable at every grid point up to eps = {eps_hi:.3g}"


def compute_eps_star(
    loop: ClosedLoop,
    *,
    max_pencil_states: int = MAX_PENCIL_STATES,
    max_sweep_states: int = MAX_SWEEP_STATES,
    sweep_range: tuple[float, float] | None = None,
    sweep_points: int = 97,
) -> EpsStar:
    """eps* of a closed loop: exact (pencil) when small enough, else an eigenvalue-sweep estimate.

    Parameters
    ----------
    loop : ClosedLoop
    max_pencil_states : int
        Largest n for the exact pencil (cost O(n^6) / 8).
    max_sweep_states : int
        Largest n for the sweep; above it eps* is skipped.
    sweep_range : (float, float), optional
        Sweep bounds; default ``eps / 1e4`` to ``eps * 1e4`` around the plant's eps.
    sweep_points : int
        Grid points of the sweep (geometric).

    Returns
    -------
    EpsStar
    """
    t0 = time.perf_counter()
    v = loop.validity()
    common = {"valid": v["valid"], "reduced_max_real": v["reduced_max_real"], "fast_max_real": v["fast_max_real"]}
    if not v["valid"]:
        parts = (("F0 = As - Bs K", "F0", "the reduced loop F0 = As - Bs K", v["reduced_stability"]),
                 ("F22", "F22", "the fast block F22", v["fast_stability"]))
        failed = [part for part in parts if not part[3].stable]
        if all(verdict.status == "unresolved" for *_, verdict in failed):
            # Neither "stable for small eps" nor "not stable for any": the validity condition is undecidable.
            names = " and ".join(name for name, *_ in failed)
            reasons = "; ".join(f"{short}: {verdict.reason}" for _, short, _, verdict in failed)
            return EpsStar(value=None, method="validity-condition", exact=False,
                           seconds=time.perf_counter() - t0,
                           note=f"no eps*: double precision cannot decide whether {names} is Hurwitz ({reasons})",
                           **common)
        which = "; ".join(f"{what} is not Hurwitz (max Re {verdict.margin:.4g}: {verdict.reason})"
                          for _, _, what, verdict in failed)
        return EpsStar(value=0.0, method="validity-condition", exact=True, seconds=time.perf_counter() - t0,
                       note=which + ": the loop is not stable for any small eps", **common)
    n = loop.n
    if n <= max_pencil_states:
        roots = pencil_roots(loop.AF, loop.r)
        value = float(roots[0]) if roots.size else float("inf")
        return EpsStar(
            value=value,
            method="pencil",
            exact=True,
            crossings=[float(x) for x in roots[:5]],
            check=_cross_check(loop, value),
            seconds=time.perf_counter() - t0,
            **common,
        )
    if n <= max_sweep_states:
        eps = loop.system.eps
        lo, hi = sweep_range if sweep_range is not None else (eps * 1e-4, eps * 1e4)
        value, note = _sweep(loop, lo, hi, sweep_points)
        return EpsStar(
            value=value,
            method="eigenvalue-sweep",
            exact=False,
            check=_cross_check(loop, value) if value is not None else {},
            seconds=time.perf_counter() - t0,
            note=(
                f"n = {n} > max_pencil_states = {max_pencil_states}: estimate from eigenvalues on a "
                f"{sweep_points}-point grid in [{lo:.3g}, {hi:.3g}] (a window of instability narrower than "
                "the grid can be missed)" + (f"; {note}" if note else "")
            ),
            **common,
        )
    return EpsStar(
        value=None,
        method="skipped",
        exact=False,
        seconds=time.perf_counter() - t0,
        note=f"n = {n} > max_sweep_states = {max_sweep_states}: eps* not computed",
        **common,
    )


def eps_star(
    system: Any,
    K: Any,
    *,
    gain: str = "auto",
    max_pencil_states: int = MAX_PENCIL_STATES,
    max_sweep_states: int = MAX_SWEEP_STATES,
) -> EpsStar:
    """eps* of the gain ``K`` on ``system`` (a :class:`SingularlyPerturbedSystem` or :class:`Plant`).

    Parameters
    ----------
    system : SingularlyPerturbedSystem or Plant
    K : array_like of shape (m, r) or (m, n)
    gain : {"auto", "slow", "full"}
    max_pencil_states, max_sweep_states : int
        See :func:`compute_eps_star`.

    Returns
    -------
    EpsStar

    Examples
    --------
    The parasitic-lag example ``x1' = x2, x2' = z, eps z' = -z + u`` with ``K = [1, sqrt(3)]``: the
    characteristic polynomial ``eps s^3 + s^2 + sqrt(3) s + 1`` is Hurwitz iff ``eps < sqrt(3)`` (Routh).

    >>> from sptoolbox.models import SingularlyPerturbedSystem
    >>> sp = SingularlyPerturbedSystem(A11=[[0, 1], [0, 0]], A12=[[0], [1]], A21=[[0, 0]], A22=[[-1]],
    ...                                B1=[[0], [0]], B2=[[1]], eps=0.1)
    >>> round(eps_star(sp, [[1.0, 3 ** 0.5]]).value ** 2, 10)
    3.0
    """
    from ._closed_loop import closed_loop_of, resolve_system

    sys_, _ = resolve_system(system)
    return compute_eps_star(
        closed_loop_of(sys_, K, gain), max_pencil_states=max_pencil_states, max_sweep_states=max_sweep_states
    )
