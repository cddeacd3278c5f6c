"""The reduced model's one-point tasks beside the full equations': a TT angle, a branch in λ.

Module-level functions of plain data returning plain data (:mod:`validation.tasks` lists them):
:func:`reduced_tt_angle` (the reduced model's and LOT's TT inclination, the long axis of f2,
:func:`reduced.dynamics.tt_angle`) and :func:`reduced_branch_scan` (the counterpart of
:func:`validation.studies.full_points.full_branch_scan`).
"""

from __future__ import annotations

import math

__all__ = ["reduced_tt_angle", "reduced_branch_scan"]

_REDUCED_DEPS = ("reduced", "validation.studies.reduced_points")


def reduced_tt_angle(delta, lam, ca) -> dict:
    """The reduced model's and LOT's TT inclination at (Δ, λ, Ca) (κ̄ = ε/Ca).

    Returns
    -------
    dict
        ``reduced`` (radians, or None where no TT state is found), ``lot`` (radians, None
        beyond the LOT fold), ``z0``.
    """
    from reduced.lot import lot_tt_angle
    from reduced.stability import tt_angle, tt_state

    delta, lam, ca = float(delta), float(lam), float(ca)
    fp = tt_state(delta, lam, math.sqrt(delta) / ca, require_stable=False)
    lot = lot_tt_angle(lam, delta)
    return {"delta": delta, "lam": lam, "ca": ca,
            "reduced": float(tt_angle(fp.c)) if fp.converged else None,
            "z0": float(fp.z0) if fp.converged else None,
            "lot": None if math.isnan(lot) else float(lot)}

def reduced_branch_scan(delta, kappa_bar, lams) -> dict:
    """The reduced model's counterpart of :func:`full_branch_scan`: its TT fixed point followed
    over ``lams`` (each λ from the state of the one below) and the leading eigenvalue of its
    spectrum, as ``rows`` with ``lam``, ``inclination``, ``z0``, ``eigenvalues`` ([re, im] of
    the two of largest real part) and ``re_over_kappa_bar``; a λ without a fixed point ends
    the scan."""
    from reduced.coefficients import CoefficientSet
    from reduced.dynamics import tt_angle
    from reduced.model import ReducedModel
    from reduced.stability import tt_spectrum, tt_state

    delta, kb = float(delta), float(kappa_bar)
    rows, guess = [], None
    for lam in (float(x) for x in lams):
        fp = tt_state(delta, lam, kb, guess=guess)
        if not fp.converged:
            break
        guess = fp.c
        ev = tt_spectrum(ReducedModel(delta, coeffs=CoefficientSet.paper(lam), kappa_bar=kb),
                         fp.c)[0]
        rows.append({"lam": lam, "inclination": float(tt_angle(fp.c)), "z0": float(fp.z0),
                     "eigenvalues": [[float(z.real), float(z.imag)] for z in ev[:2]],
                     "re_over_kappa_bar": float(ev[0].real) / kb})
    return {"delta": delta, "kappa_bar": kb, "rows": rows}


reduced_tt_angle.sweep_deps = reduced_branch_scan.sweep_deps = _REDUCED_DEPS
