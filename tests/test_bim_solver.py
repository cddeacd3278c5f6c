"""bim.solve against exact results that do not come from the paper's appendix
(docs/conventions.md §10)."""

import numpy as np
import pytest

import bim
from bim.fields import vsh_synthesis
from bim.quadrature import sphere_grid
from bim.sh import SHGrid, resample

SHEAR = bim.SHEAR
# a purely rotational flow u = W X (W antisymmetric): any shape rotates rigidly
ROTATION = np.array([[0.0, 0.5, 0.0], [-0.5, 0.0, -0.3], [0.0, 0.3, 0.0]])

# inextensible unit sphere in shear, ∂t f = b1 E2: measured ≤ 4e-15
SPHERE_B1_TOL = 1e-13
# linear relaxation rates by complex step (exact linearisation): measured ≤ 3e-14 relative
RELAX_TOL = 1e-12
# rigid rotation of a deformed vesicle, v = W R: measured ≤ 2.3e-13 (λ = 1e3), tension 7e-11
RIGID_VEL_TOL = 1e-12
RIGID_TENSION_TOL = 3e-10
# volume conservation ∫(1+f)²∂t f, relative to ∫|∂t f|: spectral in p, measured ≤ 1.9e-10
# at p = 10 and ≤ 1.04e-13 at p = 14 (default q = p)
VOLUME_TOL = 3e-13
# Galerkin inextensibility: degree-≤p projection of J div_Σ v, measured 1.6e-14
AREA_PROJ_TOL = 1e-12
# λ = 1 Schur shortcut against the general saddle-point path: measured 7e-13 relative
SHORTCUT_TOL = 1e-11


