"""Run time against accuracy of the full boundary-integral solver (``bim.solve``).

The case: a free-tension vesicle (tension_mean=None) in simple shear at viscosity contrast
λ, bending rigidity κ = 1, on a seeded quasi-spherical shape ``f = ε f2 + ε² f4`` (f2 = xᵀAx
with the paper's normalisation 2∫f2² d²x = 1, f4 a random degree-4 harmonic with the same
normalisation).
The error of each degree p is the relative L2 error of ∂t f against a reference solve at
``p_ref = max(degrees) + 8``.
"""

import os
import platform
import sys
import time

import numpy as np

import bim

SHEAR = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])


def bench_shape(eps, seed=2024):
    """The benchmark's seeded shape function ``f(x)`` (x: (n, 3) unit vectors)."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((3, 3))
    A = A + A.T
    A -= np.trace(A) / 3.0 * np.eye(3)
    g = bim.SHGrid(8)
    A /= np.sqrt(2.0 * np.sum(g.weights * np.einsum("ni,ij,nj->n", g.points, A, g.points) ** 2))
    c4 = rng.standard_normal(9)
    c4 /= np.sqrt(2.0 * np.sum(c4**2))  # same normalisation as f2: 2∫f4² d²x = 1
    g4 = bim.SHGrid(4)

    def f(x):
        f2 = np.einsum("ni,ij,nj->n", x, A, x)
        f4 = g4.evaluate(np.concatenate([np.zeros(16), c4]), x)
        return eps * f2 + eps**2 * f4

    return f


def _solve(f, p, lam):
    surf = bim.Surface.from_function(f, p)
    t0 = time.perf_counter()
    sol = bim.solve(surf, lam=lam, kappa=1.0, flow=SHEAR, tension_mean=None)
    return sol, surf, time.perf_counter() - t0


def run_bench(degrees=(8, 12, 16, 24, 32), lam=5.0, eps=0.2, progress=True, repeat=2):
    """Time ``bim.solve`` over degrees p and measure the error of ∂t f.

    Parameters
    ----------
    degrees : tuple of int
    lam, eps : viscosity contrast and deformation
    progress : bool, print progress to stderr
    repeat : int, timed runs per degree (the minimum is reported)

    Returns
    -------
    dict with "rows" (list of {"degree", "seconds", "error", "iterations", "assembly",
    "gmres"}), "reference_degree", "case", "machine".
    """
    degrees = tuple(int(p) for p in degrees)
    f = bench_shape(eps)
    _solve(f, 4, lam)  # warm the numba cache / JIT
    p_ref = max(degrees) + 8
    if progress:
        print(f"reference solve at p = {p_ref} ...", file=sys.stderr, flush=True)
    ref, ref_surf, t_ref = _solve(f, p_ref, lam)
    gref = ref_surf.grid
    cref = gref.analysis(ref.dfdt)
    rows = []
    for p in degrees:
        best, sol, surf = np.inf, None, None
        for _ in range(max(1, int(repeat))):
            sol, surf, t = _solve(f, p, lam)
            best = min(best, t)
        c = bim.resample(surf.grid.analysis(sol.dfdt), p_ref)
        err = float(np.linalg.norm(c - cref) / np.linalg.norm(cref))
        rows.append(dict(degree=p, seconds=best, error=err, iterations=sol.iterations,
                         assembly=sol.timings["assembly"], gmres=sol.timings["gmres"]))
        if progress:
            print(f"p={p:3d}  {best:8.3f} s  err={err:.2e}  it={sol.iterations}",
                  file=sys.stderr, flush=True)
    machine = dict(platform=platform.platform(), processor=platform.processor(),
                   cpus=os.cpu_count(), python=platform.python_version(),
                   numpy=np.__version__)
    return dict(rows=rows, reference_degree=p_ref, reference_seconds=t_ref,
                case=dict(lam=lam, eps=eps, kappa=1.0, flow="simple shear",
                          tension="free"), machine=machine)
