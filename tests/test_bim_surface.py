"""Tests of bim.surface: geometry of radial graphs R = x(1+f) against exact results."""

import numpy as np
import pytest
from _shapes import random_shape
from scipy.special import ellipeinc, ellipkinc

from bim.sh import SHGrid, lm_index
from bim.surface import Surface

# sphere of radius r: H = -1/r, K = 1/r², J = r², area, volume (reached ~1e-15 relative)
SPHERE_TOL = 1e-13
# ellipsoid (1.2, 1.0, 0.85) at p = 32, q = 48: pointwise H, K vs closed form (reached 1.5e-11,
# 3e-11: the truncation error of the radial function at p = 32) and integrals (reached 4e-15)
ELLIPSOID_CURVATURE_TOL = 1e-10
ELLIPSOID_INTEGRAL_TOL = 5e-14
# Gauss-Bonnet ∫K dA - 4π on band-limited shapes resolved with q = 6p (reached ~5e-15)
GAUSS_BONNET_TOL = 5e-14
# identities that are exact for band-limited fields on a grid with q >= p+1 (reached ~7e-14)
IDENTITY_TOL = 3e-13
# integral identities (quadrature of non-polynomial integrands, q = 6p; reached ~5e-15)
INTEGRAL_IDENTITY_TOL = 5e-14
# complex-step derivatives of shape invariants (∫K dA, ∫Δ_Σ h dA), which are 0 (reached 3e-13)
INVARIANT_DERIVATIVE_TOL = 2e-12
# closed-form H vs -½ div_Σ N computed pseudo-spectrally at q = 48 (reached 1.8e-12)
H_DIV_N_TOL = 1e-11
# complex step vs 4th-order central finite difference (step 1e-3: truncation ~h⁴, rounding
# ~eps |Q|/h), relative to the size of the quantity (reached 1.4e-13 .. 6e-13)
COMPLEX_STEP_TOL = 3e-12

ABC = (1.2, 1.0, 0.85)


def _ellipsoid_f(abc):
    a, b, c = abc

    def f(x):
        return 1.0 / np.sqrt((x[:, 0] / a) ** 2 + (x[:, 1] / b) ** 2 + (x[:, 2] / c) ** 2) - 1.0

    return f


def _ellipsoid_area(a, b, c):
    """Closed form for a > b > c (Legendre's incomplete elliptic integrals)."""
    phi = np.arccos(c / a)
    m = a * a * (b * b - c * c) / (b * b * (a * a - c * c))
    return 2 * np.pi * c * c + 2 * np.pi * a * b / np.sin(phi) * (
        ellipeinc(phi, m) * np.sin(phi) ** 2 + ellipkinc(phi, m) * np.cos(phi) ** 2)


def _ellipsoid_curvatures(R, abc):
    a, b, c = abc
    X, Y, Z = R.T
    q = X**2 / a**4 + Y**2 / b**4 + Z**2 / c**4
    K = 1.0 / (a * a * b * b * c * c * q**2)
    # sign: H = -1/r on a sphere of radius r
    H = (X**2 + Y**2 + Z**2 - a * a - b * b - c * c) / (2 * a * a * b * b * c * c * q**1.5)
    return H, K


@pytest.mark.parametrize("r", [0.6, 1.0, 2.5])
def test_sphere(r):
    surf = Surface.from_function(lambda x: np.full(len(x), r - 1.0), 5)
    assert not surf.is_complex
    assert np.abs(surf.H + 1.0 / r).max() < SPHERE_TOL / r
    assert np.abs(surf.K - 1.0 / r**2).max() < SPHERE_TOL / r**2
    assert np.abs(surf.J - r**2).max() < SPHERE_TOL * r**2
    np.testing.assert_allclose(surf.N, surf.x, rtol=0, atol=SPHERE_TOL)
    np.testing.assert_allclose(surf.R, r * surf.x, rtol=0, atol=SPHERE_TOL * r)
    assert abs(surf.area() / (4 * np.pi * r**2) - 1) < SPHERE_TOL
    assert abs(surf.volume() / (4 * np.pi * r**3 / 3) - 1) < SPHERE_TOL
    # Δ_Σ Y_lm = -l(l+1)/r² Y_lm
    for l, m in [(1, 0), (2, -1), (3, 3), (5, -2)]:
        e = np.zeros(surf.grid.ncoef)
        e[lm_index(l, m)] = 1.0
        y = surf.grid.synthesis(e)
        assert np.abs(surf.laplace_beltrami(y) + l * (l + 1) / r**2 * y).max() \
            < SPHERE_TOL * l * (l + 1)


