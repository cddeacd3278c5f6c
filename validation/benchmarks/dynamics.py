"""Timings of the full-equation dynamics: a TT state by Newton/Broyden, one λ_c point, and the
λ_c task of the dynamics speed work.

:func:`dynamics_timings`: Δ = 0.05, λ = 3, κ = 1 (Ca = 1), simple shear; the λ_c point is at
Δ = 0.05, κ = 1 (a Hopf bifurcation near λ = 22.5), entered at λ = 3, TT block monitored;
seconds, real and complex solves, Newton evaluations and a yardstick (the best of 5 products of
two 1500×1500 matrices on one BLAS thread, measured in the same run).

:func:`lambda_c_task_timings`: the full-equation critical-λ task
``full_lambda_c_kappa(0.05, 100.0, degree=6, lam_start=9.48, classes=[0], rtol=1e-5,
check=False)`` in fresh processes, this installation and (``against``, e.g. an export of an
older commit, put first on the child's ``PYTHONPATH``) another tree interleaved, N repeats
each; CPU seconds (on a shared machine CPU time, not wall clock, compares), wall seconds, the
load average and a yardstick per run, and the λ_c each tree found
(``scripts/bench_dynamics.py``, data/bench_dynamics.json).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time

__all__ = ["DYNAMICS_DEGREES", "dynamics_timings", "lambda_c_task_timings"]

#: the default degrees of :func:`dynamics_timings`
DYNAMICS_DEGREES = (8, 10, 12)

#: the λ_c task, run in a fresh process; argv[1] is the tree expected to be imported ("" for
#: this installation)
_TASK = r"""
import json, os, sys, time
import bim
try:  # where the task lives in this tree (it moved between versions)
    from validation.studies.full_points import full_lambda_c_kappa
except ImportError:
    try:
        from validation.studies.full import full_lambda_c_kappa
    except ImportError:
        from validation.full import full_lambda_c_kappa
from validation.bench import yardstick
if sys.argv[1]:
    assert os.path.realpath(bim.__file__).startswith(os.path.realpath(sys.argv[1]))
load, y = os.getloadavg()[0], yardstick()
t, c = time.perf_counter(), time.process_time()
r = full_lambda_c_kappa(0.05, 100.0, degree=6, lam_start=9.48, classes=[0], rtol=1e-5,
                        check=False)
print(json.dumps(dict(cpu_s=time.process_time() - c, wall_s=time.perf_counter() - t,
                      load=load, load_after=os.getloadavg()[0], yardstick_s=y,
                      yardstick_after_s=yardstick(), lambda_c=r["lambda_c"],
                      kind=r["kind"], eigenvalue=r["eigenvalue"],
                      n_evaluations=r["n_evaluations"])))
"""


def _task(tree):
    env = dict(os.environ)
    if tree:
        env["PYTHONPATH"] = os.pathsep.join([tree, *filter(None, [env.get("PYTHONPATH")])])
    out = subprocess.run([sys.executable, "-c", _TASK, tree or ""], capture_output=True,
                         text=True, check=True, cwd=tempfile.gettempdir(), env=env)
    return json.loads(out.stdout.strip().splitlines()[-1])


def lambda_c_task_timings(against=None, repeats=2, log=None) -> dict:
    """The λ_c task in fresh processes (see the module docstring).

    Parameters
    ----------
    against : str, optional
        Another tree to time beside this installation (its ``bim`` must be the one imported).
    repeats : int
    log : callable, optional
        Told each run.

    Returns
    -------
    dict
        ``machine``, ``trees`` (``this``: ``"this installation"``; ``against``: its folder's
        name only), ``runs``, ``best_cpu_s`` and, with ``against``, ``speedup_cpu`` and
        ``lambda_c_rel_diff``.
    """
    trees = {"this": None}
    if against is not None:
        trees["against"] = os.path.abspath(against)
    runs = {k: [] for k in trees}
    for i in range(repeats):
        for k, tree in (trees.items() if i % 2 == 0 else reversed(trees.items())):
            r = _task(tree)
            runs[k].append(r)
            if log is not None:
                log(f"{k} {r}")
    res = dict(machine=f"{os.cpu_count()} cores",
               trees={k: "this installation" if v is None else os.path.basename(v)
                      for k, v in trees.items()},
               runs=runs, best_cpu_s={k: min(r["cpu_s"] for r in v) for k, v in runs.items()})
    if "against" in runs:
        res["speedup_cpu"] = res["best_cpu_s"]["against"] / res["best_cpu_s"]["this"]
        a, b = runs["this"][0]["lambda_c"], runs["against"][0]["lambda_c"]
        res["lambda_c_rel_diff"] = abs(a - b) / abs(b)
    return res


def dynamics_timings(degrees=DYNAMICS_DEGREES, lambda_c=False, log=None) -> dict:
    """A TT state (and with ``lambda_c`` one λ_c point) at each degree, timed.

    Returns
    -------
    dict
        ``machine``, ``load``, the yardstick before and after, ``tank_treading`` and
        ``lambda_c`` rows (seconds, residual or λ_c, evaluations, ...).
    """
    import bim
    from validation.bench import yardstick

    out = dict(machine=f"{os.cpu_count()} cores", load=os.getloadavg()[0],
               yardstick_matmul_1500_s=yardstick(), tank_treading=[], lambda_c=[])
    for p in degrees:
        t = time.perf_counter()
        tt = bim.tank_treading(0.05, 3.0, 1.0, p)
        row = dict(degree=p, seconds=time.perf_counter() - t, residual=tt.residual,
                   evaluations=len(tt.history), inclination=tt.inclination,
                   real_solves=tt.timings["real_solves"],
                   complex_solves=tt.timings["complex_solves"])
        out["tank_treading"].append(row)
        if log is not None:
            log(f"TT {row}")
        if lambda_c:
            t = time.perf_counter()
            cr = bim.critical_lambda(0.05, 1.0, p, lam_start=3.0, classes=[0])
            row = dict(degree=p, seconds=time.perf_counter() - t, lambda_c=cr.lambda_c,
                       kind=cr.kind, error_estimate=cr.error_estimate,
                       evaluations=len(cr.history))
            out["lambda_c"].append(row)
            if log is not None:
                log(f"lambda_c {row}")
    out["yardstick_after_s"] = yardstick()
    return out
