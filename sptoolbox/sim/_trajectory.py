"""Sampled trajectory data: the only thing a learner ever sees.

A :class:`Trajectory` holds time stamps, the applied input, and either the measured signal ``y``, the full
state ``x`` (available only from simulation), or both. It is pure numpy on purpose (this module imports only
numpy and :mod:`sptoolbox.errors`): the simulator writes it, a measured record is loaded into it, and the
learners read its arrays without importing it, as the model-free boundary (docs/learners.md#the-model-free-boundary)
forbids them from importing the simulator. Public as :class:`sptoolbox.sim.Trajectory` (formerly
``sptoolbox.trajectory.Trajectory``, which still works for one release).

File formats
------------
CSV
    One header row, then one row per time stamp, numbers written with ``'%.17g'`` so that a round trip is
    exact. Columns ``t``, ``y1 .. yr``, ``x1 .. xn``, ``u1 .. um`` (only the groups that are present, in that
    order when written; any order is accepted when read). Every line ends with a newline: a file whose last
    line does not is refused as possibly truncated. CSV does not carry the ``interval`` metadata: use NPZ to
    keep it.
NPZ
    ``numpy.savez`` archive with arrays ``t``, ``u``, ``y`` and/or ``x``, and the scalar ``interval`` when
    set.
"""

from __future__ import annotations

import csv
import io
import os
import re
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sptoolbox._core._checks import check_time_grid
from sptoolbox._core._input import MAX_DATA_BYTES, check_readable, read_text
from sptoolbox._core._io import write_atomic
from sptoolbox.errors import DataError

__all__ = ["Trajectory"]

_FORMATS = (".csv", ".npz")
_COLUMN = re.compile(r"^(y|x|u)([1-9][0-9]*)$")
_NPZ_KEYS = ("t", "u", "y", "x", "interval")


def _as_float_array(name: str, value: object) -> np.ndarray:
    try:
        return np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise DataError(f"{name} is not numeric: {exc}") from None


