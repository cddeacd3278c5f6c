"""Numerical stress tests of the full solver: what breaks first, and how loudly.

Sections (each prints a table and lands in data/bim_stress.json):

* ``deformation``: reduced-model shapes ``f = ε² f0 + ε f2 + ε² f4`` (validation.bench.
  reduced_shape, seed 2024) for growing ε until the radial graph fails; p = 16 vs p = 24.
* ``viscosity``: λ from 0 to 1e6: the exact sphere result ∂t f = b1 E2 and the rigid
  rotation of a deformed vesicle (v = W R, κ = 0).
* ``small``: a pure mode f = δ Y_lm at δ = 1e-2 .. 1e-12 (prescribed Z̄, real δ): the
  relaxation rate against the closed form; and a near-sphere f = δ·(shape) in shear with
  free tension (the tension solve is ill-conditioned: Z̄ ~ 1/δ).
* ``degree``: large p (memory estimate first; ``--big`` tries p = 48 and 64).

Usage: python scripts/bim_stress.py [--big] [--sections a,b,...]
"""

import argparse
import json
import os
import sys
import time
import warnings

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # must precede the numpy import

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

import numpy as np  # noqa: E402

import bim  # noqa: E402
from validation.bench import SHEAR, machine_info, reduced_shape  # noqa: E402

ROTATION = np.array([[0.0, 0.5, 0.0], [-0.5, 0.0, -0.3], [0.0, 0.3, 0.0]])


def _solve(*args, **kw):
    """bim.solve, recording warnings and errors instead of stopping."""
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        try:
            sol = bim.solve(*args, **kw)
            err = None
        except ValueError as e:
            sol, err = None, str(e)
    return sol, err, [str(x.message) for x in w]


def relaxation_rate(l, lam, kappa, zbar):
    """Closed-form linear rate of f = δY_lm (see tests/test_bim_solver.py)."""
    return -(l - 1) * l * (l + 1) * (l + 2) * (zbar + kappa * l * (l + 1)) / (
        (2 * l**3 + 3 * l**2 - 5) * lam + 2 * l**3 + 3 * l**2 + 4)


def deformation():
    rows = []
    for eps in (0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.5):
        f = reduced_shape(eps, 2024)
        row = dict(eps=eps)
        sols = {}
        for p in (16, 24):
            try:
                s = bim.Surface.from_function(f, p)
            except ValueError as e:
                row[f"p{p}"] = dict(error=str(e))
                continue
            t = time.perf_counter()
            sol, err, warn = _solve(s, 5.0, 1.0, SHEAR)
            row[f"p{p}"] = dict(min_radius=float(s.u.min()), seconds=time.perf_counter() - t,
                                error=err, warnings=warn)
            if sol is not None:
                row[f"p{p}"].update(iterations=sol.iterations, residual=sol.residual,
                                    volume_defect=sol.volume_defect)
                sols[p] = (s, sol)
        if len(sols) == 2:
            c16 = bim.resample(sols[16][0].grid.analysis(sols[16][1].dfdt), 24)
            c24 = sols[24][0].grid.analysis(sols[24][1].dfdt)
            row["diff_16_24"] = float(np.linalg.norm(c16 - c24) / np.linalg.norm(c24))
        rows.append(row)
        print(eps, {k: (v if not isinstance(v, dict) else {a: b for a, b in v.items()
                                                             if a != "warnings"})
                    for k, v in row.items()}, flush=True)
    return rows


def viscosity():
    rows = []
    sphere = bim.Surface.from_function(lambda x: 0.0 * x[:, 0], 8)
    shape = bim.Surface.from_function(reduced_shape(0.3, 2024), 12)
    S = 0.5 * (SHEAR + SHEAR.T)
    E2 = 0.5 * np.einsum("ni,ij,nj->n", sphere.grid.points, S, sphere.grid.points)
    for lam in (0.0, 1e-3, 0.5, 1.0, 10.0, 1e2, 1e3, 1e4, 1e6):
        b1 = 120.0 / (23.0 * lam + 32.0)
        row = dict(lam=lam)
        for method in ("direct", "gmres"):
            sol, err, warn = _solve(sphere, lam, 1.0, SHEAR, None, method=method)
            row[f"sphere_{method}"] = (float(np.abs(sol.dfdt - b1 * E2).max() / b1)
                                       if sol is not None else err)
            sol, err, warn = _solve(shape, lam, 0.0, ROTATION, None, method=method)
            if sol is not None:
                row[f"rigid_{method}"] = float(np.abs(sol.velocity - shape.R @ ROTATION.T).max())
                row[f"rigid_{method}_iters"] = sol.iterations
                row[f"rigid_{method}_residual"] = sol.residual
            row[f"warnings_{method}"] = warn
            sol, err, warn = _solve(shape, lam, 1.0, SHEAR, None, method=method)
            row[f"shear_{method}_iters"] = None if sol is None else sol.iterations
            row[f"shear_{method}_volume_defect"] = None if sol is None else sol.volume_defect
            row[f"shear_{method}_warnings"] = warn
        a, _, _ = _solve(shape, lam, 1.0, SHEAR, None, method="direct")
        b, _, _ = _solve(shape, lam, 1.0, SHEAR, None, method="gmres")
        row["shear_direct_vs_gmres"] = float(np.abs(a.dfdt - b.dfdt).max()
                                             / np.abs(a.dfdt).max())
        rows.append(row)
        print({k: v for k, v in row.items() if "warn" not in k}, flush=True)
    return rows


