"""Speed of the full solver in plain processes: with and without OPENBLAS_NUM_THREADS=1.

Each case runs in a fresh process started without the thread variables (as a user's script or
notebook is), optionally next to a background load (one busy process per core minus one), and
reports the best of ``--repeat`` timings of ``prepare + solve`` at each degree:

- ``env=1``: OPENBLAS_NUM_THREADS=1 exported (what ``make`` does);
- ``library``: nothing exported, bim limits its own BLAS threads (the default);
- ``unlimited``: nothing exported and the library's limit switched off
  (``bim.set_blas_threads(None)``), i.e. the old behaviour outside make.

Usage: ``python scripts/bench_threads.py [--degrees 12 16 24] [--load] [--json]``.
"""

import argparse
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")

CHILD = r"""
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
    env = {k: v for k, v in os.environ.items() if k not in THREAD_VARS}
    env["PYTHONPATH"] = ROOT
    if mode == "env=1":
        env["OPENBLAS_NUM_THREADS"] = "1"
    r = subprocess.run([sys.executable, "-c", CHILD, mode, ",".join(map(str, degrees)),
                        str(repeat)], capture_output=True, text=True, env=env, check=True)
    return json.loads(r.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--degrees", type=int, nargs="+", default=[12, 16, 24])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--load", action="store_true", help="a busy process on all cores but one")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    load = []
    if args.load:
        n = max(1, (os.cpu_count() or 2) - 1)
        load = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]
        time.sleep(0.5)
    try:
        res = {m: run_case(m, args.degrees, args.repeat) for m in ("env=1", "library",
                                                                   "unlimited")}
    finally:
        for pr in load:
            pr.kill()
            pr.wait()
    res["load"] = bool(args.load)
    res["cpus"] = os.cpu_count()
    if args.json:
        print(json.dumps(res, indent=1))
        return
    print(f"cpus {res['cpus']}, background load: {'yes' if args.load else 'no'}")
    print("p    " + "  ".join(f"{m:>10s}" for m in ("env=1", "library", "unlimited")))
    for p in args.degrees:
        print(f"{p:<4d} " + "  ".join(f"{res[m]['seconds'][str(p)]:10.3f}"
                                      for m in ("env=1", "library", "unlimited")))


if __name__ == "__main__":
    main()
