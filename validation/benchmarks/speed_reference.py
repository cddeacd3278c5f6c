"""Reference answers of the full solver, to check speed work against.

Cases (:func:`reference_cases`): the benchmark's free-tension shear solve at λ = 5
(:func:`validation.bench.bench_shape`, ε = 0.2, centro-symmetric) at p = 8, 16, 32; the same
shape with an odd degree-3 part (general assembly path) at p = 16; a complex shape (complex
step 1e-3i along Y_32) at p = 16; λ = 1 (Schur shortcut) and a prescribed tension at p = 12.
For each: ∂t f, the velocity and the tension on the output grid (:func:`reference_answers`).
:func:`largest_differences` compares two sets of answers (``scripts/bim_speed_reference.py``;
the answers are written to out/, not stored in data/).
"""

from __future__ import annotations

import warnings

import numpy as np

__all__ = ["SPEED_TOL", "reference_cases", "reference_answers", "largest_differences"]

#: the largest relative difference accepted by the comparison (rounding level)
SPEED_TOL = 1e-13


def _odd(x):
    return 0.05 * x[:, 0] * x[:, 1] * x[:, 2] + 0.03 * x[:, 2] ** 3


def reference_cases():
    """``(name, surface, λ, Z̄ or None)`` of each case (see the module docstring)."""
    import bim
    from validation.bench import bench_shape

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


def reference_answers(log=None) -> dict:
    """``{"<case>:dfdt" | ":velocity" | ":tension": array}`` of every case.

    Parameters
    ----------
    log : callable, optional
        Told each case's solve time and method.
    """
    import bim

    res = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", bim.ConvergenceWarning)
        for name, surf, lam, zbar in reference_cases():
            sol = bim.solve(surf, lam=lam, kappa=1.0, flow=bim.SHEAR, tension_mean=zbar)
            res[name + ":dfdt"] = sol.dfdt
            res[name + ":velocity"] = sol.velocity
            res[name + ":tension"] = sol.tension
            if log is not None:
                log(f"{name}: {sol.timings['total']:.3f} s ({sol.timings['method']})")
    return res


def largest_differences(answers, reference) -> dict:
    """``{key: max |Δ| / max |ref|}`` for every key of ``reference`` (a mapping of arrays,
    e.g. a loaded ``.npz``)."""
    keys = reference.files if hasattr(reference, "files") else list(reference)
    return {key: float(np.max(np.abs(answers[key] - reference[key]))
                       / np.max(np.abs(reference[key]))) for key in keys}
