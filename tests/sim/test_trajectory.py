"""Tests of sptoolbox.sim.Trajectory: validation, sampling properties, CSV/NPZ IO and malformed files."""

from __future__ import annotations

import contextlib
import dataclasses
import os
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from sptoolbox.errors import DataError
from sptoolbox.sim import Trajectory


def make(n: int = 100, *, y: bool = True, x: bool = False, interval: float | None = 0.1, seed: int = 0):
    """A trajectory with awkward (non-round) floats, so IO must keep full precision."""
    rng = np.random.default_rng(seed)
    t = 0.3 + np.arange(n) / 7.0
    return Trajectory(
        t=t,
        u=rng.standard_normal((n, 2)) * 1e-3,
        y=rng.standard_normal((n, 3)) * 1e5 if y else None,
        x=rng.standard_normal((n, 4)) / 3.0 if x else None,
        interval=interval,
    )


@contextlib.contextmanager
def raises_one_line(match: str):
    """``pytest.raises(DataError, match=...)`` that also checks the message is a single line."""
    with pytest.raises(DataError, match=match) as info:
        yield info
    assert "\n" not in str(info.value)


# --- validation
class TestValidation:
    def test_valid_trajectory_properties(self):
        traj = make(11)
        assert traj.n_samples == 11
        assert traj.n_inputs == 2
        assert traj.duration == pytest.approx(10 / 7.0, rel=1e-15)
        assert traj.dt == pytest.approx(1 / 7.0, rel=1e-12)
        assert traj.interval == 0.1
        assert traj.t.dtype == float and traj.u.dtype == float

    def test_arrays_are_read_only_copies(self):
        t = np.linspace(0, 1, 5)
        u = np.zeros((5, 1))
        traj = Trajectory(t=t, u=u, y=np.ones((5, 1)))
        u[0, 0] = 99.0
        assert traj.u[0, 0] == 0.0
        with pytest.raises(ValueError, match="read-only"):
            traj.u[0, 0] = 1.0
        with pytest.raises(dataclasses.FrozenInstanceError):
            traj.t = t  # type: ignore[misc]

    def test_integer_input_is_converted_to_float(self):
        traj = Trajectory(t=[0, 1, 2], u=[[1], [2], [3]], x=[[0], [0], [0]])
        assert traj.u.dtype == float and traj.t.dtype == float

    def test_row_mismatch_names_array_and_shapes(self):
        t = np.arange(100.0)
        with raises_one_line(r"^u has 99 rows; expected 100 \(one per time stamp\)$"):
            Trajectory(t=t, u=np.zeros((99, 1)), y=np.zeros((100, 1)))
        with raises_one_line(r"^y has 101 rows; expected 100"):
            Trajectory(t=t, u=np.zeros((100, 1)), y=np.zeros((101, 1)))
        with raises_one_line(r"^x has 3 rows; expected 100"):
            Trajectory(t=t, u=np.zeros((100, 1)), x=np.zeros((3, 2)))

    def test_dimensions(self):
        t = np.arange(4.0)
        with raises_one_line(r"t must be 1-D of shape \(n_samples,\); got shape \(4, 1\)"):
            Trajectory(t=t[:, None], u=np.zeros((4, 1)), y=np.zeros((4, 1)))
        with raises_one_line(r"u must be 2-D .* got shape \(4,\) \(use u.reshape\(-1, 1\)"):
            Trajectory(t=t, u=np.zeros(4), y=np.zeros((4, 1)))
        with raises_one_line(r"y must be 2-D of shape \(n_samples, n_outputs\); got shape \(4, 1, 1\)"):
            Trajectory(t=t, u=np.zeros((4, 1)), y=np.zeros((4, 1, 1)))
        with raises_one_line("x has no columns"):
            Trajectory(t=t, u=np.zeros((4, 1)), x=np.zeros((4, 0)))

    def test_needs_a_signal(self):
        with raises_one_line("needs a measured signal y or a state x"):
            Trajectory(t=np.arange(3.0), u=np.zeros((3, 1)))

    def test_needs_two_samples(self):
        with raises_one_line("at least 2 time stamps; got 1"):
            Trajectory(t=[0.0], u=[[0.0]], y=[[0.0]])

    @pytest.mark.parametrize("name", ["u", "y", "x"])
    def test_non_finite_values_named(self, name):
        arrays = {"u": np.zeros((5, 2)), "y": np.zeros((5, 2)), "x": np.zeros((5, 2))}
        arrays[name][3, 1] = np.nan
        with raises_one_line(f"^{name} has a non-finite value at row 3, column 1$"):
            Trajectory(t=np.arange(5.0), **arrays)

    def test_non_finite_time(self):
        with raises_one_line("t has a non-finite value at row 2"):
            Trajectory(t=[0.0, 1.0, np.inf], u=np.zeros((3, 1)), y=np.zeros((3, 1)))

    @pytest.mark.parametrize("t", [[0.0, 1.0, 1.0, 2.0], [0.0, 2.0, 1.0, 3.0]])
    def test_time_strictly_increasing(self, t):
        with raises_one_line(r"t must be strictly increasing; t\[2\] = .* follows t\[1\]"):
            Trajectory(t=t, u=np.zeros((4, 1)), y=np.zeros((4, 1)))

    def test_non_numeric(self):
        with raises_one_line("u is not numeric"):
            Trajectory(t=[0.0, 1.0], u=[["a"], ["b"]], y=[[0.0], [0.0]])

    @pytest.mark.parametrize("interval", [0.0, -1.0, np.nan, "soon"])
    def test_bad_interval(self, interval):
        with raises_one_line("interval must be a positive"):
            Trajectory(t=[0.0, 1.0], u=[[0.0], [0.0]], y=[[0.0], [0.0]], interval=interval)

    def test_dt_rejects_uneven_spacing(self):
        traj = Trajectory(t=[0.0, 0.1, 0.2, 0.35], u=np.zeros((4, 1)), y=np.zeros((4, 1)))
        with raises_one_line("time stamps are not evenly spaced: step 2"):
            _ = traj.dt

    def test_dt_tolerates_rounding_of_large_times(self):
        # t = t0 + k h rounds at the level of |t|, far above h * 1e-12 for t0 = 1e6.
        t = 1e6 + 1e-3 * np.arange(1001)
        traj = Trajectory(t=t, u=np.zeros((1001, 1)), y=np.zeros((1001, 1)))
        assert traj.dt == pytest.approx(1e-3, rel=1e-6)

    def test_equality_is_identity(self):
        a = make(5)
        assert a == a
        assert a != make(5)


