"""Cost of bim.evolve: one strain unit of simple shear at p = 12 and 16.

A reduced-model-like shape (f = ε f2 + ε² f4 with f2 at 45° in the shear plane, ε = 0.3),
λ = 5, κ = 0.1, free tension, default tolerance. Prints seconds, steps, rejections and
right-hand sides per degree, with a yardstick (a 1500x1500 matmul timed in the same run) and
the machine, and writes data/bench_evolve.json.

    OPENBLAS_NUM_THREADS=1 python scripts/bench_evolve.py [--degrees 12 16]
"""

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np

import bim
from bim.sh import lm_index

OUT = Path(__file__).resolve().parents[1] / "data" / "bench_evolve.json"


def yardstick():
    """The project's yardstick (validation.bench.yardstick): a 1500×1500 matmul."""
    from validation.bench import yardstick as _y

    return _y()


def initial_shape(p, eps=0.3):
    """ε f2 + ε² f4: f2 ∝ xy (long axis at 45° in the shear plane), f4 axisymmetric."""
    c = np.zeros((p + 1) ** 2)
    c[lm_index(2, -2)] = eps
    c[lm_index(4, 0)] = 0.2 * eps**2
    return bim.Surface(c, p)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--degrees", type=int, nargs="+", default=[12, 16])
    ap.add_argument("--t-end", type=float, default=1.0)
    args = ap.parse_args()
    lam, kappa = 5.0, 0.1
    rows = []
    matmul = yardstick()
    print(f"yardstick: 1500x1500 matmul {matmul:.3f} s; cores {os.cpu_count()}", flush=True)
    for p in args.degrees:
        surf = initial_shape(p)
        t0 = time.perf_counter()
        traj = bim.evolve(surf, lam, kappa, bim.SHEAR, args.t_end, n_out=1)
        sec = time.perf_counter() - t0
        row = dict(degree=p, seconds=sec, steps=int(traj.steps[-1]),
                   rejected=int(traj.rejected[-1]), rhs_calls=int(traj.rhs_calls[-1]),
                   seconds_per_rhs=sec / traj.rhs_calls[-1],
                   area_drift=float(traj.area_drift[-1]),
                   volume_drift=float(traj.volume_drift[-1]),
                   inclination=float(traj.inclination[-1]),
                   tension_mean=float(traj.tension_mean[-1]),
                   spectral_tail=float(traj.spectral_tail[-1]))
        rows.append(row)
        print(f"p = {p}: {sec:.1f} s, {row['steps']} steps ({row['rejected']} rejected), "
              f"{row['rhs_calls']} RHS ({row['seconds_per_rhs']:.3f} s each), "
              f"area drift {row['area_drift']:.1e}, volume drift {row['volume_drift']:.1e}",
              flush=True)
    result = dict(
        description="one strain unit of bim.evolve in simple shear, free tension, "
                    "f = 0.3 f2(45°) + 0.018 Y40, default rtol",
        lam=lam, kappa=kappa, t_end=args.t_end, rtol=bim.evolve.__kwdefaults__["rtol"],
        yardstick_matmul_1500_s=matmul,
        machine=dict(cores=os.cpu_count(), processor=platform.processor() or platform.machine(),
                     python=platform.python_version(),
                     openblas_threads=os.environ.get("OPENBLAS_NUM_THREADS")),
        rows=rows)
    OUT.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
