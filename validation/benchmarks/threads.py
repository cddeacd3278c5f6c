"""Speed of the full solver in plain processes: with and without OPENBLAS_NUM_THREADS=1.

Each case runs in a fresh process started without the thread variables (as a user's script or
notebook is), optionally next to a background load (one busy process per core minus one), and
reports the best of ``repeat`` timings of ``prepare + solve`` at each degree
(:data:`THREAD_MODES`):

- ``env=1``: OPENBLAS_NUM_THREADS=1 exported (what ``make`` does);
- ``library``: nothing exported, bim limits its own BLAS threads (the default);
- ``unlimited``: nothing exported and the library's limit switched off
  (``bim.set_blas_threads(None)``), i.e. the old behaviour outside make.

``scripts/bench_threads.py``; printed (numbers in docs/bim.md, "Threads"), nothing in data/.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

__all__ = ["THREAD_VARS", "THREAD_MODES", "run_case", "thread_timings", "thread_table"]

#: the variables removed from the children's environment
THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
#: the cases, in the order they run
THREAD_MODES = ("env=1", "library", "unlimited")

_CHILD = r"""
import json, sys, time, warnings
import bim
from bim._threads import current_blas_threads
from validation.bench import bench_shape
mode, degrees, repeat = sys.argv[1], [int(p) for p in sys.argv[2].split(",")], int(sys.argv[3])
if mode == "unlimited":
    bim.set_blas_threads(None)
f = bench_shape(0.2)
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    bim.solve(bim.Surface.from_function(f, 4), 5.0, 1.0, bim.SHEAR)  # JIT / cache warm-up
out = {"blas_threads_outside": current_blas_threads(), "seconds": {}}
for p in degrees:
    surf = bim.Surface.from_function(f, p)
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        bim.solve(surf, 5.0, 1.0, bim.SHEAR)
        best = min(best, time.perf_counter() - t)
    out["seconds"][p] = best
print(json.dumps(out))
"""


def run_case(mode, degrees, repeat):
    """One case in a fresh process (the installed package; no thread variables but, for
    ``env=1``, OPENBLAS_NUM_THREADS=1): ``blas_threads_outside`` and ``seconds`` per degree."""
    env = {k: v for k, v in os.environ.items() if k not in THREAD_VARS}
    if mode == "env=1":
        env["OPENBLAS_NUM_THREADS"] = "1"
    r = subprocess.run([sys.executable, "-c", _CHILD, mode, ",".join(map(str, degrees)),
                        str(repeat)], capture_output=True, text=True, env=env, check=True)
    return json.loads(r.stdout.strip().splitlines()[-1])


def thread_timings(degrees=(12, 16, 24), repeat=3, load=False) -> dict:
    """Every case of :data:`THREAD_MODES` (with ``load``: next to busy processes).

    Returns
    -------
    dict
        Per mode :func:`run_case`'s result, ``load`` and ``cpus``.
    """
    busy = []
    if load:
        n = max(1, (os.cpu_count() or 2) - 1)
        busy = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]
        time.sleep(0.5)
    try:
        res = {m: run_case(m, degrees, repeat) for m in THREAD_MODES}
    finally:
        for pr in busy:
            pr.kill()
            pr.wait()
    res["load"] = bool(load)
    res["cpus"] = os.cpu_count()
    return res


def thread_table(res, degrees) -> str:
    """The seconds of :func:`thread_timings` per degree and mode as a text table."""
    lines = [f"cpus {res['cpus']}, background load: {'yes' if res['load'] else 'no'}",
             "p    " + "  ".join(f"{m:>10s}" for m in THREAD_MODES)]
    for p in degrees:
        lines.append(f"{p:<4d} " + "  ".join(f"{res[m]['seconds'][str(p)]:10.3f}"
                                             for m in THREAD_MODES))
    return "\n".join(lines)
