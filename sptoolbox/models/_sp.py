"""Singularly perturbed LTI systems in explicit form (paper eq. 3, docs/theory/singular-perturbation.md#sp-form).

::

    y' = A11 y + A12 z + B1 u              y in R^r      (slow)
    eps z' = A21 y + A22 z + B2 u          z in R^(n-r)  (fast), A22 Hurwitz
    q = C [y; z]
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._core._checks import hurwitz_margin, is_hurwitz, unstable_modes
from ..errors import AssumptionError, ModelError
from ._checks import as_matrix, check_eps, check_shape, check_sp_eps, check_square
from ._lti import LTISystem
from ._split import as_lti, split_coordinates

__all__ = ["SPDecomposition", "SingularlyPerturbedSystem", "check_eps"]


@dataclass(frozen=True, eq=False)
class SingularlyPerturbedSystem:
    """Singularly perturbed LTI system in explicit form.

    Parameters
    ----------
    A11 : array_like of shape (r, r)
    A12 : array_like of shape (r, n - r)
    A21 : array_like of shape (n - r, r)
    A22 : array_like of shape (n - r, n - r)
        Must be Hurwitz (the paper's Assumption 2).
    B1 : array_like of shape (r, m)
    B2 : array_like of shape (n - r, m)
    eps : float
        Singular-perturbation parameter, > 0.
    C : array_like of shape (p, n), optional
        Output matrix acting on ``[y; z]`` (used by output-feedback designs).

    Examples
    --------
    >>> sp = SingularlyPerturbedSystem(
    ...     A11=[[0.0]], A12=[[1.0]], A21=[[0.0]], A22=[[-1.0]], B1=[[0.0]], B2=[[1.0]], eps=0.1)
    >>> sp.n_slow, sp.n_fast, sp.n_inputs
    (1, 1, 1)
    >>> sp.slow().A
    array([[0.]])
    """

    A11: np.ndarray
    A12: np.ndarray
    A21: np.ndarray
    A22: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    eps: float
    C: np.ndarray | None = field(default=None)

    def __post_init__(self) -> None:
        A11 = as_matrix(self.A11, "A11")
        check_square(A11, "A11")
        A22 = as_matrix(self.A22, "A22")
        check_square(A22, "A22")
        r, nf = A11.shape[0], A22.shape[0]
        if r == 0 or nf == 0:
            raise ModelError(
                f"an SP system needs at least one slow and one fast state; found r={r}, n-r={nf}"
            )
        A12 = as_matrix(self.A12, "A12")
        check_shape(A12, (r, nf), "A12", "rows of A11 by columns of A22")
        A21 = as_matrix(self.A21, "A21")
        check_shape(A21, (nf, r), "A21", "rows of A22 by columns of A11")
        B1 = as_matrix(self.B1, "B1")
        check_shape(B1, (r, B1.shape[1]), "B1", "one row per slow state")
        m = B1.shape[1]
        B2 = as_matrix(self.B2, "B2")
        check_shape(B2, (nf, m), "B2", "one row per fast state, as many columns as B1")
        eps = check_sp_eps(self.eps)
        margin = hurwitz_margin(A22)
        if not is_hurwitz(A22, margin):
            modes = unstable_modes(np.linalg.eigvals(A22), float(np.linalg.norm(A22, 1)))
            raise AssumptionError(
                f"A22 is not Hurwitz ({modes}): Assumption 2 fails, so the fast subsystem is not stable and no "
                "slow model exists; damp the fast modes (e.g. the machines' damping in a swing model) or choose "
                "other slow states"
            )
        for name, val in (("A11", A11), ("A12", A12), ("A21", A21), ("A22", A22), ("B1", B1), ("B2", B2)):
            object.__setattr__(self, name, val)
        object.__setattr__(self, "eps", eps)
        if self.C is not None:
            C = as_matrix(self.C, "C")
            check_shape(C, (C.shape[0], r + nf), "C", f"one column per state, n = {r + nf}")
            object.__setattr__(self, "C", C)

    # sizes ---------------------------------------------------------------
    @property
    def n_slow(self) -> int:
        """Number of slow states r."""
        return self.A11.shape[0]

    @property
    def n_fast(self) -> int:
        """Number of fast states n - r."""
        return self.A22.shape[0]

    @property
    def n_states(self) -> int:
        """Number of states n."""
        return self.n_slow + self.n_fast

    @property
    def n_inputs(self) -> int:
        """Number of inputs m."""
        return self.B1.shape[1]

    @property
    def T(self) -> np.ndarray:
        """Slow-state selector ``[I_r, 0]`` of shape (r, n): ``y = T [y; z]``."""
        return np.hstack([np.eye(self.n_slow), np.zeros((self.n_slow, self.n_fast))])

    @property
    def G(self) -> np.ndarray:
        """Fast-state selector ``[0, I]`` of shape (n - r, n)."""
        return np.hstack([np.zeros((self.n_fast, self.n_slow)), np.eye(self.n_fast)])

    @property
    def fast_bandwidth(self) -> float:
        """Slowest fast rate ``min |eig(A22)| / eps`` in rad/s (original time)."""
        return float(np.min(np.abs(np.linalg.eigvals(self.A22)))) / self.eps

    @property
    def fast_decay_rate(self) -> float:
        """Slowest decay of the fast modes ``min |Re eig(A22)| / eps`` in 1/s (original time).

        Equal to :attr:`fast_bandwidth` when the fast modes are real; far below it when they are lightly damped
        oscillations (a power system's local swing modes: 7.2 rad/s, decaying at 0.25 1/s). The boundary layer
        lasts as long as the slowest of these decays, not the slowest modulus.
        """
        return float(np.min(np.abs(np.linalg.eigvals(self.A22).real))) / self.eps

    # models ---------------------------------------------------------------
    def full(self) -> LTISystem:
        """Full model in the original time scale.

        Returns
        -------
        LTISystem
            ``A = [[A11, A12], [A21/eps, A22/eps]]`` (n, n), ``B = [B1; B2/eps]`` (n, m),
            and ``C`` when given; the state is ``[y; z]``.
        """
        A = np.block([[self.A11, self.A12], [self.A21 / self.eps, self.A22 / self.eps]])
        B = np.vstack([self.B1, self.B2 / self.eps])
        return LTISystem(A, B, self.C)

    def slow(self) -> LTISystem:
        """Reduced slow subsystem (eps -> 0): ``As = A11 - A12 A22^-1 A21``, ``Bs = B1 - A12 A22^-1 B2``."""
        X = np.linalg.solve(self.A22, np.hstack([self.A21, self.B2]))
        As = self.A11 - self.A12 @ X[:, : self.n_slow]
        Bs = self.B1 - self.A12 @ X[:, self.n_slow :]
        return LTISystem(As, Bs)

    def fast(self) -> LTISystem:
        """Boundary-layer subsystem in fast time ``tau = t / eps``: ``dz/dtau = A22 z + B2 u``."""
        return LTISystem(self.A22, self.B2)

    def exact_slow(self) -> LTISystem:
        """Exact slow model ``As(eps)``, ``Bs(eps)`` from the Chang decoupling.

        See docs/theory/singular-perturbation.md#chang.
        """
        from ._decoupling import chang_decoupling

        d = chang_decoupling(self)
        return LTISystem(d.As, d.Bs)

    def with_eps(self, eps: float) -> SingularlyPerturbedSystem:
        """The same plant with another ``eps``."""
        return dataclasses.replace(self, eps=eps)

    def to_statespace(self) -> Any:
        """The full model as a python-control ``StateSpace`` (``C`` defaults to the identity)."""
        return self.full().to_statespace()

    @classmethod
    def from_lti(
        cls,
        A: Any,
        B: Any = None,
        *,
        n_slow: int | None = None,
        T: Any = None,
        G: Any = None,
        C: Any = None,
        eps: float | None = None,
        min_gap: float | None = None,
    ) -> SPDecomposition:
        """Split a generic LTI plant by its slow and fast invariant subspaces (or a given ``T``).

        See :func:`sptoolbox.models.decompose` (this is the same function, with the same parameters); ``A``
        may also be an :class:`LTISystem` or a python-control ``StateSpace`` (then ``B``, ``C`` come from it).
        """
        s = split_coordinates(as_lti(A, B, C), n_slow=n_slow, T=T, G=G, eps=eps, min_gap=min_gap)
        r, e = s.T.shape[0], s.eps
        system = cls(
            A11=s.Ah[:r, :r],
            A12=s.Ah[:r, r:],
            A21=e * s.Ah[r:, :r],
            A22=e * s.Ah[r:, r:],
            B1=s.Bh[:r],
            B2=e * s.Bh[r:],
            eps=e,
            C=s.Ch,
        )
        return SPDecomposition(
            system=system,
            T=s.T,
            G=s.G,
            eps=e,
            eps_estimate=s.eps_estimate,
            gap=s.gap,
            slow_eigenvalues=s.slow_eigenvalues,
            fast_eigenvalues=s.fast_eigenvalues,
        )

    def __repr__(self) -> str:
        return (
            f"SingularlyPerturbedSystem(n_slow={self.n_slow}, n_fast={self.n_fast}, "
            f"n_inputs={self.n_inputs}, eps={self.eps:g})"
        )


@dataclass(frozen=True, eq=False)
class SPDecomposition:
    """A generic LTI plant written in explicit SP form.

    Attributes
    ----------
    system : SingularlyPerturbedSystem
        The plant in the coordinates ``[y; z] = [T; G] x``.
    T : ndarray of shape (r, n)
        Slow-state map ``y = T x``.
    G : ndarray of shape (n - r, n)
        Fast-state map ``z = G x``.
    eps : float
        The eps used to scale the fast block (estimated unless given).
    eps_estimate : float
        ``|lambda_r| / |lambda_(r+1)|`` with eigenvalues sorted by modulus; with a given ``T``, the slow
        model's largest eigenvalue modulus over the fast block's smallest.
    gap : float
        ``1 / eps_estimate`` (``inf`` when the slow eigenvalues are all zero).
    slow_eigenvalues, fast_eigenvalues : ndarray
        Eigenvalues of ``A`` assigned to each subspace.
    """

    system: SingularlyPerturbedSystem
    T: np.ndarray
    G: np.ndarray
    eps: float
    eps_estimate: float
    gap: float
    slow_eigenvalues: np.ndarray
    fast_eigenvalues: np.ndarray

    @property
    def transform(self) -> np.ndarray:
        """``[T; G]``, shape (n, n): ``[y; z] = transform @ x``."""
        return np.vstack([self.T, self.G])

    def to_original(self, xi: np.ndarray) -> np.ndarray:
        """Map SP coordinates ``[y; z]`` (shape (..., n)) back to ``x``."""
        return np.linalg.solve(self.transform, np.asarray(xi, dtype=float).T).T
