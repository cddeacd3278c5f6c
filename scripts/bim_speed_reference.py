"""Reference answers of the full solver, to check speed work against (issue 12).

Usage::

    python scripts/bim_speed_reference.py --save [path]   # default out/bim_speed_reference.npz
    python scripts/bim_speed_reference.py [path]          # compare the current code with it

Cases: the benchmark's free-tension shear solve at λ = 5 (validation.bench.bench_shape,
ε = 0.2, centro-symmetric) at p = 8, 16, 32; the same shape with an odd degree-3 part
(general assembly path) at p = 16; a complex shape (complex step 1e-3i along Y_32) at
p = 16; λ = 1 (Schur shortcut) and a prescribed tension at p = 12. For each: ∂t f, the
velocity and the tension on the output grid. The comparison prints the largest relative
difference (max |Δ| / max |ref|) per case and field.
"""

import os
import sys
import warnings

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

import bim  # noqa: E402
from validation.bench import bench_shape  # noqa: E402

DEFAULT = os.path.join(ROOT, "out", "bim_speed_reference.npz")


def _odd(x):
    return 0.05 * x[:, 0] * x[:, 1] * x[:, 2] + 0.03 * x[:, 2] ** 3


def cases():
    f = bench_shape(0.2)
    out = []
    for p in (8, 16, 32):
        out.append((f"bench_p{p}", bim.Surface.from_function(f, p), 5.0, None))
    s = bim.Surface.from_function(lambda x: f(x) + _odd(x), 16)
    out.append(("odd_p16", s, 5.0, None))
    base = bim.Surface.from_function(f, 16)
    c = base.coeffs.astype(complex)
    c[3 * 3 + 3 + 2] += 1e-3j
    out.append(("complex_p16", bim.Surface(c, 16), 5.0, None))
    s12 = bim.Surface.from_function(lambda x: f(x) + _odd(x), 12)
    out.append(("lam1_p12", s12, 1.0, None))
    out.append(("prescribed_p12", s12, 5.0, 3.0))
    return out


def run():
    res = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", bim.ConvergenceWarning)
        for name, surf, lam, zbar in cases():
            sol = bim.solve(surf, lam=lam, kappa=1.0, flow=bim.SHEAR, tension_mean=zbar)
            res[name + ":dfdt"] = sol.dfdt
            res[name + ":velocity"] = sol.velocity
            res[name + ":tension"] = sol.tension
            print(f"{name}: {sol.timings['total']:.3f} s ({sol.timings['method']})",
                  flush=True)
    return res


def main(argv):
    save = "--save" in argv
    argv = [a for a in argv if a != "--save"]
    path = argv[0] if argv else DEFAULT
    res = run()
    if save:
        os.makedirs(os.path.dirname(path), exist_ok=True)
        np.savez(path, **res)
        print(f"wrote {path}")
        return 0
    ref = np.load(path)
    worst = 0.0
    for key in ref.files:
        d = float(np.max(np.abs(res[key] - ref[key])) / np.max(np.abs(ref[key])))
        worst = max(worst, d)
        print(f"{key:28s} {d:.2e}")
    print(f"largest relative difference: {worst:.2e}")
    return 0 if worst <= 1e-13 else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
