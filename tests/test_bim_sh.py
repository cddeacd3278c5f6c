"""Tests of bim.sh: the real orthonormal SH basis, the Gauss-Legendre grid and the transforms."""

import numpy as np
import pytest
from scipy.special import gamma, sph_harm_y

from bim import sh
from bim.sh import SHGrid, lm_index, resample

# relative round-trip error ||analysis(synthesis(a)) - a|| / ||a|| (reached: ~1e-15 .. 5e-15)
SH_ROUNDTRIP_TOL = 2e-14
# Gram matrix of the basis under the grid quadrature vs identity (reached ~2e-15 at p = 12)
SH_ORTHONORMALITY_TOL = 1e-14
# pointwise agreement with scipy's sph_harm_y combination (values O(1); reached ~1e-15)
SH_SCIPY_TOL = 1e-13
# quadrature of monomials vs the closed form (reached ~1e-15)
QUADRATURE_TOL = 1e-13
# gradient of band-limited polynomials vs the projected Cartesian gradient
# (reached 1.5e-14 at p = 11; spectral differentiation error grows ~p² eps)
SH_GRADIENT_TOL = 5e-14
# Hessian of the same polynomial by the exact band-limited route (reached 3.7e-14 at p = 9)
SH_HESSIAN_TOL = 1e-13


def _random_coeffs(rng, grid, complex_=False, cols=()):
    a = rng.standard_normal((grid.ncoef,) + cols)
    if complex_:
        a = a + 1j * rng.standard_normal((grid.ncoef,) + cols)
    return a


@pytest.mark.parametrize("p", [1, 5, 16, 40])
def test_roundtrip_real_complex_columns(p):
    rng = np.random.default_rng(100 + p)
    grid = SHGrid(p)
    for complex_, cols in [(False, ()), (True, ()), (False, (3,)), (True, (2, 3))]:
        a = _random_coeffs(rng, grid, complex_, cols)
        v = grid.synthesis(a)
        assert v.shape == (grid.n,) + cols
        assert np.iscomplexobj(v) == complex_
        b = grid.analysis(v)
        assert np.iscomplexobj(b) == complex_
        assert np.linalg.norm(b - a) / np.linalg.norm(a) < SH_ROUNDTRIP_TOL


def test_grid_layout_and_weights():
    grid = SHGrid(6)
    assert (grid.nlat, grid.nphi, grid.n, grid.ncoef) == (7, 14, 98, 49)
    assert np.all(np.diff(grid.theta) > 0)
    # flattening k = i*nphi + j
    i, j = 3, 5
    th, ph = grid.theta[i], grid.phi[j]
    expect = [np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)]
    np.testing.assert_allclose(grid.points[i * grid.nphi + j], expect, rtol=0, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(grid.points, axis=1), 1.0, rtol=0, atol=1e-15)
    assert abs(grid.weights.sum() - 4 * np.pi) < 1e-13


def test_index_helpers():
    grid = SHGrid(5)
    for l in range(6):
        for m in range(-l, l + 1):
            k = lm_index(l, m)
            assert k == grid.lm_index(l, m) == l * l + l + m
            assert grid.l_of[k] == l and grid.m_of[k] == m
    np.testing.assert_array_equal(grid.laplacian_eigenvalues(), -grid.l_of * (grid.l_of + 1))
    with pytest.raises(ValueError):
        lm_index(2, 3)
    with pytest.raises(ValueError):
        grid.lm_index(6, 0)


def test_orthonormality_by_quadrature():
    grid = SHGrid(12)
    basis = grid.synthesis(np.eye(grid.ncoef))  # (n, ncoef)
    gram = basis.T @ (grid.weights[:, None] * basis)
    assert np.abs(gram - np.eye(grid.ncoef)).max() < SH_ORTHONORMALITY_TOL


