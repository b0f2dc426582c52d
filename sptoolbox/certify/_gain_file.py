"""Reading a gain from a file: what ``sptoolbox certify --gain FILE`` takes."""

from __future__ import annotations

import os
import zipfile
import zlib

import numpy as np

from sptoolbox._core._input import check_readable, loads_json, read_text
from sptoolbox._core._matrices import _to_float_array
from sptoolbox.errors import ModelError, ModelFileError

__all__ = ["load_gain"]


def load_gain(path: str | os.PathLike[str]) -> np.ndarray:
    """Read a gain from JSON (``{"K": [[...]]}``) or ``.npz`` (array ``K``).

    A vector is read as a one-row gain.

    Parameters
    ----------
    path : path
        A ``.json`` file holding an object with key ``"K"``, or a ``.npz`` archive holding an array ``K``.

    Returns
    -------
    ndarray of shape (m, cols)

    Raises
    ------
    ModelFileError
        Missing or unreadable file, unknown extension, no ``K``, or a ``K`` that is not a numeric matrix.
    """
    p = check_readable(path, what="gain file", error=ModelFileError, missing="no such gain file",
                       expected="a .json or .npz gain file")
    suffix = p.suffix.lower()
    if suffix == ".json":
        data = loads_json(read_text(p, what="gain file", error=ModelFileError), source=str(path),
                          error=ModelFileError)
        if not isinstance(data, dict) or "K" not in data:
            raise ModelFileError(f'{path}: expected a JSON object with key "K", e.g. {{"K": [[1.0, 2.0]]}}')
        raw = data["K"]
    elif suffix == ".npz":
        try:
            with np.load(p, allow_pickle=False) as npz:
                if "K" not in npz.files:
                    raise ModelFileError(f"{path}: the .npz file has no array 'K' (arrays: {sorted(npz.files)})")
                raw = np.array(npz["K"])
        except (OSError, ValueError, MemoryError, zipfile.BadZipFile, EOFError, zlib.error) as exc:
            # (MemoryError: a header claiming terabytes; BadZipFile, EOFError: a truncated file; zlib.error: a
            # damaged compressed member)
            reason = str(exc).splitlines()[0] if str(exc) else repr(exc)
            raise ModelFileError(f"{path}: cannot read the .npz file ({reason})") from None
    else:
        raise ModelFileError(f"{path}: unknown gain-file extension {suffix!r}; expected .json or .npz")
    try:
        # (strings, booleans and complex numbers refused, as in every matrix the toolbox reads)
        K = _to_float_array(raw, "K", "matrix")
    except ModelError as exc:
        raise ModelFileError(f"{path}: {exc}") from None
    if K.ndim == 1:
        K = K.reshape(1, -1)
    if K.ndim != 2 or K.size == 0:
        raise ModelFileError(f"{path}: K must be a non-empty matrix; found shape {K.shape}")
    if not np.all(np.isfinite(K)):
        raise ModelFileError(f"{path}: K has a non-finite entry")
    return K