def test_ellipsoid_closed_forms():
    a, b, c = ABC
    surf = Surface.from_function(_ellipsoid_f(ABC), 32, upsample=48)
    H, K = _ellipsoid_curvatures(surf.R, ABC)
    assert np.abs(surf.H - H).max() < ELLIPSOID_CURVATURE_TOL
    assert np.abs(surf.K - K).max() < ELLIPSOID_CURVATURE_TOL
    assert abs(surf.volume() - 4 * np.pi * a * b * c / 3) < ELLIPSOID_INTEGRAL_TOL
    assert abs(surf.area() - _ellipsoid_area(a, b, c)) < ELLIPSOID_INTEGRAL_TOL
    assert abs(surf.integrate(surf.K) - 4 * np.pi) < ELLIPSOID_INTEGRAL_TOL
    # the points lie on the ellipsoid and N is its normalised gradient
    X, Y, Z = surf.R.T
    assert np.abs((X / a) ** 2 + (Y / b) ** 2 + (Z / c) ** 2 - 1).max() < ELLIPSOID_CURVATURE_TOL
    grad = np.stack([X / a**2, Y / b**2, Z / c**2], axis=1)
    grad /= np.linalg.norm(grad, axis=1)[:, None]
    assert np.abs(surf.N - grad).max() < ELLIPSOID_CURVATURE_TOL


def test_ellipsoid_exponential_convergence():
    a, b, c = ABC
    errs = []
    degrees = [8, 12, 16, 20]
    for p in degrees:
        surf = Surface.from_function(_ellipsoid_f(ABC), p, upsample=2 * p)
        H, K = _ellipsoid_curvatures(surf.R, ABC)
        errs.append(max(np.abs(surf.H - H).max(), np.abs(surf.K - K).max(),
                        abs(surf.area() - _ellipsoid_area(a, b, c))))
    errs = np.array(errs)
    # geometric decay: the error shrinks by a factor > 10 per +4 degrees (measured ~ 20-25),
    # i.e. the log-error is linear in p with a slope of at least log(10)/4
    assert np.all(errs[1:] < errs[:-1] / 10), errs
    assert errs[-1] < 1e-6


@pytest.mark.parametrize("seed,lmax,amp", [(1, 3, 0.2), (2, 6, 0.15), (3, 9, 0.1)])
def test_gauss_bonnet(seed, lmax, amp):
    surf = Surface.from_coefficients(random_shape(seed, lmax, amp), lmax, upsample=6 * lmax)
    assert abs(surf.integrate(surf.K) - 4 * np.pi) < GAUSS_BONNET_TOL


def test_band_limited_identities():
    # exact (rounding level) on a grid with q = p+1: R_i has degree p+1
    p = 6
    surf = Surface.from_coefficients(random_shape(2, p, 0.15), p, upsample=p + 1)
    n = surf.grid.n
    # tangency and unit length of N, orthogonality to the tangent map image of ∇_S f
    assert np.abs(np.einsum("ki,ki->k", surf.N, surf.N) - 1).max() < IDENTITY_TOL
    # ∇_Σ R_i = e_i - N N_i (the tangent projector)
    grad_r = np.swapaxes(surf.surface_gradient(surf.R), 1, 2)  # [k, i, j] = (∇_Σ R_i)_j
    proj = np.eye(3)[None] - surf.N[:, :, None] * surf.N[:, None, :]
    assert np.abs(grad_r - proj).max() < IDENTITY_TOL
    # Δ_Σ R = 2 H N
    lap_r = np.stack([surf.laplace_beltrami(surf.R[:, i]) for i in range(3)], axis=1)
    assert np.abs(lap_r - 2 * surf.H[:, None] * surf.N).max() < IDENTITY_TOL
    # rigid motions are divergence free: translation and rotation Ω × R
    omega = np.array([0.3, -0.7, 0.5])
    assert np.abs(surf.surface_divergence(np.tile([1.0, -2.0, 0.5], (n, 1)))).max() \
        < IDENTITY_TOL
    assert np.abs(surf.surface_divergence(np.cross(omega[None], surf.R))).max() < IDENTITY_TOL
    # defining property of ∇_Σ: ∇_Σ h · dR(t) = ∇_S h · t for every unit-sphere tangent t
    rng = np.random.default_rng(12)
    t = rng.standard_normal((n, 3))
    t -= surf.x * np.einsum("ki,ki->k", t, surf.x)[:, None]
    h = surf.x[:, 0] * surf.x[:, 1] ** 2 - surf.x[:, 2]
    dr_t = surf.tangent_map(t)
    assert np.abs(np.einsum("ki,ki->k", dr_t, surf.N)).max() < IDENTITY_TOL
    grad_s = surf.grid.gradient(surf.grid.analysis(h))
    lhs = np.einsum("ki,ki->k", surf.surface_gradient(h), dr_t)
    assert np.abs(lhs - np.einsum("ki,ki->k", grad_s, t)).max() < IDENTITY_TOL
    assert np.abs(surf.projector @ surf.N[:, :, None]).max() < IDENTITY_TOL
    # several columns at once
    both = surf.surface_gradient(np.stack([h, surf.R[:, 1]], axis=1))
    assert np.abs(both[:, :, 0] - surf.surface_gradient(h)).max() < IDENTITY_TOL
    assert np.abs(both[:, :, 1] - grad_r[:, 1, :]).max() < IDENTITY_TOL
    # div_Σ R = tr(I - N Nᵀ) = 2
    assert np.abs(surf.surface_divergence(surf.R) - 2).max() < IDENTITY_TOL


