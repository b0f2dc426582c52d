"""What an experiment is set up with: :class:`LearningSettings` (exploration, learner) and :class:`ObserverSettings`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from ..errors import ModelError

__all__ = ["LearningSettings", "ObserverSettings", "Prior"]

Prior = Literal["informed", "paper"]


@dataclass(frozen=True)
class LearningSettings:
    """How the exploration experiment and the learner are set up.

    Attributes
    ----------
    n_intervals : int or None
        Learning intervals the learner uses (``--samples``); the discard window is recorded on top. ``None``
        (default): the learner's rule, for an SP / LTI plant :func:`~sptoolbox.experiment.default_record` (at
        least 2,000, more when the band is low for the unknowns), else 2,000.
    interval : float
        Learning interval ``T`` in seconds (the paper uses 0.01 s).
    substeps : int
        Samples per interval (the integrals use composite Simpson over them).
    seed : int
        Seed of the exploration design (frequencies and phases).
    band : (float, float) or None
        Exploration band in rad/s; ``None`` picks :func:`exploration_band`.
    discard : float or None
        Seconds of initial data the learner drops; ``None`` means ten slowest fast time constants
        (``10 eps / min |Re eig(A22)|``: the decay, not the modulus, of the fast modes), the boundary layer of
        paper Remark 2.
    noise_std : float
        Standard deviation of additive measurement noise on the recorded signal.
    tol, max_iter : float, int
        Stopping rule of the Kleinman iteration.
    workers : int
        Threads for the per-cluster iterations of the decentralized network learner (``n_jobs`` of
        :class:`~sptoolbox.learn.DecentralizedClusterADP`); the result does not depend on it.
    uncertainty_blocks : int or None
        Blocks of the block-jackknife uncertainty of the learned gain (:meth:`~sptoolbox.learn.OffPolicyADP.
        uncertainty`), computed after learning and warned about (:class:`~sptoolbox.errors.UncertaintyWarning`)
        when ``K_rel`` exceeds 3 %; ``None`` skips it (sweeps that judge against the model anyway).
    """

    n_intervals: int | None = None
    interval: float = 0.01
    substeps: int = 10
    seed: int = 0
    band: tuple[float, float] | None = None
    discard: float | None = None
    noise_std: float = 0.0
    tol: float = 1e-8
    max_iter: int = 50
    workers: int = 1
    uncertainty_blocks: int | None = 8


@dataclass(frozen=True)
class ObserverSettings:
    """The observer of an output-feedback experiment: its prior, gain and learning rates.

    The prior ``A_hat`` is the true SP matrix with every block scaled: ``A11`` and ``A12`` (the slow rows) by
    ``1 + slow_error`` with ``-shift I`` added to ``A11`` (the true plants have a slow eigenvalue at or near 0, so
    ``A_hat`` must differ there to be Hurwitz), ``A21`` and ``A22`` (the fast rows) by ``1 + fast_error``; so
    ``A_hat`` keeps the SP structure (sparsity, signs, ``1/eps`` scaling) and differs from ``A`` in every block
    with a nonzero error.

    ``prior="informed"`` (default): ``slow_error = 0.2``, ``fast_error = 0``, ``B_hat = B``. ``prior="paper"``:
    the paper's literal assumptions, ``slow_error = fast_error = 0.2`` and ``B`` unknown (no ``B_hat``: the
    network absorbs ``B u``). The observer cannot recover the directions of ``ker C`` from data
    (docs/output.md); only the informed prior meets the accuracy target (K within 10 % of Kbar) on the
    Section 7.3 plant.

    Attributes
    ----------
    prior : {"informed", "paper"}
    slow_error, fast_error : float or None
        Relative errors of the slow and fast rows; None takes the prior's value.
    input_error : float or None
        ``B_hat = (1 + input_error) B``; None takes the prior's (0 for "informed", no ``B_hat`` for "paper").
        A negative value means "no B_hat" explicitly.
    shift : float
        ``A11_hat = (1 + slow_error) A11 - shift I``.
    hidden_units, eta1, eta2, rho1, rho2, seed
        Of :class:`~sptoolbox.learn.NeuroAdaptiveObserver`.
    measurement : float
        ``G = kalman_observer_gain(A_hat, C, measurement=...)``: smaller is a faster observer.
    """

    prior: Prior = "informed"
    slow_error: float | None = None
    fast_error: float | None = None
    input_error: float | None = None
    shift: float = 0.5
    hidden_units: int = 10
    eta1: float = 100.0
    eta2: float = 1.0
    rho1: float = 1e-3
    rho2: float = 1e-3
    measurement: float = 1e-4
    seed: int = 0

    def resolved(self) -> tuple[float, float, float | None]:
        """``(slow_error, fast_error, input_error or None for no B_hat)`` after the prior's defaults."""
        if self.prior not in ("informed", "paper"):
            raise ModelError(f"prior must be 'informed' or 'paper'; got {self.prior!r}")
        informed = self.prior == "informed"
        slow = 0.2 if self.slow_error is None else float(self.slow_error)
        fast = (0.0 if informed else 0.2) if self.fast_error is None else float(self.fast_error)
        if self.input_error is None:
            inp: float | None = 0.0 if informed else None
        else:
            inp = None if self.input_error < 0 else float(self.input_error)
        return slow, fast, inp

    def describe(self) -> str:
        """One line saying exactly what the prior is."""
        slow, fast, inp = self.resolved()
        b = "B unknown (no B_hat)" if inp is None else f"B_hat = {1 + inp:g} B"
        return (f"{self.prior}: A_hat = SP blocks of A with A11, A12 x {1 + slow:g} and A11 - {self.shift:g} I, "
                f"A21, A22 x {1 + fast:g}; {b}; G from kalman_observer_gain(measurement={self.measurement:g})")
