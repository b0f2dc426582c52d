"""SIGTERM is handled like Ctrl-C: one line, exit status 143, no worker process left behind (a campaign found the
forkserver, two workers and the resource tracker alive for more than 15 minutes after SIGTERM to `gap --workers 2`).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.skipif(os.name != "posix", reason="process groups and SIGTERM are POSIX")


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # pragma: no cover - a member we cannot signal still exists
        return True
    return True


def test_sigterm_to_a_gap_sweep_on_two_workers_ends_every_process(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "sptoolbox", "gap", "chow-kokotovic", "--workers", "2",
                             "--seeds", "40"], cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        time.sleep(6)  # the pool is up and working
        assert proc.poll() is None, proc.communicate()
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
        assert proc.returncode == 143, err
        assert err.strip().splitlines()[-1] == "error: terminated (SIGTERM)"
        deadline = time.monotonic() + 15
        while _group_alive(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not _group_alive(proc.pid), "worker, forkserver or resource-tracker processes outlived the command"
    finally:
        if _group_alive(proc.pid):
            os.killpg(proc.pid, signal.SIGKILL)


def test_sigterm_while_simulate_writes_leaves_neither_the_file_nor_a_temporary_one(tmp_path, monkeypatch, capsys):
    from sptoolbox._core import _io
    from sptoolbox.cli import main

    real_fsync = _io.os.fsync

    def fsync_then_terminated(fd):  # the signal arrives after the data is written, before the rename
        real_fsync(fd)
        os.kill(os.getpid(), signal.SIGTERM)

    monkeypatch.setattr(_io.os, "fsync", fsync_then_terminated)
    out = tmp_path / "data.csv"
    assert main(["simulate", "chow-kokotovic", "--out", str(out)]) == 143
    assert capsys.readouterr().err.strip().splitlines()[-1] == "error: terminated (SIGTERM)"
    assert list(tmp_path.iterdir()) == []  # no data.csv, no .data.csv.XXXX.tmp
    assert signal.getsignal(signal.SIGTERM) is not None  # the previous handler is back
