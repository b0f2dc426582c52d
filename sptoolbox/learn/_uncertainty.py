"""How far the data let a learned gain be trusted: a block jackknife over the learning intervals.

The learned ``K`` is the fixed point of Kleinman's iteration on the whole record. Cut the record into ``B``
consecutive blocks of intervals, and learn again ``B`` times, each time without one block (warm-started at the
learned ``K``, so two or three iterations suffice; every iteration reuses the Gram matrix minus the block's
share, so a refit costs no pass over the data). The spread of the ``B`` gains is the jackknife standard error

    se(K) = sqrt((B - 1) / B * sum_b ||K_(b) - mean_b K_(b)||_F^2),

reported relative to ``||K||`` as ``K_rel``. It measures what the data alone say about ``K``: noise, too little
excitation (an ill-conditioned regression amplifies any small model mismatch into a large, data-dependent
error), and non-stationarity (a boundary-layer transient left in the first block, a drifting record), each of
which makes the leave-one-block-out gains disagree. It cannot see a bias that every block shares (an exploration
band reaching toward the fast modes biases every block alike): docs/theory/algorithm-1.md#uncertainty.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from sptoolbox._core._json import json_number
from sptoolbox.errors import SptoolboxError

from ._data import DataMatrices, _gram
from ._kleinman import kleinman_offpolicy

__all__ = ["GainUncertainty", "UNCERTAINTY_WARN", "jackknife_gain"]

#: ``K_rel`` above which a learned gain is flagged (``learn`` warns): the data do not pin it to a few percent.
#: ``K_rel`` is a standard error; the error itself was up to about twice it in the runs measured on
#: docs/theory/algorithm-1.md#uncertainty, so 3 % flags gains that may be more than a few percent off.
UNCERTAINTY_WARN = 0.03
#: Blocks of the jackknife: enough for a spread, few enough that each block is a real stretch of the record.
DEFAULT_BLOCKS = 8
#: Indefiniteness a refit tolerates (times ||P||): a refit fails only when P_k is clearly indefinite.
_REFIT_PSD_RTOL = 1e-4
#: Stopping rule and iteration cap of a refit (see jackknife_gain).
_REFIT_TOL = 1e-6
_REFIT_ITER = 3


@dataclass(frozen=True)
class GainUncertainty:
    """The block-jackknife uncertainty of a learned gain.

    Attributes
    ----------
    K_rel : float
        Jackknife standard error of ``K`` relative to ``||K||`` (Frobenius); ``inf`` when a refit failed.
    block_K_rel_max : float
        Largest ``||K_(b) - K|| / ||K||`` over the blocks (``inf`` when a refit failed).
    n_blocks : int
        Blocks the record was cut into.
    block_K_rel : tuple of float
        ``||K_(b) - K|| / ||K||`` per left-out block, in time order (the first block holds the start of the
        record: a large value there alone points at a transient left in); it stops at the first refit that
        failed (``inf``), since one failure decides the verdict.
    failed : tuple of str
        One line per refit that failed (e.g. ``"block 0: P_0 is indefinite ..."``).
    method : str
        ``"block jackknife over learning intervals"``.
    """

    K_rel: float
    block_K_rel_max: float
    n_blocks: int
    block_K_rel: tuple[float, ...]
    failed: tuple[str, ...] = ()
    method: str = "block jackknife over learning intervals"

    @property
    def trustworthy(self) -> bool:
        """``K_rel`` at most :data:`UNCERTAINTY_WARN` and no refit failed."""
        return not self.failed and self.K_rel <= UNCERTAINTY_WARN

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (``uncertainty`` of ``sptoolbox learn --json``)."""
        return {"K_rel": json_number(self.K_rel), "block_K_rel_max": json_number(self.block_K_rel_max),
                "n_blocks": self.n_blocks, "block_K_rel": [json_number(v) for v in self.block_K_rel],
                "failed": list(self.failed), "method": self.method, "threshold": UNCERTAINTY_WARN}


def _without_block(data: DataMatrices, lo: int, hi: int) -> DataMatrices:
    """``data`` without the intervals ``lo:hi``; the Gram matrix by subtraction, not a new pass."""
    keep = np.r_[0:lo, hi : data.n_intervals]
    block = data.Z[lo:hi]
    gram = data.gram - _gram(block)
    return dataclasses.replace(
        data, delta_sym=data.delta_sym[keep], I_sym=data.I_sym[keep], I_yu=data.I_yu[keep], I_yw=data.I_yw[keep],
        gram=gram,
        _condition=None,
    )


def jackknife_gain(
    data: DataMatrices,
    Q: np.ndarray,
    R: np.ndarray,
    K: np.ndarray,
    *,
    n_blocks: int = DEFAULT_BLOCKS,
    tol: float = 1e-8,
    max_iter: int = 50,
) -> GainUncertainty:
    """Block-jackknife uncertainty of the gain ``K`` learned from ``data``.

    Parameters
    ----------
    data : DataMatrices
        The interval data the gain was learned from.
    Q : ndarray of shape (r, r)
    R : ndarray of shape (m, m)
        The validated weights the gain was learned with.
    K : ndarray of shape (m, r)
        The learned gain (each refit starts from it).
    n_blocks : int, default 8
        Consecutive blocks of intervals (at most one per interval).
    tol, max_iter : float, int
        Stopping rule of each refit.

    Returns
    -------
    GainUncertainty
    """
    N = data.n_intervals
    B = int(max(2, min(n_blocks, N)))
    edges = np.linspace(0, N, B + 1).round().astype(int)
    norm_K = float(np.linalg.norm(K)) or 1.0
    gains: list[np.ndarray] = []
    rel: list[float] = []
    failed: list[str] = []
    for b in range(B):
        try:
            # A P_k indefinite by round-off (a near-singular P on exact data) says nothing about the spread of K.
            # Started at the learned K, which is within the spread of the refit's fixed point, Kleinman's
            # quadratic convergence leaves O(spread^2) after one step: a few steps measure the spread (on network25's
            # full design the spread agrees to 1e-6 relative after one step and after convergence).
            res = kleinman_offpolicy(_without_block(data, edges[b], edges[b + 1]), Q, R, K, tol=max(tol, _REFIT_TOL),
                                     max_iter=min(max_iter, _REFIT_ITER), raise_on_max_iter=False,
                                     psd_rtol=_REFIT_PSD_RTOL)
        except SptoolboxError as exc:
            # One failed refit decides the verdict (K_rel = inf); the others would only cost time (a refit that
            # fails for rank has gone through the slow QR path already).
            failed.append(f"block {b}: {str(exc).splitlines()[0]}")
            rel.append(float("inf"))
            break
        gains.append(res.K)
        rel.append(float(np.linalg.norm(res.K - K)) / norm_K)
    if failed or len(gains) < 2:
        return GainUncertainty(K_rel=float("inf"), block_K_rel_max=float("inf"), n_blocks=B, block_K_rel=tuple(rel),
                               failed=tuple(failed))
    stack = np.stack(gains)
    spread = float(np.sqrt((B - 1) / B * np.sum((stack - stack.mean(axis=0)) ** 2)))
    return GainUncertainty(K_rel=spread / norm_K, block_K_rel_max=max(rel), n_blocks=B, block_K_rel=tuple(rel))
