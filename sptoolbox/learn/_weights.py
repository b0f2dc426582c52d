"""Validation of the design weights Q, R and the initial gain K0 against the data dimensions."""

from __future__ import annotations

import numpy as np

from sptoolbox._core._matrices import check_shape, weight_matrix
from sptoolbox.errors import ModelError

__all__ = ["validate_weights"]


def _columns(n: int) -> str:
    return f"{n} column" if n == 1 else f"{n} columns"


def _as_float(value: object, name: str) -> np.ndarray:
    """A float copy (the caller's matrix is never modified); text and other non-numbers are a ModelError."""
    if isinstance(value, str | bytes):
        raise ModelError(f"{name} must be a number or a matrix; found {value!r}")
    try:
        return np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ModelError(f"{name} must be a number or a matrix; found {value!r}") from None


def validate_weights(
    Q: object, R: object, K0: object, r: int, m: int, signal_name: str = "y"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return float copies of ``Q`` (r, r), ``R`` (m, m) and ``K0`` (m, r), checked against the data.

    ``Q`` may be a scalar ``q`` (meaning ``q I``) or a symmetric positive semidefinite matrix; ``R`` a scalar or a
    symmetric positive definite matrix; ``K0`` None (zeros) or an (m, r) array (a 1-D array is one row).

    Raises
    ------
    DimensionError
        A shape does not match the data; the message names the matrix and both shapes.
    ModelError
        A weight is non-finite, not symmetric, or not (semi)definite.
    """
    # The same checks, in the same words, as the weights of a model file (sptoolbox._core._matrices).
    Qa = np.array(weight_matrix(Q, r, "Q", definite=False, why=f"a signal of {_columns(r)}"))
    Ra = np.array(weight_matrix(R, m, "R", definite=True, why=f"an input of {_columns(m)}"))
    if K0 is None:
        Ka = np.zeros((m, r))
    else:
        Ka = _as_float(K0, "K0")
        if Ka.ndim < 2:
            Ka = np.atleast_2d(Ka)
        check_shape(Ka, (m, r), "K0", f"an input of {_columns(m)} and a signal {signal_name} of {_columns(r)}")
        if not np.all(np.isfinite(Ka)):
            raise ModelError("K0 contains NaN or inf")
    return Qa, Ra, Ka
