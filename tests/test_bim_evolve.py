"""bim.evolve: time evolution of the full equations (W-methods ROS34PW2 and ROS2,
bim/evolve.py, bim/_rosenbrock.py)."""

import numpy as np
import pytest
from _shapes import random_shape
from scipy.linalg import expm

import bim
from bim import _rosenbrock as ros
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
                      n_out=20, rtol=1e-3)
    exact = delta * np.exp(rate * traj.times)
    # measured: 6.8e-4 (integrator, below rtol per relaxation time; ROS2: 1.4e-3; the
    # nonlinear and solver parts are ~1e-6), at the 19 interpolated outputs no larger
    assert np.max(np.abs(traj.coeffs[:, k] / exact - 1.0)) < 1.5e-3
    # dense output: the 20 outputs cost no steps (9 steps, 37 RHS as with one output)
    one = bim.evolve(bim.Surface(c, P), lam, kappa, None, t_end, tension_mean=zbar,
                     n_out=1, rtol=1e-3)
    assert traj.steps[-1] == one.steps[-1] < 20
    np.testing.assert_array_equal(traj.coeffs[-1], one.coeffs[-1])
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
    traj = bim.evolve(surf, 0.5, 0.0, W, 1.0, n_out=2, rtol=1e-5)
    x = get_grid(12).points
    for t, s in zip(traj.times, traj.surfaces, strict=True):
        rotated = surf.evaluate(x @ expm(W * t))  # f(exp(−Wt) x)
        # measured: 7.6e-6 at t = 1 (shape amplitude ~0.1; rtol 1e-5, 32 steps, 129 RHS;
        # ROS2 needs rtol 1e-4, 90 steps, 181 RHS for 1.2e-5)
        assert np.max(np.abs(s.evaluate(x) - rotated)) < 2e-5
    # with J = 0 (κ = 0) the method is explicit: its amplitude error shows in the area
    assert np.max(np.abs(traj.area_drift)) < 1e-6  # measured 4.5e-7
    assert np.max(np.abs(traj.volume_drift)) < 1e-6  # measured 3.5e-7


def test_area_and_volume_conserved_over_20_strain_units():
    c = np.zeros((P + 1) ** 2)
    c[lm_index(2, -2)], c[lm_index(2, 0)], c[lm_index(3, 1)] = 0.1, -0.03, 0.01
    traj = bim.evolve(bim.Surface(c, P), 1.0, 1.0, bim.SHEAR, 20.0, n_out=4)
    # default rtol 1e-3; measured drifts 2.5e-6 (area), 2.1e-6 (volume) after 20 units, in
    # 20 steps, 81 RHS (ROS2: 1.1e-6, 1.8e-6 in 50 steps, 102 RHS); last inclination change
    # 5.9e-5
    assert np.max(np.abs(traj.area_drift)) < 5e-6
    assert np.max(np.abs(traj.volume_drift)) < 5e-6
    np.testing.assert_allclose(traj.area, traj.surfaces[0].area(), rtol=1e-3)
    # it reached tank treading: inclination settled below π/4, f4 content generated
    assert 0.6 < traj.inclination[-1] < np.pi / 4
    assert abs(traj.inclination[-1] - traj.inclination[-2]) < 1e-4
    assert traj.f4[-1] > 1e-3 and traj.f2[-1] > 0.1
    assert np.all(np.diff(traj.steps) >= 0) and traj.rhs_calls[-1] >= 4 * traj.steps[-1]
    assert traj.method == bim.evolve.__kwdefaults__["method"] == "ros34pw2"


def _observed_order(ends):
    return np.log2(np.linalg.norm(ends[0] - ends[1]) / np.linalg.norm(ends[1] - ends[2]))


