"""Numerical stress tests of the full solver: what breaks first, and how loudly.

Sections (:data:`SECTIONS`, each a function returning its rows; ``scripts/bim_stress.py``,
data/bim_stress.json):

* :func:`deformation`: reduced-model shapes ``f = ε² f0 + ε f2 + ε² f4``
  (:func:`validation.bench.reduced_shape`, seed 2024) for growing ε until the radial graph
  fails; p = 16 vs p = 24.
* :func:`viscosity`: λ from 0 to 1e6: the exact sphere result ∂t f = b1 E2 and the rigid
  rotation of a deformed vesicle (v = W R, κ = 0).
* :func:`small`: a pure mode f = δ Y_lm at δ = 1e-2 .. 1e-12 (prescribed Z̄, real δ): the
  relaxation rate against the closed form; and a near-sphere f = δ·(shape) in shear with
  free tension (the tension solve is ill-conditioned: Z̄ ~ 1/δ).
* :func:`degree`: large p (memory estimate first; ``big`` tries p = 48 and 64).
"""

from __future__ import annotations

import time
import warnings

import numpy as np

import bim
from validation.bench import SHEAR, machine_info, reduced_shape

__all__ = ["SECTIONS", "ROTATION", "relaxation_rate", "deformation", "viscosity", "small",
           "degree", "stress_study"]

#: the sections, in the order they run by default
SECTIONS = ("deformation", "viscosity", "small", "degree")

#: a rigid rotation (antisymmetric velocity gradient)
ROTATION = np.array([[0.0, 0.5, 0.0], [-0.5, 0.0, -0.3], [0.0, 0.3, 0.0]])


def _log(log, *items):
    if log is not None:
        log(" ".join(str(x) for x in items))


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


def deformation(log=None):
    """Rows per ε of the reduced-model shapes: per degree 16 and 24 the smallest radius, the
    solve's seconds, error, warnings, iterations, residual and volume defect, and the
    relative difference of ∂t f between the two degrees."""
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
        _log(log, eps, {k: (v if not isinstance(v, dict) else {a: b for a, b in v.items()
                                                                if a != "warnings"})
                        for k, v in row.items()})
    return rows


def viscosity(log=None):
    """Rows per λ: the sphere's error against b1 E2, the rigid rotation's error, the shear
    solve's iterations and volume defect, direct and GMRES, and their difference."""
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
        _log(log, {k: v for k, v in row.items() if "warn" not in k})
    return rows


def small(log=None):
    """``mode``: the relaxation rate of f = δY_lm against :func:`relaxation_rate` and the
    leak into other modes; ``near_sphere``: f = δ·(shape) in shear, direct and GMRES."""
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
            _log(log, out["mode"][-1])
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
        _log(log, row)
    return out


def degree(big=False, log=None):
    """Rows per p = 32, 40, 48, 64: the memory estimates and (p ≤ 40, or ``big``) one solve's
    seconds, iterations, residual, volume defect and timings."""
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
        _log(log, row)
    return rows


def stress_study(sections=SECTIONS, big=False, previous=None, on_section=None,
                 log=None) -> dict:
    """Run ``sections`` in order.

    Parameters
    ----------
    sections : sequence of str
        Names among :data:`SECTIONS`.
    big : bool
        :func:`degree` also solves at p = 48 and 64.
    previous : dict, optional
        A stored result whose other sections are kept.
    on_section : callable, optional
        ``on_section(result)`` after each section (for partial writes).
    log : callable, optional
        Told each row.

    Returns
    -------
    dict
        ``script``, ``machine`` and, per section, its rows and ``<section>_seconds``.
    """
    run = {"deformation": deformation, "viscosity": viscosity, "small": small,
           "degree": lambda log=None: degree(big, log)}
    res = dict(script="scripts/bim_stress.py", machine=machine_info())
    if previous is not None:
        res.update({k: v for k, v in previous.items() if k not in res})
    for name in sections:
        if name not in run:
            raise ValueError(f"unknown section {name!r}; the sections are {SECTIONS}")
        _log(log, f"== {name}")
        t = time.perf_counter()
        res[name] = run[name](log=log)
        res[f"{name}_seconds"] = time.perf_counter() - t
        if on_section is not None:
            on_section(res)
    return res
