"""Rotated-grid transforms, Wigner rotations and the singular layer operators of bim."""

import numpy as np
import pytest

import bim
from bim import fields as fl
from bim import operators as op
from bim import quadrature as qd
from bim.sh import SHGrid

# transforms and rotations are exact up to rounding (measured ~2e-15 .. 8e-14 at p = 7..12)
TRANSFORM_TOL = 3e-13
# unit sphere: S and D are exact at q = 2p (azimuthal averages of the kernels times |r| are
# polynomials); measured 2e-15 at p = 10
SPHERE_EIG_TOL = 1e-13
# PV identity  Σ_q K N J W = −½ I  on non-spherical shapes, max over the two shapes:
# measured 8.5e-9 at (p, q) = (12, 24) and 3.6e-11 at (16, 32)
PV_TOL = {(12, 24): 2e-8, (16, 32): 1e-10}
# ∫ G·N dA = 0: limited by the degree-p interpolation of N; measured (random shape, ellipsoid)
# 1.5e-5, 3.8e-6 at p = 12 and 1.6e-6, 2.9e-7 at p = 16
SN_TOL = {12: 2e-5, 16: 2e-6}


def _ry(t):
    return np.array([[np.cos(t), 0, np.sin(t)], [0, 1, 0], [-np.sin(t), 0, np.cos(t)]])


def _rz(t):
    return np.array([[np.cos(t), -np.sin(t), 0], [np.sin(t), np.cos(t), 0], [0, 0, 1]])


def _shape(x, eps):
    """A smooth non-spherical radial graph (degrees 2..4, odd ones included)."""
    return (eps * (x[:, 0] ** 2 - x[:, 2] ** 2) + 0.3 * eps * x[:, 0] * x[:, 1] * x[:, 2]
            + 0.2 * eps * x[:, 1] ** 4 + 0.1 * eps * x[:, 1])


def _ellipsoid(x, axes=(1.2, 1.0, 0.85)):
    a, b, c = axes
    return 1.0 / np.sqrt((x[:, 0] / a) ** 2 + (x[:, 1] / b) ** 2 + (x[:, 2] / c) ** 2) - 1.0


def test_transforms_match_shgrid_and_are_adjoint():
    p = 9
    grid, sh = qd.sphere_grid(p), SHGrid(p)
    rng = np.random.default_rng(0)
    a = rng.standard_normal(((p + 1) ** 2, 2))
    vals = qd.synth(grid, grid.P, a)
    assert np.abs(vals.reshape(-1, 2) - sh.synthesis(a)).max() < TRANSFORM_TOL
    back = qd.proj(grid, grid.PT, vals * grid.weights[:, :, None])
    assert np.abs(back - a).max() < TRANSFORM_TOL
    c = rng.standard_normal((3, (p + 1) ** 2, 2))
    c[1:, 0] = 0.0
    v = qd.vsh_synth(grid, *c)
    assert np.abs(qd.vsh_proj(grid, v * grid.weights[:, :, None, None]) - c).max() < TRANSFORM_TOL
    g = rng.standard_normal(v.shape)
    assert abs(np.sum(g * v) - np.sum(qd.vsh_proj(grid, g) * c)) < TRANSFORM_TOL * np.sum(g * g)
    # the Ψ part is the unit-sphere gradient
    grad = fl.vsh_synthesis(grid, np.stack([0 * a[:, 0], np.sqrt(sh.l_of * (sh.l_of + 1.0))
                                            * a[:, 0], 0 * a[:, 0]]))
    assert np.abs(grad - sh.gradient(a[:, 0])).max() < TRANSFORM_TOL * p


def test_rotations_of_coefficients():
    p = 12
    sh = SHGrid(p)
    rng = np.random.default_rng(1)
    pts = rng.standard_normal((20, 3))
    pts /= np.linalg.norm(pts, axis=1)[:, None]
    f = rng.standard_normal(sh.ncoef)
    for alpha in (0.3, 2.5):
        lhs = sh.evaluate(f, pts @ _rz(alpha).T)
        rhs = sh.evaluate(qd.rotate_z(f[:, None], alpha)[:, 0], pts)
        assert np.abs(lhs - rhs).max() < TRANSFORM_TOL
    for theta in (0.4, 1.9, 3.0):
        D = qd.wigner_y(p, [theta])
        c = qd.apply_wigner([d[0] for d in D], f[:, None], transpose=True)[:, 0]
        assert np.abs(sh.evaluate(f, pts @ _ry(theta).T) - sh.evaluate(c, pts)).max() \
            < TRANSFORM_TOL


