"""Data matrices of the off-policy Kleinman iteration (Jiang & Jiang 2012; paper Algorithm 1, step 1).

Only numpy and the toolbox's exceptions are used here: this module sees sampled data, never a model.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sptoolbox._core._checks import TIME_GRID_RTOL, check_time_grid
from sptoolbox.errors import DataError, RankError

__all__ = ["DataMatrices", "build_data_matrices", "as_signal"]

# Relative tolerance on the uniformity of the time stamps and on "interval is a multiple of the spacing".
_TIME_RTOL = TIME_GRID_RTOL  # float time stamps scatter below it
# |signal| growing by more than this factor between the start and the end of the record means the behaviour
# policy is destabilizing: the data would be dominated by one exponential mode and the quadrature by round-off.
_GROWTH_LIMIT = 1e3
# Fraction of the record (each end) compared by the growth check.
_GROWTH_WINDOW = 0.1


@dataclass(frozen=True, eq=False)
class DataMatrices:
    """Interval data of one trajectory, ready for :func:`kleinman_offpolicy`.

    Row ``i`` belongs to the learning interval ``[t_i, t_i + interval]``; the intervals are consecutive and do not
    overlap. The symmetric monomials are ``y_a y_b`` for ``a <= b`` in ``numpy.triu_indices(r)`` order, the
    input products ``y_a u_j`` are ordered ``a * m + j`` (the order of ``y ⊗ u``), the products with a measured
    exogenous signal ``y_a w_i`` likewise ``a * p + i`` (``y ⊗ w``).

    Attributes
    ----------
    delta_sym : ndarray of shape (n_intervals, r(r+1)/2)
        ``y_a y_b`` at the end of each interval minus its value at the start.
    I_sym : ndarray of shape (n_intervals, r(r+1)/2)
        Integral of ``y_a y_b`` over each interval.
    I_yu : ndarray of shape (n_intervals, r m)
        Integral of ``y_a u_j`` over each interval.
    I_yw : ndarray of shape (n_intervals, r p)
        Integral of ``y_a w_i`` over each interval, for a measured exogenous signal ``w`` of ``p`` columns
        (``p = 0``, no columns, without one).
    interval : float
        Length of a learning interval, in seconds.
    spacing : float
        Sample spacing of the record, in seconds.
    n_sub : int
        Samples spacings per interval (``interval / spacing``).
    rule : {"simpson", "trapezoid"}
        Quadrature used: composite Simpson when ``n_sub`` is even, composite trapezoid otherwise.
    t_start, t_end : float
        Time span covered by the intervals (after the discard window).
    rank : int
        Numerical rank of the column-normalized ``[I_sym, I_yu]``.
    gram : ndarray of shape (n_features, n_features)
        ``Z'Z`` for ``Z = [delta_sym, I_sym, I_yu, I_yw]``, formed once: everything the iteration needs from the
        data.
    condition : float
        Its 2-norm condition number (``inf`` when rank-deficient). For well-conditioned data (full rank proven by a
        Cholesky factorization of the normalized Gram matrix with reciprocal condition above 1e-12) it is computed
        on first access, since learning does not need it; otherwise the SVD of the data gave it already.
    well_conditioned : bool
        Full rank with a condition number below about 1e6 (decided when the matrices are built).
    n_signal, n_inputs : int
        Signal columns ``r`` and input columns ``m``.
    n_exogenous : int
        Columns ``p`` of the measured exogenous signal (0 without one).
    signal_name : str
        Name of the signal used in messages (``"y"`` for the slow state, ``"x"`` for the full state).
    """

    delta_sym: np.ndarray = field(repr=False)
    I_sym: np.ndarray = field(repr=False)
    I_yu: np.ndarray = field(repr=False)
    interval: float
    spacing: float
    n_sub: int
    rule: str
    t_start: float
    t_end: float
    rank: int
    n_signal: int
    n_inputs: int
    signal_name: str = "y"
    gram: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    well_conditioned: bool = True
    _condition: float | None = field(default=None, repr=False)
    I_yw: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    n_exogenous: int = 0

    def __post_init__(self) -> None:
        if self.I_yw is None:  # no exogenous signal: zero columns, so Z and its Gram matrix are as without one
            object.__setattr__(self, "I_yw", np.zeros((self.delta_sym.shape[0], 0)))
        if self.gram is None:
            object.__setattr__(self, "gram", _gram(self.Z))

    @property
    def condition(self) -> float:
        """2-norm condition number of the column-normalized ``[I_sym, I_yu, I_yw]`` (computed once, on demand)."""
        if self._condition is None:
            s = self.n_sym
            cond = _gram_condition(self.gram[s:, s:])
            if cond is None:  # the Gram cannot resolve it: the data decide
                _, cond = _numerical_rank(self.Z[:, s:])
            object.__setattr__(self, "_condition", cond)
        return float(self._condition)

    @property
    def n_intervals(self) -> int:
        """Number of learning intervals (rows)."""
        return self.delta_sym.shape[0]

    @property
    def n_sym(self) -> int:
        """Number of symmetric monomials ``r(r+1)/2``."""
        return self.delta_sym.shape[1]

    @property
    def unknowns(self) -> int:
        """Unknowns per Kleinman iteration: ``r(r+1)/2 + r m + r p``."""
        return self.n_sym + self.I_yu.shape[1] + self.I_yw.shape[1]

    @property
    def n_features(self) -> int:
        """Columns of :attr:`Z`: ``r(r+1) + r m + r p``."""
        return 2 * self.n_sym + self.I_yu.shape[1] + self.I_yw.shape[1]

    @property
    def exploration_time(self) -> float:
        """Seconds of data used: ``n_intervals * interval``."""
        return self.n_intervals * self.interval

    @property
    def Z(self) -> np.ndarray:
        """The data-dependent block ``[delta_sym, I_sym, I_yu, I_yw]``, of shape (n_intervals, n_features)."""
        return np.hstack([self.delta_sym, self.I_sym, self.I_yu, self.I_yw])


def as_signal(values: object, name: str, n_rows: int | None = None) -> np.ndarray:
    """Convert sampled data to a finite float array of shape (N, columns).

    A 1-D array is read as a single column. Raises :class:`DataError` for other ranks, for a row count different
    from ``n_rows`` and for NaN or inf samples.
    """
    arr = np.asarray(values, dtype=float)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2:
        raise DataError(f"{name} must be an array of shape (n_samples, n_columns); got shape {arr.shape}")
    if arr.shape[1] == 0:
        raise DataError(f"{name} has no columns (shape {arr.shape})")
    if n_rows is not None and arr.shape[0] != n_rows:
        raise DataError(f"{name} has {arr.shape[0]} rows but t has {n_rows} samples")
    _check_finite(arr, name)
    return arr


def _check_finite(arr: np.ndarray, name: str) -> None:
    bad = ~np.isfinite(arr)
    if bad.any():
        rows = np.flatnonzero(bad.reshape(arr.shape[0], -1).any(axis=1))
        raise DataError(
            f"{name} contains {int(bad.sum())} non-finite value(s) (NaN or inf), first in row {int(rows[0])}"
        )


def _check_growth(t: np.ndarray, y: np.ndarray, name: str) -> None:
    """Reject records whose norm grows by orders of magnitude (a destabilizing behaviour policy)."""
    norms = np.linalg.norm(y, axis=1)
    w = max(1, int(np.ceil(_GROWTH_WINDOW * norms.size)))
    first, last = float(norms[:w].max()), float(norms[-w:].max())
    # A record that starts exactly at rest gives no reference level; the check then cannot judge growth.
    if first > 0.0 and last > _GROWTH_LIMIT * first:
        raise DataError(
            f"the behaviour policy K0 does not stabilize the plant: |{name}| grew from {first:.3g} to "
            f"{last:.3g} over the record (t = {t[0]:g} .. {t[-1]:g} s)"
        )


def _check_magnitude(M: np.ndarray, y: np.ndarray, u: np.ndarray, name: str) -> None:
    """The interval integrals are products of samples: refuse data whose products overflow or underflow.

    The learned gain does not depend on the units of the data (Kleinman's equations are homogeneous of degree 2
    in the signal and the input), so rescaling is always possible; beyond about 1e150 the products are inf and
    below about 1e-150 they lose their digits in the subnormal range.
    """
    peak_y, peak_u = float(np.max(np.abs(y))), float(np.max(np.abs(u)))
    if not np.all(np.isfinite(M)):
        raise DataError(
            f"the products of the data overflow double precision (max |{name}| = {peak_y:.3g}, max |u| = "
            f"{peak_u:.3g}): rescale {name} and u by a common factor (the learned gain does not depend on it)"
        )
    if peak_y > 0 and float(np.max(np.abs(M), initial=0.0)) < 1e4 * np.finfo(float).tiny:
        raise DataError(
            f"the products of the data underflow double precision (max |{name}| = {peak_y:.3g}, max |u| = "
            f"{peak_u:.3g}): rescale {name} and u by a common factor (the learned gain does not depend on it)"
        )


def _quadrature_weights(n_sub: int, h: float) -> tuple[np.ndarray, str]:
    """Weights of the n_sub + 1 samples of one interval: Simpson if n_sub is even, trapezoid otherwise."""
    if n_sub % 2 == 0:
        w = np.ones(n_sub + 1)
        w[1:-1:2] = 4.0
        w[2:-1:2] = 2.0
        return w * (h / 3.0), "simpson"
    w = np.ones(n_sub + 1)
    w[0] = w[-1] = 0.5
    return w * h, "trapezoid"


def _bandwidth(u: np.ndarray, h: float) -> float:
    """Angular frequency (rad/s) below which 99 % of the non-constant energy of every input column lies."""
    uc = u - u.mean(axis=0)
    # A Hann window keeps the leakage of a non-integer number of periods from posing as bandwidth.
    power = np.abs(np.fft.rfft(uc * np.hanning(u.shape[0])[:, None], axis=0)) ** 2
    freqs = 2.0 * np.pi * np.fft.rfftfreq(u.shape[0], d=h)
    total = power.sum(axis=0)
    band = 0.0
    for j in np.flatnonzero(total > 0):
        cum = np.cumsum(power[:, j]) / total[j]
        band = max(band, float(freqs[min(int(np.searchsorted(cum, 0.99)), freqs.size - 1)]))
    return band


def _is_linear_feedback(y: np.ndarray, u: np.ndarray) -> bool:
    """Whether u = G y to round-off while y itself is rich, i.e. the record carries no exploration at all.

    When y spans fewer than r dimensions (too little bandwidth) u may lie in its span for that reason alone.
    """
    G, _, rank_y, _ = np.linalg.lstsq(y, u, rcond=None)
    if rank_y < y.shape[1]:
        return False
    return bool(np.linalg.norm(u - y @ G) <= 1e-8 * max(np.linalg.norm(u), np.finfo(float).tiny))


def _gram(Z: np.ndarray) -> np.ndarray:
    """``Z'Z`` by a symmetric rank-k update (half the flops of a general product); ``Z`` best in Fortran order."""
    import scipy.linalg.blas

    p = Z.shape[1]
    if Z.size == 0:
        return np.zeros((p, p))
    U = scipy.linalg.blas.dsyrk(1.0, np.asfortranarray(Z), trans=1, lower=0)  # upper triangle, zeros below
    G = U + U.T
    G.flat[:: p + 1] *= 0.5
    G.setflags(write=False)
    return G