def test_integral_identities():
    p = 6
    surf = Surface.from_coefficients(random_shape(2, p, 0.15), p, upsample=6 * p)
    x = surf.x
    h = x[:, 0] * x[:, 1] + x[:, 2] ** 3
    h2 = x[:, 1] - x[:, 2] ** 2
    v = np.stack([h, h * h, x[:, 0]], axis=1) + 0.5 * surf.R
    lap_h = surf.laplace_beltrami(h)
    # ∫ Δ_Σ h dA = 0
    assert abs(surf.integrate(lap_h)) < INTEGRAL_IDENTITY_TOL
    # Green: ∫ h2 Δ_Σ h dA = -∫ ∇_Σ h2 · ∇_Σ h dA
    green = surf.integrate(h2 * lap_h) + surf.integrate(
        np.einsum("ki,ki->k", surf.surface_gradient(h), surf.surface_gradient(h2)))
    assert abs(green) < INTEGRAL_IDENTITY_TOL
    # divergence theorem: ∫ div_Σ v dA = -2 ∫ H v·N dA (the tangential part integrates to 0,
    # div_Σ(φN) = -2Hφ; on the unit sphere v = N gives 8π on both sides)
    lhs = surf.integrate(surf.surface_divergence(v))
    rhs = -2 * surf.integrate(surf.H * np.einsum("ki,ki->k", v, surf.N))
    assert abs(lhs - rhs) < INTEGRAL_IDENTITY_TOL
    assert abs(lhs) > 1.0  # not trivially zero
    # volume by the divergence theorem in 3-D: (1/3) ∫ R·N dA
    assert abs(surf.integrate(np.einsum("ki,ki->k", surf.R, surf.N)) / 3 - surf.volume()) \
        < INTEGRAL_IDENTITY_TOL


def test_mean_curvature_is_minus_half_div_normal():
    # closed-form H vs the pseudo-spectral -½ div_Σ N (converges with q: 1.6e-3, 1.5e-6,
    # 1.6e-9, 1.8e-12 at q = 12, 24, 36, 48 for this p = 5 shape with odd degrees)
    p = 5
    surf = Surface.from_coefficients(random_shape(3, p, 0.15), p, upsample=48)
    assert np.abs(surf.H + 0.5 * surf.surface_divergence(surf.N)).max() < H_DIV_N_TOL


def test_laplace_beltrami_matches_div_grad_when_resolved():
    # the closed-form Δ_Σ and the composition div_Σ ∇_Σ (pseudo-spectral, converges with q)
    p = 4
    coeffs = random_shape(5, p, 0.1)
    diffs = []
    for q in (12, 24, 36):
        surf = Surface.from_coefficients(coeffs, p, upsample=q)
        h = surf.x[:, 0] * surf.x[:, 2] - surf.x[:, 1] ** 2
        diffs.append(np.abs(surf.laplace_beltrami(h)
                            - surf.surface_divergence(surf.surface_gradient(h))).max())
    assert diffs[1] < diffs[0] / 100 and diffs[2] < diffs[1] / 100, diffs


def _fd4(fun, h=1e-3):
    """Fourth-order central difference of fun at 0."""
    return (-fun(2 * h) + 8 * fun(h) - 8 * fun(-h) + fun(-2 * h)) / (12 * h)


