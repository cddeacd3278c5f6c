"""Which sources a sweep task's result depends on, derived statically from the imports.

A stored result may be reused only while the code that made it is unchanged. The code that can
run when a task ``fn(**inputs)`` runs is found here from the source text alone (:mod:`ast`; no
module is imported, nothing is executed), by :func:`derive_dependencies`:

1. **The task's own module**, at the granularity of its top-level statements: the statement that
   defines the task (its ``def`` with its decorators), then every top-level statement defining a
   name that an included statement mentions (functions, classes, constants, the imports that bind
   a name), transitively. Top-level statements that define no name (a bare call) are included
   too; the docstring, ``if __name__ == "__main__":`` blocks and the engine's own declarations
   (``fn.sweep_deps = ...``, ``fn.sweep_data = ...``) are not. Adding or editing an unrelated
   task in a catalogue module therefore leaves the other tasks' keys alone.
2. **Every project module those statements import**, by a module-level import, a
   ``from x import y`` or an import inside a function (relative imports resolved), and every
   module reached as an attribute of an imported module (``import a`` then ``a.b.f``: the
   submodule ``a.b``, or ``a`` itself when ``b`` is not a submodule). Such a module is *used*:
   its whole file is hashed and **every** import in it, inside functions included, is followed
   in turn, to closure. When a used module imports names from the task's own module, those
   names join item 1 (the whole file is hashed only when the module object itself is imported).
3. **The parent packages** of every module reached (``a/__init__.py`` and ``a/b/__init__.py``
   of ``a.b.c``), which run on import. A package that is only a parent is *imported*: its whole
   file is hashed, but only the imports its module-level code executes are followed (not those
   inside its function bodies, which run only when called, and then through a reference that
   item 2 follows). ``import a.b.c`` uses ``a.b.c``; ``a`` and ``a.b`` are its parents.

"Project" means the source tree of the task's top-level package: the folder holding it (its
siblings there are project packages too) — never a folder of installed packages
(``site-packages``), where the project is the distribution that installed the task's package.
Nothing is hard-coded: the engine knows no package by name.

Data files are not imports: a task declares the files it reads as ``fn.sweep_data`` (a tuple of
paths, or a callable of the task's inputs returning one; relative paths are relative to the
project root), and their contents are hashed with the sources.

The derivation is cached per process (:func:`clear_cache`, called by
:func:`validation.engine.store.clear_code_version_cache`, forgets it after an edit of a source
in a running process). What it cannot see: code reached only through dynamic imports
(``importlib.import_module`` of a computed name) or through objects handed in from outside the
task's imports. Tasks take plain-data inputs, so the second does not arise in a sweep.
"""

from __future__ import annotations

import ast
import hashlib
import site
import sys
import sysconfig
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

__all__ = ["Dependencies", "derive_dependencies", "project_root", "data_files", "data_digest",
           "clear_cache", "DATA_ATTRIBUTE", "ENGINE_ATTRIBUTES"]

#: The attribute of a task function that names the data files it reads.
DATA_ATTRIBUTE = "sweep_data"
#: Attributes that only talk to the engine: their assignments are not part of a task's code.
ENGINE_ATTRIBUTES = frozenset({"sweep_deps", "sweep_data"})

_INFO: dict = {}  # (module, path) -> _ModuleInfo
_DERIVED: dict = {}  # (module, qualname) -> Dependencies
_DATA: dict = {}  # (root, paths) -> (names, digest)


def clear_cache():
    """Forget every cached derivation, parse and data hash (after editing a file in-process)."""
    _INFO.clear()
    _DERIVED.clear()
    _DATA.clear()
    _site_dirs.cache_clear()
    _distribution_tops.cache_clear()


# ---------------------------------------------------------------------- the project


@lru_cache(maxsize=1)
def _site_dirs() -> frozenset:
    dirs = set(site.getsitepackages()) | {site.getusersitepackages()}
    dirs |= {sysconfig.get_paths()[k] for k in ("purelib", "platlib")}
    return frozenset(Path(d).resolve() for d in dirs if d)


@lru_cache(maxsize=64)
def _distribution_tops(top: str) -> frozenset | None:
    """The top-level names installed by the distribution(s) that installed ``top``."""
    from importlib.metadata import packages_distributions

    table = packages_distributions()
    dists = set(table.get(top, ()))
    if not dists:
        return frozenset({top})
    return frozenset(t for t, ds in table.items() if dists & set(ds))


