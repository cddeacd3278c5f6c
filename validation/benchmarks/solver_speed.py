"""The full solver's run time against the degree p, and the speed targets.

:func:`speed_study` times the free-tension shear solve at λ = 5 (prepare + solve, minimum of
3; one run at p ≥ 48) in this process: the bench shape real, with complex ε (ε e^{0.3i}, the
order extraction), with an odd part (real, no inversion symmetry) and with a complex step
1e-20i along Y_32, with a yardstick measured in the same run (the best of 5 products of two
1500×1500 matrices on one BLAS thread), the process CPU time (least of the runs; on a shared
machine less sensitive to other processes than the wall clock), the 1-minute load average and
the peak resident memory in GB of 1e9 bytes (cumulative over the cases of the run, and for
p ≥ 48 that of a fresh process making the real solve alone, :func:`fresh_peak`).
:func:`bench_table` and :func:`solvers_table` print :func:`validation.bench.run_bench` and
:func:`validation.bench.compare_solvers` (``scripts/bench_bim.py``: data/bim_bench.json,
data/bim_solvers.json).
"""

from __future__ import annotations

import os
import sys

__all__ = ["SPEED_DEGREES", "speed_study", "fresh_peak", "bench_table", "solvers_table"]

#: the degrees of the speed targets
SPEED_DEGREES = (16, 32, 64)

_FRESH = """
import warnings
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


def fresh_peak(p):
    """Peak resident memory (GB) of a fresh process that makes one real free-tension solve
    of the bench shape at degree p (the issue's memory target: not the cumulative peak of
    the --speed process, which keeps the tables of the earlier cases)."""
    import subprocess

    out = subprocess.run([sys.executable, "-c", _FRESH.format(p=p)],
                         capture_output=True, text=True, check=True).stdout.split()
    return float(out[0])


def speed_study(degrees=SPEED_DEGREES, log=print) -> dict:
    """The speed timings of the module docstring at ``degrees``.

    Parameters
    ----------
    degrees : sequence of int
    log : callable
        Told one line per case.

    Returns
    -------
    dict
        ``yardstick_matmul_1500``, ``threads``, ``machine``, ``load_average``, ``rows`` (per
        degree and kind: seconds, CPU seconds, load, prepare and solve seconds, iterations,
        the assembly's timings, the peak resident memory so far and the estimate) and
        ``fresh_peak_rss_GB`` (p ≥ 48).
    """
    import resource
    import time
    import warnings

    import numpy as np

    import bim
    from bim import operators as op
    from validation.bench import bench_shape, yardstick

    f = bench_shape(0.2)
    with warnings.catch_warnings():  # warm the numba cache and the transform tables
        warnings.simplefilter("ignore", bim.ConvergenceWarning)
        bim.solve(bim.Surface.from_function(f, 6), 5.0, 1.0, bim.SHEAR, method="gmres")
    out = dict(yardstick_matmul_1500=yardstick(), threads=op.assembly_threads(32, 99),
               machine=os.cpu_count(), load_average=os.getloadavg(), rows=[])
    log(f"yardstick (1500x1500 matmul, 1 thread): {out['yardstick_matmul_1500']:.3f} s")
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
            log(f"p={p:3d} {kind:7s} {best:8.3f} s (prepare {parts[0]:.3f}, solve "
                  f"{parts[1]:.3f}, {parts[2]} it.; CPU {cpu:.3f} s, load "
                  f"{row['load_average']:.1f})  peak RSS so far {row['peak_rss_GB']:.2f} "
                  f"GB, estimate {row['estimate_GB']:.2f} GB")
    out["fresh_peak_rss_GB"] = {}
    for p in degrees:
        if p >= 48:  # where the memory target bites
            out["fresh_peak_rss_GB"][str(p)] = gb = fresh_peak(p)
            log(f"p={p:3d} real, fresh process: peak RSS {gb:.3f} GB, estimate "
                  f"{bim.solver.memory_estimate(p, 5.0, False, symmetric=True) / 1e9:.3f} GB",
                  flush=True)
    return out


def bench_table(res) -> str:
    """The table of a :func:`validation.bench.run_bench` result (machine, case, per degree:
    seconds, assembly, solve, method, iterations, error)."""
    lines = [f"machine: {res['machine']['cpus']} cpus, {res['machine']['platform']}, "
             f"load {res['machine']['load_average']}",
             f"case: {res['case']}, reference p = {res['reference_degree']}",
             f"{'p':>4} {'seconds':>9} {'assembly':>9} {'solve':>7} {'method':>7} "
             f"{'iters':>5} {'error':>9}"]
    for r in res["rows"]:
        lines.append(f"{r['degree']:4d} {r['seconds']:9.3f} {r['assembly']:9.3f} "
                     f"{r['solve']:7.3f} {r['method']:>7} {r['iterations']:5d} "
                     f"{r['error']:9.2e}")
    return "\n".join(lines)


def solvers_table(res) -> str:
    """The table of a :func:`validation.bench.compare_solvers` result (per degree and method:
    prepare, first, next and total seconds)."""
    lines = [f"machine: {res['machine']['cpus']} cpus, load {res['machine']['load_average']}",
             f"{'p':>4} {'method':>7} {'prepare':>8} {'first':>8} {'next':>8} {'total':>8}"]
    for r in res["rows"]:
        lines.append(f"{r['degree']:4d} {r['method']:>7} {r['prepare']:8.3f} "
                     f"{r['first']:8.3f} {r['next']:8.4f} {r['total']:8.3f}")
    return "\n".join(lines)
