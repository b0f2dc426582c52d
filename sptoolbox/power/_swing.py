"""Linearized swing equations of a network of machines (docs/power.md#swing-equations).

Per machine ``i`` (angles in rad, speeds as deviations in per unit of the synchronous speed)::

    delta_i' = omega_s * omega_i
    M_i omega_i' = -sum_j K_ij delta_j - D_i omega_i + u_i

``M_i`` the inertia (``2 H_i`` on the system base), ``D_i`` the damping, ``K_ij = dPe_i / d delta_j`` the
synchronizing coefficients (a Laplacian-like matrix: rows sum to about zero; symmetric only for lossless lines)
and ``u_i`` a power injection on the speed equation. State ``x = [delta_1..delta_n, omega_1..omega_n]``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._core._matrices import as_matrix, as_vector, check_shape, check_square
from ..errors import ModelError
from ..models import LTISystem

__all__ = ["SwingNetwork", "machine_names"]


def machine_names(names: Sequence[str] | None, n: int) -> tuple[str, ...]:
    """``names`` checked (``n`` distinct non-empty strings), or ``G1 .. Gn``."""
    if names is None:
        return tuple(f"G{i + 1}" for i in range(n))
    out = tuple(names)
    if len(out) != n or not all(isinstance(s, str) and s for s in out) or len(set(out)) != n:
        raise ModelError(f"machine names must be {n} distinct non-empty strings; found {list(out)!r}")
    return out


@dataclass(frozen=True, eq=False)
class SwingNetwork:
    """Linearized swing equations of ``n`` machines.

    Parameters
    ----------
    M : array_like of shape (n,)
        Inertias ``M_i > 0`` (``2 H_i`` in seconds on the system base for per-unit models).
    D : array_like of shape (n,)
        Damping ``D_i >= 0``.
    K : array_like of shape (n, n)
        Synchronizing matrix ``dPe / d delta``.
    omega_s : float
        Factor of the angle equations ``delta' = omega_s omega``: ``2 pi f0`` (377 rad/s at 60 Hz) when the
        speeds are in per unit, 1 when they are in rad/s.
    names : sequence of str, optional
        Machine names (default ``G1 .. Gn``).

    Examples
    --------
    >>> net = SwingNetwork(M=[2.0, 2.0], D=[0.1, 0.1], K=[[1.0, -1.0], [-1.0, 1.0]])
    >>> net.A.shape, net.B.shape
    ((4, 4), (4, 2))
    """

    M: np.ndarray
    D: np.ndarray
    K: np.ndarray
    omega_s: float = 1.0
    names: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        M = as_vector(self.M, "M")
        n = M.size
        if not np.all(M > 0):
            raise ModelError(f"every inertia M_i must be > 0; found min {float(M.min()):g}")
        D = as_vector(self.D, "D")
        check_shape(D.reshape(-1, 1), (n, 1), "D", f"one damping per machine, {n}")
        if not np.all(D >= 0):
            raise ModelError(f"every damping D_i must be >= 0; found min {float(D.min()):g}")
        K = as_matrix(self.K, "K")
        check_square(K, "K")
        check_shape(K, (n, n), "K", f"one row and column per machine, {n}")
        if not (np.isfinite(self.omega_s) and self.omega_s > 0):
            raise ModelError(f"omega_s must be a finite number > 0; found {self.omega_s!r}")
        object.__setattr__(self, "M", M)
        object.__setattr__(self, "D", D)
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "omega_s", float(self.omega_s))
        object.__setattr__(self, "names", machine_names(self.names or None, n))

    @property
    def n_machines(self) -> int:
        """Number of machines n."""
        return self.M.size

    @property
    def delta_index(self) -> np.ndarray:
        """Positions of the angles in the state, ``0 .. n-1``."""
        return np.arange(self.n_machines)

    @property
    def omega_index(self) -> np.ndarray:
        """Positions of the speeds in the state, ``n .. 2n-1``."""
        return np.arange(self.n_machines, 2 * self.n_machines)

    @property
    def A(self) -> np.ndarray:
        """State matrix ``[[0, omega_s I], [-M^-1 K, -M^-1 D]]`` of shape (2n, 2n)."""
        n = self.n_machines
        Minv = 1.0 / self.M
        return np.block([
            [np.zeros((n, n)), self.omega_s * np.eye(n)],
            [-Minv[:, None] * self.K, -np.diag(Minv * self.D)],
        ])

    @property
    def B(self) -> np.ndarray:
        """Input matrix of power injections on the speed equations, ``[0; M^-1]``, shape (2n, n)."""
        n = self.n_machines
        return np.vstack([np.zeros((n, n)), np.diag(1.0 / self.M)])

    @property
    def state_names(self) -> tuple[str, ...]:
        """``delta <name>`` then ``omega <name>`` for every machine."""
        return tuple(f"delta {g}" for g in self.names) + tuple(f"omega {g}" for g in self.names)

    def system(self) -> LTISystem:
        """The swing network as an :class:`~sptoolbox.models.LTISystem` ``(A, B)``."""
        return LTISystem(self.A, self.B)

    def inertia_weighted_coupling(self) -> np.ndarray:
        """``M^-1 K`` of shape (n, n): the matrix slow coherency groups the machines by."""
        return self.K / self.M[:, None]

    @classmethod
    def from_state_matrix(
        cls,
        A: Any,
        M: Any,
        *,
        delta_index: Sequence[int],
        omega_index: Sequence[int],
        names: Sequence[str] | None = None,
    ) -> SwingNetwork:
        """The swing structure of a linearized model: ``K``, ``D`` and ``omega_s`` read from its ``A``.

        Parameters
        ----------
        A : array_like of shape (N, N)
            State matrix of a model whose states include every machine's angle and speed (other states, such
            as fluxes, exciters and governors, are ignored here: their effect on the speeds is not in ``K``).
        M : array_like of shape (n,)
            Inertias, in the units of the speed equations of ``A`` (``M_i omega_i' = ...``).
        delta_index, omega_index : sequence of int, each of length n
            Positions of the angles and speeds in the state.
        names : sequence of str, optional

        Returns
        -------
        SwingNetwork
            ``K = -M A[omega, delta]``, ``D = -M diag(A[omega, omega])`` and ``omega_s`` the common entry of
            ``A[delta, omega]``.

        Raises
        ------
        ModelError
            The angle rows are not ``delta_i' = omega_s omega_i`` (one common ``omega_s``), or the indices are
            out of range.
        """
        A = as_matrix(A, "A")
        check_square(A, "A")
        M = as_vector(M, "M")
        d = np.asarray(delta_index, dtype=int)
        w = np.asarray(omega_index, dtype=int)
        n = M.size
        if d.shape != (n,) or w.shape != (n,):
            raise ModelError(f"delta_index and omega_index need one position per machine, {n}")
        if np.any(np.concatenate([d, w]) < 0) or np.any(np.concatenate([d, w]) >= A.shape[0]):
            raise ModelError(f"delta_index / omega_index out of range for a {A.shape[0]}-state A")
        Adw = A[np.ix_(d, w)]
        omega_s = float(np.mean(np.diag(Adw)))
        if not (omega_s > 0 and np.allclose(Adw, omega_s * np.eye(n), rtol=1e-9, atol=1e-9 * omega_s)):
            raise ModelError(
                "the angle rows of A are not delta_i' = omega_s omega_i with one omega_s (expected a positive "
                "multiple of the identity in A[delta, omega]); check delta_index and omega_index"
            )
        K = -M[:, None] * A[np.ix_(w, d)]
        D = np.maximum(-M * np.diag(A[np.ix_(w, w)]), 0.0)
        return cls(M=M, D=D, K=K, omega_s=omega_s, names=tuple(names) if names is not None else ())
