"""What the command line and the reports share for output: JSON conversion, progress bars and
the ``--merge`` of the study scripts (new rows replace the stored ones of the same key)."""

from __future__ import annotations

import math
import sys

import numpy as np

__all__ = ["to_jsonable", "settings_record", "progress_bar", "merge_rows", "command_history",
           "history"]


def to_jsonable(obj):
    """Convert numpy scalars/arrays (and non-finite floats) into plain JSON values."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return to_jsonable(obj.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None if math.isnan(obj) else ("inf" if obj > 0 else "-inf")
    return obj


def settings_record(settings) -> dict:
    """A study's settings as its result records them: tuple values as lists, the rest as
    given (a shallow copy)."""
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in settings.items()}


def merge_rows(old_rows, new_rows, key):
    """The stored rows whose ``key(row)`` is not among the new rows', then the new rows."""
    new = {key(r) for r in new_rows}
    return [r for r in old_rows if key(r) not in new] + list(new_rows)


def history(old, new):
    """A merged file's record of its runs: the stored entry (one, or a list of them), then
    ``new`` (for commands, settings dictionaries, ...)."""
    return [*(old if isinstance(old, list) else [old]), new]


def command_history(old_command, command):
    """The commands that made a merged file: the stored one (a string or a list), then this."""
    return history(old_command, command)


def progress_bar(desc):
    """A tqdm-backed ``progress(done, total)`` callback on stderr, created on its first call."""
    from tqdm import tqdm

    state = {}

    def cb(done, total):
        if "bar" not in state:
            state["bar"] = tqdm(total=total, desc=desc, file=sys.stderr, leave=False)
        state["bar"].n = done
        state["bar"].refresh()
        if done >= total:
            state["bar"].close()

    return cb
