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
import warnings

import numpy as np

import bim
from bim import SHEAR
from validation.bridge.projection import volume_shift


def yardstick(n=1500, repeats=5):
    """Best of ``repeats`` products of two seeded n×n float64 matrices on one BLAS thread
    (seconds): the machine's speed, measured beside a benchmark so its numbers compare
    across machines and loads."""
    rng = np.random.default_rng(0)
    a, b = rng.standard_normal((2, n, n))
    best = np.inf
    with bim.blas_threads(1):
        for _ in range(repeats):
            t = time.perf_counter()
            a @ b
            best = min(best, time.perf_counter() - t)
    return best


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


def reduced_shape(eps, seed):
    """Seeded shape of the reduced model's form ``f = ε² f0 + ε f2 + ε² f4``.

    f2 = xᵀAx (A random symmetric traceless) and f4 a random degree-4 harmonic, each with
    ``2∫f_k² d²x = 1``; the constant f0 makes the volume 4π/3 exactly
    (``∫(1+f)³ d²x = 4π``, by :func:`validation.bridge.projection.volume_shift` with the integrals
    on a degree-12 grid, exact for the cubic).
    """
    g = bench_shape(1.0, seed)  # f2 + f4 at eps = 1: split the two parts by scaling
    grid = bim.SHGrid(12)
    x = grid.points
    a = 0.5 * (g(x) - bench_shape(-1.0, seed)(x))  # odd in eps: f2
    b = g(x) - a  # f4
    h = eps * a + eps**2 * b
    c = volume_shift(np.sum(grid.weights * h**2), np.sum(grid.weights * h**3))
    f2f4 = bench_shape(eps, seed)

    def f(x):
        return c + f2f4(x)

    f.f0_term = c
    return f


def ellipsoid_shape(aspect=2.0):
    """Prolate spheroid of volume 4π/3 and axis ratio ``aspect`` as a radial graph, f = r − 1.

    Semi-axes ``(aspect, 1, 1)·aspect^(−1/3)`` along (x, y, z); ``r(x) = (Σ x_i²/a_i²)^(−½)``.
    Not band limited: f is truncated at the degree used.
    """
    ax = np.array([aspect, 1.0, 1.0]) * aspect ** (-1.0 / 3.0)

    def f(x):
        return 1.0 / np.sqrt(np.sum((x / ax) ** 2, axis=1)) - 1.0

    return f


def self_convergence(f, degrees, p_ref, lam=5.0, kappa=1.0, flow=SHEAR, tension_mean=None,
                     truncation_tol=np.inf, progress=False):
    """Relative L2 errors of ∂t f and of the tension against a reference degree.

    Errors are measured on the SH coefficients (resampled to ``p_ref``); the shape is
    truncated at each degree (``truncation_tol`` as in :meth:`bim.Surface.from_function`).

    Returns
    -------
    dict with "degrees", "err_dfdt", "err_tension", "seconds", "p_ref", "ref_seconds".
    """
    t = time.perf_counter()
    rs = bim.Surface.from_function(f, p_ref, truncation_tol=truncation_tol)
    ref = bim.solve(rs, lam, kappa, flow, tension_mean)
    t_ref = time.perf_counter() - t
    cref = rs.grid.analysis(ref.dfdt)
    zref = ref.tension_coeffs
    out = dict(degrees=[], err_dfdt=[], err_tension=[], seconds=[], p_ref=int(p_ref),
               ref_seconds=t_ref)
    for p in degrees:
        t = time.perf_counter()
        s = bim.Surface.from_function(f, p, truncation_tol=truncation_tol)
        sol = bim.solve(s, lam, kappa, flow, tension_mean)
        dt = time.perf_counter() - t
        c = bim.resample(s.grid.analysis(sol.dfdt), p_ref)
        z = bim.resample(sol.tension_coeffs, p_ref)
        out["degrees"].append(int(p))
        out["err_dfdt"].append(float(np.linalg.norm(c - cref) / np.linalg.norm(cref)))
        out["err_tension"].append(float(np.linalg.norm(z - zref) / np.linalg.norm(zref)))
        out["seconds"].append(dt)
        if progress:
            print(f"  p={p:3d} {dt:7.2f} s  err dfdt {out['err_dfdt'][-1]:.2e}  tension "
                  f"{out['err_tension'][-1]:.2e}", file=sys.stderr, flush=True)
    return out