# Below this condition number the eigenvalues of the Gram matrix give the singular values to better than 1e-4
# relative (their absolute error is about machine eps times the largest); above it the SVD of the data decides.
_GRAM_COND_MAX = 1e6


def _gram_condition(gram: np.ndarray) -> float | None:
    """2-norm condition of M from its Gram matrix M'M, or None when the Gram cannot decide.

    After unit-diagonal scaling, a Cholesky factorization proves full rank; the extreme eigenvalues then come
    from Lanczos (the largest directly, the smallest by inverse iteration through the factor), which is cheaper
    than all eigenvalues. Beyond :data:`_GRAM_COND_MAX` (or if Lanczos does not converge) None is returned and
    the SVD of the data decides.
    """
    import scipy.linalg
    import scipy.sparse.linalg as spla

    d = np.sqrt(np.diag(gram))
    if not (np.all(d > 0) and np.all(np.isfinite(gram))):
        return None
    Gn = gram / np.outer(d, d)
    try:
        factor = scipy.linalg.cho_factor(Gn, check_finite=False)
    except np.linalg.LinAlgError:
        return None
    if Gn.shape[0] <= 64:  # small: all eigenvalues are cheaper than Lanczos' overhead
        lam = np.linalg.eigvalsh(Gn)
        lo, hi = float(lam[0]), float(lam[-1])
    else:
        inverse = spla.LinearOperator(
            Gn.shape, matvec=lambda v: scipy.linalg.cho_solve(factor, v, check_finite=False), dtype=float
        )
        try:
            hi = float(spla.eigsh(Gn, k=1, which="LA", return_eigenvectors=False, tol=1e-10)[0])
            lo = 1.0 / float(spla.eigsh(inverse, k=1, which="LA", return_eigenvectors=False, tol=1e-10)[0])
        except spla.ArpackNoConvergence:
            lam = np.linalg.eigvalsh(Gn)
            lo, hi = float(lam[0]), float(lam[-1])
    if not (lo > 0 and hi / lo < _GRAM_COND_MAX**2):
        return None
    return float(np.sqrt(hi / lo))


