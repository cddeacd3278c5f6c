"""Work-precision of :func:`bim.evolve`: ROS34PW2 (the default) beside ROS2 (the old scheme).

The case of :mod:`validation.benchmarks.evolve` (f = 0.3 f2(45°) + 0.018 Y40, λ = 5, simple
shear, free tension, one strain unit) at degree p and bending rigidity κ. The error of a run
is the relative L2 error of the shape after one strain unit, ``‖c − c_ref‖₂ / ‖c_ref,l≥1‖₂``
(c the SH coefficients of f, so ‖·‖₂ is the L2 norm over the unit sphere, relative to the
deformation), against a tight reference: ROS34PW2 at fixed steps 1/n_ref, whose own error
is estimated by the run at 1/(n_ref/2) (third order: the difference over 7).

Two measurements, both schemes in one run (``scripts/bench_evolve.py``,
data/bench_evolve.json, the plot out/evolve_precision.png):

- fixed-step orders: the error at fixed steps 1/n for a few n, and the observed order
  ``log2(e_n / e_2n)``;
- work-precision: adaptive runs over a range of rtol, the error against seconds (and
  right-hand sides), the two schemes alternated so that both see the same machine load; the
  cost at a given error is interpolated log-log between the bracketing runs.
"""

from __future__ import annotations

import math
import os
import time

import numpy as np

__all__ = ["PRECISION_LAM", "METHOD_RTOLS", "reference_state", "shape_error",
           "fixed_step_orders", "work_precision", "cost_at_error", "precision_study",
           "plot_precision"]

PRECISION_LAM = 5.0
#: rtol of the adaptive runs, per scheme (ROS2's cost grows like rtol^(−1/2), so its list
#: stops one decade earlier)
METHOD_RTOLS = {"ros2": (1e-2, 1e-3, 1e-4, 1e-5), "ros34pw2": (1e-2, 1e-3, 1e-4, 1e-5, 1e-6)}


def _run(p, kappa, method, **kw):
    import bim
    from validation.benchmarks.evolve import initial_shape

    t0 = time.perf_counter()
    traj = bim.evolve(initial_shape(p), PRECISION_LAM, kappa, bim.SHEAR, 1.0, n_out=1,
                      method=method, **kw)
    return traj, time.perf_counter() - t0


def shape_error(coeffs, ref):
    """Relative L2 error of the shape: ``‖c − c_ref‖₂ / ‖c_ref,l≥1‖₂``."""
    return float(np.linalg.norm(coeffs - ref) / np.linalg.norm(ref[1:]))


def reference_state(p, kappa, n_ref=256):
    """Tight reference after one strain unit: ROS34PW2 at fixed steps 1/n_ref.

    Returns ``(coeffs, info)``, info holding n_ref, the seconds, and ``error_estimate``:
    the relative difference to the run at 1/(n_ref/2) over 7 (third order)."""
    half, s_half = _run(p, kappa, "ros34pw2", dt=2.0 / n_ref)
    full, s_full = _run(p, kappa, "ros34pw2", dt=1.0 / n_ref)
    ref = full.coeffs[-1]
    est = shape_error(half.coeffs[-1], ref) / 7.0
    return ref, dict(n_ref=n_ref, seconds=s_half + s_full, error_estimate=est)


def fixed_step_orders(p, kappa, ref, steps):
    """Error at fixed steps 1/n for each scheme and n in ``steps`` (dict method -> ns).

    Returns a dict method -> list of rows (n, error, rhs_calls, seconds, order), order the
    observed ``log2(e_n / e_2n)`` against the previous row (None on the first)."""
    out = {}
    for method, ns in steps.items():
        rows = []
        for n in ns:
            traj, sec = _run(p, kappa, method, dt=1.0 / n)
            err = shape_error(traj.coeffs[-1], ref)
            order = None if not rows else math.log(rows[-1]["error"] / err) / math.log(
                n / rows[-1]["n"])
            rows.append(dict(n=int(n), error=err, rhs_calls=int(traj.rhs_calls[-1]),
                             seconds=sec, order=order))
        out[method] = rows
    return out


def work_precision(p, kappa, ref, rtols=None, repeats=2, log=None):
    """Adaptive runs of both schemes over their rtol lists, alternated (the same load),
    each run ``repeats`` times (seconds: the fastest; the answer is deterministic).

    Returns a dict method -> rows (rtol, error, seconds, steps, rejected, rhs_calls)."""
    rtols = METHOD_RTOLS if rtols is None else rtols
    out = {m: [] for m in rtols}
    depth = max(len(v) for v in rtols.values())
    for i in range(depth):
        for method, rts in rtols.items():
            if i >= len(rts):
                continue
            traj, sec = _run(p, kappa, method, rtol=rts[i])
            for _ in range(repeats - 1):
                sec = min(sec, _run(p, kappa, method, rtol=rts[i])[1])
            row = dict(rtol=rts[i], error=shape_error(traj.coeffs[-1], ref), seconds=sec,
                       steps=int(traj.steps[-1]), rejected=int(traj.rejected[-1]),
                       rhs_calls=int(traj.rhs_calls[-1]))
            out[method].append(row)
            if log is not None:
                log(f"  {method} rtol {rts[i]:.0e}: error {row['error']:.2e}, {sec:.2f} s, "
                    f"{row['steps']} steps, {row['rhs_calls']} RHS")
    return out


