"""Standard output that cannot take the results is reported, never lost silently.

A campaign found `sptoolbox reference ... >&-` exiting 0 with the results gone (print() to a closed stdout is a
no-op in Python), and a full disk reported as a bare "[Errno 28]".
"""

from __future__ import annotations

import io
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
ENV = dict(os.environ, PYTHONPATH=str(ROOT))

posix = pytest.mark.skipif(os.name != "posix", reason="closing fd 1 and /dev/full are POSIX")


@posix
def test_a_closed_stdout_is_refused_with_exit_2(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "sptoolbox", "reference", "chow-kokotovic"], cwd=tmp_path,
                          env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                          pass_fds=(), preexec_fn=lambda: os.close(1))
    assert proc.returncode == 2
    assert proc.stderr.strip() == ("error: standard output is closed; redirect it to a file (or to /dev/null to "
                                   "discard the results)")


@posix
@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_a_full_disk_on_stdout_is_one_line_and_exit_1(tmp_path):
    with open("/dev/full", "w") as full:
        proc = subprocess.run([sys.executable, "-m", "sptoolbox", "reference", "chow-kokotovic"], cwd=tmp_path,
                              env=ENV, stdout=full, stderr=subprocess.PIPE, text=True)
    assert proc.returncode == 1
    assert proc.stderr.strip().splitlines() == ["error: cannot write standard output: No space left on device"]


class _Stream(io.StringIO):
    def __init__(self, exc: OSError) -> None:
        super().__init__()
        self.exc = exc

    def flush(self) -> None:
        raise self.exc

    def fileno(self) -> int:  # what os.dup2 redirects on a broken pipe
        return self._fd

    _fd = -1


def test_a_reader_that_went_away_ends_quietly_with_141(monkeypatch, capsys, tmp_path):
    from sptoolbox.cli import main

    stream = _Stream(BrokenPipeError(32, "Broken pipe"))
    target = open(tmp_path / "stdout", "w")  # stands for the pipe's fd, which dup2 points at /dev/null
    stream._fd = target.fileno()
    monkeypatch.setattr(sys, "stdout", stream)
    try:
        assert main(["reference", "chow-kokotovic", "--json"]) == 141
    finally:
        target.close()
    assert capsys.readouterr().err == ""


def test_an_unnamed_write_error_at_exit_names_stdout(monkeypatch, capsys, tmp_path):
    from sptoolbox.cli import main

    stream = _Stream(OSError(5, "Input/output error"))
    with open(tmp_path / "stdout", "w") as target:
        stream._fd = target.fileno()
        monkeypatch.setattr(sys, "stdout", stream)
        assert main(["reference", "chow-kokotovic", "--json"]) == 1
    assert capsys.readouterr().err == "error: cannot write standard output: Input/output error\n"
