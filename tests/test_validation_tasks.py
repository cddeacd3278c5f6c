"""The task catalogue (validation.tasks.TASKS): every task the project maps is in it, none names
its dependencies by hand, and the derived dependencies hold what each task runs and reads."""

import ast
import importlib
import os
from pathlib import Path

import pytest

from validation.engine.deps import data_files, derive_dependencies
from validation.tasks import TASKS

ROOT = Path(__file__).resolve().parent.parent
#: the engine's own physics-free task (validation.engine.sweep.probe_task), for its benchmarks
ENGINE_TASKS = {"probe_task"}


def _mapped_task_names():
    """``(file, name)`` of every function handed to a sweep: ``x.map(fn, ...)`` and the studies'
    ``_map(sweeper, fn, ...)``, in validation/ and scripts/ (a plain name; a variable of the
    mapping helpers themselves, ``fn``, is skipped)."""
    out = []
    for folder in ("validation", "scripts"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            tree = ast.parse(path.read_text())
            for node in ast.walk(tree):
                if not isinstance(node, ast.Call):
                    continue
                f = node.func
                if isinstance(f, ast.Attribute) and f.attr == "map" and node.args:
                    arg = node.args[0]
                elif isinstance(f, ast.Name) and f.id == "_map" and len(node.args) > 1:
                    arg = node.args[1]
                else:
                    continue
                skip = {"fn", "func", "task"} | ENGINE_TASKS
                if isinstance(arg, ast.Name) and arg.id not in skip:
                    out.append((str(path.relative_to(ROOT)), arg.id))
    return out


def test_every_mapped_function_is_a_catalogued_task():
    found = _mapped_task_names()
    assert found, "the scan found no sweep"
    missing = sorted({(f, n) for f, n in found if n not in TASKS})
    assert not missing, missing


@pytest.mark.parametrize("name", sorted(TASKS))
def test_task_is_importable_by_name_and_names_no_dependencies(name):
    fn = TASKS[name]
    assert getattr(importlib.import_module(fn.__module__), fn.__qualname__) is fn
    assert not hasattr(fn, "sweep_deps"), f"{name} keeps a hand-written dependency list"
    dep = derive_dependencies(fn)
    assert fn.__module__ in dep.modules


def test_the_fig1_evolution_depends_on_the_shape_module():
    """The drift the hand-written lists had: the Fig. 1 tasks call shape_tail, whose module their
    list omitted, so an edit there would have reused stale results."""
    for name in ("full_evolution_point", "block_check", "full_lambda_c_kappa", "full_tt_angle"):
        mods = derive_dependencies(TASKS[name]).modules
        assert "validation.studies.shape" in mods, name
        assert "bim" in mods or any(m.startswith("bim.") for m in mods), name


def test_reduced_tasks_do_not_depend_on_the_full_solver():
    for name in ("lambda_c_point", "phase_border", "phase_point", "reduced_tt_angle"):
        mods = derive_dependencies(TASKS[name]).modules
        assert not any(m == "bim" or m.startswith("bim.") for m in mods), (name, mods)


def test_the_corrected_set_declares_the_coefficient_reference():
    from validation.bridge.reference import REFERENCE_FILE

    fn = TASKS["lambda_c_point"]
    assert data_files(fn, {"delta": 0.1, "ca": 1.0, "coeffs": "paper"}) == ()
    got = data_files(fn, {"delta": 0.1, "ca": 1.0, "coeffs": "corrected"})
    assert [os.path.realpath(p) for p in got] == [os.path.realpath(REFERENCE_FILE)]
    assert "validation.bridge.reference" in derive_dependencies(fn).modules
