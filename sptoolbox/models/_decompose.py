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
    min_gap: float | None = None,
) -> SPDecomposition:
    """Split a generic LTI plant into slow and fast parts.

    Without ``T``, the slow subspace is the invariant subspace of the ``n_slow`` eigenvalues of
    smallest modulus, computed by an ordered real Schur form ``A = Z S Z'``: ``T = Z1'`` and
    ``G = Z2'`` (orthonormal rows), so ``A21 = 0`` and the slow eigenvalues are exact. With ``T``
    (e.g. cluster averages, an area's centre-of-inertia angle and speed), ``G`` defaults to an orthonormal basis of
    the complement, and ``eps`` (unless given) is the slow model's largest eigenvalue modulus over the fast
    block's smallest.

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
    min_gap : float, optional
        Without ``T``: the smallest acceptable ``|lambda_(r+1)| / |lambda_r|`` (default 2); below it there is no
        time-scale separation at ``n_slow`` and the split is refused. With ``T``: the smallest acceptable ratio of
        the fast block's slowest mode to the slow model's fastest (default 1.5); a split that inverts the time
        scales or separates them less is refused with both figures.

    Returns
    -------
    SPDecomposition

    Raises
    ------
    ModelError
        No eigenvalue gap at ``n_slow``, or ``T``/``G`` do not form an invertible map.
    AssumptionError
        With ``T``: the fast block is not Hurwitz, or not ``min_gap`` times faster than the slow model.

    Warns
    -----
    WeakSeparationWarning
        eps >= 0.5: the reduced design has no O(eps) guarantee (docs/theory/singular-perturbation.md#generic-lti).

    Examples
    --------
    >>> d = decompose([[-1.0, 0.0], [0.0, -100.0]], [[1.0], [1.0]], n_slow=1)
    >>> round(d.eps_estimate, 6)
    0.01
    """
    return SingularlyPerturbedSystem.from_lti(A, B, n_slow=n_slow, T=T, G=G, C=C, eps=eps, min_gap=min_gap)
