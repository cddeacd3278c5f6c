"""The solver's own control of BLAS threads.

The solver's hot loops are its own numba kernels; what it hands to BLAS are many small dense
products and factorisations, which threaded OpenBLAS runs 2-3x slower on a couple of shared cores
than one thread does (docs/bim.md, "Threads"). A user's script or notebook does not export
``OPENBLAS_NUM_THREADS=1`` the way ``make`` does, so the public entry points limit the BLAS pools
themselves while they run, with :mod:`threadpoolctl`, and restore them on return.

:data:`BLAS_THREADS` is the limit (``None``: leave the pools alone). Nested calls (``solve``
calling ``prepare``) enter the limit once.

The decorator adds a frame between a decorated function and its caller. So that a warning the
function raises with ``stacklevel=2`` still names the caller's line (and a filter on the
caller's module sees it), the warnings raised inside a call are collected and re-issued on
return: those attributed to the wrapper are re-issued at the caller, the others at their
original location. (In threads other than the main one they are left as raised, since
:func:`warnings.catch_warnings` is not thread-safe.)
"""

from __future__ import annotations

import functools
import sys
import threading
import warnings

__all__ = ["BLAS_THREADS", "blas_threads", "set_blas_threads", "limit_blas_threads",
           "current_blas_threads"]

#: BLAS threads used inside the decorated entry points (``None``: do not touch the pools).
BLAS_THREADS: int | None = 1

_state = threading.local()
_controller = {"obj": None}


def set_blas_threads(n: int | None) -> None:
    """Set :data:`BLAS_THREADS` (``None``: let the decorated entry points leave BLAS alone)."""
    global BLAS_THREADS
    if n is not None and int(n) < 1:
        raise ValueError(f"BLAS threads must be >= 1 or None, got {n}")
    BLAS_THREADS = None if n is None else int(n)


def _get_controller():
    from threadpoolctl import ThreadpoolController

    ctl = _controller["obj"]
    if ctl is None:
        ctl = ThreadpoolController()
        _controller["obj"] = ctl
    return ctl


def current_blas_threads() -> int | None:
    """Largest thread count among the loaded BLAS pools (None when no BLAS is loaded)."""
    from threadpoolctl import threadpool_info

    n = [d["num_threads"] for d in threadpool_info() if d.get("user_api") == "blas"]
    return max(n) if n else None


def blas_threads(n: int | None = None):
    """Context manager limiting the BLAS pools to ``n`` threads (default :data:`BLAS_THREADS`).

    Re-entrant: inside an active limit it does nothing. Example::

        with bim.blas_threads(1):
            ...  # numpy / scipy BLAS on one thread here
    """
    return _BlasLimit(n)


class _BlasLimit:

    def __init__(self, n: int | None = None):
        self.n = BLAS_THREADS if n is None else int(n)
        self._ctx = None

    def __enter__(self):
        depth = getattr(_state, "depth", 0)
        _state.depth = depth + 1
        if depth == 0 and self.n is not None:
            self._ctx = _get_controller().limit(limits=self.n, user_api="blas")
            self._ctx.__enter__()
        return self

    def __exit__(self, *exc):
        _state.depth -= 1
        if self._ctx is not None:
            ctx, self._ctx = self._ctx, None
            ctx.__exit__(*exc)
        return False


def _module_name(filename):
    """Name of the loaded module whose file is ``filename`` (what ``warnings.warn`` uses)."""
    for name, mod in list(sys.modules.items()):
        if getattr(mod, "__file__", None) == filename:
            return name
    return filename[:-3] if filename.endswith(".py") else filename


def _reissue(caught):
    """Re-issue collected warnings: at the decorated function's caller or where they arose."""
    for w in caught:
        if w.filename == __file__:  # raised with stacklevel=2 by the decorated function
            warnings.warn(w.message, w.category, stacklevel=3)
        else:
            name = _module_name(w.filename)
            mod = sys.modules.get(name)
            registry = (mod.__dict__.setdefault("__warningregistry__", {})
                        if mod is not None else None)
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno, module=name,
                                   registry=registry)


def limit_blas_threads(func):
    """Decorator: run ``func`` inside :class:`blas_threads` (the module's :data:`BLAS_THREADS`).

    Warnings raised inside are re-issued on return so that they keep pointing at the caller
    (see the module docstring).
    """

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        if getattr(_state, "depth", 0) > 0 or threading.current_thread() is not \
                threading.main_thread():
            with blas_threads(BLAS_THREADS):
                return func(*args, **kwargs)
        caught = []
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                with blas_threads(BLAS_THREADS):
                    return func(*args, **kwargs)
        finally:
            _reissue(caught)

    return wrapper