# --- round trips
@pytest.mark.parametrize("ext", [".csv", ".npz"])
@pytest.mark.parametrize(("y", "x"), [(True, False), (False, True), (True, True)])
def test_round_trip_is_exact(tmp_path, ext, y, x):
    traj = make(57, y=y, x=x)
    path = traj.save(tmp_path / f"traj{ext}")
    back = Trajectory.load(path)
    for name in ("t", "u", "y", "x"):
        original, loaded = getattr(traj, name), getattr(back, name)
        if original is None:
            assert loaded is None
        else:
            assert_array_equal(loaded, original)  # bit-for-bit: '%.17g' round-trips every double
    # CSV carries no metadata row; NPZ keeps the interval.
    assert back.interval == (traj.interval if ext == ".npz" else None)


def test_csv_header_order(tmp_path):
    make(5, y=True, x=True).save(tmp_path / "a.csv")
    header = (tmp_path / "a.csv").read_text().splitlines()[0]
    assert header == "t,y1,y2,y3,x1,x2,x3,x4,u1,u2"
    make(5, y=False, x=True).save(tmp_path / "b.csv")
    assert (tmp_path / "b.csv").read_text().splitlines()[0] == "t,x1,x2,x3,x4,u1,u2"


def test_npz_keys(tmp_path):
    make(5, y=True, x=False, interval=None).save(tmp_path / "a.npz")
    with np.load(tmp_path / "a.npz") as archive:
        assert sorted(archive.files) == ["t", "u", "y"]


