"""Accuracy of the full solver at p = 16, 24, 32 on a physical ε = 0.2 shape.

The shape is the reduced model's tank-treading state at Δ = 0.04 (ε = 0.2), λ = 5, Ca = 10, so
its f4 has the size the dynamics gives it. This differs from the benchmark shape, whose f4 is as
large as f2 (2∫f4² = 1). The solve is free-tension, in shear, at κ = 1/Ca; the error is against
p = 40. Writes data/bim_accuracy_tt_shape.json.
Usage: ``python scripts/bim_accuracy_tt_shape.py``.
"""

import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import bim  # noqa: E402
from reduced.stability import tt_state  # noqa: E402
from validation.bridge.projection import ShapeState, shape_function  # noqa: E402

DELTA, LAM, CA = 0.04, 5.0, 10.0


def main():
    eps = DELTA**0.5
    fp = tt_state(DELTA, LAM, eps / CA)
    state = ShapeState(fp.c[:5], fp.c[5:])
    f = shape_function(state, eps)
    G = bim.SHEAR
    sols = {}
    for p in (16, 24, 32, 40):
        surf = bim.Surface.from_function(f, p)
        t = time.perf_counter()
        sol = bim.solve(surf, lam=LAM, kappa=1.0 / CA, flow=G)
        sols[p] = (surf.grid.analysis(sol.dfdt), time.perf_counter() - t)
    ref = sols[40][0]
    rows = []
    for p in (16, 24, 32):
        c = np.zeros_like(ref)
        c[: sols[p][0].size] = sols[p][0]
        rows.append({"degree": p, "seconds": sols[p][1],
                     "error": float(np.linalg.norm(c - ref) / np.linalg.norm(ref))})
        print(f"p={p:2d}  {sols[p][1]:.2f} s  rel. error of dt f {rows[-1]['error']:.2e}")
    out = {"script": "scripts/bim_accuracy_tt_shape.py", "delta": DELTA, "lam": LAM, "ca": CA,
           "norm_c2": float(np.linalg.norm(state.c2)), "norm_c4": float(np.linalg.norm(state.c4)),
           "reference_degree": 40, "rows": rows}
    with open(os.path.join("data", "bim_accuracy_tt_shape.json"), "w") as fh:
        json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()