def _real_from_scipy(l, m, theta, phi):
    """The module's real basis written with scipy's complex Y (which has the CS phase)."""
    y = sph_harm_y(l, abs(m), theta, phi)
    cs = (-1.0) ** abs(m)
    if m == 0:
        return y.real
    if m > 0:
        return np.sqrt(2.0) * cs * y.real
    return np.sqrt(2.0) * cs * y.imag


def test_against_scipy_sph_harm():
    p = 9
    grid = SHGrid(p)
    th = np.repeat(grid.theta, grid.nphi)
    ph = np.tile(grid.phi, grid.nlat)
    rng = np.random.default_rng(7)
    pts = rng.standard_normal((50, 3))
    pts /= np.linalg.norm(pts, axis=1)[:, None]
    pts[0] = [0.0, 0.0, 1.0]  # poles are fine for evaluate
    pts[1] = [0.0, 0.0, -1.0]
    th_r = np.arccos(np.clip(pts[:, 2], -1, 1))
    ph_r = np.arctan2(pts[:, 1], pts[:, 0])
    for l, m in [(0, 0), (1, -1), (1, 0), (1, 1), (2, 2), (3, -2), (5, 3), (7, -7), (9, 4)]:
        e = np.zeros(grid.ncoef)
        e[lm_index(l, m)] = 1.0
        assert np.abs(grid.synthesis(e) - _real_from_scipy(l, m, th, ph)).max() < SH_SCIPY_TOL
        assert np.abs(grid.evaluate(e, pts) - _real_from_scipy(l, m, th_r, ph_r)).max() \
            < SH_SCIPY_TOL
    # explicit low degrees: Y_11 ∝ x, Y_1-1 ∝ y, Y_10 ∝ z, all with sqrt(3/4π)
    c1 = np.sqrt(3 / (4 * np.pi))
    for m, comp in [(1, 0), (-1, 1), (0, 2)]:
        e = np.zeros(grid.ncoef)
        e[lm_index(1, m)] = 1.0
        np.testing.assert_allclose(grid.synthesis(e), c1 * grid.points[:, comp], atol=1e-15)


def _sphere_monomial_integral(a, b, c):
    if a % 2 or b % 2 or c % 2:
        return 0.0
    return 2 * gamma((a + 1) / 2) * gamma((b + 1) / 2) * gamma((c + 1) / 2) / gamma(
        (a + b + c + 3) / 2)


@pytest.mark.parametrize("p", [3, 8])
def test_quadrature_exact_to_degree_2p_plus_1(p):
    grid = SHGrid(p)
    x, y, z = grid.points.T
    for deg in range(2 * p + 2):
        for a in range(deg + 1):
            for b in range(deg + 1 - a):
                c = deg - a - b
                val = grid.integrate(x**a * y**b * z**c)
                assert abs(val - _sphere_monomial_integral(a, b, c)) < QUADRATURE_TOL
    # and not beyond: z^(2p+2) is integrated with a visible error
    assert abs(grid.integrate(z ** (2 * p + 2)) - _sphere_monomial_integral(0, 0, 2 * p + 2)) \
        > 1e3 * QUADRATURE_TOL


def _poly(pts):
    x, y, z = pts.T
    val = x**3 * y - 2 * z**4 + x * z + 0.5 * y**2 * z
    grad = np.stack([3 * x**2 * y + z, x**3 + y * z, -8 * z**3 + x + 0.5 * y**2], axis=1)
    return val, grad