def project_root(module_name: str) -> Path:
    """The folder holding the top-level package (or module) of ``module_name``.

    Raises
    ------
    ValueError
        For ``__main__`` or a module that has no source file (a task must be importable by
        name, so that workers can run it and its sources can be found).
    """
    top = module_name.partition(".")[0]
    mod = sys.modules.get(top)
    if top == "__main__" or mod is None:
        raise ValueError(f"cannot derive the dependencies of a task in {module_name!r}: a task "
                         "must be a function of an importable module (not __main__), or name "
                         "its sources with fn.sweep_deps")
    f = getattr(mod, "__file__", None)
    if f:
        f = Path(f).resolve()
        return f.parent.parent if f.name == "__init__.py" else f.parent
    paths = list(getattr(mod, "__path__", []))  # a namespace package
    if not paths:
        raise ValueError(f"{top!r} has no source file: cannot derive its dependencies")
    return Path(paths[0]).resolve().parent


class _Project:
    """Module names -> source files inside one source tree."""

    def __init__(self, root: Path, top: str):
        self.root = root
        self.tops = _distribution_tops(top) if root in _site_dirs() else None
        self._files: dict = {}

    def file(self, name: str) -> Path | None:
        """The source file of module ``name`` if it is a project module, else ``None``."""
        if name in self._files:
            return self._files[name]
        parts = name.split(".")
        f = None
        if all(p.isidentifier() for p in parts) and (self.tops is None
                                                     or parts[0] in self.tops):
            base = self.root.joinpath(*parts)
            if (base / "__init__.py").is_file():
                f = base / "__init__.py"
            elif base.with_suffix(".py").is_file():
                f = base.with_suffix(".py")
        self._files[name] = f
        return f


# ---------------------------------------------------------------------- one module's AST


@dataclass
class _Import:
    """One import: ``import target [as alias]`` (``names is None``) or ``from target import
    names`` (``names``: ``(name, alias)`` pairs)."""

    target: str
    names: tuple | None
    alias: str | None
    toplevel: bool  # executed by the module's own code (not inside a function body)

    def bindings(self):
        """``(bound name, module it may be)`` pairs."""
        if self.names is None:
            if self.alias:
                return [(self.alias, self.target)]
            head = self.target.partition(".")[0]
            return [(head, head)]
        return [(a or n, f"{self.target}.{n}") for n, a in self.names if n != "*"]


@dataclass
class _Stmt:
    """One top-level statement of a module."""

    span: tuple  # (first line, last line), decorators included
    defines: frozenset
    modifies: frozenset  # names whose attributes or items it assigns
    refs: frozenset  # every name it mentions
    imports: tuple  # _Import, nested ones included
    chains: frozenset  # dotted attribute chains ``a.b.c`` it mentions
    top_chains: frozenset  # those outside function bodies (run on import)
    kind: str  # "def" (defines names), "code" (defines none), "skip" (docstring, main, engine)


@dataclass
class _ModuleInfo:
    name: str
    path: Path
    source: bytes
    lines: list
    stmts: list


def _resolve_relative(module: str, is_pkg: bool, level: int, name: str | None) -> str:
    if level == 0:
        return name or ""
    base = module.split(".") if is_pkg else module.split(".")[:-1]
    if level > 1:
        base = base[:len(base) - (level - 1)]
    return ".".join(base + ([name] if name else []))


def _bound_names(node) -> set:
    """Names a (possibly compound) statement binds at module level."""
    out = set()
    stack = [node]
    while stack:
        n = stack.pop()
        if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            out.add(n.name)
            continue  # what it binds inside is local
        if isinstance(n, (ast.Import, ast.ImportFrom)):
            for a in n.names:
                if a.name != "*":
                    out.add(a.asname or a.name.partition(".")[0])
            continue
        if isinstance(n, ast.Name) and isinstance(n.ctx, (ast.Store, ast.Del)):
            out.add(n.id)
        if isinstance(n, ast.Lambda):
            continue
        stack.extend(ast.iter_child_nodes(n))
    return out