def paper_shape(eps, seed):
    """``f = ε f2 + ε²(f3 + f4)`` with f2 = xᵀAx normalised by 2∫f2² d²x = 1 (seeded)."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((3, 3))
    A = A + A.T
    A -= np.trace(A) / 3 * np.eye(3)
    g = SHGrid(8)
    A /= np.sqrt(2 * np.sum(g.weights * np.einsum("ni,ij,nj->n", g.points, A, g.points) ** 2))
    B = rng.standard_normal(6)

    def f(x):
        X, Y, Z = x.T
        f2 = np.einsum("ni,ij,nj->n", x, A, x)
        f4 = 0.5 * (B[0] * (X**4 - 3 * X**2 * Y**2) + B[1] * X * Y * Z**2 + B[2] * Z**4
                    + B[3] * X * Z**3)
        f3 = 0.3 * (B[4] * X * Y * Z + B[5] * Z**3)
        return eps * f2 + eps**2 * (f4 + f3)

    return f


def relaxation_rate(l, lam, kappa, zbar):
    """Growth rate of f = δY_lm on a sphere, from linearising the very equations solved.

    Force of the mode (docs/conventions.md §4 linearised, H = −1 + δ(1 − L/2)Y, L = l(l+1)):
    ``F = δ[(−(L−2)(Z̄ + κL) − 2z) Y x + z ∇Y]``; velocity from the sphere's VSH blocks of S
    and D (:func:`bim.sphere_blocks`), z from ``div_S v = 0``; rate = v_r/δ. Closed form:
    ``−(l−1)l(l+1)(l+2)(Z̄ + κL) / [(2l³+3l²−5)λ + 2l³+3l²+4]`` (l = 2 gives
    −24(Z̄+6κ)/(23λ+32), the classical a1).
    """
    S2, _, D2, _ = bim.sphere_blocks(l)
    L = l * (l + 1.0)
    sL = np.sqrt(L)
    A = (1 + lam) * np.eye(2) - 2 * (1 - lam) * D2
    # VSH components (radial, Ψ) of the force: constant part and the part per unit z
    f0 = np.array([-(L - 2) * (zbar + kappa * L), 0.0])
    fz = np.array([-2.0, sL])
    v0 = np.linalg.solve(A, 2 * S2 @ f0)
    vz = np.linalg.solve(A, 2 * S2 @ fz)
    div = np.array([2.0, -sL])  # div_S of (radial, Ψ) on the unit sphere
    z = -(div @ v0) / (div @ vz)
    rate = (v0 + z * vz)[0]
    closed = -(l - 1) * l * (l + 1) * (l + 2) * (zbar + kappa * L) / (
        (2 * l**3 + 3 * l**2 - 5) * lam + 2 * l**3 + 3 * l**2 + 4)
    assert abs(rate - closed) < 1e-12 * abs(closed)
    return rate


@pytest.mark.parametrize("lam", [0.0, 0.5, 1.0, 5.0, 1e3])
@pytest.mark.parametrize("tension_mean", [None, 2.0])
def test_sphere_in_shear(lam, tension_mean):
    p = 6
    surf = bim.Surface.from_function(lambda x: 0.0 * x[:, 0], p)
    sol = bim.solve(surf, lam=lam, kappa=1.0, flow=SHEAR, tension_mean=tension_mean)
    S = 0.5 * (SHEAR + SHEAR.T)
    E2 = 0.5 * np.einsum("ni,ij,nj->n", sol.points, S, sol.points)
    b1 = 120.0 / (23.0 * lam + 32.0)
    assert np.abs(sol.dfdt - b1 * E2).max() < SPHERE_B1_TOL


def test_relaxation_rate_closed_form_classical():
    """l = 2: a1 = −24(Z̄+6κ)/(23λ+32); l = 4: c1/ε = −40(Z̄+20κ)/(19λ+20)
    (docs/conventions.md §1)."""
    lam, kappa, zbar = 0.7, 1.3, 0.4
    a1 = -24 * (zbar + 6 * kappa) / (23 * lam + 32)
    c1 = -40 * (zbar + 20 * kappa) / (19 * lam + 20)
    assert relaxation_rate(2, lam, kappa, zbar) == pytest.approx(a1, rel=1e-14)
    assert relaxation_rate(4, lam, kappa, zbar) == pytest.approx(c1, rel=1e-14)


@pytest.mark.parametrize("lam", [0.3, 1.0, 5.0])
def test_relaxation_of_small_modes(lam):
    """f = iδ Y_lm (complex step): Re(P_lm ∂t f)/(iδ) is the exact linear rate, l = 2..5."""
    p, h, kappa, zbar = 7, 1e-20, 0.8, 2.5
    grid = SHGrid(p)
    for l in (2, 3, 4, 5):
        for m in (0, -1, l):
            k = l * l + l + m
            a = np.zeros(grid.ncoef, dtype=complex)
            a[k] = 1j * h
            surf = bim.Surface.from_coefficients(a, p)
            sol = bim.solve(surf, lam=lam, kappa=kappa, tension_mean=zbar)
            rate = (grid.analysis(sol.dfdt)[k] / (1j * h)).real
            want = relaxation_rate(l, lam, kappa, zbar)
            assert abs(rate - want) < RELAX_TOL * abs(want), (l, m, rate, want)


@pytest.mark.parametrize("lam", [0.0, 0.5, 1.0, 5.0, 1e3])
def test_rigid_rotation_of_deformed_vesicle(lam):
    """F = 0 (κ = 0, Z = 0) and u∞ a rigid rotation: v = u∞ solves the equation."""
    p = 10
    surf = bim.Surface.from_function(paper_shape(0.2, 1), p)
    sol = bim.solve(surf, lam=lam, kappa=0.0, flow=ROTATION)
    assert np.abs(sol.velocity - surf.R @ ROTATION.T).max() < RIGID_VEL_TOL
    assert np.abs(sol.tension).max() < RIGID_TENSION_TOL


@pytest.mark.parametrize("lam, tension_mean", [(5.0, None), (0.5, 2.0), (1.0, None)])
def test_volume_and_area_conservation(lam, tension_mean):
    p = 14
    surf = bim.Surface.from_function(paper_shape(0.2, 2), p)
    sol = bim.solve(surf, lam=lam, kappa=0.7, flow=SHEAR, tension_mean=tension_mean)
    w = surf.grid.weights
    vol_rate = np.sum(w * surf.u**2 * sol.dfdt)
    assert abs(vol_rate) < VOLUME_TOL * np.sum(w * np.abs(sol.dfdt))
    # the constraint as solved: on the geometry grid (degree 2p) where v is resolved exactly
    fine = bim.Surface(surf.coeffs, p, upsample=2 * p)
    v = vsh_synthesis(sphere_grid(p, fine.grid.nlat, fine.grid.nphi), sol.velocity_vsh)
    proj = fine.grid.analysis(fine.J * fine.surface_divergence(v))
    if tension_mean is None:
        assert np.abs(proj).max() < AREA_PROJ_TOL
    else:  # the degree-0 equation is dropped: only degrees 1..p vanish
        assert np.abs(proj[1:]).max() < AREA_PROJ_TOL


# pointwise J div_Σ v (free tension): measured 6.9e-4 (p = 8), 6.8e-5 (12), 4.9e-6 (16)
# (the Galerkin constraint holds for degrees ≤ p; this is the aliased remainder above p)
AREA_POINTWISE_TOL = {8: 1e-3, 16: 6e-6}


def test_local_area_conservation_converges():
    """Free tension: J div_Σ v → 0 pointwise, spectrally in p."""
    errs = []
    for p in AREA_POINTWISE_TOL:
        surf = bim.Surface.from_function(paper_shape(0.2, 2), p, upsample=3 * p)
        sol = bim.solve(surf, lam=5.0, kappa=0.7, flow=SHEAR)
        v = vsh_synthesis(sphere_grid(p, surf.grid.nlat, surf.grid.nphi), sol.velocity_vsh)
        errs.append(np.abs(surf.J * surf.surface_divergence(v)).max())
        assert errs[-1] < AREA_POINTWISE_TOL[p]
    assert errs[1] < 0.05 * errs[0]


@pytest.mark.parametrize("tension_mean", [None, 1.5])
def test_lam1_shortcut_matches_general_path(tension_mean):
    surf = bim.Surface.from_function(paper_shape(0.2, 3), 10)
    a = bim.solve(surf, lam=1.0, kappa=0.7, flow=SHEAR, tension_mean=tension_mean)
    b = bim.solve(surf, lam=1.0, kappa=0.7, flow=SHEAR, tension_mean=tension_mean,
                  lam1_shortcut=False)
    assert np.abs(a.dfdt - b.dfdt).max() < SHORTCUT_TOL * np.abs(a.dfdt).max()
    assert np.abs(a.tension - b.tension).max() < SHORTCUT_TOL * np.abs(a.tension).max()


def _rotation(a, b, c):
    def rz(t):
        return np.array([[np.cos(t), -np.sin(t), 0], [np.sin(t), np.cos(t), 0], [0, 0, 1]])

    def ry(t):
        return np.array([[np.cos(t), 0, np.sin(t)], [0, 1, 0], [-np.sin(t), 0, np.cos(t)]])

    return rz(a) @ ry(b) @ rz(c)


# joint rotation of shape and flow: equal up to the discretisation error (the grid is not
# rotation invariant); measured at p = 12, ε = 0.1: 5.0e-7 (∂t f), 2.9e-8 (tension), relative
EQUIVARIANCE_TOL = 1e-6


def test_equivariance():
    p, lam = 12, 2.0
    Q = _rotation(0.4, 1.1, -0.7)
    f = paper_shape(0.1, 4)
    s1 = bim.Surface.from_function(f, p)
    s2 = bim.Surface.from_function(lambda x: f(x @ Q), p)  # f2(x) = f(Qᵀx)
    a = bim.solve(s1, lam=lam, kappa=0.5, flow=SHEAR)
    b = bim.solve(s2, lam=lam, kappa=0.5, flow=Q @ SHEAR @ Q.T)
    grid = s1.grid
    dfdt_rot = grid.evaluate(grid.analysis(a.dfdt), grid.points @ Q)
    scale = np.abs(a.dfdt).max()
    assert np.abs(b.dfdt - dfdt_rot).max() < EQUIVARIANCE_TOL * scale
    z_rot = grid.evaluate(a.tension_coeffs, grid.points @ Q)
    assert np.abs(b.tension - z_rot).max() < EQUIVARIANCE_TOL * np.abs(a.tension).max()


def _convergence(eps, degrees, p_ref, lam=5.0):
    f = paper_shape(eps, 5)
    ref = bim.solve(bim.Surface.from_function(f, p_ref), lam=lam, kappa=0.5, flow=SHEAR)
    gref = SHGrid(p_ref)
    cref, zref = gref.analysis(ref.dfdt), ref.tension_coeffs
    out = []
    for p in degrees:
        surf = bim.Surface.from_function(f, p)
        sol = bim.solve(surf, lam=lam, kappa=0.5, flow=SHEAR)
        c = resample(surf.grid.analysis(sol.dfdt), p_ref)
        z = resample(sol.tension_coeffs, p_ref)
        out.append((np.linalg.norm(c - cref) / np.linalg.norm(cref),
                    np.linalg.norm(z - zref) / np.linalg.norm(zref)))
    return np.array(out)


# self-convergence: relative L2 errors of (∂t f, tension) against p_ref, measured
# ε = 0.05: (1.6e-3, 9.7e-5) at p = 6 and (3.8e-6, 2.0e-7) at p = 10 (reference p = 14..18)
CONV_005 = {6: 3e-3, 10: 8e-6}


def test_self_convergence_small_eps():
    errs = _convergence(0.05, (6, 10), 14)
    for (p, tol), e in zip(CONV_005.items(), errs, strict=True):
        assert e.max() < tol, (p, e)
    assert np.all(errs[1] < 1e-2 * errs[0])  # at least a factor 100 per 4 degrees


# ε = 0.2: ∂t f 8.3e-3, 7.3e-4, 5.2e-5 at p = 8, 12, 16 (reference p = 22)
CONV_02 = {8: 1.5e-2, 12: 1.5e-3, 16: 1e-4}


@pytest.mark.slow
def test_self_convergence_eps_02():
    errs = _convergence(0.2, (8, 12, 16), 22)
    for (p, tol), e in zip(CONV_02.items(), errs, strict=True):
        assert e.max() < tol, (p, e)
    rates = errs[1:] / errs[:-1]
    assert np.all(rates < 0.15)  # measured 0.07..0.09 per 4 degrees


# ------------------------------------------------------------------ input validation
@pytest.fixture(scope="module")
def small_surface():
    return bim.Surface.from_function(paper_shape(0.2, 6), 4)


@pytest.mark.parametrize("kwargs", [
    dict(lam=-1.0), dict(lam=np.nan), dict(lam=1j), dict(kappa=-0.1), dict(kappa=np.inf),
    dict(flow=np.eye(2)), dict(flow=np.eye(3)), dict(flow=np.full((3, 3), np.nan)),
    dict(tension_mean=np.nan), dict(flow="shear"),
])
def test_invalid_input(small_surface, kwargs):
    with pytest.raises(ValueError):
        bim.solve(small_surface, **kwargs)


def test_not_a_surface():
    with pytest.raises(ValueError, match="Surface"):
        bim.solve(np.zeros(10))


# the p = 4 surface is under-resolved (spectral tail 0.14): only the input check is tested
@pytest.mark.filterwarnings("ignore:under-resolved:bim.ConvergenceWarning")
def test_traceless_tolerance_is_relative(small_surface):
    G = 1e8 * SHEAR
    G[0, 0] = 1e-6  # |tr G| = 1e-14 |G|: accepted
    bim.solve(small_surface, flow=G, kappa=0.0)


def test_nonconvergence_warns(small_surface):
    with pytest.warns(bim.ConvergenceWarning):
        bim.solve(small_surface, lam=3.0, flow=SHEAR, maxiter=2, method="gmres")