def test_complex_f_is_the_analytic_continuation():
    # complex step: Im Q(f + i h g) / h = dQ/dt (f + t g) at t = 0 (exact to O(h²))
    p = 6
    base = random_shape(7, p, 0.1)
    pert = random_shape(8, p, 0.1)
    q = 4 * p
    h_cs = 1e-20

    def quantities(coeffs):
        surf = Surface.from_coefficients(coeffs, p, upsample=q)
        return np.array([surf.area(), surf.volume(), surf.integrate(surf.H),
                         surf.integrate(surf.K), surf.integrate(surf.laplace_beltrami(
                             surf.x[:, 0] ** 2))])

    cs = quantities(base + 1j * h_cs * pert).imag / h_cs
    fd = _fd4(lambda t: quantities(base + t * pert))
    surf_c = Surface.from_coefficients(base + 1j * h_cs * pert, p, upsample=q)
    assert surf_c.is_complex
    assert np.abs(cs[:3] - fd[:3]).max() < COMPLEX_STEP_TOL * 4 * np.pi
    # Gauss-Bonnet and ∫Δ_Σ dA = 0 are shape-independent: their derivatives vanish
    assert np.abs(cs[3:]).max() < INVARIANT_DERIVATIVE_TOL
    # real part equals the real computation
    real = quantities(base)
    assert np.abs(quantities(base + 1j * h_cs * pert).real - real).max() < 1e-14 * 4 * np.pi
    # a complex callable goes through from_function too
    surf_f = Surface.from_function(lambda x: 0.1 * x[:, 2] + 0.05j * x[:, 0] * x[:, 1], 3)
    assert surf_f.is_complex and np.iscomplexobj(surf_f.H)


def test_complex_pointwise_geometry():
    # the pointwise fields are analytic too: complex step of H and J vs finite differences
    p = 5
    base = random_shape(9, p, 0.1)
    pert = random_shape(10, p, 0.1)
    h_cs = 1e-20
    s_c = Surface.from_coefficients(base + 1j * h_cs * pert, p)
    for name in ("H", "K", "J"):
        cs = getattr(s_c, name).imag / h_cs
        fd = _fd4(lambda t, name=name: getattr(Surface.from_coefficients(base + t * pert, p),
                                               name))
        scale = np.abs(getattr(s_c, name).real).max()
        assert np.abs(cs - fd).max() < COMPLEX_STEP_TOL * scale, name


def test_validation_errors():
    with pytest.raises(ValueError, match="callable"):
        Surface.from_function(np.zeros(3), 4)
    with pytest.raises(ValueError, match="degree"):
        Surface.from_function(lambda x: 0 * x[:, 0], 0)
    with pytest.raises(ValueError, match="upsample"):
        Surface.from_function(lambda x: 0 * x[:, 0], 4, upsample=3)
    with pytest.raises(ValueError, match="shape"):
        Surface.from_function(lambda x: np.zeros((len(x), 2)), 4)
    with pytest.raises(ValueError, match="non-finite"):
        Surface.from_function(lambda x: np.where(x[:, 2] > 0.5, np.nan, 0.0), 4)
    with pytest.raises(ValueError, match="1 \\+ f <= 0"):
        Surface.from_function(lambda x: -1.2 * x[:, 2] ** 2, 4)
    with pytest.raises(ValueError, match="1 \\+ f <= 0"):  # real part counts
        Surface.from_function(lambda x: -1.0 + 0.5j * x[:, 0], 4)
    # visible content above the truncation degree
    with pytest.raises(ValueError, match="too small"):
        Surface.from_function(_ellipsoid_f(ABC), 4)
    Surface.from_function(_ellipsoid_f(ABC), 4, truncation_tol=0.1)  # explicit opt-in works
    with pytest.raises(ValueError, match="too small"):
        Surface.from_coefficients(random_shape(1, 8, 0.2), 4)
    with pytest.raises(ValueError, match="coefficient"):
        Surface.from_coefficients(np.zeros(10), 4)
    surf = Surface.from_coefficients(random_shape(1, 3, 0.1), 3)
    with pytest.raises(ValueError):
        surf.surface_gradient(np.zeros(surf.grid.n + 1))
    with pytest.raises(ValueError):
        surf.surface_divergence(np.zeros((surf.grid.n, 2)))


def test_grid_and_degree_semantics():
    surf = Surface.from_coefficients(random_shape(1, 3, 0.1), 5, upsample=8)
    assert surf.degree == 5 and surf.grid.degree == 5
    assert (surf.grid.nlat, surf.grid.nphi) == (9, 18)
    assert surf.coeffs.shape == (36,)
    np.testing.assert_allclose(surf.f, surf.grid.synthesis(surf.coeffs), rtol=0, atol=1e-15)
    ref = SHGrid(5, nlat=9, nphi=18)
    np.testing.assert_array_equal(surf.grid.points, ref.points)
    np.testing.assert_allclose(surf.weights, surf.grid.weights * surf.J, rtol=1e-15)
