"""The full equations in a general planar linear flow u = ((s0 + ω0) y, (s0 − ω0) x, 0)
(bim.flows.planar_flow, docs/conventions.md §15): simple shear as its special case, the
time-rescaling equivalence of ω0 = s0 with shear, the pure-strain state on the extensional
axis, and bim.stability.critical_rotation (the march on a synthetic branch; against
critical_lambda through the equivalence; the small-Δ border)."""

import math
import warnings
from types import SimpleNamespace

import numpy as np
import pytest

import bim
from bim.flows import planar_flow
from bim.stability import critical_rotation, lot_omega_ratio

# the same TT state reached by two Newton runs from different guesses (the shear angle and
# the extensional axis): Newton's tolerance 1e-10 with a margin for the conditioning;
# measured 1.4e-16 (Δ = 0.05, p = 5, Newton converges quadratically past its tolerance)
SAME_STATE_TOL = 1e-9
# and its eigenvalues at rate 2 are twice the rate-1 ones: measured 5e-15 relative
SAME_SPECTRUM_RTOL = 1e-8
# pure strain: the inclination's distance from π/4 is the discretisation's breaking of the
# x <-> y mirror symmetry (not Newton's tolerance), falling spectrally with p: measured
# 2.0e-6 (p = 6) and 1.6e-7 (p = 8) at Δ = 0.05, λ = 1, κ = 1 (2.0e-5 and 1.8e-6 at Δ = 0.1)
STRAIN_ANGLE_TOL_P6 = 1e-5
STRAIN_ANGLE_DROP_6_TO_8 = 0.2
# small Δ at fixed κ̄ = √Δ κ = 0.1, p = 6: the linear extrapolation in ε of Λ̃_c from Δ = 0.01 and
# 0.0025 to ε = 0; measured 4.7e-4 below √2 (the O(ε²) remainder plus p = 6's discretisation:
# p = 4 moves Λ̃_c by 5e-3 at Δ = 0.01)
FULL_BORDER_EXTRAP_TOL = 2e-3


def test_planar_flow_half_half_is_shear_bitwise():
    G = planar_flow(0.5, 0.5)
    assert np.array_equal(G, bim.SHEAR)
    surf = bim.Surface(bim.tank_treading(0.05, 1.0, 1.0, 4).coeffs, 4)
    with warnings.catch_warnings():  # p = 4 is under-resolved: the same warning for both
        warnings.simplefilter("ignore", bim.ConvergenceWarning)
        a, b = bim.solve(surf, 1.0, 1.0, G), bim.solve(surf, 1.0, 1.0, bim.SHEAR)
    assert np.array_equal(a.velocity, b.velocity) and np.array_equal(a.tension, b.tension)
    ta, tb = bim.tank_treading(0.05, 1.0, 1.0, 4, flow=G), bim.tank_treading(0.05, 1.0, 1.0, 4)
    assert np.array_equal(ta.coeffs, tb.coeffs) and ta.inclination == tb.inclination
    assert np.array_equal(ta.eigenvalues, tb.eigenvalues)


def test_rate_two_shear_is_shear_at_half_kappa():
    """ω0 = s0 = 1 is simple shear at rate 2. The velocity is linear in (G, κ), so
    ∂t f(G = 2·SHEAR, κ) = 2 ∂t f(SHEAR, κ/2): the steady state at κ is the shear state at
    κ/2 (not 2κ), its eigenvalues twice the shear ones."""
    delta, lam, kappa, p = 0.05, 1.0, 1.0, 5
    rot = bim.tank_treading(delta, lam, kappa, p, flow=planar_flow(1.0, 1.0))
    half = bim.tank_treading(delta, lam, kappa / 2, p)
    scale = np.linalg.norm(half.coeffs)
    assert np.linalg.norm(rot.coeffs - half.coeffs) < SAME_STATE_TOL * scale
    np.testing.assert_allclose(rot.eigenvalues[:6], 2 * half.eigenvalues[:6],
                               rtol=SAME_SPECTRUM_RTOL)
    double = bim.tank_treading(delta, lam, 2 * kappa, p)
    assert np.linalg.norm(rot.coeffs - double.coeffs) > 1e3 * SAME_STATE_TOL * scale


def test_pure_strain_state_lies_on_the_extensional_axis():
    """ω0 = 0: u = (y, x, 0) is symmetric under the mirrors x <-> y and x <-> −y, so the TT
    state's long axis is the extensional axis (1, 1, 0)/√2, inclination π/4; it is stable
    and its spectrum (spectrum() on a planar, non-shear state) is real at the top."""
    dev = {}
    for p in (6, 8):
        tt = bim.tank_treading(0.05, 1.0, 1.0, p, flow=planar_flow(1.0, 0.0))
        dev[p] = abs(tt.inclination - math.pi / 4)
    sp = bim.spectrum(tt, classes=[0])
    assert sp.leading.real < 0 and sp.leading.imag == 0
    assert dev[6] < STRAIN_ANGLE_TOL_P6
    assert dev[8] < STRAIN_ANGLE_DROP_6_TO_8 * dev[6]


