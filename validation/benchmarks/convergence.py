"""Spectral self-convergence of the full solver in the degree p.

Shapes: the reduced model's form ``f = ε² f0 + ε f2 + ε² f4`` (seeded random f2, f4 with
``2∫f_k² = 1``, f0 fixing the volume; :func:`validation.bench.reduced_shape`) at ε = 0.05,
0.2, 0.5, and a prolate spheroid of aspect ratio 2 (:func:`validation.bench.ellipsoid_shape`,
truncated at each p). Case: free tension, simple shear, λ = 5, κ = 1. Errors of ∂t f and of
the tension (relative L2 of the SH coefficients) against a reference degree p_ref, with the
fitted exponential decay rates r (err ≈ C e^{−r p}) (``scripts/bim_convergence.py``,
data/bim_convergence.json).
"""

from __future__ import annotations

import time

import numpy as np

__all__ = ["SEED", "FIT_FLOOR", "EPSILONS", "convergence_study", "plot_convergence"]

SEED = 2024
#: errors at or below this are left out of the fits: the reference (p = 40) and GMRES
#: tolerance floor is ~1.3e-12 (ε = 0.05 flattens there from p = 22)
FIT_FLOOR = 1e-11
#: the ε of the reduced-model shapes
EPSILONS = (0.05, 0.2, 0.5)


def convergence_study(pmax=32, pref=40, step=2, log=None) -> dict:
    """Errors against p_ref at p = 6, 6 + step, ..., ≤ pmax, and their decay rates.

    Parameters
    ----------
    pmax, pref, step : int
    log : callable, optional
        Told the reference degree of each shape and its rates.

    Returns
    -------
    dict
        The content of data/bim_convergence.json: ``results`` per shape
        (:func:`validation.bench.self_convergence` with ``rate_dfdt``, ``rate_tension``),
        the case, the machine and ``wall_seconds``.
    """
    from validation.bench import (
        decay_rate,
        ellipsoid_shape,
        machine_info,
        reduced_shape,
        self_convergence,
    )

    degrees = list(range(6, pmax + 1, step))
    cases = [(f"eps={e}", reduced_shape(e, SEED)) for e in EPSILONS]
    cases.append(("ellipsoid aspect 2", ellipsoid_shape(2.0)))
    results = {}
    t0 = time.perf_counter()
    for name, f in cases:
        if log is not None:
            log(f"{name}: reference p = {pref}")
        r = self_convergence(f, degrees, pref, progress=True)
        r["rate_dfdt"] = decay_rate(r["degrees"], r["err_dfdt"], FIT_FLOOR)
        r["rate_tension"] = decay_rate(r["degrees"], r["err_tension"], FIT_FLOOR)
        results[name] = r
        if log is not None:
            log(f"{name:20s} decay rate per degree: dfdt {r['rate_dfdt']:.3f}, tension "
                f"{r['rate_tension']:.3f}")
    return dict(script="scripts/bim_convergence.py", seed=SEED, fit_floor=FIT_FLOOR,
                case=dict(lam=5.0, kappa=1.0, flow="simple shear", tension="free"),
                shapes="f = eps^2 f0 + eps f2 + eps^2 f4 (validation.bench.reduced_shape); "
                       "prolate spheroid (validation.bench.ellipsoid_shape)",
                results=results, machine=machine_info(),
                wall_seconds=time.perf_counter() - t0)


def plot_convergence(path, out):
    """Errors of ∂t f and of the tension against p, per shape (log scale)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pref = next(iter(out["results"].values()))["p_ref"] if out["results"] else None
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for name, r in out["results"].items():
        for ax, key in zip(axes, ("dfdt", "tension"), strict=True):
            e = np.maximum(np.array(r[f"err_{key}"]), 1e-17)
            ax.semilogy(r["degrees"], e, "o-", ms=3,
                        label=f"{name} (rate {r[f'rate_{key}']:.2f})")
    for ax, title in zip(axes, ("∂t f", "tension Z"), strict=True):
        ax.set_xlabel("degree p")
        ax.set_title(f"{title}: relative L2 error vs p_ref = {pref}", fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    axes[0].set_ylabel("relative error")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