@pytest.mark.parametrize("name", ["ros2", "ros34pw2"])
def test_tableau_order_holds_for_any_jacobian(name):
    # a W-method's order conditions do not involve J: on a small nonlinear system with a
    # random diagonal-plus-rank-one J the solution shows the tableau's order and the
    # embedded one its order (measured with n = 64, 128, 256 steps: 1.95 / 0.99 for ROS2,
    # whose large γ delays the asymptotic range; 3.00 / 2.00 for ROS34PW2)
    tab = ros.TABLEAUS[name]
    rng = np.random.default_rng(0)
    D, u, v = -np.abs(rng.normal(size=4)), rng.normal(size=4), rng.normal(size=4)

    def F(y):
        return np.array([-y[0] + y[1] ** 2, -2 * y[1] + np.sin(y[0]),
                         0.5 * y[2] * y[0] - y[3], y[2] - 0.1 * y[3] ** 3])

    def integrate(n, embedded):
        y, h = np.array([0.5, 0.3, -0.2, 0.4]), 1.0 / n
        for _ in range(n):
            y_new, err = ros.w_step(tab, F, y, h, D, F(y), u, v)
            y = y_new - err if embedded else y_new
        return y

    for embedded, order in ((False, tab.order), (True, tab.embedded_order)):
        ends = [integrate(n, embedded) for n in (64, 128, 256)]
        assert abs(_observed_order(ends) - order) < 0.1


def test_fixed_step_order_two_of_ros2_when_mildly_stiff():
    # ROS2 is second order for any approximate J, but the O(h³) terms carry (γ h J)², so
    # the order shows once γ h |r_max| << 1: here |r_max| = 4.0, γ h |r_max| <= 0.21.
    # Measured order here: 1.91 (t_end = 0.5 with (8,16,32) steps: 1.78, (16,32,64): 1.86);
    # in the stiff range it falls to 0.8-1.2 (next test, docs/evolve.md).
    surf = bim.Surface(_padded(random_shape(7, 4, 0.05)), P)
    t_end, ns = 0.25, (8, 16, 32)
    ends = [bim.evolve(surf, 1.0, 0.05, bim.SHEAR, t_end, tension_mean=0.5, n_out=1,
                       dt=t_end / n, method="ros2").coeffs[-1] for n in ns]
    assert _observed_order(ends) > 1.8


#: the order the issue asks of the default scheme in the stiff free-tension regime
STIFF_ORDER_MIN = 1.8
#: ROS2 there (measured 1.02): below this the regime is stiff enough to reduce its order
ROS2_STIFF_ORDER_MAX = 1.3


def test_fixed_step_order_in_the_stiff_free_tension_regime():
    # free tension, κ = 1, λ = 1, shear (docs/evolve.md's case): |r_6| = 89, so the steps
    # t_end/n = 1/8 .. 1/32 have h |r_max| = 11 .. 2.8. Measured (differences of n = 4, 8,
    # 16 over t_end = 0.5): ROS34PW2 2.62, ROS2 1.02 (against a tight reference over one
    # strain unit: ROS34PW2 2.7-3.1, ROS2 0.8-1.2)
    c = np.zeros((P + 1) ** 2)
    c[lm_index(2, -2)], c[lm_index(2, 0)], c[lm_index(3, 1)] = 0.1, -0.03, 0.01
    surf, t_end = bim.Surface(c, P), 0.5
    order = {}
    for method in ("ros34pw2", "ros2"):
        ends = [bim.evolve(surf, 1.0, 1.0, bim.SHEAR, t_end, n_out=1, dt=t_end / n,
                           method=method).coeffs[-1] for n in (4, 8, 16)]
        order[method] = _observed_order(ends)
    assert order["ros34pw2"] > STIFF_ORDER_MIN, order
    assert order["ros2"] < ROS2_STIFF_ORDER_MAX, order


@pytest.mark.parametrize("kw", [
    dict(lam=-1.0), dict(lam=np.nan), dict(lam=1 + 1j), dict(kappa=-0.1),
    dict(kappa=np.inf), dict(t_end=0.0), dict(t_end=-1.0), dict(t_end=np.nan),
    dict(t_end="1"), dict(flow=np.eye(3)), dict(flow=np.zeros((2, 2))),
    dict(flow="shear"), dict(tension_mean=np.nan), dict(surf=np.zeros(49)),
    dict(rtol=0.0), dict(dt=-0.1), dict(n_out=0), dict(t_out=[0.5, 0.2]),
    dict(jacobian="exact"), dict(method="rk4"),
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
