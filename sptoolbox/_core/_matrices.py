"""Matrices from user input: numeric, finite, of the expected shape; cost weights symmetric and (semi)definite.

numpy only, so that every layer (the model files, the references, the learners) checks a matrix the same way and
says the same thing about it. Messages follow python-control's ``_check_shape`` style: they name the matrix and
give both the expected and the found shape.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sptoolbox.errors import DimensionError, ModelError

__all__ = ["as_matrix", "as_vector", "check_shape", "check_square", "first_boolean", "first_text", "weight_matrix"]


def first_boolean(value: Any) -> bool | None:
    """The first boolean found in a (nested) value, or None (``true`` in a model file is not the number 1)."""
    found = _first_leaf(value, (bool, np.bool_), "b")
    return None if found is None else bool(found)


def _first_leaf(value: Any, types: tuple[type, ...], kinds: str) -> Any:
    """The first item of one of ``types`` (or, in an array, of a dtype kind in ``kinds``) in a nested value."""
    if isinstance(value, types):
        return value
    if isinstance(value, np.ndarray):
        if value.dtype.kind in kinds:
            return value.flat[0] if value.size else None
        if value.dtype.kind != "O":
            return None
        value = value.ravel().tolist()
    if isinstance(value, list | tuple):
        for item in value:
            found = _first_leaf(item, types, kinds)
            if found is not None:
                return found
    return None


def _holds_none(value: Any) -> bool:
    """Whether a nested list (or object array) holds None: JSON's ``null``, which numpy would read as NaN."""
    if value is None:
        return True
    if isinstance(value, np.ndarray):
        return value.dtype.kind == "O" and any(_holds_none(v) for v in value.ravel().tolist())
    if isinstance(value, list | tuple):
        return any(_holds_none(v) for v in value)
    return False


def _refuse_non_numbers(value: Any, name: str, kind: str) -> None:
    text = first_text(value)
    if text is not None:
        raise ModelError(f"{name} must be a numeric {kind}; found the string {text!r} in it")
    flag = first_boolean(value)
    if flag is not None:
        raise ModelError(f"{name} must be a numeric {kind}; found the boolean {flag} in it (write 1 or 0)")
    if isinstance(value, np.ndarray) and value.dtype.kind not in "biufcO":
        # (datetime64, timedelta64 and structured arrays convert to floats without complaint)
        raise ModelError(f"{name} must be a numeric {kind}; found an array of dtype {value.dtype}")
    if _holds_none(value):
        raise ModelError(f"{name} must be a numeric {kind}; found null (an empty entry) in it")
    z = _first_leaf(value, (complex, np.complexfloating), "c")
    if z is not None:
        # (numpy would drop the imaginary part with a warning, and the result would be another matrix)
        raise ModelError(f"{name} must be a real {kind}; found the complex number {complex(z)} in it")


def _to_float_array(value: Any, name: str, kind: str) -> np.ndarray:
    _refuse_non_numbers(value, name, kind)
    try:
        return np.array(value, dtype=float)
    except OverflowError:
        # (an integer literal such as 1 followed by 400 zeros: beyond every float)
        raise ModelError(f"{name} has an entry too large for a floating-point number (beyond 1.8e308)") from None
    except (TypeError, ValueError) as exc:
        raise ModelError(f"{name} must be a numeric {kind}; could not read it as one ({exc})") from None


def first_text(value: Any) -> str | bytes | None:
    """The first string found in a (nested) value, or None.

    numpy converts numeric strings (``"0.4"``) to floats without complaint; a model file that quotes its numbers
    is malformed (and ``eps = "0.01"`` is refused already), so matrices refuse them too instead of guessing.
    """
    return _first_leaf(value, (str, bytes), "US")


