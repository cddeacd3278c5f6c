"""Task dependencies derived from the imports (validation.engine.deps): editing any module a task
uses changes its store key and its result is recomputed; editing anything else does not.

A small project of three packages is written to a temporary folder and edited on disk for real;
on the real project, every project line a cheap task executes (traced) lies in its derived
sources, and every project function an expensive task names (followed through the live objects)
lives in one of its derived modules."""

import importlib
import sys
import textwrap
import types
from pathlib import Path

import pytest

from validation.engine.deps import derive_dependencies
from validation.engine.store import ResultStore, clear_code_version_cache
from validation.engine.sweep import Sweeper, Task

ROOT = Path(__file__).resolve().parents[1]

#: the fake project: alpha.tasks.task uses alpha.helpers (relative import), beta.core (imported
#: inside the function) and beta.consts (relative import of beta.core); gamma is unrelated.
FILES = {
    "alpha/__init__.py": '"""Package alpha."""\n',
    "alpha/tasks.py": '''\
        """The catalogue of alpha."""

        import math

        from .helpers import scale

        __all__ = ["task", "unrelated"]

        OFFSET = 1.0


        def _inner(x):
            return scale(x) + OFFSET


        def task(x):
            from beta.core import kernel

            table = float((Path(__file__).parent / "data" / "table.txt").read_text())
            return kernel(_inner(x)) + table + math.floor(0.5)


        def unrelated(x):
            from gamma.other import thing

            return thing(x)


        def chained(x):
            import gamma

            return gamma.tool.twice(x)  # a submodule reached as an attribute


        def dotted(x):
            import beta.consts

            return beta.consts.FACTOR * x


        def via_package(x):
            import beta

            return beta.cli() + x  # a function of the package itself


        from pathlib import Path  # noqa: E402  (a late import the task needs)

        task.sweep_data = ("alpha/data/table.txt",)
        ''',
    "alpha/helpers.py": "def scale(x):\n    return 2.0 * x\n",
    "alpha/data/table.txt": "100.0\n",
    "beta/__init__.py": '''\
        """Package beta: its function-local import runs only when cli() is called."""


        def cli():
            from gamma.cli import main

            return main()
        ''',
    "beta/core.py": "from .consts import FACTOR\n\n\ndef kernel(y):\n    return FACTOR * y\n",
    "beta/consts.py": "FACTOR = 3.0\n",
    "gamma/__init__.py": "",
    "gamma/other.py": "def thing(x):\n    return -x\n",
    "gamma/cli.py": "def main():\n    return 0\n",
    "gamma/tool.py": "def twice(x):\n    return 2 * x\n",
}
PACKAGES = ("alpha", "beta", "gamma")


@pytest.fixture()
def project(tmp_path, monkeypatch):
    """The fake project on ``sys.path`` (removed again, with its modules, afterwards)."""
    root = tmp_path / "proj"
    for name, text in FILES.items():
        f = root / name
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(textwrap.dedent(text))
    monkeypatch.setattr(sys, "dont_write_bytecode", True)  # an edit is never hidden by a .pyc
    monkeypatch.syspath_prepend(str(root))
    _forget_modules()
    clear_code_version_cache()
    yield root
    _forget_modules()
    clear_code_version_cache()


def _forget_modules():
    for m in [m for m in sys.modules if m.partition(".")[0] in PACKAGES]:
        del sys.modules[m]
    importlib.invalidate_caches()


def _task():
    """The task function, imported afresh (after an edit)."""
    _forget_modules()
    clear_code_version_cache()
    return importlib.import_module("alpha.tasks").task


def _key(x=1.0):
    return Task(_task(), {"x": x}).key()


def _edit(root, name, old, new):
    f = root / name
    text = f.read_text()
    assert old in text, (name, old)
    f.write_text(text.replace(old, new, 1))


