"""Exact integer numerators of the coefficients, recovered from extractions at several λ.

Each coefficient (or each Z0 / κ̄ part of one) is printed in the appendix as
``prefactor · N(λ) / D(λ)`` with an integer polynomial ``N`` over a product ``D`` of the factors
(23λ+32), (19λ+20), (2λ+5). Given extracted values at several λ, ``N(λ_i) = value_i D(λ_i) /
prefactor`` is fitted by a polynomial of the printed degree (least squares, more λ than unknowns,
so the residual is a check) and each fitted coefficient is compared with the nearest integer. A
numerator is *recovered* when every coefficient is within ``INTEGER_TOL`` of an integer; it is then
compared with the printed one.

What a recovery shows: the denominators, prefactors and degrees are the paper's, and the printed
integers are re-derived from the printed formulas by the same fit, so a recovered numerator equal
to the printed one restates the agreement of the coefficient values on the scale of those
denominators; it does not derive the denominators independently. Where the extraction is not
precise enough (high-degree numerators over large denominators), the deviation is reported
instead of a guess.

Only the denominators, prefactors and numerator degrees are transcribed here; the printed
numerators are obtained by the same fit applied to the appendix's values (exact to rounding).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from reduced.coefficients import AFFINE_NAMES, paper_parts

__all__ = ["DENOMINATORS", "INTEGER_TOL", "numerator_values", "recover_numerators"]

#: distance to the nearest integer below which a fitted numerator coefficient counts as that
#: integer. The distance is the extraction's relative error (~1e-12) times the size of the
#: numerator's coefficients (up to 1e10 for the quartics b3, b4, b5, d5), so it is rounding
#: noise: measured worst distances over the 26 numerators at p = 8, the 8 λ of the headline
#: job, extraction seeds 1-6: 0.003-0.033 (b4, once a3/κ̄ at 0.027; the same spread, 0.006-
#: 0.027, with the solver code before the issue-12 preconditioner commit). An earlier value of
#: 0.02, set from single runs (2.7e-3, 5.1e-3), failed on 5 of these 12 runs (2 of the 6
#: with the code before). 0.1 is three times the worst measured; the next integer is 1 away,
#: so a distance below 0.1 is still decisive.
INTEGER_TOL = 0.1

_A, _B, _C = (23, 32), (19, 20), (2, 5)  # factors (aλ + b)

#: name or (name, part) -> (prefactor, factors of D with multiplicity, degree of N)
DENOMINATORS = {
    ("a1", "z0"): (Fraction(-24), [_A], 0),
    ("a1", "kappa"): (Fraction(-24), [_A], 0),
    ("a2", "z0"): (Fraction(24), [_A, _A], 1),
    ("a2", "kappa"): (Fraction(24), [_A, _A], 1),
    ("a3", "z0"): (Fraction(-8, 175), [_A, _A, _A, _B], 3),
    ("a3", "kappa"): (Fraction(-8, 175), [_A, _A, _A, _B], 3),
    ("a4", "z0"): (Fraction(4), [_B, _A, _A], 2),
    ("a4", "kappa"): (Fraction(4), [_B, _A, _A], 2),
    "b1": (Fraction(120), [_A], 0),
    "b2": (Fraction(2400), [_A, _A], 1),
    "b3": (Fraction(1, 70), [_C, _B, _A, _A, _A], 4),
    "b4": (Fraction(-1, 630), [_C, _B, _A, _A, _A], 4),
    "b5": (Fraction(1, 315), [_C, _B, _A, _A, _A], 4),
    "b6": (Fraction(-40), [_A, _A], 1),
    ("c1", "z0"): (Fraction(-40), [_B], 0),
    ("c1", "kappa"): (Fraction(-40), [_B], 0),
    ("c2", "z0"): (Fraction(16, 3), [_B, _A], 1),
    ("c2", "kappa"): (Fraction(16, 3), [_B, _A], 1),
    ("c3", "z0"): (Fraction(-4, 63), [_A, _A, _B, _B], 3),
    ("c3", "kappa"): (Fraction(-16, 63), [_A, _A, _B, _B], 3),
    ("c4", "z0"): (Fraction(2), [_A, _B, _B], 2),
    ("c4", "kappa"): (Fraction(96), [_A, _B, _B], 2),
    "d1": (Fraction(20, 3), [_A, _B], 1),
    "d2": (Fraction(10), [_A, _B], 1),
    "d3": (Fraction(1, 6), [_C, _A, _B, _B], 3),
    "d5": (Fraction(1, 42), [_C, _A, _A, _B, _B], 4),
}


def _denominator(factors, lam):
    d = 1.0
    for a, b in factors:
        d *= a * lam + b
    return d


def _value(values: dict, key):
    if isinstance(key, tuple):
        name, part = key
        return values[name][0 if part == "z0" else 1]
    return values[key]


def numerator_values(key, lams, values_per_lam):
    """``N(λ_i) = value_i · D(λ_i) / prefactor`` for one coefficient (part)."""
    pref, factors, _ = DENOMINATORS[key]
    return np.array([_value(v, key) * _denominator(factors, lam) / float(pref)
                     for lam, v in zip(lams, values_per_lam, strict=True)])


def _fit(lams, y, degree):
    V = np.vander(np.asarray(lams, dtype=float), degree + 1, increasing=True)
    coef, *_ = np.linalg.lstsq(V, y, rcond=None)
    resid = float(np.abs(V @ coef - y).max())
    return coef, resid


def _paper_values(lam):
    parts = paper_parts(lam)
    return {n: (tuple(parts[n]) if n in AFFINE_NAMES else parts[n]) for n in parts}


def recover_numerators(lams, values_per_lam):
    """Fit every numerator from extracted values at the λ values ``lams``.

    Parameters
    ----------
    lams : sequence of float
        Viscosity contrasts (at least degree + 2 of them for a checked fit of a quartic: 6).
    values_per_lam : sequence of dict
        Extracted values (as :attr:`validation.bridge.extraction.ExtractionResult.values`) per λ.

    Returns
    -------
    dict key -> {"fitted": [...], "printed": [...], "max_dev_from_integer", "fit_residual",
    "recovered" (all within INTEGER_TOL of integers), "matches_printed" (recovered and equal to
    the printed integers), "max_abs_diff_printed"}. Keys are "b1" or "a1/z0" style strings.
    """
    lams = list(lams)
    paper = [_paper_values(lam) for lam in lams]
    out = {}
    for key, (_, _, degree) in DENOMINATORS.items():
        if len(lams) < degree + 2:
            raise ValueError(f"{key}: need at least {degree + 2} values of lambda")
        coef, resid = _fit(lams, numerator_values(key, lams, values_per_lam), degree)
        pcoef, _ = _fit(lams, numerator_values(key, lams, paper), degree)
        printed = np.rint(pcoef)
        dev = float(np.abs(coef - np.rint(coef)).max())
        recovered = dev < INTEGER_TOL
        label = f"{key[0]}/{key[1]}" if isinstance(key, tuple) else key
        out[label] = {"fitted": coef.tolist(), "printed": printed.astype(int).tolist(),
                      "max_dev_from_integer": dev, "fit_residual": resid,
                      "recovered": bool(recovered),
                      "matches_printed": bool(recovered and np.array_equal(np.rint(coef), printed)),
                      "max_abs_diff_printed": float(np.abs(coef - printed).max())}
    return out