def _modified_names(node) -> set:
    """Base names of ``x.attr = ...`` / ``x[k] = ...`` targets of a statement."""
    targets = []
    if isinstance(node, ast.Assign):
        targets = node.targets
    elif isinstance(node, (ast.AugAssign, ast.AnnAssign)):
        targets = [node.target]
    out = set()
    for t in targets:
        if not isinstance(t, (ast.Attribute, ast.Subscript)):
            continue
        while isinstance(t, (ast.Attribute, ast.Subscript)):
            t = t.value
        if isinstance(t, ast.Name):
            out.add(t.id)
    return out


def _is_engine_declaration(node) -> bool:
    """``f.sweep_deps = ...`` (and chains of such targets): talks to the engine only."""
    return (isinstance(node, ast.Assign)
            and all(isinstance(t, ast.Attribute) and t.attr in ENGINE_ATTRIBUTES
                    for t in node.targets))


def _is_main_guard(node) -> bool:
    if not isinstance(node, ast.If):
        return False
    t = node.test
    return (isinstance(t, ast.Compare) and isinstance(t.left, ast.Name)
            and t.left.id == "__name__" and len(t.comparators) == 1
            and isinstance(t.comparators[0], ast.Constant)
            and t.comparators[0].value == "__main__")


def _body_only(node):
    """The children of ``node`` with whether module-level code runs them."""
    if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
        body = node.body if isinstance(node.body, list) else [node.body]
        for child in ast.iter_child_nodes(node):
            yield child, not any(child is b for b in body)
    else:
        for child in ast.iter_child_nodes(node):
            yield child, True


def _walk_imports(node, module, is_pkg, toplevel=True):
    """Every import inside ``node``, marked whether module-level code executes it."""
    out = []
    if isinstance(node, ast.Import):
        out.extend(_Import(a.name, None, a.asname, toplevel) for a in node.names)
    elif isinstance(node, ast.ImportFrom):
        target = _resolve_relative(module, is_pkg, node.level, node.module)
        out.append(_Import(target, tuple((a.name, a.asname) for a in node.names), None,
                           toplevel))
    for child, runs in _body_only(node):
        out.extend(_walk_imports(child, module, is_pkg, toplevel and runs))
    return out


def _chains(node, toplevel=True, out=None) -> tuple:
    """``(all, outside function bodies)``: the dotted chains ``a.b.c`` inside ``node``."""
    if out is None:
        out = (set(), set())
    if isinstance(node, ast.Attribute):
        parts = []
        v = node
        while isinstance(v, ast.Attribute):
            parts.append(v.attr)
            v = v.value
        if isinstance(v, ast.Name):
            chain = ".".join([v.id, *reversed(parts)])
            out[0].add(chain)
            if toplevel:
                out[1].add(chain)
    for child, runs in _body_only(node):
        _chains(child, toplevel and runs, out)
    return out


def _refs(node) -> set:
    out = set()
    for n in ast.walk(node):
        if isinstance(n, ast.Name):
            out.add(n.id)
        elif isinstance(n, (ast.Global, ast.Nonlocal)):
            out.update(n.names)
    return out


def _module_info(name: str, path: Path) -> _ModuleInfo:
    """The parsed top-level statements of one source file (cached per process)."""
    info = _INFO.get((name, path))
    if info is not None:
        return info
    source = path.read_bytes()
    tree = ast.parse(source, filename=str(path))
    is_pkg = path.name == "__init__.py"
    lines = source.decode("utf-8", errors="surrogateescape").splitlines(keepends=True)
    stmts = []
    for i, node in enumerate(tree.body):
        first = min([node.lineno] + [d.lineno for d in getattr(node, "decorator_list", [])])
        docstring = (i == 0 and isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant)
                     and isinstance(node.value.value, str))
        defines = frozenset(_bound_names(node))
        if docstring or _is_main_guard(node) or _is_engine_declaration(node):
            kind = "skip"
        else:
            kind = "def" if defines else "code"
        chains, top_chains = _chains(node)
        stmts.append(_Stmt(span=(first, node.end_lineno), defines=defines,
                           modifies=frozenset(_modified_names(node)),
                           refs=frozenset(_refs(node)),
                           imports=tuple(_walk_imports(node, name, is_pkg)),
                           chains=frozenset(chains), top_chains=frozenset(top_chains),
                           kind=kind))
    info = _ModuleInfo(name, path, source, lines, stmts)
    _INFO[(name, path)] = info
    return info


