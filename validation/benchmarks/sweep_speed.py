"""Speed-up of the sweep layer on this machine, its overheads, and a projection to 64 cores.

Measured side by side in one run (``scripts/bench_sweep.py``; printed, and written to
``--json`` when given, nothing in data/):

1. :func:`speedup_rows`: a 16-λ coefficient extraction
   (:func:`validation.tasks.coefficient_comparison`, the headline job's settings: p = 8, 2
   states, orders 0-2) serial against a LocalCluster of 2 workers; the reduced model's
   Δ = 0.43 phase diagram (one task per Ca column) serial against 2 workers;
2. :func:`overhead_rows`: the overhead per task of the scheduler and of the store, from tasks
   that do nothing (:func:`validation.engine.sweep.probe_task`);
3. :func:`projection`: the projected wall time of the full-equation Tables 1 and 2 on 64
   cores: a PROJECTION. It multiplies the measured cost of one full solve by the number of
   solves one λ_c point is assumed to need (stated in the output), and schedules the flat
   task graph (independent λ_c points, then the fits) on 64 workers.

Every store used here is a fresh temporary folder, so nothing is served from earlier runs.
Results equal between serial and parallel runs are checked (exact equality).
"""

from __future__ import annotations

import math
import os
import sys
import tempfile
import time

import numpy as np

from validation.engine.store import clear_code_version_cache, code_version

__all__ = ["speedup_rows", "overhead_rows", "projection", "sweep_benchmark"]

#: the packages whose sources must not change during a comparison
CODE = ("bim", "reduced", "validation")


def _unchanged(v0):
    """Whether the sources are those of ``v0`` (equality is only meaningful then)."""
    clear_code_version_cache()
    return code_version(CODE) == v0


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def _warm():
    """Import the packages and load the numba kernels (both sides of a comparison do it)."""
    import warnings

    import bim
    from reduced.coefficients import CoefficientSet
    from reduced.model import ReducedModel
    from validation.bench import SHEAR, bench_shape

    m = ReducedModel(0.43, coeffs=CoefficientSet.paper(1.0), ca=1.0)
    m.rhs(0.0, np.full(14, 0.1))  # 5 f2 + 9 f4 coefficients
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        bim.solve(bim.Surface.from_function(bench_shape(0.1), 4), lam=1.0, kappa=1.0,
                  flow=SHEAR)
    return True


def speedup_rows(quick):
    """Serial against 2 workers for the coefficient extraction and the phase diagram
    (``quick``: smaller studies); per study the seconds, the speed-up and the equality."""
    from validation.engine.sweep import Sweeper
    from validation.tasks import sweep_coefficients, sweep_phase_diagram

    lams = list(np.round(np.linspace(0.25, 10.0, 16), 4))
    coeff_kw = {"degree": 8, "n_states": 2, "n_flows": 2, "radius": 0.1, "n_points": 16,
                "max_order": 2, "seed": 0, "flag_tol": 1e-8}
    if quick:
        lams, coeff_kw = lams[:4], dict(coeff_kw, n_states=1, max_order=1, n_points=8)
    grid = 8 if quick else 16
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        studies = [
            (f"coefficients, {len(lams)} lambda (p = {coeff_kw['degree']}, "
             f"{coeff_kw['n_states']} states)",
             lambda sw: sweep_coefficients(sw, lams, **coeff_kw)),
            (f"phase diagram Delta = 0.43, {grid} x {grid}",
             lambda sw: sweep_phase_diagram(sw, delta=0.43, n_ca=grid, n_lam=grid)),
        ]
        for name, study in studies:
            v0 = code_version(CODE)
            ser = Sweeper(store=os.path.join(tmp, "serial"), serial=True, progress=False)
            _warm()
            r_ser, t_ser = _timed(lambda: study(ser))  # noqa: B023
            par = Sweeper(store=os.path.join(tmp, "parallel"), workers=2, progress=False)
            with par:
                t0 = time.perf_counter()
                par.client().run(_warm)  # cluster start-up and imports, reported apart
                t_start = time.perf_counter() - t0
                r_par, t_par = _timed(lambda: study(par))  # noqa: B023
            rows.append({"study": name, "tasks": ser.stats["tasks"], "serial_s": t_ser,
                         "workers": 2, "parallel_s": t_par, "cluster_start_s": t_start,
                         "speedup": t_ser / t_par,
                         "speedup_with_start": t_ser / (t_par + t_start),
                         "task_seconds_serial": ser.stats["seconds_tasks"],
                         "task_seconds_parallel": par.stats["seconds_tasks"],
                         "equal": r_ser == r_par, "load_average": os.getloadavg(),
                         "code_unchanged": _unchanged(v0)})
            print(f"{name}: serial {t_ser:.1f} s, 2 workers {t_par:.1f} s (+{t_start:.1f} s "
                  f"cluster start) -> {t_ser / t_par:.2f}x; equal: {r_ser == r_par} "
                  f"(sources unchanged: {rows[-1]['code_unchanged']}; load average "
                  f"{os.getloadavg()[0]:.1f})",
                  file=sys.stderr, flush=True)
    return rows


