"""Exploration signals for off-policy learning: sums of sinusoids and their exosystems.

A sum of sinusoids is the output of a linear exosystem ``w' = S w``, ``e = H w``. Augmenting the plant with
that exosystem turns "plant driven by exploration" into an autonomous LTI system, which :func:`simulate`
discretizes exactly with the matrix exponential (no step-size error, whatever the stiffness).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from ..errors import DimensionError, ModelError
from ..models import ClusteredNetwork, SingularlyPerturbedSystem

__all__ = ["SumOfSinusoids", "ExcitationWarning", "design_exploration", "default_band"]


class ExcitationWarning(UserWarning):
    """The exploration is unlikely to excite enough directions for the rank condition."""


@dataclass(frozen=True, eq=False)
class SumOfSinusoids:
    """Exploration input ``e_i(t) = sum_j a_ij sin(w_ij t + phi_ij)``, one sum per input channel.

    Parameters
    ----------
    frequencies : array_like of shape (n_inputs, n_per_input)
        Angular frequencies ``w_ij`` in rad/s, finite and non-negative (a zero frequency is a constant offset
        ``a_ij sin(phi_ij)``).
    amplitudes : array_like of shape (n_inputs, n_per_input)
        Amplitudes ``a_ij`` in input units. Zero pads inputs that need fewer sinusoids.
    phases : array_like of shape (n_inputs, n_per_input)
        Phases ``phi_ij`` in rad.

    Examples
    --------
    >>> import numpy as np
    >>> e = SumOfSinusoids(frequencies=[[1.0, 3.0]], amplitudes=[[1.0, 0.5]], phases=[[0.0, np.pi / 2]])
    >>> e.n_inputs, e.n_per_input, e.band
    (1, 2, (1.0, 3.0))
    >>> e(np.array([0.0])).round(12).tolist()
    [[0.5]]
    >>> S, H, w0 = e.exosystem()
    >>> S.shape, H.shape, w0.shape
    ((4, 4), (1, 4), (4,))
    """

    frequencies: np.ndarray
    amplitudes: np.ndarray
    phases: np.ndarray

    def __post_init__(self) -> None:
        arrays = {}
        for name in ("frequencies", "amplitudes", "phases"):
            arr = np.array(getattr(self, name), dtype=float)
            if arr.ndim != 2 or arr.shape[0] == 0 or arr.shape[1] == 0:
                raise DimensionError(
                    f"{name} must be a non-empty 2-D array of shape (n_inputs, n_per_input); "
                    f"got shape {arr.shape}"
                )
            if not np.all(np.isfinite(arr)):
                raise ModelError(f"{name} has a non-finite entry")
            arrays[name] = arr
        shape = arrays["frequencies"].shape
        for name in ("amplitudes", "phases"):
            if arrays[name].shape != shape:
                raise DimensionError(
                    f"Incompatible dimensions of {name}; expected {shape} (as frequencies) "
                    f"but found {arrays[name].shape}"
                )
        if np.any(arrays["frequencies"] < 0):
            raise ModelError("frequencies must be non-negative (rad/s); flip the amplitude sign instead")
        for name, arr in arrays.items():
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def n_inputs(self) -> int:
        """Number of input channels ``m``."""
        return int(self.frequencies.shape[0])

    @property
    def n_per_input(self) -> int:
        """Number of sinusoids per input channel ``k``."""
        return int(self.frequencies.shape[1])

    @property
    def n_exostates(self) -> int:
        """Dimension ``2 m k`` of the exosystem state (a sine and a cosine per sinusoid)."""
        return 2 * self.frequencies.size

    @property
    def band(self) -> tuple[float, float]:
        """Lowest and highest frequency in rad/s."""
        return float(self.frequencies.min()), float(self.frequencies.max())

    def __call__(self, t: npt.ArrayLike) -> np.ndarray:
        """Evaluate the signal.

        Parameters
        ----------
        t : float or array_like of shape (n_samples,)
            Times in seconds.

        Returns
        -------
        ndarray of shape (n_samples, n_inputs), or (n_inputs,) for a scalar ``t``
        """
        t_arr = np.asarray(t, dtype=float)
        ts = np.atleast_1d(t_arr)[:, None]
        out = np.zeros((ts.shape[0], self.n_inputs))
        # One sinusoid column at a time keeps memory at (n_samples, n_inputs), not (n_samples, m, k).
        for j in range(self.n_per_input):
            out += self.amplitudes[:, j] * np.sin(self.frequencies[:, j] * ts + self.phases[:, j])
        return out[0] if t_arr.ndim == 0 else out

    def exosystem(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Linear exosystem generating exactly this signal.

        The state holds ``(sin(theta_ij), cos(theta_ij))`` with ``theta_ij = w_ij t + phi_ij``, pair by pair
        (input-major: sinusoid ``j`` of input ``i`` occupies entries ``2 (i k + j)`` and ``2 (i k + j) + 1``).
        Amplitudes sit in ``H`` so that the state stays of unit size.

        Returns
        -------
        S : ndarray of shape (2 m k, 2 m k)
            Block diagonal with blocks ``[[0, w], [-w, 0]]``: ``w' = S w``.
        H : ndarray of shape (m, 2 m k)
            Output map: ``e(t) = H w(t)``.
        w0 : ndarray of shape (2 m k,)
            Initial state ``w(0)``.
        """
        freq = self.frequencies.ravel()
        q = self.n_exostates
        S = np.zeros((q, q))
        idx = np.arange(0, q, 2)
        S[idx, idx + 1] = freq
        S[idx + 1, idx] = -freq
        H = np.zeros((self.n_inputs, q))
        rows = np.repeat(np.arange(self.n_inputs), self.n_per_input)
        H[rows, idx] = self.amplitudes.ravel()
        return S, H, self.exosystem_state(0.0)

    def exosystem_state(self, t: npt.ArrayLike) -> np.ndarray:
        """Exosystem state ``w(t)`` in closed form (exact, no propagation drift).

        Parameters
        ----------
        t : float or array_like of shape (n_samples,)

        Returns
        -------
        ndarray of shape (n_samples, 2 m k), or (2 m k,) for a scalar ``t``
        """
        t_arr = np.asarray(t, dtype=float)
        theta = np.atleast_1d(t_arr)[:, None] * self.frequencies.ravel() + self.phases.ravel()
        w = np.empty((theta.shape[0], self.n_exostates))
        w[:, 0::2] = np.sin(theta)
        w[:, 1::2] = np.cos(theta)
        return w[0] if t_arr.ndim == 0 else w