# ---------------------------------------------------------------------- the derivation


@dataclass(frozen=True)
class Dependencies:
    """The project sources a task's result depends on (see the module docstring).

    Attributes
    ----------
    task : str
        ``module.qualname`` of the task function.
    root : pathlib.Path
        The project's source tree.
    modules : tuple of str
        Every project module whose code can run when the task runs, sorted.
    files : tuple of pathlib.Path
        Their source files, in the same order.
    parts : dict
        ``module -> tuple of (first, last) line spans``: the modules hashed by statement (the
        task's own module, unless some other module imports it whole); the others are hashed
        whole.
    digest : str
        SHA-256 (hex) over each module's name and hashed source (the whole file, or the spans of
        ``parts`` in file order).
    """

    task: str
    root: Path
    modules: tuple
    files: tuple
    parts: dict
    digest: str

    def covers(self, filename, line=None) -> bool:
        """Whether the code at ``filename`` (line ``line``) is among the hashed sources.

        A module hashed whole covers every line; one hashed by statement (:attr:`parts`)
        covers the lines of its hashed statements only (and no line when ``line`` is None).
        """
        f = Path(filename).resolve()
        if f not in self.files:
            return False
        mod = self.modules[self.files.index(f)]
        if mod not in self.parts:
            return True
        return line is not None and any(a <= line <= b for a, b in self.parts[mod])


class _Closure:
    """The fixed point of items 1-3 of the module docstring."""

    def __init__(self, project: _Project, own: str):
        self.project = project
        self.own = own
        self.used: set = set()
        self.imported: set = set()
        self.own_names: set = set()
        self.own_whole = False
        self._queue: list = []

    # requests -------------------------------------------------------

    def _parents(self, name):
        parts = name.split(".")
        for k in range(1, len(parts)):
            self.request_imported(".".join(parts[:k]))

    def request_imported(self, name):
        if name == self.own:  # a package's own code runs on import: hash it whole
            self.request_used(name)
            return
        if name in self.imported or name in self.used or self.project.file(name) is None:
            return
        self.imported.add(name)
        self._parents(name)
        self._queue.append(("imported", name))

    def request_used(self, name):
        if name == self.own:
            if not self.own_whole:
                self.own_whole = True
                self._queue.append(("own", None))
            return
        if name in self.used or self.project.file(name) is None:
            return
        self.used.add(name)
        self.imported.discard(name)
        self._parents(name)
        self._queue.append(("used", name))

    def request_own_names(self, names):
        new = set(names) - self.own_names
        if new:
            self.own_names |= new
            self._queue.append(("own", None))

    def follow_import(self, imp: _Import):
        if imp.names is None:  # import a.b.c: a.b.c is used, a and a.b run (chains: a.f)
            self.request_used(imp.target)
            return
        names = [n for n, _ in imp.names]
        if imp.target == self.own and "*" not in names:
            self.request_own_names(names)
        else:
            self.request_used(imp.target)
        self._parents(imp.target)
        for n in names:
            if n != "*" and self.project.file(f"{imp.target}.{n}") is not None:
                self.request_used(f"{imp.target}.{n}")

    def follow_chains(self, info: _ModuleInfo, stmts, toplevel_only):
        """Modules reached as attributes of imported modules: ``a.b.f`` after ``import a``
        makes the submodule ``a.b`` used (or ``a`` itself when ``b`` is no submodule)."""
        aliases = {}
        for s in info.stmts:  # every binding of a module name in the file (over-approximated)
            for imp in s.imports:
                for bound, mod in imp.bindings():
                    if self.project.file(mod) is not None:
                        aliases.setdefault(bound, set()).add(mod)
        for s in stmts:
            for chain in (s.top_chains if toplevel_only else s.chains):
                head, *attrs = chain.split(".")
                for base in aliases.get(head, ()):
                    for a in attrs:
                        if self.project.file(f"{base}.{a}") is None:
                            break
                        base = f"{base}.{a}"
                    self.request_used(base)

    # processing -----------------------------------------------------

    def info(self, name):
        return _module_info(name, self.project.file(name))

    def own_statements(self, info):
        """The task module's statements reached from :attr:`own_names`, in file order."""
        want = set(self.own_names)
        chosen = [False] * len(info.stmts)
        changed = True
        while changed:
            changed = False
            for i, s in enumerate(info.stmts):
                if chosen[i] or s.kind == "skip":
                    continue
                if s.kind == "code" or s.defines & want or s.modifies & want:
                    chosen[i] = True
                    want |= s.refs
                    changed = True
        return [s for s, c in zip(info.stmts, chosen, strict=True) if c]

    def run(self):
        while self._queue:
            what, name = self._queue.pop()
            if what == "own":
                info = self.info(self.own)
                stmts = info.stmts if self.own_whole else self.own_statements(info)
            else:
                info = self.info(name)
                stmts = info.stmts
            imported_only = what == "imported"
            for s in stmts:
                for imp in s.imports:
                    if imp.toplevel or not imported_only:
                        self.follow_import(imp)
            self.follow_chains(info, stmts, imported_only)