def decay_rate(degrees, errors, floor=1e-13):
    """Exponential decay rate r of ``err ≈ C exp(−r p)`` (least squares on log err).

    Points at or below ``floor`` (round-off / reference level) are left out; returns nan
    with fewer than two points left.
    """
    p = np.asarray(degrees, dtype=float)
    e = np.asarray(errors, dtype=float)
    keep = e > floor
    if keep.sum() < 2:
        return float("nan")
    return float(-np.polyfit(p[keep], np.log(e[keep]), 1)[0])


def _solve(f, p, lam, method="auto"):
    """One timed free-tension shear solve: (solution, surface, seconds, prepare seconds)."""
    surf = bim.Surface.from_function(f, p)
    if method == "auto":  # a single right-hand side: the choice solve() makes
        method = "direct" if p <= bim.DIRECT_MAX_DEGREE_SINGLE else "gmres"
    t0 = time.perf_counter()
    P = bim.prepare(surf, lam, method=method)
    t1 = time.perf_counter()
    sol = bim.solve(surf, lam=lam, kappa=1.0, flow=SHEAR, tension_mean=None, prepared=P)
    t2 = time.perf_counter()
    return sol, surf, t2 - t0, t1 - t0


def run_bench(degrees=(8, 12, 16, 24, 32), lam=5.0, eps=0.2, progress=True, repeat=2,
              method="auto"):
    """Time ``bim.solve`` over degrees p and measure the error of ∂t f.

    Parameters
    ----------
    degrees : tuple of int
    lam, eps : viscosity contrast and deformation
    progress : bool, print progress to stderr
    repeat : int, timed runs per degree (the minimum is reported)
    method : linear solver of :func:`bim.prepare`

    Returns
    -------
    dict with "rows" (list of {"degree", "seconds", "error", "iterations", "assembly"
    (prepare: operator assembly and forces), "solve" (right-hand side, linear solve, incl.
    a first LU factorisation, and output), "method"}), "reference_degree", "case",
    "machine".
    """
    degrees = tuple(int(p) for p in degrees)
    f = bench_shape(eps)
    with warnings.catch_warnings():  # p = 4 only warms the numba cache / JIT
        warnings.simplefilter("ignore", bim.ConvergenceWarning)
        _solve(f, 4, lam)
    p_ref = max(degrees) + 8
    if progress:
        print(f"reference solve at p = {p_ref} ...", file=sys.stderr, flush=True)
    ref, ref_surf, t_ref, _ = _solve(f, p_ref, lam, method="gmres")
    gref = ref_surf.grid
    cref = gref.analysis(ref.dfdt)
    rows = []
    for p in degrees:
        best, sol, surf, t_prep = np.inf, None, None, np.inf
        for _ in range(max(1, int(repeat))):
            s, sf, t, tp = _solve(f, p, lam, method)
            if t < best:
                best, sol, surf, t_prep = t, s, sf, tp
        c = bim.resample(surf.grid.analysis(sol.dfdt), p_ref)
        err = float(np.linalg.norm(c - cref) / np.linalg.norm(cref))
        rows.append(dict(degree=p, seconds=best, error=err, iterations=sol.iterations,
                         assembly=t_prep, solve=best - t_prep,
                         method=sol.timings["method"]))
        if progress:
            print(f"p={p:3d}  {best:8.3f} s  err={err:.2e}  it={sol.iterations}",
                  file=sys.stderr, flush=True)
    return dict(rows=rows, reference_degree=p_ref, reference_seconds=t_ref,
                case=dict(lam=lam, eps=eps, kappa=1.0, flow="simple shear", tension="free",
                          shape="bench_shape: f = eps f2 + eps^2 f4, 2∫f2² = 2∫f4² = 1, "
                                "seed 2024"),
                machine=machine_info())


