"""bim.evolve: time evolution of the full equations (ROS2 W-method, bim/evolve.py)."""

import numpy as np
import pytest
from _shapes import random_shape
from scipy.linalg import expm

import bim
from bim.sh import get_grid, lm_index

P = 6  # small degree: every right-hand side is one full solve (~0.03-0.07 s here)


def _padded(coeffs, p=P):
    c = np.zeros((p + 1) ** 2)
    c[:coeffs.shape[0]] = coeffs
    return c


def test_single_mode_follows_linear_relaxation():
    # f = δ Y_31 (odd mode) with prescribed Z̄ relaxes as δ exp(r_3 t), r_3 from sphere_rates
    lam, kappa, zbar, delta = 1.0, 0.5, 2.0, 1e-4
    k = lm_index(3, 1)
    c = np.zeros((P + 1) ** 2)
    c[k] = delta
    rate = bim.sphere_rates(P, lam, kappa, zbar)[k]
    t_end = 1.5 / abs(rate)
    traj = bim.evolve(bim.Surface(c, P), lam, kappa, None, t_end, tension_mean=zbar,
                      n_out=3, rtol=1e-3)
    exact = delta * np.exp(rate * traj.times)
    # measured: 1.4e-3 at t_end (integrator, ~rtol per relaxation time; the nonlinear and
    # solver parts are ~1e-6)
    assert np.max(np.abs(traj.coeffs[:, k] / exact - 1.0)) < 3e-3
    # the other coefficients stay at the nonlinear level δ² (measured 2.7e-5 δ)
    others = np.delete(traj.coeffs, k, axis=1)
    assert np.max(np.abs(others)) < 1e-4 * delta
    assert traj.times[0] == 0.0 and traj.times[-1] == t_end
    np.testing.assert_array_equal(traj.tension_mean, zbar)


def test_rotational_flow_rotates_rigidly():
    # κ = 0, free tension: no flow leaves any shape at rest, so u = W X only rotates it
    surf = bim.Surface(_padded(random_shape(3, 4, 0.1)), P)
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    W = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]],
                  [-axis[1], axis[0], 0.0]])
    traj = bim.evolve(surf, 0.5, 0.0, W, 1.0, n_out=2, rtol=1e-4)
    x = get_grid(12).points
    for t, s in zip(traj.times, traj.surfaces, strict=True):
        rotated = surf.evaluate(x @ expm(W * t))  # f(exp(−Wt) x)
        # measured: 1.2e-5 at t = 1 (shape amplitude ~0.1; rtol 1e-4)
        assert np.max(np.abs(s.evaluate(x) - rotated)) < 3e-5
    assert np.max(np.abs(traj.area_drift)) < 1e-7  # measured 1.7e-8
    assert np.max(np.abs(traj.volume_drift)) < 1e-7  # measured 3.1e-8


def test_area_and_volume_conserved_over_20_strain_units():
    c = np.zeros((P + 1) ** 2)
    c[lm_index(2, -2)], c[lm_index(2, 0)], c[lm_index(3, 1)] = 0.1, -0.03, 0.01
    traj = bim.evolve(bim.Surface(c, P), 1.0, 1.0, bim.SHEAR, 20.0, n_out=4)
    # default rtol 1e-3; measured drifts 1.1e-6 (area), 1.8e-6 (volume) after 20 units
    assert np.max(np.abs(traj.area_drift)) < 5e-6
    assert np.max(np.abs(traj.volume_drift)) < 5e-6
    np.testing.assert_allclose(traj.area, traj.surfaces[0].area(), rtol=1e-3)
    # it reached tank treading: inclination settled below π/4, f4 content generated
    assert 0.6 < traj.inclination[-1] < np.pi / 4
    assert abs(traj.inclination[-1] - traj.inclination[-2]) < 1e-4
    assert traj.f4[-1] > 1e-3 and traj.f2[-1] > 0.1
    assert np.all(np.diff(traj.steps) >= 0) and traj.rhs_calls[-1] >= 2 * traj.steps[-1]


def test_fixed_step_order_two():
    # ROS2 is second order for any approximate J, but the O(h³) terms carry (γ h J)², so
    # the order shows once γ h |r_max| << 1: here |r_max| = 4.0, γ h |r_max| <= 0.21.
    # Measured order here: 1.91 (t_end = 0.5 with (8,16,32) steps: 1.78, (16,32,64): 1.86);
    # in the stiff range (γ h |r_max| ~ 1-5, free tension in shear) it is 1.0-1.4 (docs/evolve.md).
    surf = bim.Surface(_padded(random_shape(7, 4, 0.05)), P)
    t_end, ns = 0.25, (8, 16, 32)
    ends = [bim.evolve(surf, 1.0, 0.05, bim.SHEAR, t_end, tension_mean=0.5, n_out=1,
                       dt=t_end / n).coeffs[-1] for n in ns]
    order = np.log2(np.linalg.norm(ends[0] - ends[1]) / np.linalg.norm(ends[1] - ends[2]))
    assert order > 1.8


@pytest.mark.parametrize("kw", [
    dict(lam=-1.0), dict(lam=np.nan), dict(lam=1 + 1j), dict(kappa=-0.1),
    dict(kappa=np.inf), dict(t_end=0.0), dict(t_end=-1.0), dict(t_end=np.nan),
    dict(t_end="1"), dict(flow=np.eye(3)), dict(flow=np.zeros((2, 2))),
    dict(flow="shear"), dict(tension_mean=np.nan), dict(surf=np.zeros(49)),
    dict(rtol=0.0), dict(dt=-0.1), dict(n_out=0), dict(t_out=[0.5, 0.2]),
    dict(jacobian="exact"),
])
def test_bad_input_raises_value_error(kw):
    args = dict(surf=bim.Surface(_padded(random_shape(1, 2, 0.05)), P), lam=1.0,
                kappa=1.0, flow=bim.SHEAR, t_end=1.0)
    extra = {k: v for k, v in kw.items() if k not in args}
    args.update({k: v for k, v in kw.items() if k in args})
    with pytest.raises(ValueError):
        bim.evolve(args.pop("surf"), args.pop("lam"), args.pop("kappa"), args.pop("flow"),
                   args.pop("t_end"), **extra)


def test_unresolved_shape_raises_evolution_error_with_time():
    # prescribed Z̄ = −10 with κ = 0.1: every degree up to ~9 grows (r_6 ≈ +9), the top
    # degrees fill up and the run must stop, not return a garbage shape
    surf = bim.Surface(_padded(random_shape(5, 4, 0.02)), P)
    with pytest.raises(bim.EvolutionError, match=r"t = \d") as info:
        bim.evolve(surf, 1.0, 0.1, None, 5.0, tension_mean=-10.0)
    err = info.value
    assert isinstance(err, RuntimeError)
    assert 0.0 < err.time < 5.0
    assert err.trajectory.times[-1] < err.time