def _hash_modules(closure: _Closure, modules):
    h = hashlib.sha256()
    files, parts = [], {}
    for name in modules:
        f = closure.project.file(name)
        files.append(f.resolve())
        info = _module_info(name, f)
        if name == closure.own and not closure.own_whole:
            parts[name] = tuple(s.span for s in closure.own_statements(info))
            h.update(f"module {name} statements\n".encode())
            for a, b in parts[name]:
                h.update("".join(info.lines[a - 1:b]).encode("utf-8", "surrogateescape"))
                h.update(b"\n")
        else:
            h.update(f"module {name} {len(info.source)}\n".encode())
            h.update(info.source)
    return tuple(files), parts, h.hexdigest()


def derive_dependencies(fn) -> Dependencies:
    """The project sources that can run when ``fn`` runs (cached per process).

    Parameters
    ----------
    fn : callable
        A function defined at module level in an importable project module.

    Returns
    -------
    Dependencies

    Raises
    ------
    ValueError
        For a function of ``__main__`` or of a module without a source file.
    """
    module, qualname = fn.__module__, fn.__qualname__
    key = (module, qualname)
    dep = _DERIVED.get(key)
    if dep is not None:
        return dep
    root = project_root(module)
    project = _Project(root, module.partition(".")[0])
    own_file = project.file(module)
    if own_file is None:
        raise ValueError(f"{module!r} (task {qualname!r}) has no source file under {root}")
    closure = _Closure(project, module)
    closure._parents(module)
    top = qualname.partition(".")[0]
    if any(top in s.defines for s in _module_info(module, own_file).stmts):
        closure.request_own_names({top})
    else:  # made by a factory we cannot follow by name: the whole module
        closure.request_used(module)
    closure.run()
    mods = set(closure.used) | set(closure.imported) | {module}
    modules = tuple(sorted(mods))
    files, parts, digest = _hash_modules(closure, modules)
    dep = Dependencies(task=f"{module}.{qualname}", root=root, modules=modules, files=files,
                       parts=parts, digest=digest)
    _DERIVED[key] = dep
    return dep


# ---------------------------------------------------------------------- data files


def data_files(fn, inputs=None) -> tuple:
    """The data files ``fn`` declares (``fn.sweep_data``: a tuple, or a callable of the inputs)."""
    d = getattr(fn, DATA_ATTRIBUTE, ())
    if callable(d):
        d = d(inputs if inputs is not None else {})
    if isinstance(d, (str, Path)):
        d = (d,)
    return tuple(str(p) for p in d)


def data_digest(paths, root) -> tuple:
    """``(names, digest)`` of data files: their names (relative to ``root`` when inside it) and
    a SHA-256 over names and contents (a folder: every file below it; a missing file hashes as
    missing, so that the task itself can say what is absent). Cached per process."""
    root = Path(root)
    key = (str(root), tuple(paths))
    hit = _DATA.get(key)
    if hit is not None:
        return hit
    h = hashlib.sha256()
    names = []
    for p in paths:
        f = Path(p)
        f = (f if f.is_absolute() else root / f).resolve()
        files = sorted(x for x in f.rglob("*") if x.is_file()) if f.is_dir() else [f]
        for x in files:
            name = str(x.relative_to(root)) if x.is_relative_to(root) else x.name
            names.append(name)
            h.update(f"data {name}\n".encode())
            h.update(x.read_bytes() if x.is_file() else b"<missing>")
    out = (tuple(names), h.hexdigest())
    _DATA[key] = out
    return out