def _full_rank_by_cholesky(gram: np.ndarray) -> bool:
    """Whether the normalized Gram matrix is safely positive definite: Cholesky succeeds and LAPACK's reciprocal
    condition estimate is at least 1e-12, i.e. the data have full rank with a condition below about 1e6."""
    import scipy.linalg
    import scipy.linalg.lapack

    d = np.sqrt(np.diag(gram))
    if not (np.all(d > 0) and np.all(np.isfinite(gram))):
        return False
    Gn = gram / np.outer(d, d)
    anorm = float(np.linalg.norm(Gn, 1))
    try:
        U = scipy.linalg.cholesky(Gn, lower=False, overwrite_a=True, check_finite=False)
    except np.linalg.LinAlgError:
        return False
    rcond, info = scipy.linalg.lapack.dpocon(U, anorm, uplo="U")
    return info == 0 and rcond >= 1.0 / _GRAM_COND_MAX**2


def _numerical_rank(M: np.ndarray) -> tuple[int, float]:
    """Rank and condition number of M after scaling every column to unit norm, from its SVD.

    Column scaling makes the rank decision independent of the units of y and u (numpy's default relative
    threshold ``s_max * max(M.shape) * eps`` is then applied). Well-conditioned data never get here: their full
    rank is proven by :func:`_full_rank_by_cholesky` on the Gram matrix, which is much cheaper.
    """
    # Scaled by the largest entry first: the column norms of data of size 1e200 would overflow (and of 1e-200
    # underflow), and a rank decided on inf or 0 columns would be 0.
    peak = np.max(np.abs(M), axis=0, initial=0.0)
    peak = np.where(peak > 0, peak, 1.0)
    norms = peak * np.linalg.norm(M / peak, axis=0)
    Mn = M / np.where(norms > 0, norms, 1.0)
    s = np.linalg.svd(Mn, compute_uv=False)
    if s.size == 0 or s[0] == 0.0:
        return 0, float("inf")
    rank = int(np.sum(s > s[0] * max(M.shape) * np.finfo(float).eps))
    condition = float(s[0] / s[-1]) if rank == min(M.shape) else float("inf")
    return rank, condition


