"""Accuracy of the full solver at p = 16, 24, 32 on a physical ε = 0.2 shape.

The shape is the reduced model's tank-treading state at Δ = 0.04 (ε = 0.2), λ = 5, Ca = 10, so
its f4 has the size the dynamics gives it (the benchmark shape's f4 is as large as f2,
2∫f4² = 1). The solve is free-tension, in shear, at κ = 1/Ca; the error of ∂t f is against
p = 40 (``scripts/bim_accuracy_tt_shape.py``, data/bim_accuracy_tt_shape.json).
"""

from __future__ import annotations

import time

import numpy as np

__all__ = ["DELTA", "LAM", "CA", "DEGREES", "REFERENCE_DEGREE", "tt_shape_accuracy"]

DELTA, LAM, CA = 0.04, 5.0, 10.0
#: the degrees compared with :data:`REFERENCE_DEGREE`
DEGREES = (16, 24, 32)
REFERENCE_DEGREE = 40


def tt_shape_accuracy(log=None) -> dict:
    """Relative L2 error of ∂t f's coefficients at :data:`DEGREES` against the reference.

    Parameters
    ----------
    log : callable, optional
        Told one line per degree.

    Returns
    -------
    dict
        ``delta``, ``lam``, ``ca``, the norms of the state's f2 and f4 coefficients,
        ``reference_degree`` and ``rows`` (``degree``, ``seconds`` of the solve, ``error``).
    """
    import bim
    from reduced.stability import tt_state
    from reduced.units import eps_from_delta, kappa_bar_from_ca, kappa_from_ca
    from validation.bridge.projection import ShapeState, shape_function

    eps = eps_from_delta(DELTA)
    fp = tt_state(DELTA, LAM, kappa_bar_from_ca(CA, eps))
    state = ShapeState(fp.c[:5], fp.c[5:])
    f = shape_function(state, eps)
    sols = {}
    for p in (*DEGREES, REFERENCE_DEGREE):
        surf = bim.Surface.from_function(f, p)
        t = time.perf_counter()
        sol = bim.solve(surf, lam=LAM, kappa=kappa_from_ca(CA), flow=bim.SHEAR)
        sols[p] = (surf.grid.analysis(sol.dfdt), time.perf_counter() - t)
    ref = sols[REFERENCE_DEGREE][0]
    rows = []
    for p in DEGREES:
        c = np.zeros_like(ref)
        c[: sols[p][0].size] = sols[p][0]
        rows.append({"degree": p, "seconds": sols[p][1],
                     "error": float(np.linalg.norm(c - ref) / np.linalg.norm(ref))})
        if log is not None:
            log(f"p={p:2d}  {sols[p][1]:.2f} s  rel. error of dt f {rows[-1]['error']:.2e}")
    return {"script": "scripts/bim_accuracy_tt_shape.py", "delta": DELTA, "lam": LAM, "ca": CA,
            "norm_c2": float(np.linalg.norm(state.c2)), "norm_c4": float(np.linalg.norm(state.c4)),
            "reference_degree": REFERENCE_DEGREE, "rows": rows}