def test_derived_modules(project):
    dep = derive_dependencies(_task())
    assert dep.modules == ("alpha", "alpha.helpers", "alpha.tasks", "beta", "beta.consts",
                           "beta.core")
    assert dep.root == project.resolve()
    assert set(dep.parts) == {"alpha.tasks"}  # the catalogue is hashed by statement
    src = (project / "alpha/tasks.py").read_text().splitlines()
    hashed = {src[i - 1] for first, last in dep.parts["alpha.tasks"]
              for i in range(first, last + 1)}
    for line in ("def task(x):", "def _inner(x):", "OFFSET = 1.0", "import math",
                 "from .helpers import scale", "from pathlib import Path  # noqa: E402  (a "
                 "late import the task needs)"):
        assert line in hashed, line
    for line in ("def unrelated(x):", '__all__ = ["task", "unrelated"]',
                 'task.sweep_data = ("alpha/data/table.txt",)', '"""The catalogue of alpha."""'):
        assert line not in hashed, line
    t = Task(_task(), {"x": 1.0})
    assert t.dependencies() == dep.modules + ("alpha/data/table.txt",)


@pytest.mark.parametrize("name, old, new", [
    ("alpha/helpers.py", "2.0 * x", "2.5 * x"),  # relative import at module level
    ("beta/core.py", "FACTOR * y", "FACTOR * y + 0.0"),  # imported inside the task
    ("beta/consts.py", "3.0", "4.0"),  # reached by a relative import of beta.core
    ("beta/__init__.py", '"""Package beta', '"""The package beta'),  # a parent package
    ("alpha/__init__.py", '"""Package alpha', '"""The package alpha'),
    ("alpha/tasks.py", "OFFSET = 1.0", "OFFSET = 1.5"),  # a constant the task reaches
    ("alpha/tasks.py", "return scale(x) + OFFSET", "return scale(x) + OFFSET + 0.0"),
    ("alpha/tasks.py", "+ math.floor(0.5)", "+ math.floor(0.25)"),  # the task itself
    ("alpha/tasks.py", "import math\n", "import math as math\n"),  # an import it uses
    ("alpha/data/table.txt", "100.0", "200.0"),  # a declared data file
])
def test_edit_of_a_used_source_changes_the_key(project, name, old, new):
    before = _key()
    _edit(project, name, old, new)
    assert _key() != before
    _edit(project, name, new, old)  # back as it was: the same key again
    assert _key() == before


@pytest.mark.parametrize("name, old, new", [
    ("gamma/other.py", "return -x", "return -2 * x"),  # used by another task only
    ("gamma/cli.py", "return 0", "return 1"),  # imported inside a parent's function body
    ("alpha/tasks.py", "return thing(x)", "return thing(x) + 1"),  # an unrelated task
    ("alpha/tasks.py", '"unrelated"]', '"unrelated", "new_task"]\n\n\ndef new_task(x):\n'
                                        '    return x'),  # a new task in the catalogue
    ("alpha/tasks.py", '"""The catalogue of alpha."""', '"""The catalogue."""'),
    ("alpha/tasks.py", '"alpha/data/table.txt",)', '"alpha/data/table.txt", )'),
])
def test_edit_of_anything_else_keeps_the_key(project, name, old, new):
    before = _key()
    _edit(project, name, old, new)
    assert _key() == before


def test_submodule_reached_as_an_attribute(project):
    """``import gamma`` then ``gamma.tool.twice``: gamma.tool is a dependency, gamma.other not."""
    _task()
    chained = sys.modules["alpha.tasks"].chained
    assert derive_dependencies(chained).modules == ("alpha", "alpha.tasks", "gamma",
                                                    "gamma.tool")
    before = Task(chained, {"x": 1.0}).key()
    _edit(project, "gamma/other.py", "return -x", "return -2 * x")
    clear_code_version_cache()
    assert Task(chained, {"x": 1.0}).key() == before
    _edit(project, "gamma/tool.py", "2 * x", "2.0 * x")
    clear_code_version_cache()
    assert Task(chained, {"x": 1.0}).key() != before


def test_parent_package_runs_but_its_functions_only_when_named(project):
    """``import beta.consts``: beta's module code runs, not the import inside beta.cli; naming
    ``beta.cli`` makes that import (gamma.cli) a dependency."""
    _task()
    tasks = sys.modules["alpha.tasks"]
    assert derive_dependencies(tasks.dotted).modules == ("alpha", "alpha.tasks", "beta",
                                                         "beta.consts")
    assert derive_dependencies(tasks.via_package).modules == ("alpha", "alpha.tasks", "beta",
                                                              "gamma", "gamma.cli")