def build_data_matrices(
    t: object,
    y: object,
    u: object,
    *,
    w: object = None,
    interval: float | None = None,
    discard: float = 0.0,
    signal_name: str = "y",
    check_rank: bool = True,
) -> DataMatrices:
    """Build the interval data matrices of the off-policy Kleinman iteration from one sampled trajectory.

    For each learning interval ``[t_i, t_i + T]`` (consecutive, non-overlapping, starting after the discard
    window) this computes the increment of the quadratic monomials ``y_a y_b`` (``a <= b``: the symmetric
    parametrization, ``r(r+1)/2`` of them) and the integrals of ``y_a y_b`` and of ``y ⊗ u``. The integrals use
    the fine samples inside each interval: composite Simpson when ``T / spacing`` is even, composite trapezoid
    otherwise (so choose an even number of samples per interval for fourth-order accuracy).

    Parameters
    ----------
    t : array_like of shape (N,)
        Strictly increasing, uniformly spaced time stamps (relative tolerance 1e-6), in seconds.
    y : array_like of shape (N, r)
        The fed-back signal (slow state, full state, estimate...). A 1-D array is one column.
    u : array_like of shape (N, m)
        The input actually applied, exploration included. A 1-D array is one column.
    w : array_like of shape (N, p), optional
        A measured exogenous signal the data follow besides ``u`` (``y' = F y + G u + H w``: an area's tie-line
        power, say); its products ``∫ y ⊗ w`` become :attr:`DataMatrices.I_yw` and the iteration solves for
        ``H'P`` too. A 1-D array is one column. Default: none.
    interval : float, optional
        Learning interval ``T`` in seconds; an integer multiple of the sample spacing. Default: the spacing.
    discard : float, default 0.0
        Seconds of initial data dropped, e.g. the boundary-layer transient of the fast states (paper Remark 2).
    signal_name : str, default "y"
        Name of the signal in error messages.
    check_rank : bool, default True
        Raise :class:`RankError` when the rank condition fails (the rank is computed either way).

    Returns
    -------
    DataMatrices
        The interval data with their rank and condition number.

    Raises
    ------
    DataError
        Non-finite samples, bad time stamps, mismatched shapes, an interval that is not a multiple of the
        spacing, a discard window leaving no complete interval, or a record whose norm grows by orders of
        magnitude (destabilizing behaviour policy).
    RankError
        Fewer intervals than unknowns ``r(r+1)/2 + r m (+ r p)``, or ``[I_sym, I_yu (, I_yw)]`` numerically
        rank-deficient.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 10.0, 1001)
    >>> u = np.sin(t)
    >>> x = (np.sin(t) - np.cos(t) + np.exp(-t)) / 2   # x' = -x + u, x(0) = 0
    >>> data = build_data_matrices(t, x, u, interval=0.1)
    >>> data.n_intervals, data.unknowns, data.rule, data.rank
    (100, 2, 'simpson', 2)
    """
    t_arr = np.asarray(t, dtype=float)
    h = check_time_grid(t_arr, uniform=True)
    n = t_arr.size
    ys = as_signal(y, signal_name, n)
    us = as_signal(u, "u", n)
    ws = None if w is None else as_signal(w, "w", n)
    r, m = ys.shape[1], us.shape[1]
    p = 0 if ws is None else ws.shape[1]

    if interval is None:
        interval = h
    try:
        interval = float(interval)
    except (TypeError, ValueError):
        raise DataError(f"interval must be a positive number of seconds; got {interval!r}") from None
    if not np.isfinite(interval) or interval <= 0:
        raise DataError(f"interval must be a positive number of seconds; got {interval!r}")
    ratio = interval / h
    n_sub = int(round(ratio))
    if n_sub < 1 or abs(ratio - n_sub) > _TIME_RTOL * max(ratio, 1.0):
        raise DataError(
            f"interval {interval:g} s is not an integer multiple of the sample spacing {h:g} s (ratio {ratio:.6g})"
        )
    try:
        discard = float(discard)
    except (TypeError, ValueError):
        raise DataError(f"discard must be a non-negative number of seconds; got {discard!r}") from None
    if not np.isfinite(discard) or discard < 0:
        raise DataError(f"discard must be a non-negative number of seconds; got {discard!r}")

    _check_growth(t_arr, ys, signal_name)

    span = t_arr[-1] - t_arr[0]
    if discard >= span:
        raise DataError(
            f"discard window of {discard:g} s leaves no data: the record spans {t_arr[0]:g} .. {t_arr[-1]:g} s"
        )
    i0 = int(np.ceil(discard / h - _TIME_RTOL))
    n_int = (n - 1 - i0) // n_sub
    if n_int < 1:
        raise DataError(
            f"after the discard window of {discard:g} s only {t_arr[-1] - t_arr[i0]:g} s of data remain, "
            f"less than one learning interval of {interval:g} s"
        )

    n_sym = r * (r + 1) // 2
    unknowns = n_sym + r * m + r * p
    if check_rank and n_int < unknowns:
        count = (f"r(r+1)/2 + r m = {n_sym} + {r * m}" if p == 0 else
                 f"r(r+1)/2 + r m + r p = {n_sym} + {r * m} + {r * p}")
        raise RankError(
            f"rank condition fails: {n_int} learning interval(s) of {interval:g} s after the discard window, "
            f"but {unknowns} unknowns ({count}) need at least {unknowns}; record at "
            f"least {unknowns * interval + discard:g} s of data or shorten the interval"
        )

    starts = i0 + n_sub * np.arange(n_int)
    ends = starts + n_sub
    iu, ju = np.triu_indices(r)
    delta_sym = ys[ends][:, iu] * ys[ends][:, ju] - ys[starts][:, iu] * ys[starts][:, ju]

    weights, rule = _quadrature_weights(n_sub, h)
    window = starts[:, None] + np.arange(n_sub + 1)  # (n_int, n_sub + 1) sample indices
    y_win = ys[window]  # (n_int, n_sub + 1, r)
    yw = np.swapaxes(y_win * weights[None, :, None], 1, 2)  # (n_int, r, n_sub + 1)
    I_full = yw @ y_win  # (n_int, r, r): ∫ y y'
    I_sym = I_full[:, iu, ju]
    I_yu = (yw @ us[window]).reshape(n_int, r * m)  # ∫ y u', flattened row-major = y ⊗ u order
    # ∫ y w', in the y ⊗ w order; without w no columns at all, so Z (and everything after) is as before.
    I_yw = np.zeros((n_int, 0)) if ws is None else (yw @ ws[window]).reshape(n_int, r * p)

    # Z = [delta_sym, I_sym, I_yu, I_yw] laid out column-major once, for the rank-k update of its Gram matrix.
    Z = np.empty((n_int, 2 * n_sym + r * m + r * p), order="F")
    Z[:, :n_sym], Z[:, n_sym : 2 * n_sym] = delta_sym, I_sym
    Z[:, 2 * n_sym : 2 * n_sym + r * m], Z[:, 2 * n_sym + r * m :] = I_yu, I_yw
    _check_magnitude(Z[:, n_sym:], ys, us, signal_name)
    gram = _gram(Z)
    if Z.shape[0] >= Z.shape[1] - n_sym and _full_rank_by_cholesky(gram[n_sym:, n_sym:]):
        rank, condition, well_conditioned = unknowns, None, True  # the condition number waits until asked for
    else:
        rank, condition = _numerical_rank(Z[:, n_sym:])
        well_conditioned = rank == unknowns and condition <= _GRAM_COND_MAX
    if check_rank and rank < unknowns:
        duration = n_int * interval
        used = slice(i0, ends[-1] + 1)
        band = _bandwidth(us[used], h)
        span_dims = band * duration / np.pi
        if ws is not None and np.any(np.linalg.norm(ws[used], axis=0) == 0):
            hint = "a column of w is zero over the record: it carries nothing; give the measured signal or leave w out"
        elif ws is not None and _is_linear_feedback(ys[used], ws[used]):
            hint = (
                f"w is a fixed linear function of {signal_name}: it carries nothing the signal does not, and its "
                f"products duplicate those of {signal_name}; learn without w"
            )
        elif _is_linear_feedback(ys[used], us[used]):
            hint = (
                f"u is a fixed linear function of {signal_name} (no exploration signal): add a persistently "
                f"exciting exploration e(t) to the input"
            )
        elif span_dims < unknowns:
            # The duration first: the learner cannot see how far the fast modes let the band rise (for the slow
            # learner it must stay below them), so more bandwidth is only the second way out.
            hint = (
                f"the exploration input spans roughly bandwidth x duration / pi = {band:.3g} rad/s x "
                f"{duration:g} s / pi = {span_dims:.0f} dimensions: "
                + (f"lengthen the record (to about {unknowns * np.pi / band:.3g} s) or, where the fast modes leave "
                   "room, raise the bandwidth" if band > 0 else "raise the bandwidth")
                + f" (more exploration frequencies, spread up to about {unknowns * np.pi / duration:.3g} rad/s)"
            )
        else:
            hint = (
                f"bandwidth ({band:.3g} rad/s) and duration ({duration:g} s) look sufficient, so some input or "
                f"{signal_name} direction is not excited independently; check every input carries exploration"
            )
        raise RankError(
            f"rank condition fails: [I_sym, I_yu{', I_yw' if p else ''}] has numerical rank {rank} of the "
            f"{unknowns} needed "
            f"({n_int} intervals, {duration:g} s of data); {hint} (see docs/theory/algorithm-1.md#rank)"
        )

    arrays = [np.ascontiguousarray(a) for a in (delta_sym, I_sym, I_yu, I_yw)]
    for a in arrays:
        a.setflags(write=False)
    return DataMatrices(
        delta_sym=arrays[0],
        I_sym=arrays[1],
        I_yu=arrays[2],
        interval=interval,
        spacing=h,
        n_sub=n_sub,
        rule=rule,
        t_start=float(t_arr[i0]),
        t_end=float(t_arr[ends[-1]]),
        rank=rank,
        well_conditioned=well_conditioned,
        _condition=condition,
        n_signal=r,
        n_inputs=m,
        gram=gram,
        signal_name=signal_name,
        I_yw=arrays[3],
        n_exogenous=p,
    )