@dataclass(frozen=True, eq=False)
class Trajectory:
    """One sampled record of a (simulated or measured) experiment.

    Parameters
    ----------
    t : array_like of shape (n_samples,)
        Time stamps in seconds, strictly increasing.
    u : array_like of shape (n_samples, n_inputs)
        Applied input at each time stamp.
    y : array_like of shape (n_samples, n_outputs), optional
        Measured signal (for the reduced design, the slow state ``y = T x``).
    x : array_like of shape (n_samples, n_states), optional
        Full state; only a simulator knows it. At least one of ``y`` and ``x`` must be given.
    interval : float, optional
        The learning interval the experiment was designed for (metadata; the learner may choose another).

    Notes
    -----
    The arrays are stored as read-only float copies, so a trajectory cannot change under a learner that holds
    it. Equality is identity (comparing arrays elementwise has no single truth value).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 1.0, 11)
    >>> traj = Trajectory(t=t, u=np.sin(t)[:, None], y=np.cos(t)[:, None], interval=0.1)
    >>> traj.n_samples, traj.duration, round(traj.dt, 12)
    (11, 1.0, 0.1)
    >>> Trajectory(t=t, u=np.zeros((10, 1)), y=np.zeros((11, 1)))
    Traceback (most recent call last):
        ...
    sptoolbox.errors.DataError: u has 10 rows; expected 11 (one per time stamp)
    """

    t: np.ndarray
    u: np.ndarray
    y: np.ndarray | None = None
    x: np.ndarray | None = None
    interval: float | None = None

    def __post_init__(self) -> None:
        t = _as_float_array("t", self.t)
        check_time_grid(t)
        n = t.shape[0]
        object.__setattr__(self, "t", _freeze(t))

        if self.y is None and self.x is None:
            raise DataError("a trajectory needs a measured signal y or a state x (both are missing)")
        for name, width in (("u", "n_inputs"), ("y", "n_outputs"), ("x", "n_states")):
            value = getattr(self, name)
            if value is None:
                continue
            arr = _as_float_array(name, value)
            if arr.ndim != 2:
                hint = f" (use {name}.reshape(-1, 1) for a single column)" if arr.ndim == 1 else ""
                raise DataError(
                    f"{name} must be 2-D of shape (n_samples, {width}); got shape {arr.shape}{hint}"
                )
            if arr.shape[0] != n:
                raise DataError(f"{name} has {arr.shape[0]} rows; expected {n} (one per time stamp)")
            if arr.shape[1] == 0:
                raise DataError(f"{name} has no columns; expected shape ({n}, {width}) with {width} >= 1")
            bad = ~np.isfinite(arr)
            if np.any(bad):
                row, col = (int(i) for i in np.argwhere(bad)[0])
                raise DataError(f"{name} has a non-finite value at row {row}, column {col}")
            object.__setattr__(self, name, _freeze(arr))

        if self.interval is not None:
            try:
                interval = float(self.interval)
            except (TypeError, ValueError):
                raise DataError(f"interval must be a positive number; got {self.interval!r}") from None
            if not (np.isfinite(interval) and interval > 0):
                raise DataError(f"interval must be a positive finite number; got {interval!r}")
            object.__setattr__(self, "interval", interval)

    # ------------------------------------------------------------------ sizes
    @property
    def n_samples(self) -> int:
        """Number of time stamps."""
        return int(self.t.shape[0])

    @property
    def n_inputs(self) -> int:
        """Number of input channels (columns of ``u``)."""
        return int(self.u.shape[1])

    @property
    def duration(self) -> float:
        """Recorded time span ``t[-1] - t[0]`` in seconds."""
        return float(self.t[-1] - self.t[0])

    @property
    def dt(self) -> float:
        """Uniform sampling period in seconds.

        Raises
        ------
        DataError
            If the time stamps are not evenly spaced (to rounding of the time values themselves).
        """
        steps = np.diff(self.t)
        h = self.duration / (self.n_samples - 1)
        # t = t0 + k h is exact only up to rounding of t itself, which grows with |t|, not with h.
        tol = 1e-9 * h + 64 * np.finfo(float).eps * float(np.max(np.abs(self.t)))
        worst = int(np.argmax(np.abs(steps - h)))
        if abs(steps[worst] - h) > tol:
            raise DataError(
                f"time stamps are not evenly spaced: step {worst} (t = {float(self.t[worst])!r} to "
                f"{float(self.t[worst + 1])!r} s) is {float(steps[worst])!r} s, the mean step is {float(h)!r} s"
            )
        return float(h)

    # --------------------------------------------------------------------- IO
    def save(self, path: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
        """Write the trajectory to ``path`` (format chosen by extension: ``.csv`` or ``.npz``).

        The file is written to a temporary file in the same folder and moved into place, so a crash never
        leaves a half-written file under ``path``.

        Parameters
        ----------
        path : str or path-like
            Destination; the extension selects the format.
        overwrite : bool, default False
            Replace an existing file. Without it an existing file is an error.

        Returns
        -------
        pathlib.Path
            The path written.

        Raises
        ------
        DataError
            Unknown extension, existing file without ``overwrite``, or a missing destination folder.
        """
        path = Path(path)
        suffix = _suffix(path)
        if path.exists() and not overwrite:
            raise _exists_error(path)
        folder = path.parent
        if not folder.is_dir():
            raise DataError(f"cannot write {path}: folder {folder} does not exist")
        payload = self._csv_bytes() if suffix == ".csv" else self._npz_bytes()
        write_atomic(path, payload, overwrite=overwrite, exists_message=str(_exists_error(path)), error=DataError)
        return path

    @staticmethod
    def format_of(path: str | os.PathLike[str]) -> str:
        """The file format ``".csv"`` or ``".npz"`` of ``path``, from its extension (case-insensitive).

        Raises
        ------
        DataError
            Any other extension.
        """
        return _suffix(Path(path))

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Trajectory:
        """Read a trajectory written by :meth:`save` (or by hand, following the documented format).

        Parameters
        ----------
        path : str or path-like
            A ``.csv`` or ``.npz`` file.

        Returns
        -------
        Trajectory

        Raises
        ------
        DataError
            Missing file, unknown extension, or contents that do not follow the format (the message gives the
            line number for CSV).
        """
        path = Path(path)
        suffix = _suffix(path)
        check_readable(path, what="data file", error=DataError, max_bytes=MAX_DATA_BYTES,
                       expected="a .csv or .npz data file")
        return _read_csv(path) if suffix == ".csv" else _read_npz(path)

    def _columns(self) -> tuple[list[str], np.ndarray]:
        names = ["t"]
        blocks = [self.t[:, None]]
        for prefix, arr in (("y", self.y), ("x", self.x), ("u", self.u)):
            if arr is not None:
                names += [f"{prefix}{i + 1}" for i in range(arr.shape[1])]
                blocks.append(arr)
        return names, np.hstack(blocks)

    def _csv_bytes(self) -> bytes:
        names, table = self._columns()
        buf = io.StringIO()
        # '%.17g' is the shortest printf format that round-trips every double exactly.
        np.savetxt(buf, table, fmt="%.17g", delimiter=",", header=",".join(names), comments="")
        return buf.getvalue().encode("utf-8")

    def _npz_bytes(self) -> bytes:
        arrays: dict[str, np.ndarray] = {"t": self.t, "u": self.u}
        if self.y is not None:
            arrays["y"] = self.y
        if self.x is not None:
            arrays["x"] = self.x
        if self.interval is not None:
            arrays["interval"] = np.array(self.interval)
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        return buf.getvalue()


def _freeze(arr: np.ndarray) -> np.ndarray:
    arr = np.array(arr, dtype=float, copy=True)
    arr.setflags(write=False)
    return arr


def _suffix(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix not in _FORMATS:
        raise DataError(
            f"cannot tell the format of {path}: extension {path.suffix or '(none)'!r}; use .csv or .npz"
        )
    return suffix


def _exists_error(path: Path) -> DataError:
    return DataError(
        f"{path} already exists; pass overwrite=True (--force on the command line) to replace it"
    )


def _parse_header(path: Path, header: list[str]) -> dict[str, list[int]]:
    """Map each group (``t``, ``y``, ``x``, ``u``) to the column positions of its entries, in index order."""
    names = [h.strip() for h in header]
    positions: dict[str, dict[int, int]] = {"y": {}, "x": {}, "u": {}}
    t_col: list[int] = []
    for col, name in enumerate(names):
        if name == "t":
            if t_col:
                raise DataError(f"{path}: line 1: column 't' appears twice")
            t_col.append(col)
            continue
        match = _COLUMN.match(name)
        if match is None:
            raise DataError(
                f"{path}: line 1: unknown column {name!r} (column {col + 1}); expected t, y1.., x1.., u1.."
            )
        group, index = match.group(1), int(match.group(2))
        if index in positions[group]:
            raise DataError(f"{path}: line 1: column {name!r} appears twice")
        positions[group][index] = col
    if not t_col:
        raise DataError(f"{path}: line 1: no 't' column in the header")
    if not positions["u"]:
        raise DataError(f"{path}: line 1: no input columns u1..um in the header")
    if not positions["y"] and not positions["x"]:
        raise DataError(f"{path}: line 1: no measured (y1..) or state (x1..) columns in the header")
    groups: dict[str, list[int]] = {"t": t_col}
    for group, by_index in positions.items():
        if not by_index:
            continue
        expected = list(range(1, len(by_index) + 1))
        if sorted(by_index) != expected:
            missing = sorted(set(expected) - set(by_index))[0]
            raise DataError(
                f"{path}: line 1: columns {group}1..{group}{max(by_index)} are not numbered contiguously "
                f"({group}{missing} is missing)"
            )
        groups[group] = [by_index[i] for i in expected]
    return groups


def _read_csv(path: Path) -> Trajectory:
    # utf-8-sig: spreadsheet programs often prepend a byte-order mark.
    text = read_text(path, what="data file", error=DataError, max_bytes=MAX_DATA_BYTES, encoding="utf-8-sig")
    if not text.strip():
        raise DataError(f"{path}: the file is empty")
    if "\r" in text:  # Windows (CR LF) and old Mac (CR) line ends read as plain newlines
        text = text.replace("\r\n", "\n").replace("\r", "\n")
    first, _, body = text.partition("\n")
    if not first.strip():
        raise DataError(f"{path}: line 1 is blank; the first line must be the header (t,y1..,u1..)")
    try:
        header = next(csv.reader([first]))
    except csv.Error as exc:  # (e.g. a NUL byte or an unterminated quote in the header)
        raise DataError(f"{path}: line 1: not a readable CSV header: {exc}") from None
    groups = _parse_header(path, header)
    if not body.strip():
        raise DataError(f"{path}: the file has a header but no data rows")
    if not text.endswith(("\n", "\r")):
        # A file cut short mid-number still parses (-0.4977 becomes -0.4): refuse rather than learn from it.
        raise DataError(
            f"{path}: line {text.count(chr(10)) + 1}: the file does not end with a newline, so its last line may "
            "have been cut short (a truncated file?); if the file is complete, end it with a newline"
        )
    try:
        # Fast path: numpy's C parser. Anything irregular falls through to the row-by-row reader, which
        # finds the offending line and says what is wrong with it.
        table = np.loadtxt(io.StringIO(body), delimiter=",", comments=None, ndmin=2, dtype=float)
    except ValueError:
        table = None
    if table is None or table.shape[1] != len(header):
        table = _parse_rows(path, text, header)
    arrays = {group: table[:, cols] for group, cols in groups.items()}
    try:
        return Trajectory(t=arrays["t"][:, 0], u=arrays["u"], y=arrays.get("y"), x=arrays.get("x"))
    except DataError as exc:
        raise DataError(f"{path}: {exc}") from None


def _parse_rows(path: Path, text: str, header: list[str]) -> np.ndarray:
    """Data rows of a CSV text as a float table, or a DataError naming the first bad line."""
    try:
        # Blank lines (a trailing newline is common) give empty rows and are dropped, as numpy does; a line
        # of spaces is kept and reported as having the wrong number of fields.
        rows = [(lineno, row) for lineno, row in enumerate(csv.reader(io.StringIO(text)), start=1) if row]
    except csv.Error as exc:
        raise DataError(f"{path}: not a readable CSV file: {exc}") from None
    width = len(header)
    table = np.empty((len(rows) - 1, width))
    for k, (lineno, row) in enumerate(rows[1:]):
        if len(row) != width:
            raise DataError(f"{path}: line {lineno}: {len(row)} fields; the header has {width}")
        try:
            table[k] = [float(cell) for cell in row]
        except ValueError:
            col = next(i for i, cell in enumerate(row) if not _is_number(cell))
            raise DataError(
                f"{path}: line {lineno}: column {header[col].strip()!r} is not a number: {row[col]!r}"
            ) from None
    return table


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def _read_npz(path: Path) -> Trajectory:
    try:
        with np.load(path, allow_pickle=False) as archive:
            data = {key: archive[key] for key in archive.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError, MemoryError, zlib.error) as exc:
        # (MemoryError: a header that claims more than the machine has, e.g. 8 TB; zlib.error: a damaged
        # compressed member)
        reason = str(exc).splitlines()[0] if str(exc) else repr(exc)
        raise DataError(f"cannot read {path} as an NPZ archive: {reason}") from None
    unknown = sorted(set(data) - set(_NPZ_KEYS))
    if unknown:
        raise DataError(f"{path}: unknown array {unknown[0]!r}; expected t, u, y and/or x, optional interval")
    for key in ("t", "u"):
        if key not in data:
            raise DataError(f"{path}: no array {key!r} in the archive")
    for key, arr in data.items():
        # Real numbers only: numpy would read True as 1 s, "0.01" as 0.01 and drop an imaginary part unasked.
        if arr.dtype.kind not in "iuf":
            what = {"b": "booleans", "c": "complex numbers", "U": "strings", "S": "strings"}.get(arr.dtype.kind,
                                                                                              f"dtype {arr.dtype}")
            raise DataError(f"{path}: array {key!r} holds {what}; expected real numbers")
    interval = data.get("interval")
    if interval is not None:
        if interval.shape != ():
            raise DataError(f"{path}: interval must be a scalar; got shape {interval.shape}")
        interval = float(interval)
    try:
        return Trajectory(t=data["t"], u=data["u"], y=data.get("y"), x=data.get("x"), interval=interval)
    except DataError as exc:
        raise DataError(f"{path}: {exc}") from None