def test_sweep_recomputes_after_an_edit(project):
    """End to end: the stored result is served until a used module changes, then recomputed."""
    store = ResultStore(project / "store")
    inputs = [{"x": 1.0}, {"x": 2.0}]

    def run():
        sw = Sweeper(store=store, serial=True, progress=False)
        return sw.map(_task(), inputs), sw.stats

    out, st = run()
    assert out == [3.0 * 3.0 + 100.0, 3.0 * 5.0 + 100.0] and st["computed"] == 2
    _edit(project, "gamma/other.py", "return -x", "return -3 * x")
    out2, st = run()
    assert out2 == out and st["cached"] == 2 and st["computed"] == 0
    _edit(project, "beta/consts.py", "3.0", "4.0")
    out3, st = run()
    assert out3 == [4.0 * 3.0 + 100.0, 4.0 * 5.0 + 100.0] and st["computed"] == 2
    assert len(store.keys()) == 4  # the first results stay, under their old keys
    prov = store.read(Task(_task(), inputs[0]).key())[1]
    assert prov["deps"] == list(Task(_task(), inputs[0]).dependencies())


def test_named_dependencies_still_override(project):
    """``fn.sweep_deps`` keys by the named sources only (the form kept during the migration)."""
    fn = _task()
    fn.sweep_deps = ("gamma",)
    named = Task(fn, {"x": 1.0})
    assert named.dependencies() == ("gamma",)
    before = named.key()
    _edit(project, "beta/consts.py", "3.0", "4.0")
    clear_code_version_cache()
    assert named.key() == before  # not a source it names
    _edit(project, "gamma/other.py", "return -x", "return -2 * x")
    clear_code_version_cache()
    assert named.key() != before
    assert Task(fn, {"x": 1.0}, deps=("beta",)).dependencies() == ("beta",)


def test_installed_packages_are_not_the_project():
    """A task of an installed distribution depends on that distribution's modules only."""
    dask = pytest.importorskip("dask")
    from dask import base

    dep = derive_dependencies(base.tokenize)
    assert Path(dask.__file__).resolve().parent.parent == dep.root
    assert base.tokenize.__module__ in dep.modules and len(dep.modules) > 3
    assert all(m.partition(".")[0] == "dask" for m in dep.modules), dep.modules


# ---------------------------------------------------------------------- the real project


def _traced(fn, **inputs):
    """``(result, {(file, first line)})`` of every project function called by ``fn(**inputs)``
    (the files below the repository, outside tests/)."""
    seen = set()
    tests = ROOT / "tests"

    def tracer(frame, event, arg):
        seen.add((frame.f_code.co_filename, frame.f_code.co_firstlineno))

    old = sys.gettrace()
    sys.settrace(tracer)
    try:
        out = fn(**inputs)
    finally:
        sys.settrace(old)
    calls = set()
    for f, line in seen:
        p = Path(f).resolve() if not f.startswith("<") else None
        if p is not None and p.is_relative_to(ROOT) and not p.is_relative_to(tests):
            calls.add((p, line))
    return out, calls


def _catalogue_task(module, name):
    """The task ``name``: from the catalogue (validation.tasks) once it is there, else from the
    study module that defines it today."""
    for m in ("validation.tasks", module):
        fn = getattr(importlib.import_module(m), name, None)
        if fn is not None:
            return fn
    raise AssertionError(f"no task {name!r} in validation.tasks or {module}")


CHEAP = [
    ("validation.tasks", "lambda_c_point", {"delta": 0.2, "ca": float("inf")}),
    ("validation.tasks", "lambda_c_point", {"delta": 0.1, "ca": 1.0, "coeffs": "corrected"}),
    ("validation.tasks", "phase_point", {"delta": 0.43, "ca": 1.0, "lam": 5.0,
                                         "t_transient": 10.0, "t_window": 5.0}),
    ("validation.studies.full", "full_tt_angle", {"delta": 0.1, "lam": 2.0, "ca": 1.0,
                                                  "degree": 4, "check": False}),
]


