"""Time the full-equation dynamics: a TT state by Newton/Broyden, one λ_c point, and the
λ_c task of the dynamics speed work.

Usage::

    python scripts/bench_dynamics.py [p1 p2 ...]     # default 8 10 12
    python scripts/bench_dynamics.py --lambda-c 12   # also one λ_c point at these degrees
    python scripts/bench_dynamics.py --task [--against DIR] [--repeats N]

Case: Δ = 0.05, λ = 3, κ = 1 (Ca = 1), simple shear; the λ_c point is at Δ = 0.05, κ = 1
(a Hopf bifurcation near λ = 22.5), entered at λ = 3, TT block monitored. Reports seconds,
real and complex solves, Newton evaluations and a yardstick (the best of 5 products of two
1500×1500 matrices on one BLAS thread, measured in the same run), and writes
data/bench_dynamics.json.

``--task``: the full-equation critical-λ task ``validation.studies.full_points.full_lambda_c_kappa(0.05,
100.0, degree=6, lam_start=9.48, classes=[0], rtol=1e-5, check=False)`` in fresh processes,
this tree and (``--against DIR``, e.g. an export of an older commit) another one
interleaved, N repeats each; CPU seconds (the machine is shared: CPU time, not wall
clock, compares), wall seconds, the load average and a yardstick per run, and the λ_c
each tree found. Stored under ``"lambda_c_task"`` in data/bench_dynamics.json (the other
entries kept).
"""

import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)


import bim  # noqa: E402
from validation.bench import yardstick  # noqa: E402

OUT = os.path.join(ROOT, "data", "bench_dynamics.json")

#: the λ_c task, run in a fresh process with the tree given as argv[1] first on sys.path
TASK = r"""
import json, os, sys, time
sys.path.insert(0, sys.argv[1])
import bim, validation.studies.full_points as vf
from validation.bench import yardstick
assert os.path.realpath(bim.__file__).startswith(os.path.realpath(sys.argv[1]))
load, y = os.getloadavg()[0], yardstick()
t, c = time.perf_counter(), time.process_time()
r = vf.full_lambda_c_kappa(0.05, 100.0, degree=6, lam_start=9.48, classes=[0], rtol=1e-5,
                           check=False)
print(json.dumps(dict(cpu_s=time.process_time() - c, wall_s=time.perf_counter() - t,
                      load=load, load_after=os.getloadavg()[0], yardstick_s=y,
                      yardstick_after_s=yardstick(), lambda_c=r["lambda_c"],
                      kind=r["kind"], eigenvalue=r["eigenvalue"],
                      n_evaluations=r["n_evaluations"])))
"""


def _task(tree):
    out = subprocess.run([sys.executable, "-c", TASK, tree], capture_output=True, text=True,
                         check=True, cwd="/tmp")
    return json.loads(out.stdout.strip().splitlines()[-1])


def task(argv):
    trees = {"this": ROOT}
    if "--against" in argv:
        trees["against"] = os.path.abspath(argv[argv.index("--against") + 1])
    n = int(argv[argv.index("--repeats") + 1]) if "--repeats" in argv else 2
    runs = {k: [] for k in trees}
    for i in range(n):
        for k, tree in (trees.items() if i % 2 == 0 else reversed(trees.items())):
            r = _task(tree)
            runs[k].append(r)
            print(k, r, flush=True)
    res = dict(machine=f"{os.cpu_count()} cores", trees=trees, runs=runs,
               best_cpu_s={k: min(r["cpu_s"] for r in v) for k, v in runs.items()})
    if "against" in runs:
        res["speedup_cpu"] = res["best_cpu_s"]["against"] / res["best_cpu_s"]["this"]
        a, b = runs["this"][0]["lambda_c"], runs["against"][0]["lambda_c"]
        res["lambda_c_rel_diff"] = abs(a - b) / abs(b)
    old = {}
    if os.path.exists(OUT):
        with open(OUT) as fh:
            old = json.load(fh)
    old["lambda_c_task"] = dict(res, script="scripts/bench_dynamics.py --task")
    with open(OUT, "w") as fh:
        json.dump(old, fh, indent=1, default=float)
    print(json.dumps({k: v for k, v in res.items() if k != "runs"}, indent=1))


def main(argv):
    if "--task" in argv:
        return task(argv)
    crit = "--lambda-c" in argv
    degs = [int(a) for a in argv if a.lstrip("-").isdigit()] or [8, 10, 12]
    out = dict(machine=f"{os.cpu_count()} cores", load=os.getloadavg()[0],
               yardstick_matmul_1500_s=yardstick(), tank_treading=[], lambda_c=[])
    for p in degs:
        t = time.perf_counter()
        tt = bim.tank_treading(0.05, 3.0, 1.0, p)
        row = dict(degree=p, seconds=time.perf_counter() - t, residual=tt.residual,
                   evaluations=len(tt.history), inclination=tt.inclination,
                   real_solves=tt.timings["real_solves"],
                   complex_solves=tt.timings["complex_solves"])
        out["tank_treading"].append(row)
        print("TT", row, flush=True)
        if crit:
            t = time.perf_counter()
            cr = bim.critical_lambda(0.05, 1.0, p, lam_start=3.0, classes=[0])
            row = dict(degree=p, seconds=time.perf_counter() - t, lambda_c=cr.lambda_c,
                       kind=cr.kind, error_estimate=cr.error_estimate,
                       evaluations=len(cr.history))
            out["lambda_c"].append(row)
            print("lambda_c", row, flush=True)
    out["yardstick_after_s"] = yardstick()
    if os.path.exists(OUT):  # keep the --task entry
        with open(OUT) as fh:
            task_entry = json.load(fh).get("lambda_c_task")
        if task_entry is not None:
            out["lambda_c_task"] = task_entry
    with open(OUT, "w") as fh:
        json.dump(dict(out, script="scripts/bench_dynamics.py"), fh, indent=1, default=float)


if __name__ == "__main__":
    main(sys.argv[1:])
