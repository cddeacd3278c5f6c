"""The scripts are thin: each imports and answers ``--help``, none edits ``sys.path``, and every
stored data file is named by the docstring of the script that remakes it."""

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = sorted((ROOT / "scripts").glob("*.py"))

#: run in one child process: every script with ``--help``, the outcome of each as JSON
_HELP_ALL = r"""
import contextlib, io, json, runpy, sys
out = {}
for path in sys.argv[1:]:
    sys.argv = [path, "--help"]
    buf = io.StringIO()
    try:
        with contextlib.redirect_stdout(buf):
            runpy.run_path(path, run_name="__main__")
        out[path] = "returned without printing its usage"
    except SystemExit as exc:
        out[path] = "ok" if exc.code in (0, None) and "usage" in buf.getvalue() else \
            f"exit {exc.code!r}: {buf.getvalue()[-300:]}"
    except Exception as exc:  # noqa: BLE001 - reported per script
        out[path] = f"{type(exc).__name__}: {exc}"
print(json.dumps(out))
"""


def _parses_arguments(script):
    return "ArgumentParser" in script.read_text()


@pytest.fixture(scope="module")
def help_outcomes():
    # a script that does not parse its arguments would run for real on --help: not run here
    r = subprocess.run([sys.executable, "-c", _HELP_ALL,
                        *(str(p) for p in SCRIPTS if _parses_arguments(p))],
                       capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_there_are_scripts():
    assert len(SCRIPTS) >= 20


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_script_answers_help(script, help_outcomes):
    if not _parses_arguments(script):
        pytest.fail(f"{script.name} does not parse its arguments: --help would run it")
    assert help_outcomes[str(script)] == "ok"


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_script_does_not_edit_sys_path(script):
    assert "sys.path" not in script.read_text()


def _docstrings():
    return {p.name: ast.get_docstring(ast.parse(p.read_text())) or "" for p in SCRIPTS}


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_script_has_a_docstring(script):
    assert _docstrings()[script.name].strip()


@pytest.mark.parametrize("data", sorted(p.name for p in (ROOT / "data").glob("*.json")))
def test_every_data_file_is_named_by_the_script_that_remakes_it(data):
    named = [s for s, doc in _docstrings().items() if f"data/{data}" in doc]
    assert named, f"no script docstring names data/{data}"