def _fake_branch(monkeypatch, lam, g_of, x_fold=math.inf, imag=0.5):
    """Replace bim.stability._evaluate by a synthetic branch in ω0/s0, checking that
    critical_rotation asks for the planar flow of that ratio at the given λ."""
    import bim.stability as stab

    def fake_evaluate(excess_area, lam_, kappa, p, flow, guess, classes, coarse_degree,
                      jac0=None):
        x = 0.5 * (flow[0, 1] - flow[1, 0])
        assert lam_ == lam
        np.testing.assert_allclose(flow, planar_flow(1.0, x), rtol=0, atol=1e-14)
        if x >= x_fold:
            return None
        g = g_of(x)
        tt = SimpleNamespace(surface=SimpleNamespace(coeffs=np.array([x])), degree=p)
        sig = complex(g, imag) if imag else complex(-math.sqrt(-g) if g < 0 else g, 0.0)
        return (g if imag else sig.real * abs(sig.real)), ("hopf" if imag else "fold"), sig, \
            0, tt, None

    monkeypatch.setattr(stab, "_evaluate", fake_evaluate)


def test_critical_rotation_locates_a_synthetic_hopf_and_fold(monkeypatch):
    """The march in ω0/s0 and the location (shared with critical_lambda) on synthetic
    branches: a Hopf with g = (x − 3)/3 and a fold at x = 4.5 with σ = −√(4.5 − x)."""
    _fake_branch(monkeypatch, 2.0, lambda x: (x - 3.0) / 3.0)
    r = critical_rotation(0.1, 1.0, 6, lam=2.0, omega_start=1.0, rtol=1e-6)
    assert r.kind == "hopf" and abs(r.omega_ratio - 3.0) < 2e-6 * 3.0
    assert r.bracket[0] <= r.omega_ratio <= r.bracket[1] and r.error_estimate < 3e-6
    _fake_branch(monkeypatch, 2.0, lambda x: -(4.5 - x), x_fold=4.5, imag=0.0)
    r = critical_rotation(0.1, 1.0, 6, lam=2.0, omega_start=1.0, rtol=1e-6)
    assert r.kind == "fold" and abs(r.omega_ratio - 4.5) < 2e-6 * 4.5
    assert r.lambda_tilde == pytest.approx(r.omega_ratio / lot_omega_ratio(0.1, 2.0))


def test_critical_rotation_refuses_bad_input():
    for kw in (dict(excess_area=-0.1), dict(kappa=-1.0), dict(degree=1), dict(lam=-1.0),
               dict(omega_start=0.0), dict(growth=1.0)):
        args = dict(excess_area=0.1, kappa=1.0, degree=6) | kw
        with pytest.raises(ValueError, match=next(iter(kw))):
            critical_rotation(**args)


def test_lot_omega_ratio_is_where_lambda_tilde_is_one():
    for delta, lam in ((0.15, 1.0), (0.43, 0.0)):
        x = lot_omega_ratio(delta, lam)
        lt = 4 * x / math.sqrt(30 * math.pi) * (1 + 23 * lam / 32) * math.sqrt(delta)
        assert lt == pytest.approx(1.0, rel=1e-15)


@pytest.mark.slow
def test_critical_rotation_at_ratio_one_is_critical_lambda():
    """ω0/s0 = 1 (s0 = 1) is shear at rate 2, i.e. shear at rate 1 with κ/2
    (test_rate_two_shear_is_shear_at_half_kappa): where critical_lambda(Δ, κ/2) puts λ1,
    critical_rotation(Δ, κ, lam=λ1) puts the crossing at ω0/s0 = 1, to the two location
    errors (|d ln ω_c / d ln λ| = (23λ/32)/(1 + 23λ/32) < 1 at leading order). Measured
    1.6e-9 from 1 (error estimates 2.4e-8 and 2.5e-7), p = 4: about 23 s on 2 cores (95 s
    at load 7)."""
    delta, kappa, p = 0.05, 1.0, 4
    cl = bim.critical_lambda(delta, kappa / 2, p, classes=[0])
    cr = critical_rotation(delta, kappa, p, lam=cl.lambda_c, classes=[0])
    assert cr.kind == cl.kind and cr.block == cl.block
    assert cl.error_estimate < bim.stability.LAMBDA_RTOL * cl.lambda_c
    assert cr.error_estimate < bim.stability.OMEGA_RTOL
    assert abs(cr.omega_ratio - 1.0) <= cr.error_estimate + cl.error_estimate / cl.lambda_c


@pytest.mark.slow
def test_critical_rotation_small_delta_border():
    """At small Δ (κ̄ fixed) the full equations lose TT at a Hopf where Λ̃ = (ω0/s0)·Λ tends to
    √2, linearly in ε = √Δ, as the reduced model does
    (tests/test_reduced_stability.py::test_critical_rotation_small_delta_border_is_lebedev_cainf):
    the leading-order fold Λ̃ = 1 is not the limit (the TT branch outlives it). Measured
    Λ̃_c = 1.42622 (Δ = 0.01) and 1.41998 (Δ = 0.0025), deviations from √2 in the ratio 2.08;
    p = 6, TT block monitored (the critical mode's): about 40 s on 2 cores (55 s at load 4.6)."""
    eps = (0.1, 0.05)
    lt = []
    for e in eps:
        r = critical_rotation(e * e, 0.1 / e, 6, classes=[0])
        assert r.kind == "hopf"
        lt.append(r.lambda_tilde)
    (e1, e2), (l1, l2) = eps, lt
    extrap = (l1 * e2 - l2 * e1) / (e2 - e1)
    assert abs(extrap - math.sqrt(2.0)) < FULL_BORDER_EXTRAP_TOL
    # linear approach: the deviation halves with ε (a square-root or quadratic law would
    # give 1.41 or 4), and it is resolved (well above the tolerance)
    ratio = (l1 - math.sqrt(2.0)) / (l2 - math.sqrt(2.0))
    assert 1.6 < ratio < 2.5
    assert abs(l1 - math.sqrt(2.0)) > 5 * FULL_BORDER_EXTRAP_TOL
