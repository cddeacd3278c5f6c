"""The stored data files the pinned tests read, and the documents whose numbers they check.

:func:`load` reads a stored JSON file by name from the first folder of :data:`DATA_DIRS` that
has it (the meta-tests put a folder with modified copies in front). :func:`stated` says whether
a number, formatted as the documents print it, appears in the README or in ``docs/*.md``.
:func:`absolute_paths` lists the strings of a stored file that name a machine path.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

__all__ = ["ROOT", "DATA_DIRS", "DOC_FILES", "load", "data_files", "docs_text", "stated",
           "sci", "absolute_paths"]

ROOT = Path(__file__).resolve().parent.parent
#: where stored files are looked up, in order: measurements, then the package data
DATA_DIRS = [ROOT / "data", ROOT / "validation" / "data", ROOT / "reduced" / "data"]
#: the documents that state the headline numbers
DOC_FILES = ("README.md", "docs/*.md")
#: an absolute (or home-relative) path of at least two components at the start of a string or
#: after a blank, bracket, quote, '=', ':' or ','; "s/ε", "Re σ/κ̄" or "1/Ca" do not match
ABSOLUTE_PATH = re.compile(r"(?:^|[\s(\[\"'=:,])(~?/(?:[\w.+-]+/)+[\w.+-]*)")


def load(name: str) -> dict:
    """The stored JSON file ``name`` from the first folder of :data:`DATA_DIRS` that has it."""
    for folder in DATA_DIRS:
        path = Path(folder) / name
        if path.exists():
            with open(path, encoding="utf-8") as fh:
                return json.load(fh)
    raise FileNotFoundError(f"{name} is in none of {[str(d) for d in DATA_DIRS]}")


def data_files() -> list:
    """Every stored JSON file of :data:`DATA_DIRS`."""
    return sorted(p for folder in DATA_DIRS for p in Path(folder).glob("*.json"))


def docs_text() -> str:
    """The README and the documents under ``docs/``, one string."""
    paths = [p for pattern in DOC_FILES for p in sorted(ROOT.glob(pattern))]
    return "\n".join(p.read_text(encoding="utf-8") for p in paths)


def stated(text: str, docs: str | None = None) -> bool:
    """Whether ``text`` appears in the documents, ignoring case, with '-' also read as the
    minus sign '−' and blanks matched across line breaks."""
    docs = docs_text() if docs is None else docs
    flat = re.sub(r"\s+", " ", docs).lower()
    variants = {text, text.replace("-", "−")}
    return any(re.sub(r"\s+", " ", v).lower() in flat for v in variants)


def sci(x: float, digits: int = 1) -> str:
    """``x`` as the documents write it: 6.7e-3, not 6.7e-03."""
    mant, exp = f"{x:.{digits}e}".split("e")
    return f"{mant}e{int(exp)}"


def absolute_paths(obj, where="") -> list:
    """``(key path, path)`` for each string of a JSON value that names a machine path."""
    found = []
    if isinstance(obj, dict):
        for k, v in obj.items():
            found += absolute_paths(k, f"{where}/<key>") + absolute_paths(v, f"{where}/{k}")
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            found += absolute_paths(v, f"{where}[{i}]")
    elif isinstance(obj, str):
        found += [(where, m.group(1)) for m in ABSOLUTE_PATH.finditer(obj)]
    return found