def _per_input_count(n_inputs: int, n_unknowns: int) -> int:
    # One sinusoid (a sine/cosine pair of time functions) per two unknowns in total. The measurement of
    # docs/theory/algorithm-1.md#rank found full rank with 20 per input for 950 unknowns and 25 inputs
    # (this rule: 19). On a replica of that 25-agent network (1,900 intervals of 0.01 s, band up to 100 rad/s)
    # the rank was 812 / 950 with 3 per input, full with 5 (condition 4.7e9), 10 (2.7e6) and 19 (1.9e6): the
    # rule keeps a margin of about 4 over the bare minimum, since the products y y', y u' of the signals
    # supply the rest.
    return max(2, math.ceil(n_unknowns / (2 * n_inputs)))


def design_exploration(
    n_inputs: int,
    *,
    band: tuple[float, float],
    n_per_input: int | None = None,
    n_unknowns: int | None = None,
    duration: float | None = None,
    amplitude: float | npt.ArrayLike = 1.0,
    seed: int | np.random.Generator | None = None,
) -> SumOfSinusoids:
    """Design a sum-of-sinusoids exploration input.

    Frequencies are stratified log-uniform: the band is cut into ``n_inputs * n_per_input`` bins of equal
    width in log-frequency, one frequency is drawn log-uniformly inside each bin, and each input gets bins
    spread over the whole band. So all frequencies are distinct (distinct frequencies are what makes the
    interval integrals independent) and no two crowd together by chance. Phases are uniform on ``[0, 2 pi)``.

    Parameters
    ----------
    n_inputs : int
        Number of input channels ``m``.
    band : (float, float)
        Lowest and highest frequency in rad/s, ``0 < lo < hi``. For a singularly perturbed plant
        :func:`default_band` gives a band that keeps the data consistent with the slow model.
    n_per_input : int, optional
        Sinusoids per input. Default: from ``n_unknowns``, ``max(2, ceil(n_unknowns / (2 m)))``, i.e. about
        one sine/cosine pair per two unknowns in total.
    n_unknowns : int, optional
        Unknowns of the off-policy iteration, ``r (r + 1) / 2 + r m`` for signal dimension ``r``. Needed when
        ``n_per_input`` is not given, and for the bandwidth check.
    duration : float, optional
        Planned recording time in seconds. With ``n_unknowns`` it enables the check of
        docs/theory/algorithm-1.md#rank: the interval integrals span about ``hi * duration / pi`` dimensions,
        so when that is below ``n_unknowns`` an :class:`ExcitationWarning` says the band or the duration is short.
    amplitude : float or array_like of shape (n_inputs,), default 1.0
        Amplitude of each sinusoid (per input when an array). The peak of an input can reach
        ``n_per_input * amplitude``.
    seed : int or numpy.random.Generator, optional
        Seed for ``numpy.random.default_rng``; the same seed gives the same design.

    Returns
    -------
    SumOfSinusoids

    Examples
    --------
    >>> e = design_exploration(2, band=(0.5, 5.0), n_unknowns=7, seed=0)
    >>> e.n_inputs, e.n_per_input
    (2, 2)
    >>> bool(0.5 <= e.band[0] and e.band[1] <= 5.0)
    True
    """
    n_inputs = _positive_int("n_inputs", n_inputs)
    lo, hi = _check_band(band)
    if n_unknowns is not None:
        n_unknowns = _positive_int("n_unknowns", n_unknowns)
    if n_per_input is None:
        if n_unknowns is None:
            raise ModelError("give n_per_input, or n_unknowns so that design_exploration can choose it")
        n_per_input = _per_input_count(n_inputs, n_unknowns)
    else:
        n_per_input = _positive_int("n_per_input", n_per_input)
    amp = np.asarray(amplitude, dtype=float)
    if amp.ndim == 0:
        amp = np.full(n_inputs, float(amp))
    elif amp.shape != (n_inputs,):
        raise DimensionError(
            f"Incompatible dimensions of amplitude; expected a scalar or ({n_inputs},) but found {amp.shape}"
        )
    if not np.all(np.isfinite(amp)):
        raise ModelError("amplitude must be finite")
    if duration is not None:
        try:
            duration = float(duration)
        except (TypeError, ValueError):
            raise ModelError(f"duration must be a positive number of seconds; got {duration!r}") from None
        if not (np.isfinite(duration) and duration > 0):
            raise ModelError(f"duration must be a positive number of seconds; got {duration!r}")
        if n_unknowns is not None and hi * duration / math.pi < n_unknowns:
            warnings.warn(
                f"exploration band up to {hi:g} rad/s over {duration:g} s spans about "
                f"{hi * duration / math.pi:.0f} independent directions (hi * duration / pi) but the "
                f"iteration has {n_unknowns} unknowns: raise the band edge to at least "
                f"{math.pi * n_unknowns / duration:.3g} rad/s or record for at least "
                f"{math.pi * n_unknowns / hi:.3g} s",
                ExcitationWarning,
                stacklevel=2,
            )

    rng = np.random.default_rng(seed)
    total = n_inputs * n_per_input
    edges = np.linspace(math.log(lo), math.log(hi), total + 1)
    log_freq = edges[:-1] + rng.uniform(size=total) * np.diff(edges)
    freq = np.exp(log_freq).reshape(n_per_input, n_inputs)
    # Row j holds the j-th band slice for every input; shuffling within the row decorrelates which input
    # gets the lower end, while every input still covers the whole band.
    freq = rng.permuted(freq, axis=1).T
    phases = rng.uniform(0.0, 2.0 * math.pi, size=(n_inputs, n_per_input))
    amplitudes = np.repeat(amp[:, None], n_per_input, axis=1)
    return SumOfSinusoids(frequencies=freq, amplitudes=amplitudes, phases=phases)