def test_refuses_to_overwrite(tmp_path):
    path = tmp_path / "traj.csv"
    make(5).save(path)
    before = path.read_bytes()
    with raises_one_line(r"already exists; pass overwrite=True \(--force on the command line\)"):
        make(5, seed=1).save(path)
    assert path.read_bytes() == before
    make(5, seed=1).save(path, overwrite=True)
    assert path.read_bytes() != before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["traj.csv"]  # no temporary files left


def test_failed_write_leaves_nothing_behind(tmp_path, monkeypatch):
    path = tmp_path / "traj.npz"
    make(5).save(path)
    before = path.read_bytes()

    def broken_fsync(fd):
        raise OSError("disk full")

    monkeypatch.setattr(os, "fsync", broken_fsync)
    with pytest.raises(OSError, match="disk full"):
        make(5, seed=1).save(path, overwrite=True)
    with pytest.raises(OSError, match="disk full"):
        make(5, seed=1).save(tmp_path / "new.csv")
    assert path.read_bytes() == before  # the old file is intact
    assert sorted(p.name for p in tmp_path.iterdir()) == ["traj.npz"]


@pytest.mark.parametrize("name", ["traj.txt", "traj", "traj.csv.gz"])
def test_unknown_extension(tmp_path, name):
    with raises_one_line(r"cannot tell the format .* use \.csv or \.npz"):
        make(5).save(tmp_path / name)
    (tmp_path / name).write_text("t,y1,u1\n0,0,0\n")
    with raises_one_line(r"use \.csv or \.npz"):
        Trajectory.load(tmp_path / name)


def test_extension_is_case_insensitive(tmp_path):
    back = Trajectory.load(make(5).save(tmp_path / "TRAJ.CSV"))
    assert back.n_samples == 5


def test_missing_folder_and_file(tmp_path):
    with raises_one_line("folder .* does not exist"):
        make(5).save(tmp_path / "nope" / "traj.csv")
    with raises_one_line("no such file"):
        Trajectory.load(tmp_path / "absent.npz")


# --- malformed CSV
def write(tmp_path: Path, text: str, name: str = "bad.csv") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("", "the file is empty"),
        ("\n\n", "the file is empty"),
        ("t,y1,u1\n", "header but no data rows"),
        ("\nt,y1,u1\n0,0,0\n", "line 1 is blank"),
        ("t,y1,v1\n0,0,0\n", r"line 1: unknown column 'v1' \(column 3\)"),
        ("t,y0,u1\n0,0,0\n", "line 1: unknown column 'y0'"),
        ("time,y1,u1\n0,0,0\n", "line 1: unknown column 'time'"),
        ("y1,u1\n0,0\n", "line 1: no 't' column"),
        ("t,y1\n0,0\n", "line 1: no input columns u1..um"),
        ("t,u1\n0,0\n", r"line 1: no measured \(y1..\) or state \(x1..\) columns"),
        ("t,y1,y3,u1\n0,0,0,0\n", r"line 1: columns y1..y3 are not numbered contiguously \(y2 is missing\)"),
        ("t,y2,u1\n0,0,0\n", r"\(y1 is missing\)"),
        ("t,t,y1,u1\n0,0,0,0\n", "line 1: column 't' appears twice"),
        ("t,y1,y1,u1\n0,0,0,0\n", "line 1: column 'y1' appears twice"),
        ("t,y1,u1\n0,0,0\n1,0\n", "line 3: 2 fields; the header has 3"),
        ("t,y1,u1\n0,0,0\n1,0,0,7\n", "line 3: 4 fields; the header has 3"),
        ("t,y1,u1\n0,0,0\n1,abc,0\n", "line 3: column 'y1' is not a number: 'abc'"),
        ("t,y1,u1\n0,0,0\n1,0,\n", "line 3: column 'u1' is not a number: ''"),
        ("t,y1,u1\n0,0,0\n0,0,0\n", r"t must be strictly increasing"),
        ("t,y1,u1\n0,0,0\n1,0,nan\n", "u has a non-finite value at row 1, column 0"),
        ("t,y1,u1\n0,0,0\n", "at least 2 time stamps"),
    ],
)
def test_malformed_csv(tmp_path, text, match):
    path = write(tmp_path, text)
    with raises_one_line(match) as info:
        Trajectory.load(path)
    assert str(path) in str(info.value)


