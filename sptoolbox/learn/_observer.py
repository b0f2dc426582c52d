"""The neuro-adaptive state observer of paper Section 4.2 (Abdollahi, Talebi & Patel 2006), on recorded data.

The plant ``x' = A x + B u``, ``q = C x`` is rewritten as ``x' = A_hat x + g(x, u)`` with a designer-chosen
Hurwitz ``A_hat`` (``(C, A_hat)`` observable); the unknown ``g`` is approximated by a one-hidden-layer network
``W sigma(V x_bar)``, ``x_bar = [x; u]``, ``sigma = tanh``. With ``A_c = A_hat - G C`` Hurwitz
(docs/theory/algorithm-2.md#observer)::

    x_hat' = A_hat x_hat + W_hat sigma(V_hat x_bar_hat) + G (q - C x_hat)
    W_hat' = -eta1 (q_err' C A_c^-1)' sigma(V_hat x_bar_hat)' - rho1 ||q_err|| W_hat
    V_hat' = -eta2 (q_err' C A_c^-1 W_hat (I - Lambda(V_hat x_bar_hat)))' sgn(x_bar_hat)' - rho2 ||q_err|| V_hat

The observer sees ``t``, ``q``, ``u`` and the design matrices only (no model: this is ``sptoolbox.learn``). The
coupled estimate / weight ODE is nonlinear and, for a singularly perturbed ``A_hat`` with small eps or a fast
``A_hat - G C``, stiff; it is integrated by CasADi's CVODES over the recorded samples, which are interpolated
linearly in time: BDF with Newton iterations when the observer poles are stiff at the sampling scale, Adams with
fixed-point iterations (no Jacobian factorizations) otherwise.

What the observer can and cannot estimate (derived for this toolbox, see docs/output.md): at frequencies well
below the poles of ``A_c``, once the network has cancelled what the output error can see, the estimation error is

    e = x - x_hat = -N (A_hat N)^+ [(A - A_hat) x + (B - B_hat) u],       N: a basis of ker C,

whatever ``G`` and the learning rates are. The learning law moves ``W_hat`` only inside the column space of
``A_hat^-T C'``, so the part of ``g`` outside it is never learned; and the data ``(q, u)`` cannot tell apart two
realizations ``S A S^-1``, ``S B`` with ``C S = C``. The accuracy in the directions of ``ker C`` therefore rests on
the prior (``A_hat``, and ``B_hat`` when one is given), not on the tuning.
"""

from __future__ import annotations

import math
import numbers
import re
import time
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
import scipy.linalg

from sptoolbox._core._checks import check_time_grid, hurwitz_margin, is_hurwitz
from sptoolbox.errors import AssumptionError, ConvergenceError, DataError, DimensionError, ModelError

from .._core._signals import reraise_if_interrupted
from ._base import Estimator, Interval, Options
from ._data import as_signal

__all__ = ["NeuroAdaptiveObserver", "ObserverDesign", "kalman_observer_gain", "observability_defect"]

# PBH rank test: [lambda I - A; C] is rank deficient when its smallest singular value is below this relative level.
_PBH_RTOL = 1e-9
# Relative tolerance on uniform sample spacing (as the data matrices).
# method="auto" uses Adams (no Jacobian) when the fastest observer pole times the sample spacing is below this.
_ADAMS_LIMIT = 0.5


_POSITIVE = Interval(numbers.Real, 0, None, closed="neither", desc="a positive number")
_NON_NEGATIVE = Interval(numbers.Real, 0, None, closed="left", desc="a number >= 0")
_POSITIVE_INT = Interval(numbers.Integral, 1, None, closed="left", desc="a positive integer")
_LEARNING_RATE = Interval(numbers.Real, 0, None, closed="neither", desc="a learning rate > 0")