def default_band(
    system: SingularlyPerturbedSystem | ClusteredNetwork,
    *,
    fast_ratio: float = 20.0,
    slow_ratio: float = 10.0,
    weak_ratio: float = 2.0,
) -> tuple[float, float]:
    """Exploration band for the reduced (slow-state) design of a singularly perturbed plant or a clustered network.

    Rule: ``hi = min(fast_bandwidth / fast_ratio, slow_ratio * w_slow)`` and ``lo = hi / 10``, where
    ``fast_bandwidth = min |eig(A22)| / eps`` and ``w_slow = max |eig(As)|`` with ``As = A11 - A12 A22^-1 A21``
    (the slow cap is skipped when ``As`` has only zero eigenvalues). On a weakly separated SP / LTI plant, where
    this ``hi`` falls below ``w_slow / 2`` (a power system's inter-area modes at 3.3 rad/s and local modes at
    7.2 rad/s: ``hi`` would be 0.36 rad/s), the band reaches up to the slow modes instead, or half-way to the fast
    ones when they are closer: ``hi = min(w_slow, fast_bandwidth / weak_ratio)``. The paper's plants never take
    this branch.

    Why: the slow state obeys the reduced model only up to O(eps) once the fast states sit on the slow
    manifold, and that approximation degrades as the excitation approaches the fast bandwidth: a band reaching
    toward ``|eig(A22)| / eps`` biases the learned gain by tens of percent on the paper's plant
    (docs/theory/algorithm-1.md#exploration-band). A factor of 20 below keeps the fast states quasi-static.
    The slow cap keeps a tiny ``eps`` from pushing the band to frequencies where the slow states barely
    respond (their amplitude falls like ``1 / w``), which would waste excitation and hurt the conditioning of
    the data matrices. The other way round, a band that ends well below the slow modes leaves them unexcited: the
    slow state then follows the input quasi-statically, the data matrices are ill-conditioned, and a small
    fast-mode residue is amplified into a gain tens of percent off (measured on a two-area power system in
    docs/theory/algorithm-1.md#plant-modes, with the table of bands tried).

    For a :class:`~sptoolbox.models.ClusteredNetwork` the same rule uses its spectrum, which needs no dense SP
    form: ``fast_bandwidth`` is :attr:`ClusteredNetwork.fast_bandwidth` and ``w_slow`` the largest modulus of its
    slow eigenvalues (both equal to the SP form's up to O(eps^2) and O(eps)); the weak-separation term does not
    apply there (the network experiments raise the band for the rank themselves, up to ``fast / 2``).

    Parameters
    ----------
    system : SingularlyPerturbedSystem or ClusteredNetwork
    fast_ratio : float, default 20.0
        How far below the fast bandwidth the band must end.
    slow_ratio : float, default 10.0
        How far above the fastest slow eigenvalue the band may reach.
    weak_ratio : float, default 2.0
        On a weakly separated plant, how far below the fast bandwidth the band must still end.

    Returns
    -------
    (float, float)
        ``(lo, hi)`` in rad/s.

    Notes
    -----
    This band is for the reduced design. The full-state design needs the opposite: broadband excitation
    well above the fast modes, because its many more unknowns need ``hi * duration / pi`` of that order
    (docs/theory/algorithm-1.md#rank).
    """
    if not (fast_ratio > 0 and slow_ratio > 0 and weak_ratio > 0):
        raise ModelError(
            f"fast_ratio, slow_ratio and weak_ratio must be positive; got {fast_ratio!r}, {slow_ratio!r}, "
            f"{weak_ratio!r}"
        )
    if isinstance(system, ClusteredNetwork):
        fast = system.fast_bandwidth
        w_slow = float(np.max(np.abs(system.slow_eigenvalues())))
    elif isinstance(system, SingularlyPerturbedSystem):
        fast = system.fast_bandwidth
        w_slow = float(np.max(np.abs(np.linalg.eigvals(system.slow().A))))
    else:
        raise ModelError(
            f"default_band needs a SingularlyPerturbedSystem or a ClusteredNetwork; got {type(system).__name__}"
        )
    hi = fast / fast_ratio
    if w_slow > 0:
        hi = min(hi, slow_ratio * w_slow)
        if isinstance(system, SingularlyPerturbedSystem) and hi < 0.5 * w_slow:
            # Weak separation: the band would end below half the slow modes, which then go unexcited. (A
            # network's band has its own rule for this, for the rank: network_band, up to fast / 2.)
            hi = max(hi, min(w_slow, fast / weak_ratio))
    return hi / 10.0, hi


def _check_band(band: Any) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in band)
    except (TypeError, ValueError):
        raise ModelError(f"band must be a pair (lo, hi) of frequencies in rad/s; got {band!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
        raise ModelError(f"band must satisfy 0 < lo < hi (rad/s); got ({lo!r}, {hi!r})")
    return lo, hi


def _positive_int(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ModelError(f"{name} must be a positive integer; got {value!r}")
    return int(value)
