"""Time the full-equation dynamics: a TT state by Newton/Broyden and one λ_c point.

Usage::

    python scripts/bench_dynamics.py [p1 p2 ...]     # default 8 10 12
    python scripts/bench_dynamics.py --lambda-c 12   # also one λ_c point at these degrees

Case: Δ = 0.05, λ = 3, κ = 1 (Ca = 1), simple shear; the λ_c point is at Δ = 0.05, κ = 1
(a Hopf bifurcation near λ = 22.5), entered at λ = 3, TT block monitored. Reports seconds,
real and complex solves, Newton evaluations and a yardstick (the best of 5 products of two
1500×1500 matrices on one BLAS thread, measured in the same run), and writes
data/bench_dynamics.json.
"""

import json
import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)


import bim  # noqa: E402
from validation.bench import yardstick  # noqa: E402


def main(argv):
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
    with open(os.path.join(ROOT, "data", "bench_dynamics.json"), "w") as fh:
        json.dump(dict(out, script="scripts/bench_dynamics.py"), fh, indent=1, default=float)


if __name__ == "__main__":
    main(sys.argv[1:])