@pytest.mark.parametrize("p", [4, 11])
def test_gradient_of_polynomials(p):
    grid = SHGrid(p)
    pts = grid.points
    # coordinate functions: ∇_S x_i = e_i - x x_i
    coords = grid.analysis(pts)  # (ncoef, 3)
    grad = grid.gradient(coords)  # (n, 3, 3): grad[:, :, i] = ∇_S x_i
    expect = np.eye(3)[None, :, :] - pts[:, :, None] * pts[:, None, :]
    assert np.abs(grad - expect).max() < SH_GRADIENT_TOL
    # a degree-4 polynomial: ∇_S g = (I - x x^T) ∇g
    val, g3 = _poly(pts)
    gs = grid.gradient(grid.analysis(val))
    expect = g3 - pts * np.sum(pts * g3, axis=1)[:, None]
    assert np.abs(gs - expect).max() < SH_GRADIENT_TOL
    # complex coefficients: linear in real and imaginary parts
    gc = grid.gradient(grid.analysis(val + 2j * pts[:, 0]))
    assert np.abs(gc - (expect + 2j * (np.eye(3)[0] - pts * pts[:, :1]))).max() \
        < SH_GRADIENT_TOL


def test_gradient_dirichlet_energy_is_l_l_plus_1():
    # ∫ |∇_S Y_lm|² d²x = l(l+1): tests every order of the gradient tables at once
    p = 10
    grid = SHGrid(p, nlat=p + 2, nphi=2 * p + 4)  # |∇Y|² has degree 2p: exact here
    grads = grid.gradient(np.eye(grid.ncoef))  # (n, 3, ncoef)
    energy = np.einsum("n,nik,nik->k", grid.weights, grads, grads)
    assert np.abs(energy - grid.l_of * (grid.l_of + 1)).max() < 1e-12 * p * (p + 1)


@pytest.mark.parametrize("p,nlat,nphi", [(4, None, None), (4, 9, 18), (9, None, None)])
def test_hessian_of_polynomial(p, nlat, nphi):
    # Q = P Hess(F) P - (x·∇F) P - x (P∇F)ᵀ for any extension F; here F is the polynomial
    grid = SHGrid(p, nlat=nlat, nphi=nphi)
    pts = grid.points
    val, grad3 = _poly(pts)
    x, y, z = pts.T
    one = np.ones_like(x)
    hess3 = np.stack([np.stack([6 * x * y, 3 * x**2, one], 1),
                      np.stack([3 * x**2, z, y], 1),
                      np.stack([one, y, -24 * z**2], 1)], axis=1)
    proj = np.eye(3)[None] - pts[:, :, None] * pts[:, None, :]
    grad_s = np.einsum("kij,kj->ki", proj, grad3)
    x_dot_grad = np.sum(pts * grad3, axis=1)
    expect = proj @ hess3 @ proj - x_dot_grad[:, None, None] * proj \
        - pts[:, :, None] * grad_s[:, None, :]
    assert np.abs(grid.hessian(grid.analysis(val)) - expect).max() < SH_HESSIAN_TOL
    # trace = Laplacian, for random coefficients too
    a = np.random.default_rng(5).standard_normal(grid.ncoef)
    lap = grid.synthesis(grid.laplacian_eigenvalues() * a)
    hess = grid.hessian(a)
    assert np.abs(np.trace(hess, axis1=1, axis2=2) - lap).max() \
        < SH_HESSIAN_TOL * np.abs(lap).max()
    with pytest.raises(ValueError, match="nphi"):
        SHGrid(p, nphi=2 * p + 1).hessian(np.zeros(grid.ncoef))


@pytest.mark.parametrize("p,nlat,nphi", [(4, None, None), (4, 9, 18), (9, None, None),
                                         (32, 65, 130)])
