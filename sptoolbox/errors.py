"""Exception hierarchy of sptoolbox.

Every exception subclasses both :class:`SptoolboxError` and a builtin
(``ValueError`` for bad input, ``RuntimeError`` for a computation that failed),
so callers can catch either. The CLI maps ``ValueError`` subclasses to exit
status 2 ("bad input") and ``RuntimeError`` subclasses to exit status 1
("the computation failed"); :class:`MissingExtraError` (an ``ImportError``: an optional extra is not installed)
is bad input too; :class:`WriteError` (an ``OSError``: a full disk, a failing filesystem) is exit status 1. The
warnings (:class:`SptoolboxWarning` and its subclasses) say that a result
was computed but should not be trusted as it stands; the CLI prints each as one ``warning:`` line.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "SptoolboxError",
    "ModelError",
    "MissingExtraError",
    "DimensionError",
    "AssumptionError",
    "ModelFileError",
    "DataError",
    "RankError",
    "OutputError",
    "WriteError",
    "NotFittedError",
    "ComputationError",
    "ConvergenceError",
    "SolverError",
    "NotebookError",
    "SptoolboxWarning",
    "UncertaintyWarning",
    "WeakSeparationWarning",
    "ConditioningWarning",
    "ConvergenceWarning",
]


class SptoolboxError(Exception):
    """Base class of every error raised by sptoolbox."""


class ModelError(SptoolboxError, ValueError):
    """A model (matrices, eps, weights) is malformed."""


class DimensionError(ModelError):
    """A matrix or vector has the wrong shape; the message names it and both shapes."""


class AssumptionError(ModelError):
    """A standing assumption of the theory fails (e.g. Assumption 2: A22 Hurwitz)."""


class ModelFileError(ModelError):
    """A model file is missing, unreadable, or does not follow the documented schema."""


class DataError(SptoolboxError, ValueError):
    """Trajectory data are malformed (NaN, uneven time stamps, wrong column counts...)."""


class RankError(DataError):
    """The data do not satisfy the rank condition of the off-policy iteration."""


class OutputError(SptoolboxError, ValueError):
    """An output file cannot be written as asked: it exists (and overwriting was not allowed), or its folder
    is missing."""


class WriteError(SptoolboxError, OSError):
    """An output file could not be written although the request was valid: the disk is full, the filesystem
    failed or turned read-only while writing (an ``OSError``: exit status 1 on the CLI). The message names the
    user's path, never the temporary file, which is removed."""


class NotFittedError(SptoolboxError, ValueError, AttributeError):
    """A learned attribute was requested before ``fit`` was called."""


class ComputationError(SptoolboxError, RuntimeError):
    """A numerical computation failed on valid input."""


class ConvergenceError(ComputationError):
    """An iteration diverged or did not converge.

    Parameters
    ----------
    message : str
        What went wrong.
    history : list, optional
        The iterates computed before the failure, so callers can inspect them.
    """

    def __init__(self, message: str, history: list[Any] | None = None) -> None:
        super().__init__(message)
        self.history = list(history) if history is not None else []


class MissingExtraError(SptoolboxError, ImportError):
    """An optional extra the call needs is not installed (the message names the ``pip install`` line)."""


class NotebookError(SptoolboxError, ValueError):
    """A teaching notebook that cannot be found or served (``sptoolbox teach``): the message names what to pass."""


class SolverError(ComputationError):
    """A numerical solver (ARE, LMI, NLP) failed or returned an inaccurate answer."""


class SptoolboxWarning(UserWarning):
    """Base class of the toolbox's warnings: a result was computed, but read the message before trusting it."""


class UncertaintyWarning(SptoolboxWarning):
    """The data do not pin a learned gain down: its block-jackknife uncertainty is above the threshold."""


class WeakSeparationWarning(SptoolboxWarning):
    """The time scales are weakly separated (eps near or above 1): the reduced design has no O(eps) guarantee."""


class ConditioningWarning(SptoolboxWarning, RuntimeWarning):
    """A learner's data matrix is ill-conditioned: the gain may be far from the optimum (also a RuntimeWarning)."""


class ConvergenceWarning(SptoolboxWarning, RuntimeWarning):
    """An iteration stopped at its cap without meeting its stopping rule (also a RuntimeWarning)."""
