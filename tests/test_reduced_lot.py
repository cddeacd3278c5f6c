"""LOT closed forms, and the reduced model restricted to leading order reproduces them."""

import math

import pytest

from reduced.coefficients import AFFINE_NAMES, PLAIN_NAMES, CoefficientSet, paper_parts
from reduced.lot import LOT_OFFSET, LOT_SLOPE, big_lambda, lot_lambda_c, lot_tt_angle
from reduced.model import ReducedModel
from reduced.stability import tt_angle, tt_fixed_point, tt_spectrum, tt_state

LAMBDA_C_TOL = 1e-4  # distance from the LOT fold at which the branch must exist / not exist
ANGLE_TOL = 1e-9  # Newton-converged fixed point
# xy coefficient of a state "at zero inclination": Newton leaves ~1e-9 on the degenerate family,
# while the inclined branch 1e-4 below λ_LOT still has xy ≈ 2.6e-3 (Δ = 0.05) or 4.4e-3 (0.43)
INCLINATION_TOL = 1e-6


def lot_set(lam):
    """Only a1 and b1 of the appendix (the leading-order f2 equation), plus c1 so that the
    decoupled f4 (which stays 0) is damped rather than neutral."""
    p = paper_parts(lam)
    z = [0.0] * len(AFFINE_NAMES)
    k = [0.0] * len(AFFINE_NAMES)
    for name in ("a1", "c1"):
        i = AFFINE_NAMES.index(name)
        z[i], k[i] = p[name]
    plain = [p["b1"]] + [0.0] * (len(PLAIN_NAMES) - 1)
    return CoefficientSet(lam, tuple(z), tuple(k), tuple(plain), source="LOT")


def test_lot_closed_forms():
    assert LOT_SLOPE == pytest.approx(8 * math.sqrt(30 * math.pi) / 23, rel=1e-15)
    assert LOT_OFFSET == -32 / 23
    assert round(LOT_SLOPE, 2) == 3.38 and round(LOT_OFFSET, 2) == -1.39  # the printed rows
    for delta in (0.1, 0.43):
        lc = lot_lambda_c(delta)
        assert big_lambda(lc, delta) == pytest.approx(1.0, rel=1e-14)  # TT ends at Λ = 1
        assert lot_tt_angle(0.0, delta) == pytest.approx(0.5 * math.acos(big_lambda(0, delta)))
    assert math.isnan(lot_tt_angle(50.0, 0.43))


@pytest.mark.parametrize("delta", [0.05, 0.43])
def test_leading_order_model_gives_lot_lambda_c(delta):
    """The leading-order TT branch exists up to λ_LOT and not beyond, for any κ̄.

    (At the LOT fold a1 -> 0, so every decay rate vanishes together and the kind of the first
    eigenvalue crossing is degenerate; the existence boundary is the sharp test.)
    """
    lc = lot_lambda_c(delta)
    for kb in (1e-2, 10.0):  # LOT does not depend on Ca
        below = tt_state(delta, lc - LAMBDA_C_TOL, kb, coeffs=lot_set, leading_order=True)
        assert below.converged
        m = ReducedModel(delta, coeffs=lot_set(lc + LAMBDA_C_TOL), kappa_bar=kb,
                         leading_order=True)
        above = tt_fixed_point(m, below.c)
        # beyond λ_LOT no inclined TT state: Newton fails or lands on the degenerate a1 = 0
        # family (Z0 = −6κ̄, zero inclination) where every decay rate vanishes
        assert not above.converged or abs(above.c[0]) < INCLINATION_TOL
        # stable well inside the TT region
        m = ReducedModel(delta, coeffs=lot_set(0.8 * lc), kappa_bar=kb, leading_order=True)
        fp = tt_fixed_point(m)
        assert fp.converged and tt_spectrum(m, fp.c)[0][0].real < 0


def test_leading_order_model_gives_lot_angle():
    for lam in (0.0, 2.0):
        m = ReducedModel(0.3, coeffs=lot_set(lam), ca=3.0, leading_order=True)
        fp = tt_fixed_point(m)
        assert fp.converged
        assert abs(tt_angle(fp.c) - lot_tt_angle(lam, 0.3)) < ANGLE_TOL
