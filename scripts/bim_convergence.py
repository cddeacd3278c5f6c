"""Spectral self-convergence of the full solver in the degree p.

Shapes: the reduced model's form ``f = ε² f0 + ε f2 + ε² f4`` (seeded random f2, f4 with
``2∫f_k² = 1``, f0 fixing the volume; validation.bench.reduced_shape) at ε = 0.05, 0.2,
0.5, and a prolate spheroid of aspect ratio 2 (validation.bench.ellipsoid_shape, truncated
at each p). Case: free tension, simple shear, λ = 5, κ = 1. Errors of ∂t f and of the
tension (relative L2 of the SH coefficients) against a reference degree p_ref; fitted
exponential decay rates r (err ≈ C e^{−r p}) are printed.

Usage: python scripts/bim_convergence.py [--pmax P] [--pref PREF] [--step S]
Writes data/bim_convergence.json and out/bim_convergence.png.
"""

import argparse
import json
import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # must precede the numpy import

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

import numpy as np  # noqa: E402

from validation.bench import (  # noqa: E402
    decay_rate,
    ellipsoid_shape,
    machine_info,
    reduced_shape,
    self_convergence,
)

SEED = 2024
#: errors at or below this are left out of the fits: the reference (p = 40) and GMRES
#: tolerance floor is ~1.3e-12 (ε = 0.05 flattens there from p = 22)
FIT_FLOOR = 1e-11


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pmax", type=int, default=32)
    ap.add_argument("--pref", type=int, default=40)
    ap.add_argument("--step", type=int, default=2)
    args = ap.parse_args(argv)
    degrees = list(range(6, args.pmax + 1, args.step))
    cases = [(f"eps={e}", reduced_shape(e, SEED)) for e in (0.05, 0.2, 0.5)]
    cases.append(("ellipsoid aspect 2", ellipsoid_shape(2.0)))
    results = {}
    t0 = time.perf_counter()
    for name, f in cases:
        print(f"{name}: reference p = {args.pref}", file=sys.stderr, flush=True)
        r = self_convergence(f, degrees, args.pref, progress=True)
        r["rate_dfdt"] = decay_rate(r["degrees"], r["err_dfdt"], FIT_FLOOR)
        r["rate_tension"] = decay_rate(r["degrees"], r["err_tension"], FIT_FLOOR)
        results[name] = r
        print(f"{name:20s} decay rate per degree: dfdt {r['rate_dfdt']:.3f}, tension "
              f"{r['rate_tension']:.3f}", flush=True)
    out = dict(script="scripts/bim_convergence.py", seed=SEED, fit_floor=FIT_FLOOR,
               case=dict(lam=5.0, kappa=1.0, flow="simple shear", tension="free"),
               shapes="f = eps^2 f0 + eps f2 + eps^2 f4 (validation.bench.reduced_shape); "
                      "prolate spheroid (validation.bench.ellipsoid_shape)",
               results=results, machine=machine_info(),
               wall_seconds=time.perf_counter() - t0)
    path = os.path.join(ROOT, "data", "bim_convergence.json")
    with open(path, "w") as fh:
        json.dump(out, fh, indent=1)
    print(f"wrote {path}")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for name, r in results.items():
        for ax, key in zip(axes, ("dfdt", "tension"), strict=True):
            e = np.maximum(np.array(r[f"err_{key}"]), 1e-17)
            ax.semilogy(r["degrees"], e, "o-", ms=3,
                        label=f"{name} (rate {r[f'rate_{key}']:.2f})")
    for ax, title in zip(axes, ("∂t f", "tension Z"), strict=True):
        ax.set_xlabel("degree p")
        ax.set_title(f"{title}: relative L2 error vs p_ref = {args.pref}", fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    axes[0].set_ylabel("relative error")
    fig.tight_layout()
    os.makedirs(os.path.join(ROOT, "out"), exist_ok=True)
    png = os.path.join(ROOT, "out", "bim_convergence.png")
    fig.savefig(png, dpi=120)
    print(f"wrote {png}")


if __name__ == "__main__":
    main(sys.argv[1:])
