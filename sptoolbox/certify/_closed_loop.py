"""The closed loop of a gain on the full eps-plant, in the eps-independent form of
docs/theory/certificates.md#closed-loop.

With ``u = -K~ [y; z]`` (``K~ = [K, 0]`` for a slow-state gain ``u = -K y``) the closed loop is
``E_eps xi' = A_F xi`` with ``E_eps = diag(I_r, eps I)`` and

    A_F = [[A11 - B1 Ky, A12 - B1 Kz], [A21 - B2 Ky, A22 - B2 Kz]]

(for a slow gain ``Kz = 0``, so the off-diagonal and fast blocks are the plant's). ``A_F`` does not
depend on eps, which is what makes statements "for every eps in an interval" possible. As eps -> 0
the eigenvalues split into those of the reduced loop ``F0 = F11 - F12 F22^-1 F21`` (``= As - Bs K`` for
a slow gain) and ``eig(F22) / eps``; both Hurwitz is the validity condition of every eps bound here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._core._checks import Stability, stability
from .._core._matrices import _to_float_array
from ..errors import DimensionError, ModelError
from ..models import Plant, SingularlyPerturbedSystem

__all__ = ["ClosedLoop", "closed_loop_of", "resolve_system"]

GAIN_KINDS = ("auto", "slow", "full")


def resolve_system(system: Any) -> tuple[SingularlyPerturbedSystem, Plant | None]:
    """Accept a :class:`SingularlyPerturbedSystem` or a :class:`Plant` (whose design supplies defaults)."""
    if isinstance(system, Plant):
        return system.system, system
    if isinstance(system, SingularlyPerturbedSystem):
        return system, None
    if hasattr(system, "network"):
        raise ModelError(
            "certificates are for SP plants; for a clustered network, `sptoolbox learn` reports the closed-loop "
            "eigenvalue check (certificate.stable) of the full network"
        )
    raise ModelError(
        f"expected a SingularlyPerturbedSystem or a Plant (from load_model); found {type(system).__name__}"
    )


def _as_gain(K: Any) -> np.ndarray:
    # The toolbox's one reading of a numeric matrix: strings, booleans and complex numbers refused, an integer
    # beyond every float a ModelError (the reshape and shape messages below stay this function's).
    arr = _to_float_array(K, "K", "matrix")
    if arr.ndim == 1:
        arr = arr.reshape(1, -1)  # a single-input gain given as a vector
    if arr.ndim != 2:
        raise DimensionError(f"K must be a 2-D matrix; found an array with {arr.ndim} dimension(s)")
    if not np.all(np.isfinite(arr)):
        raise ModelError("K has a non-finite entry (NaN or inf)")
    return arr


@dataclass(frozen=True, eq=False)
class ClosedLoop:
    """A gain closed around the full plant, kept in eps-independent form.

    Attributes
    ----------
    system : SingularlyPerturbedSystem
    K : ndarray of shape (m, r) or (m, n)
        The gain as given.
    K_full : ndarray of shape (m, n)
        The same gain acting on ``[y; z]``.
    kind : str
        ``"slow"`` (``u = -K y``) or ``"full"`` (``u = -K [y; z]``).
    AF : ndarray of shape (n, n)
        ``A_F``; the closed loop is ``E_eps xi' = A_F xi``.
    """

    system: SingularlyPerturbedSystem
    K: np.ndarray
    K_full: np.ndarray
    kind: str
    AF: np.ndarray

    @property
    def r(self) -> int:
        """Number of slow states."""
        return self.system.n_slow

    @property
    def n(self) -> int:
        """Number of states."""
        return self.system.n_states

    def E(self, eps: float) -> np.ndarray:
        """``E_eps = diag(I_r, eps I)`` as a vector of its diagonal, shape (n,)."""
        return np.r_[np.ones(self.r), np.full(self.n - self.r, float(eps))]

    def acl(self, eps: float | None = None) -> np.ndarray:
        """Closed-loop matrix ``E_eps^-1 A_F`` in original time at ``eps`` (default: the plant's), (n, n)."""
        e = self.system.eps if eps is None else float(eps)
        return self.AF / self.E(e)[:, None]

    def max_real_eig(self, eps: float | None = None) -> float:
        """Largest real part of the closed-loop eigenvalues at ``eps``."""
        return float(np.max(np.linalg.eigvals(self.acl(eps)).real))

    @property
    def F22(self) -> np.ndarray:
        """Fast block of ``A_F`` (``A22`` for a slow gain), shape (n - r, n - r)."""
        return self.AF[self.r :, self.r :]

    def reduced(self) -> np.ndarray | None:
        """Reduced (eps -> 0) closed loop ``F0 = F11 - F12 F22^-1 F21``; ``None`` if ``F22`` is singular."""
        r, F = self.r, self.AF
        try:
            X = np.linalg.solve(F[r:, r:], F[r:, :r])
        except np.linalg.LinAlgError:
            return None
        if not np.all(np.isfinite(X)):
            return None
        return F[:r, :r] - F[:r, r:] @ X

    def validity(self) -> dict[str, Any]:
        """The validity condition of the eps bounds: ``F0`` and ``F22`` Hurwitz.

        Returns
        -------
        dict
            ``reduced_max_real`` (max Re eig of F0, ``inf`` if F22 is singular), ``fast_max_real``
            (max Re eig of F22), ``valid`` (both Hurwitz by the toolbox's one test, beyond round-off) and the two
            verdicts ``reduced_stability`` and ``fast_stability`` (:class:`~sptoolbox._core._checks.Stability`).
        """
        # The toolbox's one Hurwitz test, not "max Re < 0": a loop singular to machine precision has an F0
        # eigenvalue of -1e-16, which is a zero, not a stable mode.
        fast = stability(self.F22)
        F0 = self.reduced()
        if F0 is None:
            red = Stability(False, "unresolved", float("inf"), "F22 is singular")
        else:
            # F0 carries the round-off of its terms F11 and F12 F22^-1 F21, which may cancel.
            r = self.r
            terms = float(np.linalg.norm(self.AF[:r, :r], 1) + np.linalg.norm(self.AF[:r, :r] - F0, 1))
            red = stability(F0, scale=terms)
        return {"reduced_max_real": red.margin, "fast_max_real": fast.margin, "valid": bool(red.stable and fast.stable),
                "reduced_stability": red, "fast_stability": fast}

    def stability(self, eps: float | None = None) -> Stability:
        """The Hurwitz verdict (:func:`~sptoolbox._core._checks.stability`) on the closed loop at ``eps``."""
        return stability(self.acl(eps))


def closed_loop_of(system: SingularlyPerturbedSystem, K: Any, gain: str = "auto") -> ClosedLoop:
    """Close ``u = -K y`` (slow gain, shape (m, r)) or ``u = -K [y; z]`` (full gain, (m, n)) around ``system``.

    Parameters
    ----------
    system : SingularlyPerturbedSystem
    K : array_like of shape (m, r) or (m, n)
        A vector is read as a single-input gain (one row).
    gain : {"auto", "slow", "full"}
        ``"auto"`` decides by the number of columns (``r`` means slow, ``n`` means full; they never
        coincide because an SP system has at least one fast state).

    Returns
    -------
    ClosedLoop
    """
    if gain not in GAIN_KINDS:
        raise ModelError(f"gain must be one of {GAIN_KINDS}; found {gain!r}")
    K = _as_gain(K)
    r, n, m = system.n_slow, system.n_states, system.n_inputs
    shapes = {"slow": (m, r), "full": (m, n)}
    if gain == "auto":
        kind = next((k for k, s in shapes.items() if K.shape == s), None)
        if kind is None:
            raise DimensionError(
                f"Incompatible dimensions of K; expected {(m, r)} (slow-state gain: inputs by slow states) "
                f"or {(m, n)} (full-state gain: inputs by states) but found {K.shape}"
            )
    else:
        kind = gain
        if K.shape != shapes[kind]:
            what = "inputs by slow states" if kind == "slow" else "inputs by states"
            raise DimensionError(
                f"Incompatible dimensions of K; expected {shapes[kind]} ({kind}-state gain: {what}) but found {K.shape}"
            )
    K_full = K @ system.T if kind == "slow" else K
    A = np.block([[system.A11, system.A12], [system.A21, system.A22]])
    B = np.vstack([system.B1, system.B2])
    AF = A - B @ K_full
    for arr in (K, K_full, AF):
        arr.setflags(write=False)
    return ClosedLoop(system=system, K=K, K_full=K_full, kind=kind, AF=AF)