def test_singular_weights_integrate_inverse_distance():
    """``Σ W g = ∫ g/|y − e_z| d²y`` exactly for polynomials g of degree ≤ q.

    With t = cosθ and 1/|y − e_z| = Σ_n P_n(t): ∫ 1/|y − e_z| = 4π;
    z³ = (2/5)P_3 + (3/5)P_1 gives 2π(4/35 + 2/5) = 36π/35; the azimuthal mean of x² is
    1/3 − P_2/3, giving 2π(2/3 − 2/15) = 16π/15.
    """
    grid, W = qd.rotated_grid(10, 10)
    y = grid.points
    inv_dist = 1.0 / np.sqrt(2.0 - 2.0 * y[..., 2])  # W contains |y − e_z|: divide it out
    assert abs(np.sum(W[:, None] * inv_dist) - 4 * np.pi) < TRANSFORM_TOL
    g = y[..., 2] ** 3 + y[..., 0] ** 2
    assert abs(np.sum(W[:, None] * g * inv_dist) - (36 * np.pi / 35 + 16 * np.pi / 15)) \
        < TRANSFORM_TOL


@pytest.fixture(scope="module")
def sphere_ops():
    p = 10
    return p, op.assemble_layers(np.zeros((p + 1) ** 2), p, q=2 * p)


def test_sphere_eigenvalues(sphere_ops):
    """S and D on the unit sphere are diagonal in VSH with the Lamb eigenvalues.

    Uniform density: S e = (2/3) e; rigid motions: D = −½.
    """
    p, ops = sphere_ops
    ncoef = (p + 1) ** 2
    S2, _, D2, _ = op.sphere_blocks(1)
    assert np.allclose(S2 @ [1.0, np.sqrt(2.0)], [2 / 3, 2 * np.sqrt(2.0) / 3], atol=1e-15)
    assert np.allclose(D2 @ [1.0, np.sqrt(2.0)], [-0.5, -np.sqrt(2.0) / 2], atol=1e-15)
    err_s = err_d = 0.0
    for l in range(p + 1):
        S2, s_phi, D2, d_phi = op.sphere_blocks(l)
        for m in range(-l, l + 1):
            k = l * l + l + m
            for comp in range(3 if l else 1):
                c = np.zeros((3, ncoef))
                c[comp, k] = 1.0
                want_s, want_d = np.zeros_like(c), np.zeros_like(c)
                if l == 0:
                    want_d[0, k] = 0.5
                elif comp < 2:
                    want_s[:2, k], want_d[:2, k] = S2[:, comp], D2[:, comp]
                else:
                    want_s[2, k], want_d[2, k] = s_phi, d_phi
                err_d = max(err_d, np.abs(ops.double(c) - want_d).max())
                # every degree up to p: a degree-p VSH density has Cartesian degree p + 1,
                # which the density grid resolves
                dgrid = ops.density_grid
                dens = fl.vsh_synthesis(qd.sphere_grid(p, dgrid.nlat, dgrid.nphi), c)
                err_s = max(err_s, np.abs(ops.single(dens) - want_s).max())
    assert err_s < SPHERE_EIG_TOL
    assert err_d < SPHERE_EIG_TOL


@pytest.mark.parametrize("shape", ["random", "ellipsoid"])
def test_pv_identity_nonspherical(shape):
    """PV∫ K_ijk N_k dA' = −½ δ_ij: the assembled local term −Σ K N J W − ½I vanishes,
    with spectral convergence in the quadrature degree q."""
    errs = {}
    for p, q in PV_TOL:
        x = SHGrid(p).points
        f = _shape(x, 0.3) if shape == "random" else _ellipsoid(x)
        ops = op.assemble_layers(SHGrid(p).analysis(f), p, q=q)
        errs[(p, q)] = np.abs(ops.local).max()
    for key, tol in PV_TOL.items():
        assert errs[key] < tol, (key, errs[key])
    assert errs[(16, 32)] < 1e-2 * errs[(12, 24)]


