"""Print the full solver's run time and ∂t f error against the degree p.

Usage: python scripts/bench_bim.py [p1 p2 ...]  (default 8 12 16 24 32)

OpenBLAS is limited to one thread unless OPENBLAS_NUM_THREADS is set: on the shared 2-core
machine its threaded small matrix products were 2-3x slower than single-threaded ones
(p = 32: 14.9 s vs 5.7 s wall at load ≈ 3.5); the numba kernels still use both cores.
"""

import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # must precede the numpy import

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from validation.bench import run_bench  # noqa: E402


def main(argv):
    degrees = tuple(int(a) for a in argv) or (8, 12, 16, 24, 32)
    res = run_bench(degrees=degrees)
    print(f"machine: {res['machine']['cpus']} cpus, {res['machine']['platform']}")
    print(f"case: {res['case']}, reference p = {res['reference_degree']}")
    print(f"{'p':>4} {'seconds':>9} {'assembly':>9} {'gmres':>7} {'iters':>5} {'error':>9}")
    for r in res["rows"]:
        print(f"{r['degree']:4d} {r['seconds']:9.3f} {r['assembly']:9.3f} {r['gmres']:7.3f} "
              f"{r['iterations']:5d} {r['error']:9.2e}")


if __name__ == "__main__":
    main(sys.argv[1:])