def cost_at_error(rows, target, key="seconds"):
    """``key`` (seconds or rhs_calls) at the error ``target``, interpolated log-log between
    the two runs that bracket it (None when no pair does)."""
    pts = sorted((r["error"], r[key]) for r in rows)
    for (e0, c0), (e1, c1) in zip(pts, pts[1:], strict=False):
        if e0 <= target <= e1 and e0 < e1:
            w = math.log(target / e0) / math.log(e1 / e0)
            return float(math.exp((1 - w) * math.log(c0) + w * math.log(c1)))
    return None


def precision_study(degree=12, kappas=(0.1, 1.0), target=1e-4, n_ref=256, order_steps=None,
                    rtols=None, repeats=2, log=None) -> dict:
    """Fixed-step orders and work-precision of both schemes per κ, with the cost ratio at
    the error ``target``.

    Returns
    -------
    dict
        ``description``, ``degree``, ``lam``, ``target_error``, ``error_measure``, the
        yardstick, the load average before and after, and ``cases``: per κ the reference
        info, ``orders`` (:func:`fixed_step_orders`), ``runs`` (:func:`work_precision`) and
        ``at_target`` (seconds and RHS of each scheme at the target, and their ratio).
    """
    from validation.bench import yardstick

    steps = order_steps or {"ros2": (8, 16, 32, 64, 128), "ros34pw2": (4, 8, 16, 32)}
    load0 = os.getloadavg()
    matmul = yardstick()
    if log is not None:
        log(f"yardstick: 1500x1500 matmul {matmul:.3f} s; load {load0[0]:.2f}")
    cases = []
    for kappa in kappas:
        ref, info = reference_state(degree, kappa, n_ref)
        if log is not None:
            log(f"p = {degree}, κ = {kappa}: reference (n = {n_ref}) error estimate "
                f"{info['error_estimate']:.1e}, {info['seconds']:.1f} s")
        orders = fixed_step_orders(degree, kappa, ref, steps)
        if log is not None:
            for m, rows in orders.items():
                log(f"  fixed steps {m}: " + ", ".join(
                    f"n={r['n']} {r['error']:.2e}" + (f" ({r['order']:.2f})" if r["order"]
                                                      else "") for r in rows))
        runs = work_precision(degree, kappa, ref, rtols, repeats, log)
        at = {m: dict(seconds=cost_at_error(rows, target),
                      rhs_calls=cost_at_error(rows, target, "rhs_calls"))
              for m, rows in runs.items()}
        old, new = at.get("ros2", {}), at.get("ros34pw2", {})
        for key in ("seconds", "rhs_calls"):
            if old.get(key) and new.get(key):
                at[f"ratio_{key}"] = old[key] / new[key]
        if log is not None:
            log(f"  at error {target:.0e}: {at}")
        cases.append(dict(kappa=kappa, reference=info, orders=orders, runs=runs,
                          at_target=at))
    return dict(
        description="bim.evolve work-precision, ROS34PW2 (default) beside ROS2: one strain "
                    "unit of simple shear, free tension, f = 0.3 f2(45°) + 0.018 Y40",
        degree=degree, lam=PRECISION_LAM, target_error=target, repeats=repeats,
        error_measure="‖c − c_ref‖₂ / ‖c_ref,l≥1‖₂ after one strain unit",
        yardstick_matmul_1500_s=matmul, load_before=load0[0], load_after=os.getloadavg()[0],
        cases=cases)


def plot_precision(result, path):
    """Work-precision diagram of a :func:`precision_study` result: seconds against error,
    log-log, one panel per κ, both schemes. Writes a PNG to ``path`` and returns it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cases = result["cases"]
    fig, axes = plt.subplots(1, len(cases), figsize=(5.0 * len(cases), 4.0), squeeze=False)
    style = {"ros2": ("s--", "ROS2 (old)"), "ros34pw2": ("o-", "ROS34PW2 (default)")}
    for ax, case in zip(axes[0], cases, strict=True):
        for method, rows in case["runs"].items():
            fmt, label = style.get(method, ("x-", method))
            ax.loglog([r["error"] for r in rows], [r["seconds"] for r in rows], fmt,
                      label=label)
            for r in rows:
                ax.annotate(f"{r['rtol']:.0e}", (r["error"], r["seconds"]), fontsize=7,
                            textcoords="offset points", xytext=(3, 3))
        ax.axvline(result["target_error"], color="0.6", lw=0.8)
        ax.set_xlabel("relative L2 error of the shape after one strain unit")
        ax.set_ylabel("seconds")
        ratio = case["at_target"].get("ratio_seconds")
        ax.set_title(f"bim.evolve, p = {result['degree']}, λ = {result['lam']}, "
                     f"κ = {case['kappa']}" + (f"; {ratio:.1f}x at {result['target_error']:.0e}"
                                               if ratio else ""), fontsize=9)
        ax.invert_xaxis()
        ax.legend(fontsize=8)
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
