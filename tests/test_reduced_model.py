"""Flows, signs, constraint and input validation of the reduced model."""

import math

import numpy as np
import pytest
from scipy.linalg import expm

from reduced import basis
from reduced.dynamics import integrate
from reduced.flows import decompose, planar_flow, rotation_flow, simple_shear
from reduced.model import ReducedModel
from reduced.stability import tt_angle, tt_fixed_point

ROUNDOFF_TOL = 1e-14
ODE_TOL = 1e-7  # solve_ivp with rtol 1e-10, atol 1e-12 over a few time units


def test_shear_decomposition():
    S, Om = decompose(simple_shear())
    assert np.allclose(S, [[0, 0.5, 0], [0.5, 0, 0], [0, 0, 0]], atol=0)
    assert np.allclose(Om, [0, 0, 0.5], atol=0)  # x × Ω = W x: minus half the curl
    rng = np.random.default_rng(0)
    G = rng.standard_normal((3, 3))
    G -= np.trace(G) / 3 * np.eye(3)
    S, Om = decompose(G)
    x = rng.standard_normal(3)
    assert np.abs(np.cross(x, Om) - 0.5 * (G - G.T) @ x).max() < ROUNDOFF_TOL * 10
    assert np.allclose(planar_flow(0.5, 0.5), simple_shear(), atol=0)


def test_rotational_flow_rotates_shape_rigidly():
    """In u = w × X the shape relaxes exactly as without flow, carried round with the fluid."""
    delta, lam, ca = 0.3, 2.0, 5.0
    rng = np.random.default_rng(1)
    c0 = np.concatenate([rng.standard_normal(5), 0.3 * rng.standard_normal(9)])
    w = np.array([0.2, -0.4, 0.7])
    rest = ReducedModel(delta, lam=lam, ca=ca, flow=np.zeros((3, 3)))
    rot = ReducedModel(delta, lam=lam, ca=ca, flow=rotation_flow(w))
    c0 = rest.normalize(c0)
    t = 1.5
    kw = dict(t_eval=[0.0, t], rtol=1e-11, atol=1e-13, method="DOP853")
    c_rest = integrate(rest, c0, t, **kw).c[-1]
    c_rot = integrate(rot, c0, t, **kw).c[-1]
    K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    Qt = expm(t * K)  # the fluid rotates points by Q(t) = exp(t [w]×)
    # rotated shape: f_rot(x) = f_rest(Q(t)ᵀ x)
    p2, p4 = basis.project_callable(
        lambda x: basis.eval_f2(c_rest[:5], x @ Qt) + basis.eval_f4(c_rest[5:], x @ Qt), 10)
    assert np.abs(c_rot - np.concatenate([p2, p4])).max() < ODE_TOL
    # and it did move: the rotation is not trivial over this time
    assert np.abs(c_rot - c_rest).max() > 0.1


@pytest.mark.parametrize("lam", [0.0, 1.0, 3.0])
def test_tt_angle_between_flow_and_extensional_axis(lam):
    m = ReducedModel(0.2, lam=lam, ca=10.0)
    fp = tt_fixed_point(m)
    assert fp.converged
    ang = tt_angle(fp.c)
    assert 0.0 < ang < math.pi / 4


def exact_excess_area(model, c, degree=40):
    """A − 4π of the radial graph R = x(1 + f) by quadrature (f from the reduced expansion)."""
    pts, w = basis.sphere_cubature(degree)
    e = model.eps
    c2, c4 = c[:5], c[5:]
    f = model.shape(c, pts)
    # formal gradients of the homogeneous pieces; the tangential part is ∇f − x (x·∇f)
    g = e * 2 * pts @ basis.f2_matrix(c2) + e * e * np.einsum("nmk,m->nk", basis.grad_y4(pts), c4)
    gs = g - pts * np.einsum("nk,nk->n", pts, g)[:, None]
    R = 1 + f
    return float(w @ (R * np.sqrt(R * R + np.einsum("nk,nk->n", gs, gs)))) - 4 * math.pi


