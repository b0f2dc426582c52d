"""`sptoolbox teach`: list the notebooks, refuse bad input before serving, serve a notebook over HTTP."""

from __future__ import annotations

import importlib.util
import json
import os
import re
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from sptoolbox.cli import main
from sptoolbox.cli import teach as teach_cli

ROOT = Path(__file__).resolve().parents[2]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_list_names_every_notebook_in_text_and_json(capsys):
    code, out, err = run(capsys, "teach", "--list")
    assert code == 0 and err == ""
    assert [line.split()[0] for line in out.splitlines()[1:]] == [
        "01_time_scales", "02_algorithm1", "03_gap", "04_certificates", "05_networks"]
    code, out, _ = run(capsys, "teach", "--list", "--json")
    found = json.loads(out)["notebooks"]
    assert code == 0 and [nb["name"] for nb in found][1] == "02_algorithm1"
    assert all(Path(nb["path"]).is_file() and nb["title"] for nb in found)


@pytest.mark.parametrize(("argv", "message"), [
    (["nope"], "no notebook 'nope'; expected one of 01_time_scales"),
    (["missing.py"], "notebook missing.py: no such file"),
    (["--json"], "--json goes with --list"),
    (["--list", "nosuch"], "give either --list or a NOTEBOOK ('nosuch'), not both"),
])
def test_bad_input_is_one_line_and_exit_2(capsys, argv, message):
    code, _, err = run(capsys, "teach", *argv)
    assert code == 2
    assert err.startswith("error:") and message in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("port", ["70000", "x", "-1"])
def test_a_bad_port_is_refused_by_the_parser(capsys, port):
    with pytest.raises(SystemExit) as exc:
        main(["teach", "--port", port])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "expected a port number 0..65535 (0: any free port)" in err
    assert len(err.strip().splitlines()) == 1


def test_a_file_that_is_not_a_notebook_or_a_folder_is_refused(capsys, tmp_path):
    script = tmp_path / "plain.py"
    script.write_text("print('hello')\n")
    code, _, err = run(capsys, "teach", str(script))
    assert code == 2 and "not a marimo notebook (it defines no marimo.App)" in err
    code, _, err = run(capsys, "teach", str(tmp_path) + os.sep)
    assert code == 2 and "not a regular file" in err
    broken = tmp_path / "broken.py"
    broken.write_text("import marimo\napp = marimo.App()\n\n@app.cell\ndef _(:\n    return\n")
    code, out, err = run(capsys, "teach", str(broken))
    assert code == 2 and out == "" and f"notebook {broken}: line 5: " in err  # before any URL is printed


def test_a_port_in_use_is_refused_before_marimo_starts(capsys):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen(1)
        port = busy.getsockname()[1]
        code, out, err = run(capsys, "teach", "2", "--port", str(port))
    assert code == 2 and out == ""
    assert f"--port {port}: already in use on 127.0.0.1; choose another port, or --port 0" in err


def test_an_unknown_host_is_refused(capsys):
    code, _, err = run(capsys, "teach", "2", "--host", "no-such-host.invalid")
    assert code == 2 and "--host no-such-host.invalid: not an address of this machine" in err


def test_without_marimo_it_names_the_extra(capsys, monkeypatch):
    real = importlib.util.find_spec
    monkeypatch.setattr(teach_cli.importlib.util, "find_spec", lambda name, *a: None if name == "marimo"
                        else real(name, *a))
    code, out, err = run(capsys, "teach", "2")
    assert code == 2 and out == ""
    assert err.strip() == "error: sptoolbox teach needs marimo: pip install 'sptoolbox[teach]'"


@pytest.mark.skipif(importlib.util.find_spec("marimo") is None, reason="needs marimo (pip install 'sptoolbox[teach]')")
def test_it_serves_the_notebook_over_http_and_stops_on_sigterm():
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.Popen([sys.executable, "-m", "sptoolbox", "teach", "time_scales", "--port", "0",
                             "--no-browser"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
                            start_new_session=True)
    try:
        first = proc.stdout.readline()
        assert first.startswith("sptoolbox teach: serving 01_time_scales at http://127.0.0.1:"), first
        url = re.search(r"http://[\d.]+:\d+", first).group(0)
        deadline, page = time.monotonic() + 60, ""
        while time.monotonic() < deadline and not page:
            try:
                with urllib.request.urlopen(url, timeout=2) as r:
                    page = r.read().decode("utf-8", "replace")
            except OSError:
                assert proc.poll() is None, proc.stdout.read()
                time.sleep(0.3)
        assert "marimo" in page and "1. Two time scales and the reduced model" in page
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=30)
