"""Bring a generic LTI plant to explicit SP form (paper Assumption 1).

See docs/theory/singular-perturbation.md#generic-lti.
"""

from __future__ import annotations

from typing import Any

from ._sp import SingularlyPerturbedSystem, SPDecomposition

__all__ = ["SPDecomposition", "decompose"]


def decompose(
    A: Any,
    B: Any = None,
    *,
    n_slow: int | None = None,
    T: Any = None,
    G: Any = None,
    C: Any = None,
    eps: float | None = None,
    min_gap: float = 2.0,
) -> SPDecomposition:
    """Split a generic LTI plant into slow and fast parts.

    Without ``T``, the slow subspace is the invariant subspace of the ``n_slow`` eigenvalues of
    smallest modulus, computed by an ordered real Schur form ``A = Z S Z'``: ``T = Z1'`` and
    ``G = Z2'`` (orthonormal rows), so ``A21 = 0`` and the slow eigenvalues are exact. With ``T``
    (e.g. cluster averages), ``G`` defaults to an orthonormal basis of the complement.

    Parameters
    ----------
    A : array_like of shape (n, n), LTISystem or control.StateSpace
    B : array_like of shape (n, m)
    n_slow : int
        Number of slow states r (needed unless ``T`` is given).
    T : array_like of shape (r, n), optional
        A given slow-state map.
    G : array_like of shape (n - r, n), optional
        A given fast-state map (only with ``T``).
    C : array_like of shape (p, n), optional
        Output matrix in the original coordinates.
    eps : float, optional
        Use this eps instead of the eigenvalue-ratio estimate.
    min_gap : float
        Smallest acceptable ``|lambda_(r+1)| / |lambda_r|``; below it there is no time-scale
        separation at ``n_slow`` and the split is refused.

    Returns
    -------
    SPDecomposition

    Raises
    ------
    ModelError
        No eigenvalue gap at ``n_slow``, or ``T``/``G`` do not form an invertible map.

    Examples
    --------
    >>> d = decompose([[-1.0, 0.0], [0.0, -100.0]], [[1.0], [1.0]], n_slow=1)
    >>> round(d.eps_estimate, 6)
    0.01
    """
    return SingularlyPerturbedSystem.from_lti(A, B, n_slow=n_slow, T=T, G=G, C=C, eps=eps, min_gap=min_gap)
