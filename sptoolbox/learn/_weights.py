"""Validation of the design weights Q, R and the initial gain K0 against the data dimensions."""

from __future__ import annotations

import numpy as np

from sptoolbox.errors import DimensionError, ModelError

__all__ = ["validate_weights"]

_SYM_RTOL = 1e-10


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


def _square(value: object, name: str, size: int, what: str) -> np.ndarray:
    arr = _as_float(value, name)
    if arr.ndim == 0:
        arr = arr * np.eye(size)
    if arr.shape != (size, size):
        raise DimensionError(f"{name} has shape {arr.shape}; expected {(size, size)} for {what}")
    if not np.all(np.isfinite(arr)):
        raise ModelError(f"{name} contains NaN or inf")
    asym = float(np.max(np.abs(arr - arr.T)))
    if asym > _SYM_RTOL * max(1.0, float(np.max(np.abs(arr)))):
        raise ModelError(f"{name} is not symmetric (max |{name} - {name}'| = {asym:.3g})")
    return 0.5 * (arr + arr.T)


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
    Qa = _square(Q, "Q", r, f"a signal of {_columns(r)}")
    Ra = _square(R, "R", m, f"an input of {_columns(m)}")
    q_min = float(np.linalg.eigvalsh(Qa)[0])
    if q_min < -_SYM_RTOL * max(1.0, float(np.max(np.abs(Qa)))):
        raise ModelError(f"Q is not positive semidefinite (smallest eigenvalue {q_min:.3g})")
    r_min = float(np.linalg.eigvalsh(Ra)[0])
    if r_min <= 0:
        raise ModelError(f"R is not positive definite (smallest eigenvalue {r_min:.3g})")
    if K0 is None:
        Ka = np.zeros((m, r))
    else:
        Ka = _as_float(K0, "K0")
        if Ka.ndim < 2:
            Ka = np.atleast_2d(Ka)
        if Ka.shape != (m, r):
            raise DimensionError(
                f"K0 has shape {Ka.shape}; expected {(m, r)} for an input of {_columns(m)} and a signal "
                f"{signal_name} of {_columns(r)}"
            )
        if not np.all(np.isfinite(Ka)):
            raise ModelError("K0 contains NaN or inf")
    return Qa, Ra, Ka