@pytest.mark.parametrize("module, name, inputs", CHEAP)
def test_every_executed_line_is_a_derived_source(module, name, inputs):
    """Trace a cheap run: every project function it calls is in the hashed sources (a whole
    module, or a hashed statement of the task's own module)."""
    fn = _catalogue_task(module, name)
    clear_code_version_cache()
    dep = derive_dependencies(fn)
    _, calls = _traced(fn, **inputs)
    assert calls, "the trace saw no project code"
    assert any(Path(fn.__code__.co_filename).resolve() == p for p, _ in calls)
    missing = sorted((str(p.relative_to(ROOT)), line) for p, line in calls
                     if not dep.covers(p, line))
    assert not missing, f"{dep.task} ran code outside its derived sources: {missing}"


def _project_function_modules(fn, root):
    """The modules of every project function or class ``fn`` names, followed through the live
    objects (globals, function-local imports and module attributes), transitively."""
    mods, seen, todo = set(), set(), [fn]

    def project_module(obj):
        m = sys.modules.get(getattr(obj, "__module__", None) or "")
        f = getattr(m, "__file__", None)
        return m if f and Path(f).resolve().is_relative_to(root) else None

    def codes(code):
        yield code
        for c in code.co_consts:
            if isinstance(c, types.CodeType):
                yield from codes(c)

    while todo:
        g = todo.pop()
        g = getattr(g, "py_func", g)  # a numba dispatcher: its Python function
        if id(g) in seen or not isinstance(g, (types.FunctionType, type)):
            continue
        seen.add(id(g))
        m = project_module(g)
        if m is None:
            continue
        mods.add(m.__name__)
        if isinstance(g, type):
            todo.extend(v for v in vars(g).values() if isinstance(v, types.FunctionType))
            continue
        names = {n for c in codes(g.__code__) for n in c.co_names}
        spaces = [g.__globals__] + [vars(sys.modules[n]) for n in names if n in sys.modules]
        spaces += [vars(v) for ns in list(spaces) for v in ns.values()
                   if isinstance(v, types.ModuleType)]
        for ns in spaces:
            todo.extend(ns[n] for n in names if n in ns)
    return mods


EXPENSIVE = [
    ("validation.studies.fig1", "full_evolution_point", "shape_tail"),
    ("validation.studies.full", "full_tt_angle", "shape_tail"),
    ("validation.tasks", "lambda_c_point", "lambda_c_ca"),
    ("validation.tasks", "phase_point", "classify"),
]


@pytest.mark.parametrize("module, name, helper", EXPENSIVE)
def test_every_named_project_function_is_a_derived_source(module, name, helper):
    """Statically (no run): the module of every project function the task names, followed
    through the live objects, is among the derived modules — e.g. the module of ``shape_tail``
    for the Fig. 1 evolution, which the hand-written list once omitted."""
    fn = _catalogue_task(module, name)
    clear_code_version_cache()
    dep = derive_dependencies(fn)
    mods = _project_function_modules(fn, ROOT)
    assert fn.__module__ in mods
    helper_modules = {m for m in mods if hasattr(sys.modules[m], helper)
                      and getattr(getattr(sys.modules[m], helper), "__module__", None) == m}
    assert helper_modules, f"{name} names no project function {helper!r}"
    assert helper_modules <= set(dep.modules)
    assert mods <= set(dep.modules), sorted(mods - set(dep.modules))
    # and the engine never counts itself or the tests as the task's code
    assert not any(m.startswith("tests") for m in dep.modules)


def test_cached_key_is_cheap():
    """Once derived, a task's key costs well under 0.1 ms (dictionary look-ups and one hash)."""
    import time

    from validation.engine.sweep import probe_task

    assert not hasattr(probe_task, "sweep_deps")  # the derived default is what is timed
    clear_code_version_cache()
    tasks = [Task(probe_task, {"x": 1e-3 * i, "seconds": 0.0}) for i in range(2000)]
    tasks[0].key()
    t0 = time.perf_counter()
    for t in tasks:
        t.key()
    per_task = (time.perf_counter() - t0) / len(tasks)
    assert per_task < 1e-4, f"{1e6 * per_task:.1f} us per key"