def machine_info():
    """Platform, CPU count, load average and thread settings (timings depend on them)."""
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    return dict(platform=platform.platform(), processor=platform.processor(),
                cpus=os.cpu_count(), python=platform.python_version(), numpy=np.__version__,
                load_average=load, openblas_threads=os.environ.get("OPENBLAS_NUM_THREADS"))


def compare_solvers(degrees=(8, 10, 12, 14, 16, 20), lam=5.0, eps=0.2, nrhs=4, repeat=2,
                    progress=True):
    """Dense LU against GMRES for ``nrhs`` right-hand sides at fixed (surface, λ).

    The right-hand sides are the extraction pipeline's kind (validation.bridge.projection):
    prescribed mean tension, varying (κ, Z̄), shear. Per degree and method: the
    preparation time (assembly), the first solve (for LU: the factorisation included) and
    the mean of the following ones.

    Returns
    -------
    dict with "rows" (list of {"degree", "method", "prepare", "first", "next", "total"}),
    "nrhs", "case", "machine".
    """
    f = bench_shape(eps)
    with warnings.catch_warnings():  # p = 4 only warms the numba cache / JIT
        warnings.simplefilter("ignore", bim.ConvergenceWarning)
        _solve(f, 4, lam, "direct")
    rhs = [(1.0, 0.5), (0.5, 2.0), (1.5, -1.0), (0.0, 3.0)][:max(1, int(nrhs))]
    rows = []
    for p in degrees:
        surf = bim.Surface.from_function(f, p)
        for method in ("gmres", "direct"):
            best = None
            for _ in range(max(1, int(repeat))):
                t0 = time.perf_counter()
                P = bim.prepare(surf, lam, method=method)
                t_prep = time.perf_counter() - t0
                times = []
                for kappa, tm in rhs:
                    t = time.perf_counter()
                    bim.solve(surf, lam, kappa, SHEAR, tm, prepared=P)
                    times.append(time.perf_counter() - t)
                total = time.perf_counter() - t0
                if best is None or total < best["total"]:
                    nxt = float(np.mean(times[1:])) if len(times) > 1 else 0.0
                    best = dict(degree=int(p), method=method, prepare=t_prep, first=times[0],
                                next=nxt, total=total)
            rows.append(best)
            if progress:
                print(f"p={p:3d} {method:6s} prepare {best['prepare']:.3f} first "
                      f"{best['first']:.3f} next {best['next']:.4f} total {best['total']:.3f}",
                      file=sys.stderr, flush=True)
    return dict(rows=rows, nrhs=len(rhs), case=dict(lam=lam, eps=eps, flow="simple shear"),
                machine=machine_info())


def plot_bench(result, path):
    """Work-precision plot of a :func:`run_bench` result: seconds vs error, log-log.

    Each point is labelled with its degree p; the assembly share is drawn as a second
    series. Writes a PNG to ``path`` and returns the path.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = result["rows"]
    err = np.array([r["error"] for r in rows])
    sec = np.array([r["seconds"] for r in rows])
    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    ax.loglog(err, sec, "o-", label="total (prepare + solve)")
    if all("assembly" in r for r in rows):
        ax.loglog(err, [r["assembly"] for r in rows], "s--", alpha=0.6, label="assembly")
    for r in rows:
        ax.annotate(f"p={r['degree']}", (r["error"], r["seconds"]), textcoords="offset points",
                    xytext=(4, 4), fontsize=8)
    case = result.get("case", {})
    ax.set_xlabel("relative L2 error of ∂t f")
    ax.set_ylabel("seconds")
    ax.set_title(f"bim.solve, λ = {case.get('lam')}, ε = {case.get('eps')} "
                 f"(ref p = {result.get('reference_degree')})", fontsize=9)
    ax.invert_xaxis()
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