def small():
    out = dict(mode=[], near_sphere=[])
    p, lam, kappa, zbar = 7, 0.3, 0.8, 2.5
    grid = bim.SHGrid(p)
    for l, m in ((2, 1), (3, -2), (4, 0), (5, 3)):
        want = relaxation_rate(l, lam, kappa, zbar)
        k = l * l + l + m
        for delta in (1e-2, 1e-4, 1e-6, 1e-8, 1e-10, 1e-12):
            a = np.zeros(grid.ncoef)
            a[k] = delta
            s = bim.Surface.from_coefficients(a, p)
            sol, err, warn = _solve(s, lam, kappa, None, zbar)
            rate = grid.analysis(sol.dfdt)[k] / delta
            other = np.delete(grid.analysis(sol.dfdt), k)
            out["mode"].append(dict(l=l, m=m, delta=delta, rate=float(rate), exact=want,
                                    rel_err=float(abs(rate - want) / abs(want)),
                                    leak=float(np.abs(other).max() / abs(delta * want))))
            print(out["mode"][-1], flush=True)
    f = reduced_shape(1.0, 2024)
    S = 0.5 * (SHEAR + SHEAR.T)
    for delta in (1e-2, 1e-4, 1e-6, 1e-8, 1e-10, 1e-12, 1e-14):
        s = bim.Surface.from_function(lambda x, d=delta: d * f(x), 10)
        E2 = 0.5 * np.einsum("ni,ij,nj->n", s.grid.points, S, s.grid.points)
        b1 = 120.0 / (23.0 * 5.0 + 32.0)
        row = dict(delta=delta)
        for method in ("direct", "gmres"):
            sol, err, warn = _solve(s, 5.0, 1.0, SHEAR, None, method=method)
            row[method] = dict(dfdt_minus_b1E2=float(np.abs(sol.dfdt - b1 * E2).max() / b1),
                               zbar_times_delta=float(sol.tension_mean.real * delta),
                               residual=sol.residual, used=sol.timings["method"],
                               warnings=warn)
        row["direct_vs_gmres"] = None
        out["near_sphere"].append(row)
        print(row, flush=True)
    return out


def degree(big):
    rows = []
    from bim.solver import memory_estimate

    for p in (32, 40, 48, 64):
        row = dict(p=p, estimate_GB_real=memory_estimate(p, 5.0) / 1e9,
                   estimate_GB_complex=memory_estimate(p, 5.0, True) / 1e9)
        if p <= 40 or big:
            f = reduced_shape(0.2, 2024)
            s = bim.Surface.from_function(f, p)
            t = time.perf_counter()
            sol, err, warn = _solve(s, 5.0, 1.0, SHEAR, None)
            row.update(seconds=time.perf_counter() - t, error=err, warnings=warn)
            if sol is not None:
                row.update(iterations=sol.iterations, residual=sol.residual,
                           volume_defect=sol.volume_defect, timings={
                               k: v for k, v in sol.timings.items() if isinstance(v, float)})
        rows.append(row)
        print(row, flush=True)
    return rows


def main(argv):
    ap = argparse.ArgumentParser()
    ap.add_argument("--big", action="store_true")
    ap.add_argument("--sections", default="deformation,viscosity,small,degree")
    args = ap.parse_args(argv)
    res = dict(script="scripts/bim_stress.py", machine=machine_info())
    path = os.path.join(ROOT, "data", "bim_stress.json")
    if os.path.exists(path):
        with open(path) as fh:
            res.update({k: v for k, v in json.load(fh).items() if k not in res})
    for name in args.sections.split(","):
        print(f"== {name}", flush=True)
        t = time.perf_counter()
        res[name] = degree(args.big) if name == "degree" else globals()[name]()
        res[f"{name}_seconds"] = time.perf_counter() - t
        with open(path, "w") as fh:
            json.dump(res, fh, indent=1, default=str)
    print(f"wrote {path}")


if __name__ == "__main__":
    main(sys.argv[1:])
