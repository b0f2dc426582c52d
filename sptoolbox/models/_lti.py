"""Plain continuous-time LTI plant ``x' = A x + B u``, ``q = C x``."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._checks import as_matrix, check_shape, check_square

__all__ = ["LTISystem", "SparseLTISystem", "SPARSE_NNZ_LIMIT", "from_statespace"]

#: Largest number of nonzeros of a sparse closed loop ``A - B K C`` (:meth:`SparseLTISystem.closed_loop`; about
#: 12 bytes each, before any LU fill-in).
SPARSE_NNZ_LIMIT = 20_000_000


@dataclass(frozen=True, eq=False)
class LTISystem:
    """Continuous-time LTI system ``x' = A x + B u``, ``q = C x``.

    Parameters
    ----------
    A : array_like of shape (n, n)
    B : array_like of shape (n, m)
    C : array_like of shape (p, n), optional
        Output matrix; ``None`` when no output is modelled.

    Examples
    --------
    >>> sys = LTISystem([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]])
    >>> sys.n_states, sys.n_inputs
    (2, 1)
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray | None = field(default=None)

    def __post_init__(self) -> None:
        A = as_matrix(self.A, "A")
        check_square(A, "A")
        n = A.shape[0]
        B = as_matrix(self.B, "B")
        check_shape(B, (n, B.shape[1]), "B", f"B needs one row per state of A, {n}")
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", B)
        if self.C is not None:
            C = as_matrix(self.C, "C")
            check_shape(C, (C.shape[0], n), "C", f"C needs one column per state of A, {n}")
            object.__setattr__(self, "C", C)

    @property
    def n_states(self) -> int:
        """Number of states n."""
        return self.A.shape[0]

    @property
    def n_inputs(self) -> int:
        """Number of inputs m."""
        return self.B.shape[1]

    @property
    def n_outputs(self) -> int:
        """Number of outputs p (0 without ``C``)."""
        return 0 if self.C is None else self.C.shape[0]

    def poles(self) -> np.ndarray:
        """Eigenvalues of ``A``, shape (n,)."""
        return np.linalg.eigvals(self.A)

    def to_statespace(self) -> Any:
        """Return a python-control ``StateSpace`` (``C`` defaults to the identity, ``D`` to zero)."""
        import control  # lazy: python-control takes ~0.6 s to import

        C = np.eye(self.n_states) if self.C is None else self.C
        return control.ss(self.A, self.B, C, np.zeros((C.shape[0], self.n_inputs)))

    def __repr__(self) -> str:
        return f"LTISystem(n_states={self.n_states}, n_inputs={self.n_inputs}, n_outputs={self.n_outputs})"


@dataclass(frozen=True, eq=False)
class SparseLTISystem:
    """Continuous-time LTI system ``x' = A x + B u`` with a sparse state matrix, for plants too large for dense forms.

    :func:`sptoolbox.sim.simulate` simulates it without any dense ``n x n`` matrix (recording the measured signal
    only); :meth:`sptoolbox.models.ClusteredNetwork.sparse_system` builds one for a network.

    Parameters
    ----------
    A : scipy.sparse matrix or array of shape (n, n)
        Stored as a CSR array.
    B : array_like of shape (n, m)
        Dense input matrix (``m << n``; a sparse one is densified).

    Examples
    --------
    >>> import scipy.sparse as sp
    >>> sys = SparseLTISystem(-sp.eye_array(4), [[1.0], [0.0], [0.0], [0.0]])
    >>> sys
    SparseLTISystem(n_states=4, n_inputs=1, nnz=4)
    """

    A: Any
    B: np.ndarray

    def __post_init__(self) -> None:
        import scipy.sparse as sp

        from ..errors import ModelError

        if not sp.issparse(self.A):
            raise ModelError(f"SparseLTISystem needs a scipy.sparse A; got {type(self.A).__name__} (use LTISystem)")
        A = sp.csr_array(self.A, dtype=float)
        check_square(A, "A")
        if A.nnz and not np.all(np.isfinite(A.data)):
            raise ModelError("A has a non-finite entry")
        n = A.shape[0]
        B = self.B.toarray() if sp.issparse(self.B) else self.B
        B = as_matrix(B, "B")
        check_shape(B, (n, B.shape[1]), "B", f"B needs one row per state of A, {n}")
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", B)

    @property
    def n_states(self) -> int:
        """Number of states n."""
        return self.A.shape[0]

    @property
    def n_inputs(self) -> int:
        """Number of inputs m."""
        return self.B.shape[1]

    def closed_loop(self, K: np.ndarray | None, C: np.ndarray) -> Any:
        """``A - B K C`` as a sparse CSC array (``A`` when ``K`` is None).

        ``B K`` (n x p) and ``C`` (p x n) are sparsified first, so the product has the nonzeros of the coupling
        only: one dense block per pair of clusters that a network's gain couples.

        Parameters
        ----------
        K : ndarray of shape (m, p) or None
        C : ndarray of shape (p, n)

        Returns
        -------
        scipy.sparse.csc_array of shape (n, n)

        Raises
        ------
        ModelError
            The product would have more than :data:`SPARSE_NNZ_LIMIT` nonzeros (e.g. a full gain on all agents).
        """
        import scipy.sparse as sp

        from ..errors import ModelError

        A = self.A
        if K is None:
            return sp.csc_array(A)
        BK = sp.csr_array(self.B @ np.asarray(K, dtype=float))
        BK.eliminate_zeros()
        Cs = sp.csr_array(np.asarray(C, dtype=float))
        Cs.eliminate_zeros()
        # A bound on the nonzeros of BK @ Cs before forming it: row i gets at most the nonzeros of the rows of Cs
        # that row i of BK selects.
        rows = np.repeat(np.arange(BK.shape[0]), np.diff(BK.indptr))
        per_row = np.bincount(rows, weights=np.diff(Cs.indptr)[BK.indices], minlength=BK.shape[0])
        bound = int(np.sum(np.minimum(per_row, A.shape[1])))
        if bound > SPARSE_NNZ_LIMIT:
            raise ModelError(
                f"the sparse closed loop A - B K C would have up to {bound} nonzeros, above SPARSE_NNZ_LIMIT = "
                f"{SPARSE_NNZ_LIMIT}: K couples too many measured signals (use a block-diagonal gain, or fewer states)"
            )
        Acl = sp.csc_array(A - BK @ Cs)
        Acl.eliminate_zeros()
        return Acl

    def __repr__(self) -> str:
        return f"SparseLTISystem(n_states={self.n_states}, n_inputs={self.n_inputs}, nnz={self.A.nnz})"


def from_statespace(sys: Any) -> LTISystem:
    """Convert a continuous-time python-control ``StateSpace`` to :class:`LTISystem`.

    The feedthrough ``D`` must be zero (the theory has none).
    """
    from ..errors import ModelError

    dt = getattr(sys, "dt", 0)
    if dt not in (0, None):
        raise ModelError(f"only continuous-time systems are supported; the StateSpace has dt = {dt}")
    D = np.asarray(sys.D, dtype=float)
    if D.size and np.any(D != 0):
        raise ModelError("the StateSpace has a non-zero feedthrough D; sptoolbox models have D = 0")
    return LTISystem(np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C))
