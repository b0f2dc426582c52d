"""Log-log slopes with confidence intervals: the rate at which a gap shrinks with eps (Theorem 2).

A gap ``g(eps) = C eps^p`` is a straight line ``log g = log C + p log eps``; :func:`loglog_slope` fits it by
ordinary least squares (``scipy.stats.linregress``) and gives the two-sided confidence interval
``p +- t_{n-2, (1+level)/2} * stderr`` from Student's t. Points whose gap is zero, negative or not finite carry no
rate information on a log scale and are left out (and counted).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Slope", "loglog_slope"]


@dataclass(frozen=True)
class Slope:
    """A fitted log-log slope ``log y = intercept + slope * log x``.

    Attributes
    ----------
    slope : float or None
        The fitted exponent ``p`` (``None`` with fewer than two usable points or a single distinct ``x``).
    stderr : float or None
        Its standard error (``None`` with fewer than three points: two points fit exactly).
    ci_low, ci_high : float or None
        Two-sided confidence interval at ``confidence`` from Student's t with ``n - 2`` degrees of freedom.
    intercept : float or None
        ``log C`` (natural log).
    r2 : float or None
        Coefficient of determination of the fit in log-log coordinates.
    n : int
        Points used.
    dropped : int
        Points left out (gap zero, negative or not finite; ``x`` not positive).
    confidence : float
        Level of the interval (e.g. 0.95).
    note : str
        Why a field is ``None``, if one is.
    """

    slope: float | None
    stderr: float | None
    ci_low: float | None
    ci_high: float | None
    intercept: float | None
    r2: float | None
    n: int
    dropped: int
    confidence: float
    note: str = ""

    def contains(self, value: float) -> bool:
        """Whether ``value`` lies inside the confidence interval (``False`` when there is none)."""
        return self.ci_low is not None and self.ci_high is not None and self.ci_low <= value <= self.ci_high

    def predict(self, x: Any) -> np.ndarray:
        """The fitted power law ``exp(intercept) * x**slope`` at ``x`` (array of the shape of ``x``)."""
        if self.slope is None or self.intercept is None:
            raise ValueError(f"no fitted slope to evaluate ({self.note or 'too few points'})")
        return np.exp(self.intercept) * np.asarray(x, dtype=float) ** self.slope

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (``None`` for what could not be computed)."""
        return {"slope": self.slope, "stderr": self.stderr, "ci_low": self.ci_low, "ci_high": self.ci_high,
                "confidence": self.confidence, "intercept": self.intercept, "r2": self.r2, "n": self.n,
                "dropped": self.dropped, "note": self.note}


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def loglog_slope(x: Sequence[float] | np.ndarray, y: Sequence[float | None] | np.ndarray, *,
                 confidence: float = 0.95) -> Slope:
    """Fit ``log y = a + p log x`` and give ``p`` with a confidence interval.

    Parameters
    ----------
    x : array_like of shape (k,)
        Abscissae (e.g. eps values), one per point; repeated values are fine (Monte Carlo over seeds).
    y : array_like of shape (k,)
        The gaps; ``None``, ``nan``, ``inf``, zero and negative values are dropped.
    confidence : float, default 0.95
        Two-sided level of the interval, in (0, 1).

    Returns
    -------
    Slope

    Examples
    --------
    >>> s = loglog_slope([0.1, 0.01, 0.001], [2e-1, 2e-2, 2e-3])
    >>> round(s.slope, 12), s.n
    (1.0, 3)
    """
    from scipy import stats

    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1); got {confidence!r}")
    xa = np.asarray(x, dtype=float).ravel()
    ya = np.array([np.nan if v is None else v for v in np.asarray(y, dtype=object).ravel()], dtype=float)
    if xa.shape != ya.shape:
        raise ValueError(f"x and y must have the same length; got {xa.size} and {ya.size}")
    keep = np.isfinite(xa) & np.isfinite(ya) & (xa > 0) & (ya > 0)
    lx, ly = np.log(xa[keep]), np.log(ya[keep])
    n, dropped = int(keep.sum()), int((~keep).sum())
    empty = dict(slope=None, stderr=None, ci_low=None, ci_high=None, intercept=None, r2=None, n=n,
                 dropped=dropped, confidence=confidence)
    if n < 2 or np.ptp(lx) == 0:
        return Slope(**empty, note=f"needs at least two points at distinct x; have {n} usable "
                                   f"({dropped} dropped: zero, negative or not finite)")
    fit = stats.linregress(lx, ly)
    slope, intercept = float(fit.slope), float(fit.intercept)
    r2 = _finite(fit.rvalue**2)
    if n < 3:
        return Slope(slope=slope, stderr=None, ci_low=None, ci_high=None, intercept=intercept, r2=r2, n=n,
                     dropped=dropped, confidence=confidence, note="two points fit exactly: no confidence interval")
    stderr = float(fit.stderr)
    half = float(stats.t.ppf(0.5 + confidence / 2.0, n - 2)) * stderr
    return Slope(slope=slope, stderr=stderr, ci_low=slope - half, ci_high=slope + half, intercept=intercept,
                 r2=r2, n=n, dropped=dropped, confidence=confidence)
