"""Cost of :func:`bim.evolve`: one strain unit of simple shear at p = 12 and 16.

A reduced-model-like shape (f = ε f2 + ε² f4 with f2 at 45° in the shear plane, ε = 0.3),
λ = 5, κ = 0.1, free tension, default tolerance: seconds, steps, rejections and right-hand
sides per degree and time integrator (the default ROS34PW2 beside the old ROS2, alternated),
with a yardstick (a 1500x1500 matmul timed in the same run) and the machine
(``scripts/bench_evolve.py``, data/bench_evolve.json).
"""

from __future__ import annotations

import os
import platform
import time

import numpy as np

__all__ = ["EVOLVE_LAM", "EVOLVE_KAPPA", "initial_shape", "evolve_timings"]

EVOLVE_LAM, EVOLVE_KAPPA = 5.0, 0.1


def initial_shape(p, eps=0.3):
    """ε f2 + ε² f4: f2 ∝ xy (long axis at 45° in the shear plane), f4 axisymmetric."""
    import bim
    from bim.sh import lm_index

    c = np.zeros((p + 1) ** 2)
    c[lm_index(2, -2)] = eps
    c[lm_index(4, 0)] = 0.2 * eps**2
    return bim.Surface(c, p)


def evolve_timings(degrees=(12, 16), t_end=1.0, log=None,
                   methods=("ros34pw2", "ros2")) -> dict:
    """One run of :func:`bim.evolve` per degree and method from :func:`initial_shape`, timed.

    Returns
    -------
    dict
        ``description``, ``lam``, ``kappa``, ``t_end``, ``rtol``, the yardstick, the machine
        and ``rows`` (per degree and method: method, seconds, steps, rejected, rhs_calls,
        seconds_per_rhs, the area and volume drifts, inclination, tension_mean and
        spectral_tail at the end).
    """
    import bim
    from validation.bench import yardstick

    lam, kappa = EVOLVE_LAM, EVOLVE_KAPPA
    rows = []
    matmul = yardstick()
    if log is not None:
        log(f"yardstick: 1500x1500 matmul {matmul:.3f} s; cores {os.cpu_count()}")
    for p, method in ((p, m) for p in degrees for m in methods):
        surf = initial_shape(p)
        if method == methods[0]:  # untimed warm-up: compilation and the grids of degree p
            bim.evolve(surf, lam, kappa, bim.SHEAR, 1e-3, n_out=1, dt=1e-3)
        t0 = time.perf_counter()
        traj = bim.evolve(surf, lam, kappa, bim.SHEAR, t_end, n_out=1, method=method)
        sec = time.perf_counter() - t0
        row = dict(degree=p, method=method, seconds=sec, steps=int(traj.steps[-1]),
                   rejected=int(traj.rejected[-1]), rhs_calls=int(traj.rhs_calls[-1]),
                   seconds_per_rhs=sec / traj.rhs_calls[-1],
                   area_drift=float(traj.area_drift[-1]),
                   volume_drift=float(traj.volume_drift[-1]),
                   inclination=float(traj.inclination[-1]),
                   tension_mean=float(traj.tension_mean[-1]),
                   spectral_tail=float(traj.spectral_tail[-1]))
        rows.append(row)
        if log is not None:
            log(f"p = {p}, {method}: {sec:.1f} s, {row['steps']} steps "
                f"({row['rejected']} rejected), "
                f"{row['rhs_calls']} RHS ({row['seconds_per_rhs']:.3f} s each), "
                f"area drift {row['area_drift']:.1e}, volume drift {row['volume_drift']:.1e}")
    return dict(
        description="one strain unit of bim.evolve in simple shear, free tension, "
                    "f = 0.3 f2(45°) + 0.018 Y40, default rtol",
        lam=lam, kappa=kappa, t_end=t_end, rtol=bim.evolve.__kwdefaults__["rtol"],
        yardstick_matmul_1500_s=matmul,
        machine=dict(cores=os.cpu_count(), processor=platform.processor() or platform.machine(),
                     python=platform.python_version(),
                     openblas_threads=os.environ.get("OPENBLAS_NUM_THREADS")),
        rows=rows)
