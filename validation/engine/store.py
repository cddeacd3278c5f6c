"""A result store on disk for sweeps: keyed by a task's full inputs and the version of its code.

Each entry is one file ``ROOT/<key[:2]>/<key>.res``:

- the magic line ``VVSTORE1``,
- one JSON header line: ``key``, ``sha256`` and ``nbytes`` of the payload, and the provenance
  (function, inputs, code version, timings, host, ...),
- the payload: the pickled result.

Entries are written atomically (a temporary file in the same folder, flushed, fsynced, then
``os.replace``), so a killed writer leaves either the old state or the whole new entry. A read
checks the magic, the key, the length and the checksum; an entry that fails any of them is
reported as corrupt, moved aside (``*.corrupt``) and never trusted.

The key (:func:`task_key`) is the SHA-256 of the canonical JSON of the function's qualified name,
its inputs and its code version, so an edit of the code a task runs changes its key and a stale
result is never served. The code version is ``"<package version>+<16 hex digits>"``, the digits
from a SHA-256 over

- by default (:func:`task_code_version`), the sources the task can run, derived from the imports
  (:func:`validation.engine.deps.derive_dependencies`: the task's own statements in its module,
  every project module they import, closed over those modules' imports), and the data files the
  task declares (``fn.sweep_data``);
- for a task that names its sources by hand (``fn.sweep_deps``, or ``Task(deps=...)``), the source
  files of those packages, modules and data files (:func:`code_version`), as before the
  derivation existed (the keys of such tasks are unchanged).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import pickle
import tempfile
from importlib import import_module
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from validation.engine import deps as _deps

__all__ = ["ResultStore", "StoreError", "code_version", "task_code_version", "task_key",
           "canonical_inputs", "package_version", "clear_code_version_cache", "MAGIC"]

MAGIC = b"VVSTORE1\n"
_DIST = "vesicle-verifier"
_CACHE: dict = {}
_TASK_CACHE: dict = {}


class StoreError(ValueError):
    """A store entry that cannot be trusted (truncated, wrong checksum, wrong key)."""


def package_version() -> str:
    """The installed version of the project (``0+unknown`` when it is not installed)."""
    try:
        return version(_DIST)
    except PackageNotFoundError:
        return "0+unknown"


def _source_files(dep: str) -> list[Path]:
    """The source files of ``dep``: a package (every ``*.py`` below it), a module, or a file."""
    p = Path(dep)
    if p.suffix and p.exists():  # a data file the task reads
        return [p.resolve()]
    mod = import_module(dep)
    f = Path(mod.__file__).resolve()
    if f.name == "__init__.py":
        return sorted(f.parent.rglob("*.py"))
    return [f]


def clear_code_version_cache():
    """Forget the cached source hashes and derivations (after editing sources in a running
    process)."""
    _CACHE.clear()
    _TASK_CACHE.clear()
    _deps.clear_cache()


def task_code_version(fn, inputs=None) -> str:
    """The code version of task ``fn`` from its derived dependencies and declared data files.

    Parameters
    ----------
    fn : callable
        A module-level function of an importable project module.
    inputs : dict, optional
        The task's inputs (only passed to a callable ``fn.sweep_data``).

    Returns
    -------
    str
        ``"<package version>+<hash>"``: the first 16 hex digits of the SHA-256 over
        :attr:`validation.engine.deps.Dependencies.digest` and the declared data files' names
        and contents (:func:`validation.engine.deps.data_digest`). Cached per process (call
        :func:`clear_code_version_cache` after editing a source or a data file).
    """
    data = _deps.data_files(fn, inputs)
    key = (fn.__module__, fn.__qualname__, data)
    hit = _TASK_CACHE.get(key)
    if hit is not None:
        return hit
    dep = _deps.derive_dependencies(fn)
    h = hashlib.sha256(f"sources {dep.digest}\n".encode())
    if data:
        h.update(f"data {_deps.data_digest(data, dep.root)[1]}\n".encode())
    version = f"{package_version()}+{h.hexdigest()[:16]}"
    _TASK_CACHE[key] = version
    return version


def code_version(deps) -> str:
    """``"<package version>+<hash>"`` of hand-named sources (``fn.sweep_deps``, ``Task(deps=)``).

    The form used before the dependencies were derived (:func:`task_code_version` is the
    default now); it gives the same value as then, so stored keys do not change until a task
    drops its list.

    Parameters
    ----------
    deps : sequence of str
        Package names (all their ``*.py`` files), module names, or paths of data files.

    Returns
    -------
    str
        The package version and the first 16 hex digits of the SHA-256 over the dependencies'
        file names and contents (cached per process: call :func:`clear_code_version_cache`
        after editing a source).
    """
    deps = tuple(sorted(set(deps)))
    if deps not in _CACHE:
        h = hashlib.sha256()
        for dep in deps:
            h.update(f"dep {dep}\n".encode())
            files = _source_files(dep)
            root = files[0].parent if files else Path(".")
            for f in files:
                h.update(f"{f.relative_to(root) if f.is_relative_to(root) else f.name}\n"
                         .encode())
                h.update(f.read_bytes())
        _CACHE[deps] = f"{package_version()}+{h.hexdigest()[:16]}"
    return _CACHE[deps]


def canonical_inputs(obj):
    """The inputs as plain JSON values (tuples as lists, numpy scalars as Python numbers).

    Raises
    ------
    TypeError
        For a value that has no canonical JSON form (a callable, an array of objects...): a
        task's inputs must be plain data, so that they can key the store.
    """
    import numpy as np

    if isinstance(obj, dict):
        return {str(k): canonical_inputs(v) for k, v in sorted(obj.items())}
    if isinstance(obj, (list, tuple)):
        return [canonical_inputs(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return canonical_inputs(obj.tolist())
    if isinstance(obj, np.generic):
        return canonical_inputs(obj.item())
    if isinstance(obj, bool) or obj is None or isinstance(obj, (int, str)):
        return obj
    if isinstance(obj, float):
        if math.isnan(obj):
            return "nan"
        if math.isinf(obj):
            return "inf" if obj > 0 else "-inf"
        return obj
    raise TypeError(f"task input {obj!r} ({type(obj).__name__}) is not plain data")


def task_key(fn_name: str, inputs: dict, code: str) -> str:
    """SHA-256 (hex) of the canonical JSON of (function, inputs, code version)."""
    blob = json.dumps({"fn": fn_name, "inputs": canonical_inputs(inputs), "code": code},
                      sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()


class ResultStore:
    """Results on disk under ``root``, one checksummed file per task key.

    Attributes
    ----------
    root : pathlib.Path
    corrupt : list of str
        Keys whose entries failed verification in this process (moved aside, recomputed).
    """

    def __init__(self, root):
        self.root = Path(root)
        self.corrupt = []
        self.last_error = None

    def path(self, key: str) -> Path:
        """The file of ``key``."""
        return self.root / key[:2] / f"{key}.res"

    def __contains__(self, key):
        return self.path(key).exists()

    def keys(self) -> list[str]:
        """Keys of every entry on disk (not verified)."""
        if not self.root.exists():
            return []
        return sorted(p.stem for p in self.root.glob("*/*.res"))

    def read(self, key: str):
        """``(value, provenance)`` of ``key``.

        Raises
        ------
        KeyError
            No entry.
        StoreError
            The entry is truncated, has the wrong checksum or belongs to another key.
        """
        p = self.path(key)
        try:
            raw = p.read_bytes()
        except FileNotFoundError:
            raise KeyError(key) from None
        if not raw.startswith(MAGIC):
            raise StoreError(f"{p}: not a store entry (bad magic)")
        nl = raw.find(b"\n", len(MAGIC))
        if nl < 0:
            raise StoreError(f"{p}: truncated header")
        try:
            head = json.loads(raw[len(MAGIC):nl])
        except ValueError as exc:
            raise StoreError(f"{p}: unreadable header ({exc})") from exc
        payload = raw[nl + 1:]
        if head.get("key") != key:
            raise StoreError(f"{p}: entry of key {head.get('key')!r}, expected {key!r}")
        if len(payload) != head.get("nbytes"):
            raise StoreError(f"{p}: payload of {len(payload)} bytes, header says "
                             f"{head.get('nbytes')} (truncated)")
        if hashlib.sha256(payload).hexdigest() != head.get("sha256"):
            raise StoreError(f"{p}: checksum mismatch")
        return pickle.loads(payload), head.get("provenance", {})

    def get(self, key: str):
        """``(True, value, provenance)`` for a sound entry, ``(False, None, None)`` otherwise.

        A corrupt entry is renamed ``*.corrupt`` (kept for inspection), recorded in
        :attr:`corrupt`, and reported as missing.
        """
        try:
            value, prov = self.read(key)
        except KeyError:
            return False, None, None
        except (StoreError, pickle.UnpicklingError, EOFError, AttributeError,
                ImportError) as exc:
            self.corrupt.append(key)
            p = self.path(key)
            try:
                os.replace(p, p.with_suffix(".corrupt"))
            except OSError:
                pass
            self.last_error = str(exc)
            return False, None, None
        return True, value, prov

    def put(self, key: str, value, provenance: dict | None = None) -> Path:
        """Write ``value`` under ``key`` atomically, with its checksum and provenance."""
        payload = pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL)
        head = {"key": key, "sha256": hashlib.sha256(payload).hexdigest(),
                "nbytes": len(payload), "provenance": canonical_provenance(provenance or {})}
        p = self.path(key)
        p.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{key[:8]}.", suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(MAGIC)
                fh.write(json.dumps(head, sort_keys=True).encode())
                fh.write(b"\n")
                fh.write(payload)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, p)
        except BaseException:
            try:
                os.unlink(tmp)
            except OSError:
                pass
            raise
        return p


def canonical_provenance(prov: dict) -> dict:
    """Provenance as JSON values (non-plain values as their ``repr``)."""
    try:
        return canonical_inputs(prov)
    except TypeError:
        return {k: (canonical_inputs(v) if _plain(v) else repr(v)) for k, v in prov.items()}


def _plain(v) -> bool:
    try:
        canonical_inputs(v)
    except TypeError:
        return False
    return True