def test_excess_area_conserved_along_trajectory():
    errs = []
    for delta in (0.04, 0.16):
        m = ReducedModel(delta, lam=3.0, ca=2.0)
        c0 = m.normalize(np.array([0.5, 0.1, -0.3, 0.2, 0.4] + [0.0] * 9))
        tr = integrate(m, c0, 20.0, t_eval=np.linspace(0, 20, 5), rtol=1e-10, atol=1e-12)
        assert tr.ok
        norms = [m.excess_area_norm(c) for c in tr.c]
        assert max(abs(n - 1) for n in norms) < ODE_TOL  # the constraint, exactly
        errs.append(max(abs(exact_excess_area(m, c) / delta - 1) for c in tr.c))
    # the true excess area agrees with Δ to O(ε²) relative: error ratio ≈ (0.16/0.04) = 4
    ratio = errs[1] / errs[0]
    assert 2.5 < ratio < 6.0, errs


@pytest.mark.parametrize(
    "kw",
    [dict(delta=-0.1, lam=1, ca=1), dict(delta=0.0, lam=1, ca=1),
     dict(delta=4 * math.pi, lam=1, ca=1),
     dict(delta=13.0, lam=1, ca=1), dict(delta=math.nan, lam=1, ca=1),
     dict(delta=math.inf, lam=1, ca=1), dict(delta=0.3, lam=-1, ca=1),
     dict(delta=0.3, lam=math.nan, ca=1), dict(delta=0.3, lam=1, ca=-2),
     dict(delta=0.3, lam=1, ca=math.nan), dict(delta=0.3, lam=1, kappa_bar=-1),
     dict(delta=0.3, lam=1, kappa_bar=math.inf), dict(delta=0.3, lam=1)],
)
def test_rejected_inputs(kw):
    with pytest.raises(ValueError):
        ReducedModel(**kw)


def test_rejected_state_and_flow():
    m = ReducedModel(0.3, lam=1, ca=1)
    with pytest.raises(ValueError):
        m.rhs_z0(np.zeros(13))
    with pytest.raises(ValueError):
        ReducedModel(0.3, lam=1, ca=1, flow=np.eye(3))  # not traceless
    with pytest.raises(ValueError):
        ReducedModel(0.3, lam=1, ca=1, flow=np.full((3, 3), np.nan))
    with pytest.raises(ValueError):
        integrate(m, np.full(14, np.nan), 1.0)


def test_ca_inf_is_kappa_zero_and_z0_ratio():
    m = ReducedModel(0.3, lam=1, ca=math.inf)
    assert m.kappa_bar == 0.0
    c = m.normalize(np.array([0.5, 0, 0, 0, 0.5] + [0.0] * 9))
    d, z0 = m.rhs_z0(c)
    # Z0 makes the excess area stationary
    assert abs(m.excess_area_gradient(c) @ d) < 1e-12


def test_effective_vorticity_reduced_in_tt():
    """Paper: the shape correction of ω makes the effective vorticity smaller than Ω in TT."""
    m = ReducedModel(0.3, lam=2.0, ca=10.0)
    fp = tt_fixed_point(m)
    om = m.effective_rotation(fp.c)
    assert abs(om[0]) < ROUNDOFF_TOL and abs(om[1]) < ROUNDOFF_TOL  # in-plane TT: ω ∥ z
    assert 0 < om[2] < m.Omega[2]
    # ω − Ω = ε e_jkl (S A)_kl, checked against the explicit Levi-Civita sum
    from itertools import permutations

    A = basis.f2_matrix(fp.c[:5])
    SA = m.S @ A
    eps_tensor = np.zeros((3, 3, 3))
    for p in permutations(range(3)):
        eps_tensor[p] = np.linalg.det(np.eye(3)[list(p)])
    assert np.abs(om - m.Omega - m.eps * np.einsum("jkl,kl->j", eps_tensor, SA)).max() < \
        ROUNDOFF_TOL
