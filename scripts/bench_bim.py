"""Print the full solver's run time and ∂t f error against the degree p.

Usage::

    python scripts/bench_bim.py [p1 p2 ...]        # default 8 12 16 24 32
    python scripts/bench_bim.py --solvers [p ...]  # dense LU vs GMRES, 4 right-hand sides

Writes data/bim_bench.json (or data/bim_solvers.json) with the machine and load, and
out/bench.png (work-precision plot). OpenBLAS is limited to one thread unless
OPENBLAS_NUM_THREADS is set: on the shared 2-core machine its threaded small matrix
products were 2-3x slower than single-threaded ones (p = 32: 14.9 s vs 5.7 s wall at
load ≈ 3.5).
"""

import json
import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # must precede the numpy import

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from validation.bench import compare_solvers, plot_bench, run_bench  # noqa: E402


def _dump(res, name):
    path = os.path.join(ROOT, "data", name)
    res = dict(res, script="scripts/bench_bim.py")
    with open(path, "w") as fh:
        json.dump(res, fh, indent=1, default=float)
    print(f"wrote {path}")


def main(argv):
    solvers = "--solvers" in argv
    argv = [a for a in argv if a != "--solvers"]
    if solvers:
        degrees = tuple(int(a) for a in argv) or (8, 10, 12, 14, 16, 20, 24)
        res = compare_solvers(degrees=degrees)
        print(f"machine: {res['machine']['cpus']} cpus, load {res['machine']['load_average']}")
        print(f"{'p':>4} {'method':>7} {'prepare':>8} {'first':>8} {'next':>8} {'total':>8}")
        for r in res["rows"]:
            print(f"{r['degree']:4d} {r['method']:>7} {r['prepare']:8.3f} {r['first']:8.3f} "
                  f"{r['next']:8.4f} {r['total']:8.3f}")
        _dump(res, "bim_solvers.json")
        return
    degrees = tuple(int(a) for a in argv) or (8, 12, 16, 24, 32)
    res = run_bench(degrees=degrees)
    print(f"machine: {res['machine']['cpus']} cpus, {res['machine']['platform']}, "
          f"load {res['machine']['load_average']}")
    print(f"case: {res['case']}, reference p = {res['reference_degree']}")
    print(f"{'p':>4} {'seconds':>9} {'assembly':>9} {'solve':>7} {'method':>7} {'iters':>5} "
          f"{'error':>9}")
    for r in res["rows"]:
        print(f"{r['degree']:4d} {r['seconds']:9.3f} {r['assembly']:9.3f} {r['solve']:7.3f} "
              f"{r['method']:>7} {r['iterations']:5d} {r['error']:9.2e}")
    _dump(res, "bim_bench.json")
    print("wrote", plot_bench(res, os.path.join(ROOT, "out", "bench.png")))


if __name__ == "__main__":
    main(sys.argv[1:])
