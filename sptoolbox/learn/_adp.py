"""scikit-learn style off-policy ADP learners on the one Kleinman core.

The learners see a trajectory (time stamps, a measured signal, the applied input) and the design weights,
never a model: that is what lets every learned gain be checked against model-based ground truth.
"""

from __future__ import annotations

import numbers
import time
from typing import Any, ClassVar

import numpy as np

from sptoolbox._core._warn import warn
from sptoolbox.errors import ConditioningWarning, ConvergenceWarning, DataError, ModelError

from ._base import Estimator, Interval, optional
from ._data import as_signal, build_data_matrices
from ._kleinman import IterationRecord, kleinman_offpolicy
from ._uncertainty import GainUncertainty, jackknife_gain
from ._weights import validate_weights

__all__ = ["OffPolicyADP", "SlowStateADP", "FullStateADP"]

_FITTED = frozenset(
    {
        "K_",
        "P_",
        "history_",
        "n_iter_",
        "converged_",
        "n_samples_",
        "unknowns_",
        "rank_",
        "condition_",
        "exploration_time_",
        "interval_",
        "learn_time_",
        "residual_",
    }
)


class OffPolicyADP(Estimator):
    """Base class of the off-policy ADP learners (Jiang & Jiang 2012; paper Algorithms 1-3).

    A learner feeds one signal of a trajectory and the applied input to :func:`kleinman_offpolicy`. Subclasses
    choose the signal by setting ``_signal_attr`` or by overriding :meth:`_select_signal` (an observer-based or a
    cluster-wise learner maps the trajectory to its own signal and input there).

    Parameters
    ----------
    Q : float or array_like of shape (r, r)
        State weight: a scalar ``q`` means ``q I``; otherwise symmetric positive semidefinite.
    R : float or array_like of shape (m, m)
        Input weight: a scalar ``rho`` means ``rho I``; otherwise symmetric positive definite.
    K0 : array_like of shape (m, r), optional
        Initial gain of the iteration; it must stabilize the plant (Kleinman). Default None means zeros, which
        is only valid when the plant seen through the signal is itself stable. It need not be the behaviour
        policy that generated the data (the iteration is off-policy).
    tol : float, default 1e-8
        Stop when ``||P_k - P_(k-1)||_F < tol max(1, ||P_k||_F)`` (or the same for ``K``): a relative rule.
    max_iter : int, default 50
        Maximum number of Kleinman iterations.
    discard : float, default 0.0
        Seconds of initial data dropped (the boundary-layer transient, paper Remark 2).
    interval : float, optional
        Learning interval in seconds, a multiple of the sample spacing. Precedence: this value, else
        ``trajectory.interval``, else the sample spacing.
    raise_on_max_iter : bool, default True
        Raise :class:`ConvergenceError` when ``max_iter`` is reached; with False, keep the last iterate, set
        ``converged_ = False`` and warn.

    Attributes
    ----------
    K_ : ndarray of shape (m, r)
        Learned gain (the control is ``u = -K_ @ signal``).
    P_ : ndarray of shape (r, r)
        Learned cost matrix.
    history_ : list of IterationRecord
        ``P_k``, ``K_(k+1)``, residual and step sizes of every iteration.
    n_iter_ : int
        Iterations run.
    converged_ : bool
        Whether the stopping rule was met.
    n_samples_ : int
        Learning intervals used.
    unknowns_ : int
        ``r(r+1)/2 + r m`` (``+ r p`` with a measured exogenous signal ``w`` of p columns).
    rank_ : int
        Numerical rank of ``[I_sym, I_yu]`` (``[I_sym, I_yu, I_yw]`` with ``w``).
    condition_ : float
        Condition number of the column-normalized ``[I_sym, I_yu]``.
    exploration_time_ : float
        Seconds of data used (``n_samples_ * interval_``).
    interval_ : float
        Learning interval used, in seconds.
    learn_time_ : float
        Wall-clock seconds spent in :meth:`fit` (``time.perf_counter``).
    residual_ : float
        Relative residual ``||Theta_k theta - Phi_k|| / ||Phi_k||`` of the last least-squares solve (the
        ``relative_residual`` of the last ``history_`` record). Near zero for noise-free data from an LTI plant
        in this signal (quadrature error only); measurement noise, an O(eps) model mismatch or a transient left
        in the data raise it, so it says how far the data are from the model the learner assumes.
    """

    _signal_attr: ClassVar[str | None] = None
    _fitted_attrs: ClassVar[frozenset[str]] = _FITTED
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "Q": ["array-like"],
        "R": ["array-like"],
        "K0": ["array-like", None],
        "tol": [Interval(numbers.Real, 0, None, closed="neither", desc="a positive number")],
        "max_iter": [Interval(numbers.Integral, 1, None, closed="left", desc="a positive integer")],
        "discard": [Interval(numbers.Real, 0, None, closed="left", desc="a non-negative number of seconds")],
        "interval": [optional(Interval(numbers.Real, 0, None, closed="neither", desc="a positive number of seconds"))],
        "raise_on_max_iter": ["boolean"],
    }
    # discard and interval describe the record (as trajectory.interval does): a bad one is a DataError.
    _parameter_errors: ClassVar[dict[str, type[Exception]]] = {"discard": DataError, "interval": DataError}

    def __init__(
        self,
        *,
        Q: Any,
        R: Any,
        K0: Any = None,
        tol: float = 1e-8,
        max_iter: int = 50,
        discard: float = 0.0,
        interval: float | None = None,
        raise_on_max_iter: bool = True,
    ) -> None:
        self.Q = Q
        self.R = R
        self.K0 = K0
        self.tol = tol
        self.max_iter = max_iter
        self.discard = discard
        self.interval = interval
        self.raise_on_max_iter = raise_on_max_iter

    @property
    def condition_(self) -> float:
        """Condition number of the column-normalized ``[I_sym, I_yu]`` (computed on first access)."""
        return self._data.condition

    def uncertainty(self, n_blocks: int = 8) -> GainUncertainty:
        """How far the data let the learned gain be trusted: a block jackknife over the learning intervals.

        Refits the gain ``n_blocks`` times from the same data, each time without one block of consecutive
        intervals (warm-started at ``K_``, through the Gram matrix: no new pass over the data). Computed on
        demand, since it costs a few refits. See :mod:`sptoolbox.learn._uncertainty` and
        docs/theory/algorithm-1.md#uncertainty.

        Parameters
        ----------
        n_blocks : int, default 8

        Returns
        -------
        GainUncertainty
            ``K_rel`` (jackknife standard error of ``K`` relative to ``||K||``), per-block values, refits that
            failed; ``trustworthy`` is ``K_rel <= 0.03`` with every refit converged.
        """
        if isinstance(n_blocks, bool) or not isinstance(n_blocks, int | np.integer) or n_blocks < 2:
            raise ModelError(f"n_blocks must be an integer >= 2; got {n_blocks!r}")
        K = self.K_  # NotFittedError before fit
        Q, R = self._weights
        return jackknife_gain(self._data, Q, R, K, n_blocks=int(n_blocks), tol=float(self.tol),
                              max_iter=int(self.max_iter))

    def _select_signal(self, trajectory: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, str]:
        """Return ``(t, signal, u, signal_name)`` of the trajectory fed to the core."""
        name = self._signal_attr
        if name is None:
            raise TypeError(
                f"{type(self).__name__} does not choose a signal; use SlowStateADP or FullStateADP, or set "
                "_signal_attr / override _select_signal in a subclass"
            )
        for attr in ("t", "u", name):
            if getattr(trajectory, attr, None) is None:
                raise DataError(f"{type(self).__name__} needs trajectory.{attr}, which is missing")
        t = np.asarray(trajectory.t, dtype=float)
        return t, getattr(trajectory, name), trajectory.u, name

    def fit(self, trajectory: Any, w: Any = None) -> OffPolicyADP:
        """Learn the gain from one trajectory.

        Parameters
        ----------
        trajectory : object
            Any object with attributes ``t`` (N,), ``u`` (N, m) and the learner's signal (``y`` of shape (N, r)
            or ``x`` of shape (N, n)); optionally ``interval`` (float or None), as a simulator sets it.
        w : array_like of shape (N, p), optional
            A measured exogenous signal the signal's dynamics see besides ``u``: ``y' = F y + G u + H w`` (an
            area's electrical power output, through which the rest of the grid acts on its centre of inertia).
            The iteration then also solves for ``H'P`` (``r p`` unknowns more) and ``K_`` is the LQR gain of
            ``(F, G)``, ``w`` treated as a measured disturbance. Data, like the trajectory: not a parameter.

        Returns
        -------
        self
        """
        start = time.perf_counter()
        self._validate_params()

        t, signal, u, name = self._select_signal(trajectory)
        n = np.shape(t)[0] if np.ndim(t) == 1 else None
        signal = as_signal(signal, name, n)
        u = as_signal(u, "u", n)
        Q, R, K0 = validate_weights(self.Q, self.R, self.K0, signal.shape[1], u.shape[1], name)

        interval = self.interval if self.interval is not None else getattr(trajectory, "interval", None)
        data = build_data_matrices(t, signal, u, w=w, interval=interval, discard=self.discard, signal_name=name)
        result = kleinman_offpolicy(
            data, Q, R, K0, tol=float(self.tol), max_iter=int(self.max_iter),
            raise_on_max_iter=bool(self.raise_on_max_iter),
        )  # fmt: skip
        if not result.converged:
            last = result.history[-1]
            warn(
                f"{type(self).__name__}: no convergence in {result.n_iter} iteration(s) "
                f"(||P_k - P_(k-1)|| = {last.dP:.3g}, tol = {self.tol:g}); keeping the last iterate",
                ConvergenceWarning,
            )

        if not data.well_conditioned:
            warn(
                f"{type(self).__name__}: the data matrix is ill-conditioned (condition {data.condition:.3g}): the "
                "learned gain may be far from the optimum; explore longer, or with a band that reaches the slow "
                "modes (for the slow learner, still below the fast ones)",
                ConditioningWarning,
            )
        self.K_ = result.K
        self.P_ = result.P
        self.history_: list[IterationRecord] = result.history
        self.n_iter_ = result.n_iter
        self.converged_ = result.converged
        self.n_samples_ = data.n_intervals
        self.unknowns_ = data.unknowns
        self.rank_ = data.rank
        self._data = data  # condition_ is computed from it on first access
        self._weights = (Q, R)  # the validated weights, for uncertainty()
        self.exploration_time_ = data.exploration_time
        self.interval_ = data.interval
        self.residual_ = float(result.history[-1].relative_residual)
        self.learn_time_ = time.perf_counter() - start
        return self