def _positive(name: str, value: Any, *, strict: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(float(value)):
        raise ModelError(f"{name} must be a finite number; got {value!r}")
    v = float(value)
    if v < 0 or (strict and v == 0):
        what = "a positive number" if strict else "a number >= 0"
        raise ModelError(f"{name} must be {what}; got {v:g}")
    return v


def _matrix(value: Any, name: str) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ModelError(f"{name} must be a numeric matrix") from None
    if arr.ndim == 0:
        arr = arr.reshape(1, 1)
    if arr.ndim != 2 or arr.size == 0:
        raise DimensionError(f"{name} must be a non-empty 2-D matrix; got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ModelError(f"{name} has a non-finite entry (NaN or inf)")
    return arr


def observability_defect(A: Any, C: Any) -> tuple[float, complex]:
    """PBH test of ``(C, A)``: the smallest relative singular value of ``[lambda I - A; C]`` over eig(A).

    The observability matrix ``[C; CA; ...]`` is useless for stiff (singularly perturbed) ``A``, whose powers span
    many orders of magnitude; the Popov-Belevitch-Hautus test looks at one eigenvalue at a time.

    Parameters
    ----------
    A : array_like of shape (n, n)
    C : array_like of shape (p, n)

    Returns
    -------
    defect : float
        ``min_lambda sigma_min([lambda I - A; C]) / max(1, ||[A; C]||)``; ``(C, A)`` is numerically unobservable
        when this is below about 1e-9.
    eigenvalue : complex
        The eigenvalue where the minimum occurs (the least observable mode).

    Examples
    --------
    >>> d, lam = observability_defect([[-1.0, 0.0], [0.0, -2.0]], [[1.0, 0.0]])   # mode -2 is not seen
    >>> bool(d < 1e-12), complex(lam).real
    (True, -2.0)
    """
    A = np.asarray(A, dtype=float)
    C = np.asarray(C, dtype=float)
    n = A.shape[0]
    scale = max(1.0, float(np.linalg.norm(np.vstack([A, C]), 2)))
    worst, where = math.inf, complex(0.0)
    for lam in np.linalg.eigvals(A):
        M = np.vstack([lam * np.eye(n) - A, C.astype(complex)])
        s = float(np.linalg.svd(M, compute_uv=False)[-1]) / scale
        if s < worst:
            worst, where = s, complex(lam)
    return worst, where


def kalman_observer_gain(A_hat: Any, C: Any, *, process: float = 1.0, measurement: float = 1e-2) -> np.ndarray:
    """An observer gain ``G`` for ``(A_hat, C)`` from the dual Riccati equation (a Kalman-Bucy design).

    Solves ``A_hat P + P A_hat' - P C' C P / measurement + process I = 0`` and returns ``G = P C' / measurement``,
    so ``A_hat - G C`` is Hurwitz whenever ``(C, A_hat)`` is observable. Smaller ``measurement`` (or larger
    ``process``) gives a faster observer. This uses only the designer's ``A_hat`` and ``C``, never the plant.

    Parameters
    ----------
    A_hat : array_like of shape (n, n)
    C : array_like of shape (p, n)
    process, measurement : float
        Weights of the state and output noise models (positive).

    Returns
    -------
    ndarray of shape (n, p)

    Examples
    --------
    >>> import numpy as np
    >>> G = kalman_observer_gain([[-1.0, 1.0], [0.0, -2.0]], [[1.0, 0.0]])
    >>> bool(np.all(np.linalg.eigvals(np.array([[-1.0, 1.0], [0.0, -2.0]]) - G @ [[1.0, 0.0]]).real < -1))
    True
    """
    A = _matrix(A_hat, "A_hat")
    Cm = _matrix(C, "C")
    if A.shape[0] != A.shape[1]:
        raise DimensionError(f"A_hat must be square; got shape {A.shape}")
    if Cm.shape[1] != A.shape[0]:
        raise DimensionError(f"C has {Cm.shape[1]} columns; expected {A.shape[0]} (the columns of A_hat)")
    process = _positive("process", process)
    measurement = _positive("measurement", measurement)
    n, p = A.shape[0], Cm.shape[0]
    try:
        P = scipy.linalg.solve_continuous_are(A.T, Cm.T, process * np.eye(n), measurement * np.eye(p))
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise AssumptionError(f"no observer gain for (A_hat, C): the dual Riccati equation failed ({exc})") from None
    return P @ Cm.T / measurement


@dataclass(frozen=True, eq=False)
class ObserverDesign:
    """The validated design matrices of a :class:`NeuroAdaptiveObserver`.

    Attributes
    ----------
    A_hat : ndarray of shape (n, n)
    G : ndarray of shape (n, p)
    C : ndarray of shape (p, n)
    B_hat : ndarray of shape (n, m) or None
    A_c : ndarray of shape (n, n)
        ``A_hat - G C``.
    C_Ac_inv : ndarray of shape (p, n)
        ``C A_c^-1``, the sensitivity the weight laws use.
    observer_poles : ndarray of shape (n,)
        Eigenvalues of ``A_c``.
    slowest_rate : float
        ``min |Re eig(A_c)|`` in 1/s: the output-error transient decays like ``exp(-slowest_rate t)``.
    observability : float
        PBH defect of ``(C, A_hat)`` (see :func:`observability_defect`).
    """

    A_hat: np.ndarray
    G: np.ndarray
    C: np.ndarray
    B_hat: np.ndarray | None
    A_c: np.ndarray
    C_Ac_inv: np.ndarray
    observer_poles: np.ndarray
    slowest_rate: float
    observability: float

    @property
    def n_states(self) -> int:
        """Observer order n."""
        return self.A_hat.shape[0]

    @property
    def n_outputs(self) -> int:
        """Measured outputs p."""
        return self.C.shape[0]


@dataclass(frozen=True, eq=False)
class _Run:
    """What one pass of the observer over a record produced."""

    x_hat: np.ndarray
    W: np.ndarray
    V: np.ndarray
    output_error: np.ndarray
    weight_norms: np.ndarray
    chunks: list[dict[str, float]] = field(default_factory=list)


class NeuroAdaptiveObserver(Estimator):
    """Model-free state observer with a tanh network (paper Section 4.2; Abdollahi, Talebi & Patel 2006).

    Parameters
    ----------
    A_hat : array_like of shape (n, n)
        Designer's Hurwitz matrix with ``(C, A_hat)`` observable (the paper: "of SP structure but different from
        the true matrix"). It fixes which of the realizations compatible with the data the estimate converges to.
    G : array_like of shape (n, p)
        Observer gain; ``A_hat - G C`` must be Hurwitz (:func:`kalman_observer_gain` gives one).
    C : array_like of shape (p, n)
        Output matrix of the measurement ``q = C x`` (known, as in the paper).
    B_hat : array_like of shape (n, m), optional
        Not in the paper: a prior guess of the input matrix, added to the observer as ``B_hat u`` so that the
        network learns only ``g - B_hat u``. Default None is the paper's observer (``B`` entirely in ``g``).
    hidden_units : int, default 10
        Width ``k`` of the tanh layer.
    eta1, eta2 : float, default 100.0, 1.0
        Learning rates of ``W_hat`` and ``V_hat`` (> 0). They act through ``C A_c^-1``, which is small for a fast
        observer, so useful values are large (docs/output.md has a study).
    rho1, rho2 : float, default 1e-3
        e-modification gains (>= 0): a leak ``-rho ||q_err|| W`` that keeps the weights bounded.
    weight_scale : float, default 0.1
        ``V_hat(0)`` has independent normal entries of this standard deviation (seeded); ``W_hat(0) = 0``, since a
        component of ``W_hat`` outside the span the learning law reaches would never be corrected.
    seed : int, default 0
        Seed of ``numpy.random.default_rng`` for ``V_hat(0)``.
    x0_hat : array_like of shape (n,), optional
        Initial estimate (default zeros).
    rtol, atol : float, default 1e-6, 1e-8
        CVODES tolerances.
    chunk : int, default 500
        Samples integrated per CVODES call; the divergence checks run between calls.
    max_norm : float, default 1e6
        Divergence threshold: the run stops with :class:`ConvergenceError` when ``|x_hat|`` exceeds ``max_norm``
        times the scale of the data or a weight exceeds ``max_norm``.
    max_steps : int, default 2000
        CVODES steps allowed between two samples (a stiff blow-up exhausts them: :class:`ConvergenceError`).
    method : {"auto", "bdf", "adams"}, default "auto"
        CVODES scheme. ``"bdf"``: BDF with Newton iterations (for stiff runs: small eps, a fast ``A_hat - G C``);
        ``"adams"``: Adams-Moulton with fixed-point iterations, no Jacobian (much cheaper for wide observers);
        ``"auto"``: Adams when ``max |eig(A_hat - G C)|`` times the sample spacing is at most 0.5, else BDF, and
        BDF from the first chunk on which Adams fails.

    Attributes
    ----------
    design_ : ObserverDesign
        The validated matrices, ``A_c`` and its poles.
    t_ : ndarray of shape (N,)
    x_hat_ : ndarray of shape (N, n)
        Estimates at the sample times.
    output_error_ : ndarray of shape (N,)
        ``||q - C x_hat||`` at the sample times.
    weight_norms_ : ndarray of shape (N, 2)
        Frobenius norms of ``W_hat`` and ``V_hat``.
    W_, V_ : ndarray of shape (n, k) and (k, n + m)
        Final weights; ``W0_``, ``V0_`` the initial ones.
    fit_time_ : float
        Wall-clock seconds of :meth:`fit`.
    chunks_ : list of dict
        Per CVODES call: end time ``t``, ``max |x_hat|``, ``||W||``, ``||V||`` and the ``method`` used.

    Examples
    --------
    A stable 2-state plant measured through its first state; ``A_hat`` is 10 % off the true matrix and ``B`` is
    known (without ``B_hat`` the velocity estimate would be off by about 0.3 here, whatever the tuning):

    >>> import numpy as np, scipy.linalg
    >>> A = np.array([[0.0, 1.0], [-2.0, -3.0]]); B = np.array([[0.0], [1.0]]); C = np.array([[1.0, 0.0]])
    >>> M = np.zeros((4, 4)); M[:2, :2] = A; M[:2, 2:3] = B; M[2, 3], M[3, 2] = 1.0, -1.0  # u = sin t
    >>> Phi = scipy.linalg.expm(0.005 * M); xi = [np.array([0.0, 0.0, 0.0, 1.0])]
    >>> for _ in range(2000): xi.append(Phi @ xi[-1])
    >>> xi = np.array(xi); t = 0.005 * np.arange(2001); x, u = xi[:, :2], xi[:, 2:3]; q = x @ C.T
    >>> A_hat = 1.1 * A
    >>> obs = NeuroAdaptiveObserver(A_hat=A_hat, G=kalman_observer_gain(A_hat, C), C=C, B_hat=B)
    >>> err = np.abs(obs.fit(t, q, u).x_hat_[1000:] - x[1000:]).max()
    >>> bool(err < 0.05)
    True
    """

    _fitted_attrs = frozenset({"design_", "t_", "x_hat_", "output_error_", "weight_norms_", "W_", "V_", "W0_",
                               "V0_", "fit_time_", "chunks_"})
    _fit_call = "fit(t, q, u)"
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "A_hat": ["array-like"],
        "G": ["array-like"],
        "C": ["array-like"],
        "B_hat": ["array-like", None],
        "hidden_units": [_POSITIVE_INT],
        "eta1": [_LEARNING_RATE],
        "eta2": [_LEARNING_RATE],
        "rho1": [_NON_NEGATIVE],
        "rho2": [_NON_NEGATIVE],
        "weight_scale": [_NON_NEGATIVE],
        "seed": [Interval(numbers.Integral, 0, None, closed="left", desc="a non-negative integer"), None],
        "x0_hat": ["array-like", None],
        "rtol": [_POSITIVE],
        "atol": [_POSITIVE],
        "chunk": [_POSITIVE_INT],
        "max_norm": [_POSITIVE],
        "max_steps": [_POSITIVE_INT],
        "method": [Options(("auto", "bdf", "adams"))],
    }

    def __init__(
        self,
        *,
        A_hat: Any,
        G: Any,
        C: Any,
        B_hat: Any = None,
        hidden_units: int = 10,
        eta1: float = 100.0,
        eta2: float = 1.0,
        rho1: float = 1e-3,
        rho2: float = 1e-3,
        weight_scale: float = 0.1,
        seed: int = 0,
        x0_hat: Any = None,
        rtol: float = 1e-6,
        atol: float = 1e-8,
        chunk: int = 500,
        max_norm: float = 1e6,
        max_steps: int = 2000,
        method: str = "auto",
    ) -> None:
        self.A_hat = A_hat
        self.G = G
        self.C = C
        self.B_hat = B_hat
        self.hidden_units = hidden_units
        self.eta1 = eta1
        self.eta2 = eta2
        self.rho1 = rho1
        self.rho2 = rho2
        self.weight_scale = weight_scale
        self.seed = seed
        self.x0_hat = x0_hat
        self.rtol = rtol
        self.atol = atol
        self.chunk = chunk
        self.max_norm = max_norm
        self.max_steps = max_steps
        self.method = method

    # -- validation ---------------------------------------------------------------------------------------------
    def validate(self, n_inputs: int | None = None) -> ObserverDesign:
        """Check the design up front and return the validated matrices.

        Parameters
        ----------
        n_inputs : int, optional
            Input columns ``m`` of the data, to check ``B_hat`` against.

        Returns
        -------
        ObserverDesign

        Raises
        ------
        DimensionError
            ``A_hat`` not square, ``C`` of the wrong width, ``G`` or ``B_hat`` of the wrong shape.
        AssumptionError
            ``A_hat`` not Hurwitz, ``(C, A_hat)`` not observable, ``A_hat - G C`` not Hurwitz.
        ModelError
            Learning rates <= 0, negative e-modification gains, a bad width or tolerance, non-finite entries.
        """
        self._validate_params()
        A = _matrix(self.A_hat, "A_hat")
        if A.shape[0] != A.shape[1]:
            raise DimensionError(f"A_hat must be square; got shape {A.shape}")
        n = A.shape[0]
        C = _matrix(self.C, "C")
        if C.shape[1] != n:
            raise DimensionError(
                f"C has {C.shape[1]} column(s); expected {n}, the order of A_hat (C acts on the state x, q = C x)"
            )
        p = C.shape[0]
        G = _matrix(self.G, "G")
        if G.ndim == 2 and G.shape == (1, n) and p == 1 and n > 1:
            G = G.T  # a single-output gain given as a row
        if G.shape != (n, p):
            raise DimensionError(f"G has shape {G.shape}; expected ({n}, {p}) (states by outputs)")
        B_hat = None
        if self.B_hat is not None:
            B_hat = _matrix(self.B_hat, "B_hat")
            if B_hat.shape[0] != n or (n_inputs is not None and B_hat.shape[1] != n_inputs):
                want = f"({n}, {n_inputs})" if n_inputs is not None else f"({n}, m)"
                raise DimensionError(f"B_hat has shape {B_hat.shape}; expected {want} (states by inputs)")
        margin = hurwitz_margin(A)
        if not is_hurwitz(A, margin):
            raise AssumptionError(
                f"A_hat is not Hurwitz (largest real part of its eigenvalues {margin:.4g}); the observer needs a "
                "stable A_hat (shift its diagonal, e.g. A_hat - a I)"
            )
        defect, lam = observability_defect(A, C)
        if defect < _PBH_RTOL:
            raise AssumptionError(
                f"(C, A_hat) is not observable: the mode at eigenvalue {lam.real:.4g}{lam.imag:+.4g}j of A_hat is "
                f"invisible in q = C x (PBH defect {defect:.2g}); measure more states or change A_hat"
            )
        Ac = A - G @ C
        margin_c = hurwitz_margin(Ac)
        if not is_hurwitz(Ac, margin_c):
            raise AssumptionError(
                f"A_hat - G C is not Hurwitz (largest real part {margin_c:.4g}): choose G so that the observer "
                "error decays (kalman_observer_gain(A_hat, C) gives one)"
            )
        poles = np.linalg.eigvals(Ac)
        return ObserverDesign(
            A_hat=A, G=G, C=C, B_hat=B_hat, A_c=Ac, C_Ac_inv=np.linalg.solve(Ac.T, C.T).T,
            observer_poles=poles, slowest_rate=float(np.min(np.abs(poles.real))), observability=defect,
        )  # fmt: skip

    # -- the ODE -----------------------------------------------------------------------------------------------
    def _rhs(self, d: ObserverDesign, m: int, data: Any) -> tuple[Any, Any, Any, Any]:
        """CasADi MX symbols ``(w, t, t0, ode)``: state ``[x_hat; vec W; vec V]`` (column-major), time, offset.

        ``data(t + t0)`` gives ``[q; u]`` at absolute time ``t + t0``. MX keeps the matrix products whole, so
        building the integrator (and its Jacobian, for BDF) stays cheap for wide observers.
        """
        import casadi as ca

        n, p_out, k = d.n_states, d.n_outputs, int(self.hidden_units)
        w = ca.MX.sym("w", n + n * k + k * (n + m))
        t = ca.MX.sym("t")
        offset = ca.MX.sym("t0")
        qu = data(t + offset)
        xh = w[:n]
        W = ca.reshape(w[n : n + n * k], n, k)
        V = ca.reshape(w[n + n * k :], k, n + m)
        q, u = qu[:p_out], qu[p_out:]
        xb = ca.vertcat(xh, u)
        sig = ca.tanh(ca.mtimes(V, xb))
        qe = q - ca.mtimes(ca.DM(d.C), xh)
        # ||q_err|| smoothed at 0 (by 1e-12) so that the Jacobian BDF uses stays finite.
        nq = ca.sqrt(ca.dot(qe, qe) + 1e-24)
        a = ca.mtimes(ca.DM(d.C_Ac_inv).T, qe)  # (q_err' C A_c^-1)', shape (n,)
        dxh = ca.mtimes(ca.DM(d.A_hat), xh) + ca.mtimes(W, sig) + ca.mtimes(ca.DM(d.G), qe)
        if d.B_hat is not None:
            dxh = dxh + ca.mtimes(ca.DM(d.B_hat), u)
        dW = -float(self.eta1) * ca.mtimes(a, sig.T) - float(self.rho1) * nq * W
        b = ca.mtimes(W.T, a) * (1 - sig**2)  # (q_err' C A_c^-1 W (I - Lambda))', shape (k,)
        dV = -float(self.eta2) * ca.mtimes(b, ca.sign(xb).T) - float(self.rho2) * nq * V
        ode = ca.vertcat(dxh, ca.reshape(dW, -1, 1), ca.reshape(dV, -1, 1))
        return w, t, offset, ode

    def initial_state(self, n_inputs: int) -> np.ndarray:
        """The observer's initial state ``[x_hat(0); vec W(0); vec V(0)]`` (column-major), as :meth:`fit` starts.

        ``x_hat(0)`` is ``x0_hat`` (default zeros), ``W(0) = 0`` and ``V(0)`` the seeded normal draw: the same
        numbers on every call with the same ``seed``, so a simulation that runs the observer online (the
        observer-in-the-loop closed loop of ``sptoolbox.experiment``) starts it exactly as learning did.

        Parameters
        ----------
        n_inputs : int
            Input columns ``m``.

        Returns
        -------
        ndarray of shape (n + n k + k (n + m),)
        """
        d = self.validate(n_inputs=n_inputs)
        n, k = d.n_states, int(self.hidden_units)
        x0 = np.zeros(n) if self.x0_hat is None else np.asarray(self.x0_hat, dtype=float).ravel()
        if x0.shape != (n,) or not np.all(np.isfinite(x0)):
            raise DimensionError(f"x0_hat must be a finite vector of length {n}; got shape {x0.shape}")
        rng = np.random.default_rng(self.seed)
        V0 = float(self.weight_scale) * rng.standard_normal((k, n + n_inputs))
        return np.concatenate([x0, np.zeros(n * k), V0.ravel(order="F")])

    def ode_function(self, n_inputs: int) -> Any:
        """The observer's ODE as a CasADi function ``f(w, q, u) -> w'``, the one :meth:`fit` integrates.

        For simulations in which ``q`` and ``u`` are not a record but depend on a simulated plant and on the
        estimate itself (the observer in the feedback loop); ``w`` is laid out as in :meth:`initial_state`.

        Parameters
        ----------
        n_inputs : int
            Input columns ``m``.

        Returns
        -------
        casadi.Function
            Inputs ``w`` (n_w,), ``q`` (p,), ``u`` (m,); output ``w'`` (n_w,). MX-based.
        """
        import casadi as ca

        d = self.validate(n_inputs=n_inputs)
        q = ca.MX.sym("q", d.n_outputs)
        u = ca.MX.sym("u", n_inputs)
        # The record is replaced by free symbols: the expression then does not depend on time.
        w, _, _, ode = self._rhs(d, n_inputs, lambda _t: ca.vertcat(q, u))
        return ca.Function("observer_ode", [w, q, u], [ode], ["w", "q", "u"], ["dw"])

    def fit(self, t: Any, q: Any, u: Any) -> NeuroAdaptiveObserver:
        """Run the observer over a record ``(t, q, u)``.

        Parameters
        ----------
        t : array_like of shape (N,)
            Uniformly spaced, increasing time stamps (s).
        q : array_like of shape (N, p)
            Measured output ``q = C x``.
        u : array_like of shape (N, m)
            Applied input.

        Returns
        -------
        self

        Raises
        ------
        DataError
            Malformed records (non-finite, uneven time stamps, ``q`` not matching the rows of ``C``).
        ConvergenceError
            The observer diverged: estimates or weights blew up (lower ``eta1``/``eta2`` or make ``A_hat - G C``
            faster). Its ``history`` holds the per-chunk norms up to the failure.
        ComputationError
            CVODES failed for another reason.
        """
        start = time.perf_counter()
        t_arr = np.asarray(t, dtype=float)
        # The observer integrates on a uniform grid (resample first).
        h = check_time_grid(t_arr, uniform=True)
        N = t_arr.size
        qs = as_signal(q, "q", N)
        us = as_signal(u, "u", N)
        d = self.validate(n_inputs=us.shape[1])
        if qs.shape[1] != d.n_outputs:
            raise DataError(f"q has {qs.shape[1]} column(s); C has {d.n_outputs} row(s) (one per measured output)")
        n, m, k = d.n_states, us.shape[1], int(self.hidden_units)
        w0 = self.initial_state(m)
        x0 = w0[:n]
        W0 = w0[n : n + n * k].reshape((n, k), order="F")
        V0 = w0[n + n * k :].reshape((k, n + m), order="F")
        run = self._integrate(d, t_arr, h, qs, us, x0, W0, V0)
        self.design_ = d
        self.t_ = t_arr.copy()
        self.x_hat_ = run.x_hat
        self.output_error_ = run.output_error
        self.weight_norms_ = run.weight_norms
        self.W_, self.V_ = run.W, run.V
        self.W0_, self.V0_ = W0, V0
        self.chunks_ = run.chunks
        self.fit_time_ = time.perf_counter() - start
        return self

    def _method(self, d: ObserverDesign, h: float) -> str:
        if self.method != "auto":
            return str(self.method)
        # Non-stiff at the sampling scale: Adams with fixed-point iteration needs no Jacobian factorizations,
        # which dominate the cost of BDF/Newton for a wide network (a dense LU of the whole weight state).
        return "adams" if float(np.max(np.abs(d.observer_poles))) * h <= _ADAMS_LIMIT else "bdf"

    def _integrate(self, d: ObserverDesign, t: np.ndarray, h: float, q: np.ndarray, u: np.ndarray,
                   x0: np.ndarray, W0: np.ndarray, V0: np.ndarray) -> _Run:
        import casadi as ca

        n, m, k = d.n_states, u.shape[1], int(self.hidden_units)
        N = t.size
        steps = min(int(self.chunk), N - 1)
        # The record, linearly interpolated in time; padded with its last sample so that every CVODES call covers
        # the same number of samples (one integrator serves all chunks: creating one is the expensive part).
        n_pad = steps + 1
        grid = np.concatenate([t, t[-1] + h * np.arange(1, n_pad + 1)])
        values = np.vstack([np.hstack([q, u]), np.repeat(np.hstack([q[-1:], u[-1:]]), n_pad, axis=0)])
        interp = ca.interpolant("record", "linear", [grid], values.ravel(order="C"))
        w, ts, offset, ode = self._rhs(d, m, interp)
        dae = {"x": w, "t": ts, "p": offset, "ode": ode}
        tout = [h * (j + 1) for j in range(steps)]
        base = {"abstol": float(self.atol), "reltol": float(self.rtol), "max_num_steps": int(self.max_steps),
                "disable_internal_warnings": True}
        method = self._method(d, h)
        integrators: dict[str, Any] = {}

        def integrator(kind: str) -> Any:
            if kind not in integrators:
                opts = dict(base)
                if kind == "adams":
                    opts.update(linear_multistep_method="adams", nonlinear_solver_iteration="functional")
                else:
                    opts.update(linear_solver="lapacklu")
                integrators[kind] = ca.integrator(f"observer_{kind}", "cvodes", dae, 0.0, tout, opts)
            return integrators[kind]

        state = np.concatenate([x0, W0.ravel(order="F"), V0.ravel(order="F")])
        x_hat = np.empty((N, n))
        wn = np.empty((N, 2))
        x_hat[0] = x0
        wn[0] = np.linalg.norm(W0), np.linalg.norm(V0)
        scale = max(1.0, float(np.max(np.abs(q))), float(np.max(np.abs(u))), float(np.max(np.abs(x0))))
        limit = float(self.max_norm)
        chunks: list[dict[str, float]] = []
        i = 0
        while i < N - 1:
            take = min(steps, N - 1 - i)
            try:
                out = integrator(method)(x0=state, p=t[i])
            except RuntimeError as exc:
                reraise_if_interrupted(exc)  # (CasADi reports a Ctrl-C / SIGTERM mid-step as a RuntimeError)
                if method == "adams":  # fixed-point iteration fails on a stiff stretch: BDF/Newton from here on
                    method = "bdf"
                    continue
                raw = str(exc).strip().splitlines()[-1]
                flag = re.search(r'returned "(\w+)"', raw)
                msg = f"CVODES returned {flag.group(1)}" if flag else f"CVODES failed: {raw[:160]}"
                if flag and flag.group(1) == "CV_TOO_MUCH_WORK":
                    msg += f": more than max_steps = {self.max_steps} steps between two samples"
                raise ConvergenceError(
                    f"the observer diverged between t = {t[i]:.6g} and {t[i + take]:.6g} s ({msg}); "
                    "lower the learning rates eta1/eta2 or make A_hat - G C faster", chunks,
                ) from None
            X = np.asarray(out["xf"])[:, :take]  # (n_w, take)
            xs = X[:n].T
            rows = slice(i + 1, i + 1 + take)
            x_hat[rows] = xs
            wn[rows, 0] = np.linalg.norm(X[n : n + n * k], axis=0)
            wn[rows, 1] = np.linalg.norm(X[n + n * k :], axis=0)
            finite = bool(np.all(np.isfinite(X)))
            record = {"t": float(t[i + take]), "x_hat": float(np.max(np.abs(xs))) if finite else math.inf,
                      "W": float(wn[i + take, 0]) if finite else math.inf,
                      "V": float(wn[i + take, 1]) if finite else math.inf, "method": method}
            chunks.append(record)
            if not finite or record["x_hat"] > limit * scale or max(record["W"], record["V"]) > limit:
                raise ConvergenceError(
                    f"the observer diverged by t = {record['t']:.6g} s: |x_hat| = {record['x_hat']:.3g} (data scale "
                    f"{scale:.3g}), ||W|| = {record['W']:.3g}, ||V|| = {record['V']:.3g} (limit {limit:g}); lower "
                    "the learning rates eta1/eta2 or make A_hat - G C faster",
                    chunks,
                )
            state = X[:, -1]
            i += take
        W = state[n : n + n * k].reshape((n, k), order="F")
        V = state[n + n * k :].reshape((k, n + m), order="F")
        output_error = np.linalg.norm(q - x_hat @ d.C.T, axis=1)
        return _Run(x_hat=x_hat, W=W, V=V, output_error=output_error, weight_norms=wn, chunks=chunks)
