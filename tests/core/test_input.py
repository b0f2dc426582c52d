"""The one input layer (sptoolbox._core._input) and the readers that use it: models, gains, data.

A campaign found a FIFO model file blocking forever, /dev/zero read without limit, a repeated JSON key silently
taking the last value, a 100,000-deep nesting ending in a RecursionError, an NPZ header claiming 8 TB ending in a
traceback. Each is now a one-line error naming the file.
"""

from __future__ import annotations

import io
import os
import zipfile

import numpy as np
import pytest

from sptoolbox._core._input import check_readable, loads_json, read_text
from sptoolbox.certify import load_gain
from sptoolbox.errors import DataError, ModelFileError
from sptoolbox.models import load_model
from sptoolbox.sim import Trajectory

fifo_only = pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs named pipes")


@fifo_only
@pytest.mark.parametrize("reader", ["model", "gain", "data"])
def test_a_fifo_is_refused_without_being_opened(tmp_path, reader):
    name = {"model": "m.toml", "gain": "K.json", "data": "d.csv"}[reader]
    fifo = tmp_path / name
    os.mkfifo(fifo)  # opening it for reading would block forever: the test would hang, not fail
    error = DataError if reader == "data" else ModelFileError
    with pytest.raises(error, match=f"{name}: is a FIFO \\(named pipe\\); expected a "):
        {"model": load_model, "gain": load_gain, "data": Trajectory.load}[reader](fifo)


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="needs /dev/zero")
def test_a_link_to_a_device_is_refused(tmp_path):
    link = tmp_path / "z.json"
    link.symlink_to("/dev/zero")
    with pytest.raises(ModelFileError, match="z.json: is a character device; expected a .toml or .json model file"):
        load_model(link)


def test_size_limit_and_utf8(tmp_path):
    big = tmp_path / "big.json"
    big.write_bytes(b" " * 2048)
    with pytest.raises(ModelFileError, match="2,048 bytes, more than the 1,024 a model file may have"):
        read_text(big, what="model file", error=ModelFileError, max_bytes=1024)
    latin = tmp_path / "latin.toml"
    latin.write_bytes(b"name = '\xe9'\n")
    with pytest.raises(ModelFileError, match="latin.toml: not UTF-8 text"):
        load_model(latin)
    assert check_readable(big, what="x", error=ModelFileError) == big


def test_json_is_strict_about_repeated_keys_and_deep_nesting(tmp_path):
    dup = tmp_path / "dup.json"
    dup.write_text('{"kind": "singularly_perturbed", "eps": 0.01, "eps": 0.5}')
    with pytest.raises(ModelFileError, match="the key 'eps' appears twice in one object"):
        load_model(dup)
    gain = tmp_path / "K.json"
    gain.write_text('{"K": [[1, 2]], "K": [[3, 4]]}')
    with pytest.raises(ModelFileError, match="the key 'K' appears twice"):
        load_gain(gain)
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(ModelFileError, match="deep.json: not valid JSON: nested too deeply to read"):
        load_model(deep)
    deep_toml = tmp_path / "deep.toml"
    deep_toml.write_text("a = " + "[" * 100_000 + "]" * 100_000)
    with pytest.raises(ModelFileError, match="deep.toml: not valid TOML: nested too deeply to read"):
        load_model(deep_toml)
    assert loads_json('{"a": {"a": 1}}', source="s", error=ModelFileError) == {"a": {"a": 1}}  # nested: fine


def _npz_claiming_8_tb(path, names):
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(header, {"descr": "<f8", "fortran_order": False, "shape": (1 << 40,)})
    with zipfile.ZipFile(path, "w") as z:
        for name in names:
            z.writestr(f"{name}.npy", header.getvalue())


def test_an_npz_header_claiming_terabytes_is_an_error_not_a_traceback(tmp_path):
    _npz_claiming_8_tb(tmp_path / "K.npz", ["K"])
    with pytest.raises(ModelFileError, match=r"K.npz: cannot read the .npz file \(Unable to allocate 8.00 TiB"):
        load_gain(tmp_path / "K.npz")
    _npz_claiming_8_tb(tmp_path / "d.npz", ["t", "u", "y"])
    with pytest.raises(DataError, match="cannot read .*d.npz as an NPZ archive: Unable to allocate 8.00 TiB"):
        Trajectory.load(tmp_path / "d.npz")


def test_missing_files_keep_their_messages(tmp_path):
    with pytest.raises(ModelFileError, match="no such file or built-in example"):
        load_model(tmp_path / "none.toml")
    with pytest.raises(ModelFileError, match="no such gain file"):
        load_gain(tmp_path / "none.json")
    with pytest.raises(DataError, match="no such file"):
        Trajectory.load(tmp_path / "none.csv")
