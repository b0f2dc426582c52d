"""Output-feedback ADP (paper Algorithm 2): observe the state from ``q = C x``, learn the slow gain from ``T x_hat``.

Only data and design inputs are used: the observer's matrices (``A_hat``, ``G``, ``C``), the slow-coordinate map
``T`` and the weights. The observer runs first over the whole record; its convergence transient is dropped
(paper Remark 2) and the estimate ``y_hat = T x_hat`` goes to the one Kleinman core.
"""

from __future__ import annotations

import copy
import numbers
import time
from types import SimpleNamespace
from typing import Any, ClassVar

import numpy as np
import scipy.linalg

from sptoolbox.errors import ConvergenceError, DataError, DimensionError, ModelError

from ._adp import OffPolicyADP
from ._base import Interval, Options
from ._data import as_signal
from ._observer import NeuroAdaptiveObserver
from ._weights import validate_weights

__all__ = ["OutputFeedbackADP"]

# discard="auto" drops this many time constants of the slowest observer-error mode (exp(-10) ~ 4.5e-5).
_AUTO_TIME_CONSTANTS = 10.0


class _EstimateADP(OffPolicyADP):
    """The Kleinman core fed the estimate (messages name it ``y_hat``)."""

    _signal_attr = "y_hat"


class OutputFeedbackADP(OffPolicyADP):
    """Reduced-dimensional ADP from the measured output through a neuro-adaptive observer (paper Algorithm 2).

    ``fit`` runs ``observer`` over the record ``(t, q, u)``, forms ``y_hat = T x_hat``, drops the first
    ``discard`` seconds (the observer's convergence transient, Remark 2) and learns ``K`` for ``u = -K y_hat``
    with the off-policy Kleinman iteration, exactly as :class:`SlowStateADP` does with the true slow state.

    Parameters
    ----------
    observer : NeuroAdaptiveObserver
        Unfitted observer (it is copied; the object passed in is not modified).
    T : array_like of shape (r, n)
        Slow-coordinate map (a design input: which combinations of the state are slow, e.g. ``[I, 0]`` for an
        explicit SP plant, cluster averages for a network; ``T = I`` gives the full-dimensional design).
    fast_map : array_like of shape (n - r, n), optional
        Used only to report the fast-state estimation error. Default: an orthonormal basis of ``ker T`` (for
        ``T = [I, 0]`` that is ``[0, I]`` up to rotation, which does not change the error norm).
    discard : float or "auto", default "auto"
        Seconds of initial data dropped. ``"auto"``: ten time constants of the slowest mode of ``A_hat - G C``
        (a designer-known quantity), ``10 / min |Re eig(A_hat - G C)|``.

    Other Parameters
    ----------------
    Q, R : array_like
        Keyword arguments of :class:`OffPolicyADP` (as are the ones below), for the signal ``y_hat`` (r columns).
    K0 : array_like of shape (m, r), optional
    tol : float
    max_iter : int
    interval : float, optional
    raise_on_max_iter : bool

    Attributes
    ----------
    K_, P_, history_, n_iter_, converged_, n_samples_, unknowns_, rank_, condition_, exploration_time_, interval_
        As in :class:`OffPolicyADP`.
    observer_ : NeuroAdaptiveObserver
        The fitted copy of ``observer`` (``x_hat_``, ``output_error_``, weights, ``fit_time_``).
    x_hat_ : ndarray of shape (N, n)
    y_hat_ : ndarray of shape (N, r)
    transient_discarded_ : float
        Seconds dropped.
    estimation_error_ : dict
        Over the learning window: ``rms_output`` (``||q - C x_hat||``, always available) and, when the record
        holds the true state ``x`` (simulation), ``rms_slow`` (``||T (x - x_hat)||``), ``rms_fast``,
        ``max_slow``, ``rms_slow_relative`` (``rms_slow`` over the RMS of ``||T x||``); ``t_start``, ``t_end``.
        The RMS is ``sqrt(mean_t ||e(t)||^2)`` over the samples of the window.
    observe_time_ : float
        Seconds spent in the observer (part of ``learn_time_``).

    Notes
    -----
    The record is read from ``trajectory.t``, ``trajectory.u`` and the measured output ``trajectory.q`` or, when
    there is none, ``trajectory.y`` (a :class:`~sptoolbox.sim.Trajectory` simulated with ``measure=C``
    stores ``q`` there); ``trajectory.x`` is used only to report the estimation error.

    The estimate in the directions of ``ker C`` comes from the prior in the observer (``A_hat``, ``B_hat``), not
    from the data: see :mod:`sptoolbox.learn._observer` and docs/output.md.
    """

    _fitted_attrs = OffPolicyADP._fitted_attrs | {"observer_", "x_hat_", "y_hat_", "transient_discarded_",
                                                  "estimation_error_", "observe_time_"}

    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "observer": [NeuroAdaptiveObserver],
        "T": ["array-like"],
        "fast_map": ["array-like", None],
        **OffPolicyADP._parameter_constraints,
        "discard": [Interval(numbers.Real, 0, None, closed="left", desc="a number of seconds >= 0"),
                    Options(("auto",))],
    }
    _parameter_errors: ClassVar[dict[str, type[Exception]]] = {"interval": DataError}

    def __init__(
        self,
        *,
        observer: Any,
        T: Any,
        fast_map: Any = None,
        discard: float | str = "auto",
        Q: Any,
        R: Any,
        K0: Any = None,
        tol: float = 1e-8,
        max_iter: int = 50,
        interval: float | None = None,
        raise_on_max_iter: bool = True,
    ) -> None:
        super().__init__(Q=Q, R=R, K0=K0, tol=tol, max_iter=max_iter, discard=discard,  # type: ignore[arg-type]
                         interval=interval, raise_on_max_iter=raise_on_max_iter)
        self.observer = observer
        self.T = T
        self.fast_map = fast_map

    def _maps(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        try:
            T = np.array(self.T, dtype=float)
        except (TypeError, ValueError):
            raise ModelError("T must be a numeric matrix of shape (r, n)") from None
        if T.ndim == 1:
            T = T[None, :]
        if T.ndim != 2 or T.shape[1] != n or T.shape[0] < 1 or T.shape[0] > n:
            raise DimensionError(f"T has shape {T.shape}; expected (r, {n}) with 1 <= r <= {n} (the observer order)")
        if not np.all(np.isfinite(T)):
            raise ModelError("T has a non-finite entry")
        if np.linalg.matrix_rank(T) < T.shape[0]:
            raise ModelError(f"T (shape {T.shape}) has dependent rows: the slow coordinates must be independent")
        if self.fast_map is None:
            F = scipy.linalg.null_space(T).T
        else:
            F = np.array(self.fast_map, dtype=float)
            if F.ndim != 2 or F.shape[1] != n:
                raise DimensionError(f"fast_map has shape {F.shape}; expected (n - r, {n})")
        return T, F

    def _discard_for(self, observer: NeuroAdaptiveObserver, n_inputs: int) -> float:
        # discard is "auto" or a number of seconds >= 0 (checked by the constraints).
        if isinstance(self.discard, str):
            return _AUTO_TIME_CONSTANTS / observer.validate(n_inputs).slowest_rate
        return float(self.discard)

    def fit(self, trajectory: Any) -> OutputFeedbackADP:
        """Observe, discard the transient, learn.

        Parameters
        ----------
        trajectory : object
            ``t`` (N,), ``u`` (N, m), the measured output ``q`` or ``y`` (N, p); optionally the true state ``x``
            (N, n) and ``interval``.

        Returns
        -------
        self

        Raises
        ------
        DataError, DimensionError, ModelError, AssumptionError
            Bad records or observer design (see :meth:`NeuroAdaptiveObserver.validate`).
        ConvergenceError
            The observer diverged, or the Kleinman iteration failed on the estimate (then the exception's
            ``estimation_error`` attribute holds the errors measured after the discard window, as
            ``estimation_error_`` would, ``observer`` the fitted observer with its estimate ``x_hat_``,
            ``trajectory`` the record and ``discard`` the seconds dropped).
        """
        start = time.perf_counter()
        self._validate_params()
        for attr in ("t", "u"):
            if getattr(trajectory, attr, None) is None:
                raise DataError(f"{type(self).__name__} needs trajectory.{attr}, which is missing")
        q = getattr(trajectory, "q", None)
        if q is None:
            q = getattr(trajectory, "y", None)
        if q is None:
            raise DataError(f"{type(self).__name__} needs the measured output (trajectory.q or trajectory.y)")
        t = np.asarray(trajectory.t, dtype=float)
        N = t.shape[0] if t.ndim == 1 else None
        u = as_signal(trajectory.u, "u", N)
        observer = copy.deepcopy(self.observer)
        design = observer.validate(n_inputs=u.shape[1])
        T, F = self._maps(design.n_states)
        validate_weights(self.Q, self.R, self.K0, T.shape[0], u.shape[1], "y_hat")  # before the costly part
        discard = self._discard_for(observer, u.shape[1])
        if not (np.isfinite(discard) and discard >= 0):
            raise ModelError(f"discard must be a number of seconds >= 0; got {discard!r}")

        observer.fit(t, q, u)
        x_hat = observer.x_hat_
        y_hat = x_hat @ T.T
        interval = self.interval if self.interval is not None else getattr(trajectory, "interval", None)
        inner = _EstimateADP(Q=self.Q, R=self.R, K0=self.K0, tol=self.tol, max_iter=self.max_iter, discard=discard,
                             interval=interval, raise_on_max_iter=self.raise_on_max_iter)
        try:
            inner.fit(SimpleNamespace(t=t, y_hat=y_hat, u=u, interval=interval))
        except ConvergenceError as exc:
            # Say how good the estimate was: with a poor prior the estimate is not a state of any LTI model.
            window = t >= t[0] + discard
            err = self._errors(trajectory, t, x_hat, T, F, observer.output_error_,
                               SimpleNamespace(t_start=float(t[window][0]), t_end=float(t[-1])))
            slow = "" if err["rms_slow"] is None else (
                f", slow-state RMS error {err['rms_slow']:.3g} ({100 * (err['rms_slow_relative'] or 0):.0f} % of "
                "the signal)")
            failure = ConvergenceError(
                f"learning from the observer's estimate failed (output RMS error {err['rms_output']:.3g}{slow}): "
                f"{exc}", exc.history)
            failure.estimation_error = err  # type: ignore[attr-defined]
            # The estimate is kept for diagnosis (what a failed design learned from: figures, the true-state refit).
            failure.observer = observer  # type: ignore[attr-defined]
            failure.trajectory = trajectory  # type: ignore[attr-defined]
            failure.discard = discard  # type: ignore[attr-defined]
            raise failure from None

        for name in ("K_", "P_", "history_", "n_iter_", "converged_", "n_samples_", "unknowns_", "rank_",
                     "exploration_time_", "interval_", "residual_", "_data", "_weights"):
            setattr(self, name, getattr(inner, name))
        self.observer_ = observer
        self.x_hat_ = x_hat
        self.y_hat_ = y_hat
        self.transient_discarded_ = discard
        self.estimation_error_ = self._errors(trajectory, t, x_hat, T, F, observer.output_error_, inner._data)
        self.observe_time_ = observer.fit_time_
        self.learn_time_ = time.perf_counter() - start
        return self

    @staticmethod
    def _errors(trajectory: Any, t: np.ndarray, x_hat: np.ndarray, T: np.ndarray, F: np.ndarray,
                output_error: np.ndarray, data: Any) -> dict[str, float | None]:
        window = (t >= data.t_start - 1e-12) & (t <= data.t_end + 1e-12)
        out: dict[str, float | None] = {
            "t_start": float(data.t_start), "t_end": float(data.t_end),
            "rms_output": float(np.sqrt(np.mean(output_error[window] ** 2))),
            "rms_slow": None, "rms_fast": None, "max_slow": None, "rms_slow_relative": None,
        }
        x = getattr(trajectory, "x", None)
        if x is None:
            return out
        x = as_signal(x, "x", t.shape[0])
        if x.shape[1] != x_hat.shape[1]:
            raise DataError(f"x has {x.shape[1]} column(s); the observer estimates {x_hat.shape[1]} states")
        e = (x - x_hat)[window]
        es = np.linalg.norm(e @ T.T, axis=1)
        ys = np.linalg.norm(x[window] @ T.T, axis=1)
        out["rms_slow"] = float(np.sqrt(np.mean(es**2)))
        out["max_slow"] = float(es.max())
        rms_y = float(np.sqrt(np.mean(ys**2)))
        out["rms_slow_relative"] = out["rms_slow"] / rms_y if rms_y > 0 else None
        out["rms_fast"] = float(np.sqrt(np.mean(np.sum((e @ F.T) ** 2, axis=1)))) if F.shape[0] else 0.0
        return out