class SlowStateADP(OffPolicyADP):
    """Reduced-dimensional ADP from the slow state (paper Algorithm 1).

    Learns ``K`` (m, r) for ``u = -K y`` from ``trajectory.y``, the slow state ``y = T x`` (r columns), and the
    applied input ``trajectory.u``. By Theorem 2 of the paper the gain is ``Kbar + O(eps)``, with ``Kbar`` the LQR
    gain of the slow subsystem; exploring well below the fast bandwidth and discarding the initial boundary-layer
    transient (``discard``) keeps the O(eps) constant small. See :class:`OffPolicyADP` for the parameters and
    fitted attributes.

    Examples
    --------
    A stable first-order plant ``y' = -y + u`` explored with ``u = sin t`` from rest (exact solution):

    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> t = np.linspace(0.0, 10.0, 1001)
    >>> traj = SimpleNamespace(t=t, u=np.sin(t), y=(np.sin(t) - np.cos(t) + np.exp(-t)) / 2)
    >>> model = SlowStateADP(Q=1.0, R=1.0, interval=0.1).fit(traj)
    >>> print(np.round(model.K_, 4), model.converged_)   # ARE: K = sqrt(2) - 1
    [[0.4142]] True
    """

    _signal_attr = "y"


class FullStateADP(OffPolicyADP):
    """Full-state ADP (Jiang & Jiang 2012): the same iteration fed the full state ``trajectory.x``.

    Learns ``K`` (m, n) for ``u = -K x``. Needs ``n(n+1)/2 + n m`` unknowns' worth of rich data, which calls
    for broadband exploration (docs/theory/algorithm-1.md#rank). See :class:`OffPolicyADP` for the
    parameters and fitted attributes.

    Examples
    --------
    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> t = np.linspace(0.0, 10.0, 1001)
    >>> traj = SimpleNamespace(t=t, u=np.sin(t), x=(np.sin(t) - np.cos(t) + np.exp(-t)) / 2)
    >>> model = FullStateADP(Q=1.0, R=1.0, interval=0.1).fit(traj)
    >>> print(np.round(model.P_, 4), model.n_samples_, model.unknowns_)
    [[0.4142]] 100 2
    """

    _signal_attr = "x"
