"""What the command line and the reports share for output: JSON conversion and progress bars."""

from __future__ import annotations

import math
import sys

import numpy as np

__all__ = ["to_jsonable", "progress_bar"]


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
