"""The one atomic write of sptoolbox._core._io."""

import os

import pytest

from sptoolbox._core import _io
from sptoolbox._core._io import write_atomic
from sptoolbox.errors import DataError, OutputError


def test_writes_and_replaces(tmp_path):
    path = tmp_path / "out.bin"
    assert write_atomic(path, b"one", overwrite=False) == path
    assert path.read_bytes() == b"one"
    write_atomic(path, b"two", overwrite=True)
    assert path.read_bytes() == b"two"
    assert os.listdir(tmp_path) == ["out.bin"]


def test_refuses_an_existing_file_without_overwrite(tmp_path):
    path = tmp_path / "out.bin"
    path.write_bytes(b"old")
    with pytest.raises(OutputError, match="already exists; pass --force"):
        write_atomic(path, b"new", overwrite=False)
    with pytest.raises(DataError, match="^custom$"):
        write_atomic(path, b"new", overwrite=False, exists_message="custom", error=DataError)
    assert path.read_bytes() == b"old" and os.listdir(tmp_path) == ["out.bin"]


def test_missing_folder(tmp_path):
    with pytest.raises(OutputError, match="folder .* does not exist"):
        write_atomic(tmp_path / "nope" / "out.bin", b"x", overwrite=True)


def test_a_file_appearing_meanwhile_is_not_clobbered(tmp_path, monkeypatch):
    path = tmp_path / "out.bin"
    real_link = os.link

    def link(src, dst):
        path.write_bytes(b"theirs")
        return real_link(src, dst)

    monkeypatch.setattr(_io.os, "link", link)
    with pytest.raises(OutputError):
        write_atomic(path, b"ours", overwrite=False)
    assert path.read_bytes() == b"theirs" and os.listdir(tmp_path) == ["out.bin"]


def test_cleanup_on_error(tmp_path, monkeypatch):
    def fail(src, dst):
        raise KeyboardInterrupt

    monkeypatch.setattr(_io.os, "replace", fail)
    with pytest.raises(KeyboardInterrupt):
        write_atomic(tmp_path / "out.bin", b"x", overwrite=True)
    assert os.listdir(tmp_path) == []


def test_a_writer_function_gets_the_temporary_name(tmp_path):
    path = tmp_path / "out.txt"
    seen = []

    def writer(tmp):
        seen.append(tmp)
        tmp.write_text("hello")

    write_atomic(path, writer, overwrite=False)
    assert path.read_text() == "hello" and seen[0].parent == tmp_path and seen[0] != path
    assert os.listdir(tmp_path) == ["out.txt"]


def test_a_read_only_folder_is_the_callers_error_naming_the_users_path(tmp_path, monkeypatch):
    real_open = open

    def read_only(file, mode="r", *args, **kwargs):
        if "x" in mode:
            raise OSError(30, "Read-only file system", str(file))
        return real_open(file, mode, *args, **kwargs)

    monkeypatch.setattr("sptoolbox._core._io.open", read_only, raising=False)
    path = tmp_path / "out.bin"
    with pytest.raises(DataError, match=f"^cannot write {path}: Read-only file system"):
        write_atomic(path, b"x", overwrite=False, error=DataError)
    assert os.listdir(tmp_path) == []


def test_a_full_disk_is_a_write_error_naming_the_users_path(tmp_path, monkeypatch):
    from sptoolbox.errors import WriteError

    def full(fd):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(_io.os, "fsync", full)
    path = tmp_path / "out.bin"
    with pytest.raises(WriteError, match=f"^cannot write {path}: No space left on device; nothing was written$"):
        write_atomic(path, b"x", overwrite=True)
    assert os.listdir(tmp_path) == []


def test_all_or_nothing_moves_the_files_together_or_removes_them(tmp_path):
    from sptoolbox._core._io import all_or_nothing

    a, b = tmp_path / "a.txt", tmp_path / "b.txt"
    with pytest.raises(RuntimeError, match="boom"), all_or_nothing():
        write_atomic(a, b"a", overwrite=False)
        assert not a.exists()  # not moved yet: only its temporary file exists
        raise RuntimeError("boom")
    assert os.listdir(tmp_path) == []
    with all_or_nothing():
        write_atomic(a, b"a", overwrite=False)
        write_atomic(b, b"b", overwrite=False)
    assert a.read_bytes() == b"a" and b.read_bytes() == b"b" and sorted(os.listdir(tmp_path)) == ["a.txt", "b.txt"]


def test_all_or_nothing_moves_none_when_one_file_appeared_meanwhile(tmp_path):
    from sptoolbox._core._io import all_or_nothing

    a, b = tmp_path / "a.txt", tmp_path / "b.txt"
    with pytest.raises(OutputError, match="already exists"), all_or_nothing():
        write_atomic(a, b"a", overwrite=False)
        write_atomic(b, b"b", overwrite=False)
        b.write_bytes(b"someone else's")  # appears after our write, before the group commits
    assert not a.exists() and b.read_bytes() == b"someone else's" and sorted(os.listdir(tmp_path)) == ["b.txt"]