def as_matrix(value: Any, name: str) -> np.ndarray:
    """Return ``value`` as a 2-D float array (a copy), refusing non-finite entries.

    Parameters
    ----------
    value : array_like
        A nested list, array, or scalar (a scalar becomes a 1 x 1 matrix).
    name : str
        Name used in error messages.

    Returns
    -------
    ndarray of shape (rows, cols)
    """
    arr = _to_float_array(value, name, "matrix")
    if arr.ndim == 0:
        arr = arr.reshape(1, 1)
    if arr.ndim != 2:
        raise DimensionError(f"{name} must be a 2-D matrix; found an array with {arr.ndim} dimension(s)")
    if arr.size and not np.all(np.isfinite(arr)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        raise ModelError(f"{name} has a non-finite entry (NaN or inf) at index {bad}")
    arr.setflags(write=False)
    return arr


def as_vector(value: Any, name: str) -> np.ndarray:
    """Return ``value`` as a 1-D finite float array (a read-only copy)."""
    arr = _to_float_array(value, name, "vector")
    if arr.ndim == 2 and 1 in arr.shape:
        arr = arr.ravel()
    if arr.ndim != 1:
        raise DimensionError(f"{name} must be a vector; found an array of shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ModelError(
            f"{name} has a non-finite entry (NaN or inf) at index {int(np.argmax(~np.isfinite(arr)))}"
        )
    arr.setflags(write=False)
    return arr


def check_shape(arr: np.ndarray, expected: tuple[int, int], name: str, why: str = "") -> None:
    """Raise :class:`DimensionError` unless ``arr.shape == expected``."""
    if arr.shape != tuple(expected):
        tail = f" ({why})" if why else ""
        raise DimensionError(
            f"Incompatible dimensions of {name}; expected {tuple(expected)} but found {arr.shape}{tail}"
        )


def check_square(arr: np.ndarray, name: str) -> None:
    """Raise :class:`DimensionError` unless ``arr`` is square."""
    if arr.shape[0] != arr.shape[1]:
        raise DimensionError(f"{name} must be square; found shape {arr.shape}")


def weight_matrix(value: Any, size: int, name: str, *, definite: bool, why: str = "") -> np.ndarray:
    """Validate a cost weight: scalar (times identity) or symmetric (size, size) matrix.

    Parameters
    ----------
    value : float or array_like
        The weight.
    size : int
        Expected dimension.
    name : str
        Name used in messages (``"Q"``, ``"R"``...).
    definite : bool
        Require positive definiteness (``R``) instead of semi-definiteness (``Q``).
    why : str, optional
        What the size is, for the shape error (``"a signal of 2 columns"``).

    Returns
    -------
    ndarray of shape (size, size)
        Symmetrized, read-only.
    """
    try:
        scalar = np.ndim(value) == 0
    except ValueError:  # a ragged nested list: as_matrix names it in the toolbox's words
        scalar = False
    if scalar:
        if isinstance(value, str | bytes | bool | np.bool_):
            raise ModelError(f"{name} must be a number or a matrix; found {value!r}")
        try:
            arr = np.array(value, dtype=float)
        except OverflowError:
            raise ModelError(f"{name} is too large for a floating-point number (beyond 1.8e308)") from None
        except (TypeError, ValueError):
            raise ModelError(f"{name} must be a number or a matrix; found {value!r}") from None
    else:
        arr = as_matrix(value, name)
    if arr.ndim == 0:
        if not np.isfinite(arr):
            raise ModelError(f"{name} must be finite; found {float(arr)}")
        arr = float(arr) * np.eye(size)
    check_shape(arr, (size, size), name, why)
    if not np.allclose(arr, arr.T, rtol=1e-10, atol=1e-12 * max(1.0, float(np.abs(arr).max(initial=0.0)))):
        raise ModelError(f"{name} must be symmetric; found an asymmetry of {np.abs(arr - arr.T).max():.3g}")
    arr = 0.5 * (arr + arr.T)
    lam_min = float(np.linalg.eigvalsh(arr).min()) if size else 0.0
    scale = max(1.0, float(np.abs(arr).max(initial=0.0)))
    if definite and lam_min <= 1e-12 * scale:
        raise ModelError(f"{name} must be positive definite; its smallest eigenvalue is {lam_min:.3g}")
    if not definite and lam_min < -1e-10 * scale:
        raise ModelError(f"{name} must be positive semi-definite; its smallest eigenvalue is {lam_min:.3g}")
    arr = np.array(arr)
    arr.setflags(write=False)
    return arr
