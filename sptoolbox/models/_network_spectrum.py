"""The smallest eigenpairs of a network Laplacian: dense LAPACK for small networks, sparse Lanczos for large."""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .._core._sizes import DENSE_EIG_AGENTS
from ..errors import ModelError

__all__ = ["smallest_laplacian_eigenpairs"]


def smallest_laplacian_eigenpairs(Lap: Any, k: int, *, vectors: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """The ``k`` smallest eigenvalues (and eigenvectors) of a symmetric PSD Laplacian.

    Dense LAPACK below 1,500 agents; sparse shift-invert Lanczos (ARPACK) above, with a small negative shift so
    the shifted matrix is positive definite although the Laplacian is singular.

    Parameters
    ----------
    Lap : sparse or dense array of shape (n, n)
    k : int
        How many, ``1 <= k <= n``.
    vectors : bool
        Also return the eigenvectors.

    Returns
    -------
    lam : ndarray of shape (k,)
        Ascending; values below ``1e-12`` times the largest weighted degree are set to 0 (the consensus mode).
    V : ndarray of shape (n, k) or None
        Orthonormal eigenvectors (columns).
    """
    n = Lap.shape[0]
    if not 1 <= k <= n:
        raise ModelError(f"asked for {k} Laplacian eigenvalues of a {n}-agent network")
    if sp.issparse(Lap):
        diag = np.asarray(Lap.diagonal(), dtype=float)
    else:
        diag = np.diag(np.asarray(Lap, dtype=float))
    scale = max(float(diag.max(initial=0.0)), 1e-300)
    if n <= DENSE_EIG_AGENTS or k >= n - 1:
        dense = Lap.toarray() if sp.issparse(Lap) else np.asarray(Lap, dtype=float)
        if vectors:
            lam, V = sla.eigh(dense, subset_by_index=[0, k - 1])
        else:
            lam, V = sla.eigh(dense, eigvals_only=True, subset_by_index=[0, k - 1]), None
    else:
        # Shift-invert around sigma < 0: the k eigenvalues nearest sigma are the k smallest.
        sigma = -1e-3 * scale
        lam, V = spla.eigsh(sp.csc_array(Lap), k=k, sigma=sigma, which="LM")
        order = np.argsort(lam)
        lam, V = lam[order], V[:, order]
        if not vectors:
            V = None
    lam = np.where(np.abs(lam) <= 1e-12 * scale, 0.0, lam)
    return lam, V
