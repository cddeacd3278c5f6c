"""TT fixed point, λ_c and the kind of the bifurcation in the two limits."""

import math

import numpy as np
import pytest

from reduced.dynamics import integrate
from reduced.model import ReducedModel
from reduced.stability import (
    lambda_c_at_kappa,
    lambda_c_ca,
    tt_fixed_point,
    tt_spectrum,
)
from reduced.tables import lambda_c

# extrapolated λ_c0 vs the run at κ̄ = 1e5 (Δ = 0.2): each fold is located by bisection to
# reduced.stability.LAMBDA_TOL = 1e-6, so two locations differ by up to 2e-6 plus the
# extrapolation's own error (measured 2e-8 on one machine, 1.5e-6 on another: the bisection
# ends on a different side)
CA0_CONVERGENCE_TOL = 3e-6
# extrapolated λ_c∞ vs the run at κ̄ = 1.25e-4 (Δ = 0.2), which itself lies ~2e-6 above the limit
CAINF_EXTRAP_TOL = 5e-6
FIXED_POINT_TOL = 1e-6  # time integration (rtol 1e-10) settles on the Newton fixed point


def test_fixed_point_is_the_attractor():
    m = ReducedModel(0.2, lam=2.0, ca=5.0)
    fp = tt_fixed_point(m)
    assert fp.converged
    assert np.abs(m.rhs(0, fp.c)).max() < 1e-9
    assert tt_spectrum(m, fp.c)[0][0].real < 0
    c0 = m.normalize(np.array([0.6, 0, 0, 0.05, 0.3] + [0.0] * 9))
    tr = integrate(m, c0, 200.0, t_eval=[200.0], rtol=1e-10, atol=1e-12)
    assert np.abs(tr.c[-1] - fp.c).max() < FIXED_POINT_TOL


def test_ca_zero_limit_is_fold_and_converged():
    r = lambda_c_ca(0.2, 0.0)
    far = lambda_c_at_kappa(0.2, 1e5)
    assert r.kind == "fold" and far.kind == "fold"
    assert abs(r.lambda_c - far.lambda_c) < CA0_CONVERGENCE_TOL


def test_ca_inf_limit_is_hopf():
    r = lambda_c_ca(0.2, math.inf)
    assert r.kind == "hopf" and r.frequency > 0.01
    near = lambda_c_at_kappa(0.2, 1.25e-4)
    assert near.kind == "hopf"
    assert abs(r.lambda_c - near.lambda_c) < CAINF_EXTRAP_TOL


def test_lambda_c_entry_point():
    out = lambda_c(0.2, 0)
    assert out["kind"] == "fold" and out["lambda_c"] > out["lot"]
    with pytest.raises(ValueError):
        lambda_c(-0.2, 1.0)
    with pytest.raises(ValueError):
        lambda_c(0.2, -1.0)
    with pytest.raises(ValueError):
        lambda_c(0.2, math.nan)


# ---------------------------------------------------------------- critical rotation (issue 21)

# the linear extrapolation in ε of Λ̃_c from Δ = 1e-4 and 4e-4 (ε = 0.01, 0.02) leaves the
# O(ε²) remainder ε1 ε2 C: measured 5e-6 from √2 at κ̄ = 0.1 (2e-5 at κ̄ = 1), where the
# O(ε) term is 2.5e-3 at ε = 0.01
BORDER_EXTRAP_TOL = 5e-5
# the pure-strain fixed point lies on the extensional axis: Newton's residual (NEWTON_TOL)
STRAIN_ANGLE_TOL = 1e-9


@pytest.mark.parametrize("area_f4", [False, True])
def test_critical_rotation_at_ratio_one_is_lambda_c(area_f4):
    """ω0/s0 = 1 (s0 = 1) is simple shear at rate 2: the state at κ̄ is the shear state at κ̄/2
    (time rescaled by 2), so where lambda_c_at_kappa(Δ, κ̄/2) puts λ_c, critical_rotation at
    that λ puts the critical ratio at 1, to the two location tolerances (|dω_c/dλ| < 1)."""
    from reduced.stability import LAMBDA_TOL, OMEGA_TOL, critical_rotation

    delta, ca = 0.15, 10.0
    kb = math.sqrt(delta) / ca
    opts = {"omega_in_f4": True, "leading_order": False, "area_f4": area_f4}
    lc = lambda_c_at_kappa(delta, kb / 2, omega_in_f4=opts)
    r = critical_rotation(delta, ca, lc.lambda_c, area_f4=area_f4)
    assert r.kind == lc.kind
    assert abs(r.omega_ratio - 1.0) < OMEGA_TOL + LAMBDA_TOL
    assert r.lambda_tilde == pytest.approx(r.omega_ratio * 4 / math.sqrt(30 * math.pi)
                                           * (1 + 23 * lc.lambda_c / 32) * math.sqrt(delta))


def test_critical_rotation_small_delta_border_is_lebedev_cainf():
    """At small Δ (κ̄ fixed) the critical ratio grows like 1/ε and Λ̃_c = (ω0/s0)·Λ tends to
    √2 (a Hopf), not to the leading-order fold Λ̃ = 1: the rotation ω0 ~ 1/ε outruns the
    bending relaxation, the Ca → ∞ border of Lebedev et al., the ratio of the closed-form
    slopes LEBEDEV_SLOPE_CINF / LOT_SLOPE. The approach is linear in ε."""
    from reduced.lot import LEBEDEV_SLOPE_CINF, LOT_SLOPE
    from reduced.stability import critical_rotation

    limit = LEBEDEV_SLOPE_CINF / LOT_SLOPE
    assert limit == pytest.approx(math.sqrt(2.0), rel=1e-15)
    kb = 0.1
    eps = (0.01, 0.02)
    lt = []
    for e in eps:
        r = critical_rotation(e * e, e / kb, 1.0)
        assert r.kind == "hopf"
        lt.append(r.lambda_tilde)
    (e1, e2), (l1, l2) = eps, lt
    extrap = (l1 * e2 - l2 * e1) / (e2 - e1)
    assert abs(extrap - limit) < BORDER_EXTRAP_TOL
    assert abs(l1 - limit) > 10 * BORDER_EXTRAP_TOL  # the O(ε) term is resolved


def test_critical_rotation_starts_on_the_extensional_axis():
    """In pure strain (ω0 = 0) the TT fixed point lies along (1, 1, 0)/√2; the history
    starts there, stable; bad input is refused."""
    from reduced.flows import planar_flow
    from reduced.stability import _lot_state, critical_rotation, tt_angle

    m = ReducedModel(0.3, lam=1.0, ca=5.0, flow=planar_flow(1.0, 0.0))
    fp = tt_fixed_point(m, _lot_state(0.3))  # started off the axis
    assert fp.converged
    assert abs(tt_angle(fp.c) - math.pi / 4) < STRAIN_ANGLE_TOL
    assert tt_spectrum(m, fp.c)[0][0].real < 0
    with pytest.raises(ValueError, match="omega_start"):
        critical_rotation(0.3, 5.0, omega_start=-1.0)
    with pytest.raises(ValueError):
        critical_rotation(0.3, -5.0)