@pytest.mark.parametrize("cplx", [False, True])
def test_hessian_along_matches_hessian(p, nlat, nphi, cplx):
    # the covariant form tᵀQt (no auxiliary grids) against the Cartesian Hessian, the
    # gradient and the Laplacian of every degree and order up to p (coefficients ~ 1/(1+l))
    grid = SHGrid(p, nlat=nlat, nphi=nphi)
    rng = np.random.default_rng(p)
    a = rng.standard_normal(grid.ncoef) / (1.0 + grid.l_of)
    t = rng.standard_normal((grid.n, 3))
    t = t - grid.points * np.sum(t * grid.points, axis=1)[:, None]  # tangent
    if cplx:
        a, t = a * np.exp(0.3j), t * (1.0 + 0.2j)
    tqt, grad, lap = grid.hessian_along(a, t)
    want = np.einsum("ki,kij,kj->k", t, grid.hessian(a), t)
    assert np.abs(tqt - want).max() < SH_HESSIAN_TOL * np.abs(want).max()
    assert np.abs(grad - grid.gradient(a)).max() < SH_GRADIENT_TOL * np.abs(grad).max()
    assert np.abs(lap - grid.synthesis(grid.laplacian_eigenvalues() * a)).max() \
        < SH_HESSIAN_TOL * np.abs(lap).max()
    with pytest.raises(ValueError, match="tangent|shape"):
        grid.hessian_along(a, t[:-1])


def test_hessian_along_large_grid_path(monkeypatch):
    # above DERIVED_TABLE_BYTES the derived tables are built one at a time and dropped:
    # the same numbers as the kept tables
    grid = SHGrid(12, nlat=25, nphi=50)
    rng = np.random.default_rng(2)
    a = rng.standard_normal(grid.ncoef)
    t = rng.standard_normal((grid.n, 3))
    t = t - grid.points * np.sum(t * grid.points, axis=1)[:, None]
    kept = grid.hessian_along(a, t)
    monkeypatch.setattr(sh, "DERIVED_TABLE_BYTES", 0)
    fresh = SHGrid(12, nlat=25, nphi=50)
    for x, y in zip(fresh.hessian_along(a, t), kept, strict=True):
        assert np.array_equal(x, y)
    assert fresh._dplm is None and fresh._dplm_over_sint is None  # nothing kept


def test_upsampled_grid_projects_onto_degree_p():
    p, q = 6, 10
    rng = np.random.default_rng(3)
    fine = SHGrid(p, nlat=q + 1, nphi=2 * q + 2)
    assert fine.ncoef == (p + 1) ** 2 and fine.n == (q + 1) * (2 * q + 2)
    a, b = rng.standard_normal(fine.ncoef), rng.standard_normal(fine.ncoef)
    prod = fine.synthesis(a) * fine.synthesis(b)  # degree 2p = 12 <= 2q + 1 - p = 15
    # reference: a grid with band limit 2p holds the product exactly
    big = SHGrid(2 * p)
    ref = big.analysis(big.synthesis(resample(a, 2 * p)) * big.synthesis(resample(b, 2 * p)))
    assert np.linalg.norm(fine.analysis(prod) - resample(ref, p)) / np.linalg.norm(ref) \
        < SH_ROUNDTRIP_TOL
    assert np.linalg.norm(fine.analysis(fine.synthesis(a)) - a) / np.linalg.norm(a) \
        < SH_ROUNDTRIP_TOL


def test_resample():
    rng = np.random.default_rng(4)
    a = rng.standard_normal((16, 2))  # p = 3
    up = resample(a, 5)
    assert up.shape == (36, 2)
    np.testing.assert_array_equal(up[:16], a)
    np.testing.assert_array_equal(up[16:], 0.0)
    np.testing.assert_array_equal(resample(up, 3), a)
    np.testing.assert_array_equal(resample(a, 1), a[:4])
    with pytest.raises(ValueError):
        resample(np.zeros(15), 2)


def test_bad_input():
    with pytest.raises(ValueError):
        SHGrid(-1)
    with pytest.raises(ValueError):
        SHGrid(4, nlat=4)
    with pytest.raises(ValueError):
        SHGrid(4, nphi=8)
    grid = SHGrid(3)
    with pytest.raises(ValueError):
        grid.analysis(np.zeros(grid.n + 1))
    with pytest.raises(ValueError):
        grid.synthesis(np.zeros(grid.ncoef - 1))
    with pytest.raises(ValueError):
        grid.evaluate(np.zeros(grid.ncoef), np.ones((2, 3)))
