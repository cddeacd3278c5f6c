"""What a stored study file records about the run that made it, without machine paths.

A data file names the command that remakes it and the machine it ran on, never the folders of
one machine: a path inside the repository is written relative to the repository's root, a
relative path as it was given, and an absolute path outside the repository as
``<outside the repository>/NAME`` (its last component only).
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

__all__ = ["OUTSIDE", "portable_path", "portable_settings", "command_line", "write_json"]

#: what stands for the folders of an absolute path outside the repository
OUTSIDE = "<outside the repository>"


def portable_path(path, root):
    """``path`` as a data file may record it.

    Parameters
    ----------
    path : str, os.PathLike or None
    root : str or os.PathLike
        The repository's root.

    Returns
    -------
    str or None
        A relative path as given; an absolute path under ``root`` relative to it; any other
        absolute path as ``OUTSIDE/<last component>``; ``None`` for ``None``.
    """
    if path is None:
        return None
    p = Path(path)
    if not p.is_absolute():
        return os.fspath(path)
    try:
        return p.resolve().relative_to(Path(root).resolve()).as_posix()
    except ValueError:
        return f"{OUTSIDE}/{p.name}"


def portable_settings(settings, root):
    """A copy of ``settings`` (a dict, e.g. ``vars(args)``) whose absolute-path strings are
    written by :func:`portable_path`; the other values are kept as they are."""
    return {k: (portable_path(v, root) if isinstance(v, str) and os.path.isabs(v) else v)
            for k, v in settings.items()}


def _portable_arg(arg, root):
    if arg.startswith("--") and "=" in arg:
        name, value = arg.split("=", 1)
        return f"{name}={_portable_arg(value, root)}"
    return portable_path(arg, root) if os.path.isabs(arg) else arg


def command_line(script, argv, root):
    """``python SCRIPT ARG...``: the command that remade a file, its paths made portable.

    Parameters
    ----------
    script : str
        The script, relative to the repository's root (``scripts/full_cainf.py``).
    argv : list of str or None
        The arguments (``None``: ``sys.argv[1:]``).
    root : str or os.PathLike
        The repository's root.
    """
    args = sys.argv[1:] if argv is None else list(argv)
    return " ".join(["python", script, *(_portable_arg(a, root) for a in args)])


def write_json(path, obj, **dump_kw):
    """Write ``obj`` as JSON to ``path`` (its folder made when missing).

    Parameters
    ----------
    path : str or os.PathLike
    obj : object
        JSON-serialisable (see :func:`validation.engine.output.to_jsonable`).
    **dump_kw
        Passed to :func:`json.dump` (default ``indent=1``).
    """
    folder = os.path.dirname(os.fspath(path))
    if folder:
        os.makedirs(folder, exist_ok=True)
    with open(path, "w") as fh:
        json.dump(obj, fh, **({"indent": 1} | dump_kw))
