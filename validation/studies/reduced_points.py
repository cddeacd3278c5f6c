"""The reduced model's one-point tasks: λ_c, the phase diagram's points, a TT angle, a branch.

Module-level functions of plain data returning plain data (:mod:`validation.tasks` lists them):

- :func:`lambda_c_point`: one reduced-model λ_c at (Δ, Ca), for the tables, with the
  appendix's coefficients or the set rebuilt from the numerators recovered from the full solver
  (:data:`COEFFICIENT_SETS`; the latter reads :data:`validation.bridge.reference.REFERENCE_FILE`);
- :func:`phase_border`, :func:`phase_point`: the TT border at one Ca, and the motion at one
  (Ca, λ) point above it, for the phase diagram;
- :func:`reduced_tt_angle`: the reduced model's and LOT's TT inclination (the long axis of f2,
  :func:`reduced.dynamics.tt_angle`) beside the full equations';
- :func:`reduced_branch_scan`: the counterpart of
  :func:`validation.studies.full_points.full_branch_scan`.
"""

from __future__ import annotations

import math

from reduced.units import eps_from_delta, kappa_bar_from_ca
from validation.bridge.reference import REFERENCE_FILE

__all__ = ["COEFFICIENT_SETS", "lambda_c_point", "phase_border", "phase_point",
           "reduced_tt_angle", "reduced_branch_scan"]

#: the coefficient sets a reduced-model task can name: the appendix's, or the one rebuilt from
#: the integer numerators recovered from the full solver (data/coefficients_reference.json).
COEFFICIENT_SETS = ("paper", "corrected")
_corrected_cache = {}


def _coeffs(name):
    """``None`` (the appendix's set) or the corrected ``lam -> CoefficientSet``."""
    if name == "paper":
        return None
    if name == "corrected":
        if "make" not in _corrected_cache:
            from validation.bridge.reference import corrected_coefficients, load_reference

            _corrected_cache["make"] = corrected_coefficients(load_reference())
        return _corrected_cache["make"]
    raise ValueError(f"unknown coefficient set {name!r}; expected one of {COEFFICIENT_SETS}")


def lambda_c_point(delta, ca, omega_in_f4=True, coeffs="paper", area_f4=False):
    """The reduced model's ``(lambda_c, kind)`` at excess area ``delta`` and capillary ``ca``.

    ``ca`` may be ``0.0`` or ``inf`` (the limits); ``coeffs`` names the coefficient set
    (:data:`COEFFICIENT_SETS`); ``area_f4`` puts the f4 part of the excess area in the
    constraint (:func:`reduced.model.model_options`).
    """
    from reduced.model import model_options
    from reduced.stability import lambda_c_ca

    r = lambda_c_ca(float(delta), float(ca), coeffs=_coeffs(coeffs),
                    omega_in_f4=model_options(omega_in_f4, area_f4=area_f4))
    return float(r.lambda_c), r.kind


#: the coefficient reference is read only by the corrected set
lambda_c_point.sweep_data = lambda inputs: ((REFERENCE_FILE,) if inputs.get("coeffs") == "corrected"
                                            else ())


def phase_border(delta, ca, area_f4=False):
    """The TT border of the phase diagram at one Ca: ``{"ca", "lambda_c", "kind"}``.

    As in :func:`reduced.figures.phase_diagram`: λ_c by continuation at κ̄ = ε/Ca, or
    ``lambda_c = None`` and ``kind = "none (...)"`` when there is no TT branch to continue;
    ``area_f4``: the f4 part of the excess area in the constraint.
    (:func:`reduced.figures.tt_border` at one Ca.)
    """
    from reduced.figures import tt_border

    return tt_border(delta, [float(ca)], area_f4=bool(area_f4))[0]


def phase_point(delta, ca, lam, t_transient=300.0, t_window=150.0, area_f4=False):
    """The motion (:func:`reduced.dynamics.classify`) at one (Ca, λ) above the TT border;
    ``area_f4``: the f4 part of the excess area in the constraint."""
    from reduced.coefficients import CoefficientSet
    from reduced.dynamics import classify
    from reduced.model import ReducedModel

    m = ReducedModel(delta, coeffs=CoefficientSet.paper(float(lam)), ca=float(ca),
                     area_f4=bool(area_f4))
    return classify(m, t_transient=t_transient, t_window=t_window)["kind"]


def reduced_tt_angle(delta, lam, ca, area_f4=False) -> dict:
    """The reduced model's and LOT's TT inclination at (Δ, λ, Ca) (κ̄ = ε/Ca); ``area_f4``:
    the f4 part of the excess area in the constraint (:func:`reduced.model.model_options`).

    Returns
    -------
    dict
        ``reduced`` (radians, or None where no TT state is found), ``lot`` (radians, None
        beyond the LOT fold), ``z0``.
    """
    from reduced.lot import lot_tt_angle
    from reduced.model import model_options
    from reduced.stability import tt_angle, tt_state

    delta, lam, ca = float(delta), float(lam), float(ca)
    fp = tt_state(delta, lam, kappa_bar_from_ca(ca, eps_from_delta(delta)), require_stable=False,
                  omega_in_f4=model_options(area_f4=area_f4))
    lot = lot_tt_angle(lam, delta)
    return {"delta": delta, "lam": lam, "ca": ca,
            "reduced": float(tt_angle(fp.c)) if fp.converged else None,
            "z0": float(fp.z0) if fp.converged else None,
            "lot": None if math.isnan(lot) else float(lot)}


def reduced_branch_scan(delta, kappa_bar, lams, area_f4=False) -> dict:
    """The reduced model's counterpart of :func:`full_branch_scan`: its TT fixed point followed
    over ``lams`` (each λ from the state of the one below) and the leading eigenvalue of its
    spectrum, as ``rows`` with ``lam``, ``inclination``, ``z0``, ``eigenvalues`` ([re, im] of
    the two of largest real part) and ``re_over_kappa_bar``; a λ without a fixed point ends
    the scan. ``area_f4``: the f4 part of the excess area in the constraint."""
    from reduced.coefficients import CoefficientSet
    from reduced.dynamics import tt_angle
    from reduced.model import ReducedModel, model_options
    from reduced.stability import tt_spectrum, tt_state

    delta, kb = float(delta), float(kappa_bar)
    opts = model_options(area_f4=area_f4)
    rows, guess = [], None
    for lam in (float(x) for x in lams):
        fp = tt_state(delta, lam, kb, guess=guess, omega_in_f4=opts)
        if not fp.converged:
            break
        guess = fp.c
        ev = tt_spectrum(ReducedModel(delta, coeffs=CoefficientSet.paper(lam), kappa_bar=kb,
                                      area_f4=bool(area_f4)), fp.c)[0]
        rows.append({"lam": lam, "inclination": float(tt_angle(fp.c)), "z0": float(fp.z0),
                     "eigenvalues": [[float(z.real), float(z.imag)] for z in ev[:2]],
                     "re_over_kappa_bar": float(ev[0].real) / kb})
    return {"delta": delta, "kappa_bar": kb, "area_f4": bool(area_f4), "rows": rows}