def overhead_rows(n=400):
    """Seconds per task of ``n`` do-nothing tasks, bare and through each engine and store."""
    from validation.engine.sweep import Sweeper, probe_task

    inputs = [{"x": float(i)} for i in range(n)]
    bare, t_bare = _timed(lambda: [probe_task(**kw) for kw in inputs])
    out = {"tasks": n, "bare_call_s_per_task": t_bare / n}
    with tempfile.TemporaryDirectory() as tmp:
        cases = [("serial, no store", {"serial": True, "store": None}),
                 ("serial, store (write)", {"serial": True, "store": os.path.join(tmp, "a")}),
                 ("serial, store (read, all cached)", {"serial": True,
                                                       "store": os.path.join(tmp, "a")}),
                 ("local cluster 2 workers, no store", {"workers": 2, "store": None}),
                 ("local cluster 2 workers, store (write)", {"workers": 2,
                                                             "store": os.path.join(tmp, "b")})]
        for name, kw in cases:
            sw = Sweeper(progress=False, **kw)
            with sw:
                if not sw.serial:
                    sw.client()
                sw.map(probe_task, inputs[:8])  # warm-up (threadpoolctl, imports, workers)
                _, t = _timed(lambda: sw.map(probe_task, inputs))  # noqa: B023
            out[name] = {"s_per_task": t / n, "overhead_ms_per_task": 1e3 * (t - t_bare) / n}
            print(f"{name}: {1e3 * t / n:.2f} ms per task (overhead "
                  f"{1e3 * (t - t_bare) / n:.2f} ms)", file=sys.stderr, flush=True)
    return out


def projection(cores=64):
    """Projected wall time of the full-equation tables (PROJECTION, see the assumptions)."""
    import bim
    from reduced.stability import KAPPA_BAR_CA0, KAPPA_BAR_CAINF
    from reduced.tables import SMALL_DELTAS, TABLE_DELTAS
    from validation.bench import SHEAR, bench_shape

    degree, n_shape_degree = 16, 8
    f = bench_shape(0.2)
    surf = bim.Surface.from_function(f, degree)
    bim.solve(surf, lam=5.0, kappa=1.0, flow=SHEAR)  # warm-up
    times = []
    for _ in range(3):
        surf = bim.Surface.from_function(f, degree)
        t0 = time.perf_counter()
        bim.solve(surf, lam=5.0, kappa=1.0, flow=SHEAR)
        times.append(time.perf_counter() - t0)
    t_solve = min(times)
    n_dof = (n_shape_degree + 1) ** 2
    lam_steps, newton = 12, 5
    solves_per_point = lam_steps * newton * (n_dof + 1)
    t_point = solves_per_point * t_solve
    # the task graph of the reduced tables, with a full solve per kappa_bar point of each limit
    deltas = len(TABLE_DELTAS) + len(SMALL_DELTAS)
    tasks = deltas * (len(KAPPA_BAR_CA0) + len(KAPPA_BAR_CAINF))
    waves = math.ceil(tasks / cores)
    return {"PROJECTION": True,
            "assumption": (f"one lambda_c point of the full equations = {lam_steps} continuation "
                           f"steps in lambda x {newton} Newton iterations x ({n_dof} + 1) full "
                           f"solves (a finite-difference Jacobian over the shape harmonics up "
                           f"to degree {n_shape_degree}) at solver degree p = {degree}; one task "
                           "per (Delta, kappa_bar) point as the reduced model takes the limits "
                           f"(kappa_bar {list(KAPPA_BAR_CA0)} for Ca -> 0, "
                           f"{list(KAPPA_BAR_CAINF)} for Ca -> inf), {deltas} excess areas; "
                           "equal task costs; the fits cost nothing"),
            "measured_solve_s": t_solve, "solve_degree": degree,
            "solves_per_point": solves_per_point, "task_s": t_point, "tasks": tasks,
            "cores": cores, "waves": waves, "projected_wall_s": waves * t_point,
            "projected_wall_s_2_cores": math.ceil(tasks / 2) * t_point,
            "serial_s": tasks * t_point}


def sweep_benchmark(quick=False) -> dict:
    """:func:`speedup_rows`, :func:`overhead_rows` and :func:`projection` with the machine."""
    from validation.bench import machine_info

    res = {"machine": machine_info(), "speedup": speedup_rows(quick),
           "overhead": overhead_rows(100 if quick else 400), "projection": projection()}
    pr = res["projection"]
    print(f"PROJECTION full-equation tables: {pr['tasks']} tasks of {pr['task_s']:.0f} s on "
          f"{pr['cores']} cores -> {pr['projected_wall_s'] / 3600:.2f} h "
          f"(2 cores: {pr['projected_wall_s_2_cores'] / 3600:.1f} h)", file=sys.stderr)
    return res
