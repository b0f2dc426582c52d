"""The package's layout: what the root holds, how the CLI modules import each other, the ways to start the CLI."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import grimp
import pytest

import sptoolbox

ROOT = Path(sptoolbox.__file__).parent


def test_the_package_root_holds_only_the_entry_points_the_errors_and_packages():
    files = sorted(p.name for p in ROOT.iterdir() if p.is_file())
    assert files == ["__init__.py", "__main__.py", "errors.py", "py.typed"]


def test_no_cli_module_imports_the_cli_package():
    # cli/__init__ loads the command modules; they take what they share from cli/_common, so there is no cycle.
    graph = grimp.build_graph("sptoolbox")
    commands = sorted(m for m in graph.find_children("sptoolbox.cli") if m != "sptoolbox.cli.__main__")
    assert "sptoolbox.cli._common" in commands and "sptoolbox.cli.learn" in commands
    for module in commands:
        assert "sptoolbox.cli" not in graph.find_modules_directly_imported_by(module), module
    # _common stays light: of the package it takes only the standard-library JSON rule of _core.
    assert graph.find_modules_directly_imported_by("sptoolbox.cli._common") <= {"sptoolbox._core._json"}


@pytest.mark.parametrize("module", ["sptoolbox", "sptoolbox.cli"])
def test_python_m_runs_the_command(module):
    proc = subprocess.run([sys.executable, "-m", module, "--version"], capture_output=True, text=True, check=False)
    assert proc.returncode == 0 and proc.stdout == "sptoolbox 0.1.0\n"


def test_every_command_prints_its_help():
    # (`sptoolbox atlas --help` was a traceback: a bare % in a help text is an argparse format error)
    import contextlib
    import io

    from sptoolbox.cli import build_parser

    parser = build_parser()
    commands = parser._subparsers._group_actions[0].choices
    assert len(commands) >= 10
    for name in commands:
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf), pytest.raises(SystemExit) as info:
            parser.parse_args([name, "--help"])
        assert info.value.code == 0, name
        assert buf.getvalue().startswith(f"usage: sptoolbox {name}"), name
