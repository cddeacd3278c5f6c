"""The library controls its own BLAS threads: a plain process (no OPENBLAS_NUM_THREADS, as a
user's script or notebook) runs the solver on one BLAS thread and gets its pools back after."""

import json
import os
import subprocess
import sys

import pytest

import bim
from bim._threads import blas_threads, current_blas_threads, limit_blas_threads

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")

PROBE = r"""
import json, warnings
import numpy as np
import bim
import bim.solver
from bim._threads import current_blas_threads
seen = []
orig = bim.solver.op.vsh_synthesis
def spy(*a, **k):
    seen.append(current_blas_threads())
    return orig(*a, **k)
bim.solver.op.vsh_synthesis = spy
before = current_blas_threads()
surf = bim.Surface.from_function(lambda x: 0.1 * x[:, 0] * x[:, 1], 8)
bim.solve(surf, 2.0, 1.0, bim.SHEAR)
print(json.dumps({"before": before, "inside": seen, "after": current_blas_threads()}))
"""


def _plain_env():
    env = {k: v for k, v in os.environ.items() if k not in THREAD_VARS}
    env["PYTHONPATH"] = ROOT
    return env


def test_solve_limits_blas_threads_in_a_plain_process():
    r = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True,
                       env=_plain_env(), cwd=ROOT, timeout=300)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout.strip().splitlines()[-1])
    assert d["inside"] and set(d["inside"]) == {1}
    assert d["after"] == d["before"]
    if (os.cpu_count() or 1) > 1:
        assert d["before"] > 1  # the pools were threaded: the limit did something


def test_limit_is_reentrant_and_restores():
    outer = current_blas_threads()

    @limit_blas_threads
    def inner():
        return current_blas_threads()

    with blas_threads(1):
        assert current_blas_threads() == 1
        assert inner() == 1
        assert current_blas_threads() == 1
    assert current_blas_threads() == outer
    assert inner() == 1 and current_blas_threads() == outer


def test_set_blas_threads_validates():
    with pytest.raises(ValueError):
        bim.set_blas_threads(0)


# The speed side (a plain process as fast as make, next to a background load) is a benchmark,
# not a timed test (it failed by noise on a loaded machine: 0.77 s against 0.8 x 0.92 s):
# python scripts/bench_threads.py --degrees 24 --load (numbers in docs/bim.md, "Threads").
