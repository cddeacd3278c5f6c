"""bim.motion: the attractor of the full dynamics (docs/conventions.md §15).

Analytic cases first: the return map and its convergence test on synthetic signals with known
sections; then the full dynamics on exact results that do not come from the paper: a TT state is
classified TT (it is the steady state Newton finds, stable in every class), and at λ -> ∞ a
spheroid tumbles as a rigid body with Jeffery's period 2π(r + 1/r); a run too short to converge
is "undetermined".
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import bim
from bim.motion import (
    CONTRACTION_MAX,
    MOTION_TOL,
    SPIN_ANGLE,
    decays_to_zero,
    default_start,
    inplane_direction,
    motion,
    out_of_plane_fraction,
    return_map,
    sequence_converged,
)

# --------------------------------------------------------------------------- analytic


def test_sequence_converged_geometric():
    """x_n = 1 + 0.5^n: converged once the extrapolated remaining change 0.5^n is below tol,
    and the estimate is the exact remaining change."""
    x = 1.0 + 0.5 ** np.arange(12)
    ok, rest = sequence_converged(x, tol=1e-3, noise=0.0)
    assert ok
    assert rest == pytest.approx(0.5**11, rel=1e-12)
    ok, rest = sequence_converged(x[:6], tol=1e-3, noise=0.0)  # remaining 0.5^5 = 0.03
    assert not ok and rest == pytest.approx(0.5**5, rel=1e-12)


def test_sequence_not_contracting():
    """A sequence whose differences shrink by more than CONTRACTION_MAX per step (a slow
    transient) is never converged, whatever the size of its differences."""
    q = 0.5 * (1.0 + CONTRACTION_MAX)
    x = 1.0 + 1e-3 * q ** np.arange(20)
    assert sequence_converged(x, tol=1.0, noise=0.0) == (False, math.inf)
    assert not sequence_converged([1.0, 2.0, 3.0], tol=1.0)[0]  # too few values


def test_decay_to_zero_against_a_limit_cycle():
    """Swings A q^k (a damped focus, even at q = 0.95 near a Hopf) decay to zero; swings
    a* + B q^k (approach to a limit cycle) do not; a noisy or growing sequence does not."""
    k = np.arange(8)
    for q in (0.5, 0.95):
        ok, limit = decays_to_zero(0.4 * q**k)
        assert ok and abs(limit) < 1e-12
    ok, limit = decays_to_zero(0.3 + 0.2 * 0.7**k)
    assert not ok and limit == pytest.approx(0.3, rel=1e-12)
    assert not decays_to_zero(0.4 * 1.05**k)[0]
    assert not decays_to_zero([0.4, 0.3, 0.29, 0.1, 0.09])[0]  # ratios that disagree


def test_return_map_vb_synthetic():
    """ψ = 0.1 + a sin(2πt/T): VB, the periods T and the extremes 0.1 ± a."""
    T, a = 7.3, 0.4
    t = np.arange(0.0, 60.0, 0.05)
    rmap = return_map(t, 0.1 + a * np.sin(2 * np.pi * t / T))
    assert rmap["kind"] == "VB"
    assert np.allclose(rmap["periods"], T, atol=1e-3)  # linear interpolation of crossings
    assert np.allclose(rmap["maxima"], 0.1 + a, atol=1e-5)  # parabolic refinement
    assert np.allclose(rmap["minima"], 0.1 - a, atol=1e-5)


def test_return_map_tb_synthetic():
    """A long axis turning at the rate of Jeffery's orbit, tan ψ = r tan(−2πt/T): TB with
    period T (a full turn)."""
    T, r = 12.7, 1.3
    t = np.arange(0.0, 70.0, 0.1)
    psi = np.arctan2(r * np.sin(-2 * np.pi * t / T), np.cos(-2 * np.pi * t / T))
    psi = np.mod(psi + 0.5 * np.pi, np.pi) - 0.5 * np.pi
    rmap = return_map(t, psi)
    assert rmap["kind"] == "TB"
    assert len(rmap["periods"]) >= 8
    assert np.allclose(rmap["periods"], T, rtol=1e-3)


def test_signals_of_the_start():
    """The default start: long axis at π/4 in the plane, out-of-plane fraction ~ the tilt."""
    s = default_start(0.1, 6, tilt=1e-3)
    assert inplane_direction(s.coeffs) == pytest.approx(np.pi / 4, abs=1e-4)
    z = out_of_plane_fraction(s.coeffs)
    assert 1e-3 < z < 3e-3  # ∂(P2(x·n))/∂tilt / P2 norm: √3 · tilt
    assert out_of_plane_fraction(default_start(0.1, 6, tilt=0.0).coeffs) < 1e-14


def test_bad_input():
    with pytest.raises(ValueError, match="degree"):
        motion(0.1, 1.0, 1.0, 6, start=default_start(0.1, 4))
    with pytest.raises(ValueError, match="flow"):
        motion(0.1, 1.0, 1.0, 6, flow=np.zeros((3, 3)))
    with pytest.raises(ValueError, match="dt_out"):
        motion(0.1, 1.0, 1.0, 6, chunk=1.0, dt_out=0.5)
    with pytest.raises(ValueError, match="kappa"):
        motion(0.1, 1.0, 0.0, 6)


# --------------------------------------------------------------------------- full dynamics


def test_tt_state_is_classified_tt():
    """Δ = 0.1, λ = 1, Ca = 1 (stable TT, all eigenvalues below −3): from the default start the
    motion is TT, its state the TT state tank_treading finds (to the Newton tolerance), stable
    out of the plane (the class-1 eigenvalue)."""
    p = 6
    m = motion(0.1, 1.0, 1.0, p, t_max=60.0)
    assert m.kind == "TT" and m.converged and m.period is None
    ref = bim.tank_treading(0.1, 1.0, 1.0, p)
    assert np.linalg.norm(m.state.coeffs - ref.coeffs) < 1e-6 * np.linalg.norm(ref.coeffs[1:])
    assert m.inclination == (inplane_direction(m.state.coeffs),) * 2
    assert m.out_of_plane is False and m.out_of_plane_stable is True
    assert m.out_of_plane_growth == pytest.approx(ref.spectrum().by_block(1)[0].real, rel=1e-6)


def _spheroid(delta, p, angle=math.pi / 4, elevation=0.0):
    """A prolate spheroid of volume 4π/3 and area 4π + Δ, long axis at ``angle`` in the shear
    plane, raised by ``elevation`` out of it, and its aspect ratio r."""
    def area(r):
        a, b = r ** (2 / 3), r ** (-1 / 3)
        e = math.sqrt(1 - b * b / (a * a))
        return 2 * math.pi * b * b * (1 + a / (b * e) * math.asin(e))

    r = brentq(lambda r: area(r) - 4 * math.pi - delta, 1.0 + 1e-9, 10.0)
    a, b = r ** (2 / 3), r ** (-1 / 3)
    n = np.array([math.cos(angle) * math.cos(elevation), math.sin(angle) * math.cos(elevation),
                  math.sin(elevation)])
    surf = bim.Surface.from_function(
        lambda x: 1.0 / np.sqrt((x @ n) ** 2 / a**2 + (1 - (x @ n) ** 2) / b**2) - 1.0, p)
    return r, surf


#: Jeffery's period is for a rigid spheroid (λ = ∞); at λ = 1e4 the membrane still moves at
#: O(1/λ) and the degree-6 spheroid is one to ~1e-4: the converged relative gap, measured with
#: tight integrators (ROS34PW2 at rtol 1e-5: +5.2e-4; ROS2 at rtol 1e-4: +4.8e-4), is 5e-4; the
#: test's run (ROS34PW2, rtol 1e-4) measures +4.0e-4
JEFFERY_PERIOD_RTOL = 8e-4


@pytest.mark.slow
def test_rigid_limit_tumbles_with_jeffery_period():
    """λ = 1e4: the spheroid of Δ = 0.05 (r = 1.163) tumbles with period 2π(r + 1/r) (Jeffery
    1922; 12.711, against 4π = 12.566 for a sphere)."""
    r, s = _spheroid(0.05, 6)
    m = motion(0.05, 1e4, 1.0, 6, start=s, t_max=100.0, chunk=10.0, rtol=1e-4)
    assert m.kind == "TB" and m.converged
    assert m.period == pytest.approx(2 * math.pi * (r + 1 / r), rel=JEFFERY_PERIOD_RTOL)
    assert abs(m.period - 4 * math.pi) > 10 * JEFFERY_PERIOD_RTOL * m.period  # not the sphere's
    assert m.inclination == (-0.5 * math.pi, 0.5 * math.pi)


@pytest.mark.slow
def test_rigid_spheroid_tilted_out_of_the_plane_kayaks():
    """λ = 1e4, the spheroid's long axis raised 30° out of the shear plane: a rigid spheroid
    stays on its Jeffery orbit, its axis precessing about the vorticity (kayaking). The z-odd
    fraction settles (chunks of one Jeffery period) and the long axis keeps far from the
    vorticity axis (measured: mean tilt 60.2°, z = 0.752, 18 s)."""
    r, s = _spheroid(0.05, 6, elevation=math.radians(30.0))
    period = 2 * math.pi * (r + 1 / r)
    m = motion(0.05, 1e4, 1.0, 6, start=s, t_max=6 * period, chunk=period, rtol=1e-4)
    assert m.kind == "kayaking" and m.converged and m.out_of_plane is True
    assert m.tilt > SPIN_ANGLE and m.period is None


def test_too_short_is_undetermined():
    """A near-rigid vesicle (λ = 1e4) followed for 8 strain units (less than a turn of its
    tumbling): no converged return map, so "undetermined", with the reason, and no period."""
    m = motion(0.05, 1e4, 1.0, 4, t_max=8.0, chunk=4.0)
    assert m.kind == "undetermined" and not m.converged and m.period is None
    assert "t_max" in m.reason
    assert m.trajectory.times[-1] == pytest.approx(8.0)


def test_stationary_quasi_periodic_cycle():
    """A quasi-periodic VB (a second frequency modulating the swing by ±3%) never converges
    as a fixed point of the return map, but its means are stationary: read as VB with the mean
    period; a swing that keeps growing is not stationary."""
    from bim.motion import STATIONARY_ANGLE_TOL, _stationary

    t = np.arange(0.0, 200.0, 0.05)
    T = 13.6
    psi = 0.05 + 0.4 * (1 + 0.03 * np.sin(2 * np.pi * t / (T * 2.7))) * np.sin(2 * np.pi * t / T)
    rmap = return_map(t, psi)
    assert not sequence_converged(rmap["maxima"], MOTION_TOL)[0]
    period, incl, why = _stationary(rmap)
    assert period == pytest.approx(T, rel=1e-3) and "stationary" in why
    assert incl[1] == pytest.approx(0.45, abs=STATIONARY_ANGLE_TOL)
    growing = 0.05 + 0.2 * (1 + t / 100) * np.sin(2 * np.pi * t / T)
    assert _stationary(return_map(t, growing)) is None
