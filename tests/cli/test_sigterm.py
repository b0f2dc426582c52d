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


def _interrupted_integrator(signame):
    """A CasADi integrator that is interrupted mid-step, as CasADi reports it: a RuntimeError, not the signal."""
    from sptoolbox._core import _signals

    def build(*args, **kwargs):
        def call(**inputs):
            _signals.note(signame)
            raise RuntimeError("Error in Function::call for 'observer' [IntegratorInternal] at .../casadi.cpp:1:\n"
                               "rhs failed: KeyboardInterrupt")
        return call

    return build


@pytest.mark.parametrize(("signame", "status", "line"), [("SIGTERM", 143, "error: terminated (SIGTERM)"),
                                                         ("SIGINT", 130, "error: interrupted")])
def test_an_interrupt_casadi_reports_as_an_error_still_ends_the_command(capsys, monkeypatch, signame, status, line):
    # (a campaign saw exit 0 and "closed loop NOT stable, J inf" after Ctrl-C or SIGTERM during the observer)
    ca = pytest.importorskip("casadi")
    from sptoolbox.cli import main

    monkeypatch.setattr(ca, "integrator", _interrupted_integrator(signame))
    code = main(["learn", "chow-kokotovic-output", "--learner", "output", "--json"])
    out, err = capsys.readouterr()
    assert code == status and out == ""
    assert err.strip().splitlines()[-1] == line


def test_an_error_after_the_signal_is_the_signal(capsys, monkeypatch):
    # e.g. CasADi's SystemError ("returned a result with an exception set") when the signal lands in its __array__
    from sptoolbox._core import _signals
    from sptoolbox.cli import main

    def disguised(*args, **kwargs):
        _signals.note("SIGTERM")
        raise SystemError("<method 'get' of 'dict' objects> returned a result with an exception set")

    monkeypatch.setattr("sptoolbox.reference.reference_summary", disguised)
    assert main(["reference", "chow-kokotovic"]) == 143
    assert capsys.readouterr().err == "error: terminated (SIGTERM)\n"
    monkeypatch.undo()
    assert main(["reference", "chow-kokotovic", "--json"]) == 0  # a new command starts with a clean record
    assert capsys.readouterr().err == ""