def test_csv_reader_is_lenient_where_harmless(tmp_path):
    # Column groups in any order, spaces around names, a byte-order mark and trailing blank lines are fine.
    text = "\ufeffu1 , t ,y1\n1,0,10\n2,0.5,20\n\n\n"
    traj = Trajectory.load(write(tmp_path, text))
    assert_array_equal(traj.t, [0.0, 0.5])
    assert_array_equal(traj.u, [[1.0], [2.0]])
    assert_array_equal(traj.y, [[10.0], [20.0]])
    assert traj.x is None


def test_csv_columns_map_in_index_order(tmp_path):
    traj = Trajectory.load(write(tmp_path, "t,y2,u1,y1\n0,2,5,1\n1,4,6,3\n"))
    assert_array_equal(traj.y, [[1.0, 2.0], [3.0, 4.0]])


def test_binary_csv(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_bytes(b"\xff\xfe\x00\x81garbage")
    with raises_one_line("bad.csv: not UTF-8 text"):
        Trajectory.load(path)


# --- malformed NPZ
def test_npz_not_an_archive(tmp_path):
    path = tmp_path / "bad.npz"
    path.write_bytes(b"this is not a zip file")
    with raises_one_line("cannot read .* as an NPZ archive"):
        Trajectory.load(path)


def test_npz_missing_u(tmp_path):
    path = tmp_path / "bad.npz"
    np.savez(path, t=np.arange(3.0), y=np.zeros((3, 1)))
    with raises_one_line("no array 'u' in the archive"):
        Trajectory.load(path)


def test_npz_unknown_array(tmp_path):
    path = tmp_path / "bad.npz"
    np.savez(path, t=np.arange(3.0), u=np.zeros((3, 1)), y=np.zeros((3, 1)), z=np.zeros(3))
    with raises_one_line("unknown array 'z'"):
        Trajectory.load(path)


def test_npz_bad_interval(tmp_path):
    path = tmp_path / "bad.npz"
    np.savez(path, t=np.arange(3.0), u=np.zeros((3, 1)), y=np.zeros((3, 1)), interval=np.ones(2))
    with raises_one_line("interval must be a scalar; got shape"):
        Trajectory.load(path)


def test_npz_inconsistent_rows(tmp_path):
    path = tmp_path / "bad.npz"
    np.savez(path, t=np.arange(3.0), u=np.zeros((2, 1)), y=np.zeros((3, 1)))
    with raises_one_line(r"bad.npz: u has 2 rows; expected 3"):
        Trajectory.load(path)


def test_npz_with_pickled_object_is_refused(tmp_path):
    path = tmp_path / "bad.npz"
    np.savez(path, t=np.arange(3.0), u=np.array([None, None, None], dtype=object), y=np.zeros((3, 1)))
    with raises_one_line("cannot read"):
        Trajectory.load(path)


def test_the_former_module_path_still_works():
    # sptoolbox.trajectory moved to sptoolbox.sim (sptoolbox/sim/_trajectory.py); the old import stays for a release.
    import sptoolbox.trajectory

    with pytest.warns(DeprecationWarning, match="import Trajectory from sptoolbox.sim"):
        from sptoolbox.trajectory import Trajectory as Former
    assert Former is Trajectory and sptoolbox.trajectory.__all__ == ["Trajectory"]


@pytest.mark.parametrize("newline", ["\r\n", "\r"])
def test_csv_with_windows_or_old_mac_line_ends_reads_as_with_newlines(tmp_path, newline):
    # (CR-only line ends raised csv.Error "new-line character seen in unquoted field" as a traceback)
    text = "t,y1,u1\n0,1.5,0.1\n0.01,1.25,0.2\n0.02,1.0,0.3\n"
    (tmp_path / "lf.csv").write_text(text)
    (tmp_path / "cr.csv").write_bytes(text.replace("\n", newline).encode())
    lf, cr = Trajectory.load(tmp_path / "lf.csv"), Trajectory.load(tmp_path / "cr.csv")
    np.testing.assert_array_equal(cr.t, lf.t)
    np.testing.assert_array_equal(cr.y, lf.y)
    np.testing.assert_array_equal(cr.u, lf.u)