@pytest.mark.parametrize("shape", ["random", "ellipsoid"])
def test_single_layer_of_normal_vanishes(shape):
    """∫ G·N dA = 0 on a non-spherical closed surface (spectral in p)."""
    errs = {}
    for p in SN_TOL:
        sh = SHGrid(p)
        f = _shape(sh.points, 0.3) if shape == "random" else _ellipsoid(sh.points)
        ops = op.assemble_layers(sh.analysis(f), p, double=False)
        surf = bim.Surface(sh.analysis(f), p, upsample=2 * p)
        grid = qd.sphere_grid(p, surf.grid.nlat, surf.grid.nphi)
        errs[p] = np.abs(ops.single(surf.N, grid=grid)).max()
        assert errs[p] < SN_TOL[p], (p, errs[p])
    assert errs[16] < 0.2 * errs[12]


def test_complex_geometry_is_analytic():
    """Complex f: the operators are the analytic continuation (complex-step derivative
    equals a central finite difference of the real operators)."""
    p, h, d = 6, 1e-20, 1e-5
    sh = SHGrid(p)
    a = sh.analysis(_shape(sh.points, 0.2))
    b = sh.analysis(sh.points[:, 0] * sh.points[:, 1])
    def S(c):
        return op.assemble_layers(c, p).galerkin_single()

    dz = S(a + 1j * h * b).imag / h
    fd = (S(a + d * b) - S(a - d * b)) / (2 * d)
    assert np.abs(dz - fd).max() < 1e-8 * np.abs(dz).max()


def test_layer_input_rotation_convention():
    """The stored functionals act on the input rotated by Rz(φ_k) (LayerOperators._rotated):
    the rotated coefficients are those of u -> a(Rz(φ_k) u), for every target longitude."""
    p = 5
    rng = np.random.default_rng(11)
    ops = op.assemble_layers(0.05 * rng.standard_normal((p + 1) ** 2), p, double=False)
    a = rng.standard_normal((2, (p + 1) ** 2, 3))
    rot = ops._rotated(a).reshape(ops.grid.nphi, 2, -1, 3)
    g = SHGrid(p)
    u = rng.standard_normal((7, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    for k, phi in enumerate(ops.grid.phi):
        want = np.stack([qd.rotate_z(ai, phi) for ai in a])
        np.testing.assert_allclose(rot[k], want, rtol=0, atol=TRANSFORM_TOL)
        want = g.evaluate(a[0], u @ _rz(phi).T)  # a(Rz(φ_k) u)
        np.testing.assert_allclose(g.evaluate(rot[k, 0], u), want, rtol=0, atol=TRANSFORM_TOL)
    # a complex density is applied to its real and imaginary parts (real operator)
    shape = (3 * (p + 2) ** 2, 2)  # density coefficients: degree p + 1
    dens = rng.standard_normal(shape) + 1j * rng.standard_normal(shape)
    got = ops.single_values(dens)
    want = ops.single_values(dens.real) + 1j * ops.single_values(dens.imag)
    np.testing.assert_allclose(got, want, rtol=0, atol=TRANSFORM_TOL)


def test_layer_products_many_columns_match_single_columns():
    """Dense batches (functionals rotated, op.MANY_COLUMNS columns or more) equal the
    one-column products (input rotated) used by GMRES."""
    p = 6
    rng = np.random.default_rng(12)
    ops = op.assemble_layers(0.05 * rng.standard_normal((p + 1) ** 2), p)
    for fn, ncoef in ((ops.single_values, (p + 2) ** 2), (ops.double_values, (p + 1) ** 2)):
        X = rng.standard_normal((3 * ncoef, op.MANY_COLUMNS))
        many = fn(X)
        few = np.concatenate([fn(X[:, i:i + 1]) for i in range(X.shape[1])], axis=3)
        np.testing.assert_allclose(many, few, rtol=0, atol=TRANSFORM_TOL * np.abs(few).max())
