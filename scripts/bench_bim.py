"""Print the full solver's run time and ∂t f error against the degree p.

Usage::

    python scripts/bench_bim.py [p1 p2 ...]        # default 8 12 16 24 32
    python scripts/bench_bim.py --solvers [p ...]  # dense LU vs GMRES, 4 right-hand sides
    python scripts/bench_bim.py --speed [p ...]    # issue 12 targets, default 16 32 64

``--speed`` times the free-tension shear solve at λ = 5 (prepare + solve, minimum of 3;
one run at p ≥ 48) in this plain process (no environment variables: the library sets its
own threads): the bench shape real, with complex ε (ε e^{0.3i}, the order extraction),
with an odd part (real, no inversion symmetry) and with a complex step 1e-20i along Y_32,
with a yardstick measured in the same run (the best of 5 products of two 1500×1500
matrices on one BLAS thread), the process CPU time (least of the runs; on the shared
machine less sensitive to other processes than the wall clock), the 1-minute load average
and the peak resident memory in GB of 1e9 bytes (cumulative over the cases of the run, and
for p ≥ 48 that of a fresh process making the real solve alone); it adds a "speed" entry
to data/bim_bench.json.

Writes data/bim_bench.json (or data/bim_solvers.json) with the machine and load, and
out/bench.png (work-precision plot). OpenBLAS is limited to one thread unless
OPENBLAS_NUM_THREADS is set: on the shared 2-core machine its threaded small matrix
products were 2-3x slower than single-threaded ones (p = 32: 14.9 s vs 5.7 s wall at
load ≈ 3.5).
"""

import json
import os
import sys

if "--speed" not in sys.argv:  # --speed measures a plain process: no environment set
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


def _yardstick():
    """Best of 5 products of two 1500×1500 matrices on one BLAS thread (seconds)."""
    from validation.bench import yardstick

    return yardstick()


_FRESH = """
import sys, warnings
sys.path.insert(0, {root!r})
import bim
from validation.bench import bench_shape
surf = bim.Surface.from_function(bench_shape(0.2), {p})
with warnings.catch_warnings():
    warnings.simplefilter("ignore", bim.ConvergenceWarning)
    sol = bim.solve(surf, 5.0, 1.0, bim.SHEAR, method="gmres")
with open("/proc/self/status") as fh:  # VmHWM: this program's own peak (ru_maxrss keeps
    hwm = [l for l in fh if l.startswith("VmHWM")][0]  # the parent's across fork/exec)
print(int(hwm.split()[1]) * 1024 / 1e9, sol.iterations)
"""


def _fresh_peak(p):
    """Peak resident memory (GB) of a fresh process that makes one real free-tension solve
    of the bench shape at degree p (the issue's memory target: not the cumulative peak of
    the --speed process, which keeps the tables of the earlier cases)."""
    import subprocess

    out = subprocess.run([sys.executable, "-c", _FRESH.format(root=ROOT, p=p)],
                         capture_output=True, text=True, check=True).stdout.split()
    return float(out[0])


def speed(degrees):
    """The issue-12 timings (see the module docstring)."""
    import resource
    import time
    import warnings

    import numpy as np

    import bim
    from bim import operators as op
    from validation.bench import bench_shape

    f = bench_shape(0.2)
    with warnings.catch_warnings():  # warm the numba cache and the transform tables
        warnings.simplefilter("ignore", bim.ConvergenceWarning)
        bim.solve(bim.Surface.from_function(f, 6), 5.0, 1.0, bim.SHEAR, method="gmres")
    out = dict(yardstick_matmul_1500=_yardstick(), threads=op.assembly_threads(32, 99),
               machine=os.cpu_count(), load_average=os.getloadavg(), rows=[])
    print(f"yardstick (1500x1500 matmul, 1 thread): {out['yardstick_matmul_1500']:.3f} s")
    for p in degrees:
        surf = bim.Surface.from_function(f, p)
        c = surf.coeffs.astype(complex)
        c[3 * 3 + 3 + 2] += 1e-20j  # complex step along Y_32 (odd: no inversion symmetry)
        odd = bim.Surface.from_function(lambda x: f(x) + 0.02 * np.prod(x, axis=1), p)
        cases = (("real", surf), ("complex_eps", bim.Surface(surf.coeffs * np.exp(0.3j), p)),
                 ("real_odd", odd), ("complex_step", bim.Surface(c, p)))
        for kind, s in cases:
            best, parts, cpu = np.inf, None, np.inf
            for _ in range(1 if p >= 48 else 3):
                t0, c0 = time.perf_counter(), time.process_time()
                P = bim.prepare(s, 5.0, method="gmres", memory_limit=1e12)
                t1 = time.perf_counter()
                sol = bim.solve(s, 5.0, 1.0, bim.SHEAR, prepared=P)
                t2, c2 = time.perf_counter(), time.process_time()
                cpu = min(cpu, c2 - c0)
                if t2 - t0 < best:
                    best, parts = t2 - t0, (t1 - t0, t2 - t1, sol.iterations,
                                            dict(P.ops.timings))
                P_sym = P.ops.sym
                del P
            row = dict(degree=p, kind=kind, seconds=best, cpu_seconds=cpu,
                       load_average=os.getloadavg()[0], prepare=parts[0], solve=parts[1],
                       iterations=parts[2], assembly_detail=parts[3],
                       peak_rss_GB=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 / 1e9,
                       estimate_GB=bim.solver.memory_estimate(
                           p, 5.0, s.is_complex, symmetric=P_sym) / 1e9)
            out["rows"].append(row)
            print(f"p={p:3d} {kind:7s} {best:8.3f} s (prepare {parts[0]:.3f}, solve "
                  f"{parts[1]:.3f}, {parts[2]} it.; CPU {cpu:.3f} s, load "
                  f"{row['load_average']:.1f})  peak RSS so far {row['peak_rss_GB']:.2f} "
                  f"GB, estimate {row['estimate_GB']:.2f} GB", flush=True)
    out["fresh_peak_rss_GB"] = {}
    for p in degrees:
        if p >= 48:  # where the memory target bites
            out["fresh_peak_rss_GB"][str(p)] = gb = _fresh_peak(p)
            print(f"p={p:3d} real, fresh process: peak RSS {gb:.3f} GB, estimate "
                  f"{bim.solver.memory_estimate(p, 5.0, False, symmetric=True) / 1e9:.3f} GB",
                  flush=True)
    return out


def main(argv):
    if "--speed" in argv:
        degrees = tuple(int(a) for a in argv if a != "--speed") or (16, 32, 64)
        res = speed(degrees)
        path = os.path.join(ROOT, "data", "bim_bench.json")
        try:
            with open(path) as fh:
                old = json.load(fh)
        except (OSError, ValueError):
            old = {}
        old.pop("script", None)
        _dump(dict(old, speed=res), "bim_bench.json")
        return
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
    try:  # keep the --speed entry of an earlier run
        with open(os.path.join(ROOT, "data", "bim_bench.json")) as fh:
            speed_entry = json.load(fh).get("speed")
    except (OSError, ValueError):
        speed_entry = None
    _dump(res if speed_entry is None else dict(res, speed=speed_entry), "bim_bench.json")
    print("wrote", plot_bench(res, os.path.join(ROOT, "out", "bench.png")))


if __name__ == "__main__":
    main(sys.argv[1:])
