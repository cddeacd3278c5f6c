"""Tests of bim.force: the Helfrich force against exact results and its energy."""

import numpy as np
import pytest
from _shapes import random_shape

from bim.force import bending_force, helfrich_force, tension_force
from bim.sh import lm_index
from bim.surface import Surface

# force on spheres (exactly 0 / -2Z̄N/r analytically; reached 1e-12 for r = 0.7, where
# Δ_Σ of the rounding noise of the constant H is amplified by l(l+1)/r²)
SPHERE_FORCE_TOL = 5e-12
# total force and torque of the membrane force on a band-limited shape, q = 6p
# (reached 4e-14)
FORCE_BALANCE_TOL = 2e-13
# complex-step linearisation on the unit sphere vs the classical spectrum, relative to
# the largest value (reached 1.8e-15)
LINEARISATION_TOL = 1e-14
# ∫F·δR dA + dE/dt, relative to |dE/dt| (q = 6p; reached 6e-15)
ENERGY_VARIATION_TOL = 1e-13
# bending energy of a sphere, 8π for κ = 1 at any radius (reached 2e-15)
SPHERE_ENERGY_TOL = 1e-13


@pytest.mark.parametrize("r", [0.7, 1.0, 2.0])
def test_sphere_force(r):
    surf = Surface.from_function(lambda x: np.full(len(x), r - 1.0), 6)
    zero = np.zeros(surf.grid.n)
    zbar = 3.0
    assert np.abs(bending_force(surf)).max() < SPHERE_FORCE_TOL
    physical = tension_force(surf, zero, zbar, uniform_tension_trick=False)
    assert np.abs(physical + 2 * zbar / r * surf.N).max() < SPHERE_FORCE_TOL
    trick = tension_force(surf, zero, zbar)
    assert np.abs(trick - 2 * zbar * (1 - 1 / r) * surf.N).max() < SPHERE_FORCE_TOL
    # uniform tension through Z_values (physical force) equals the physical tension_mean path
    full = helfrich_force(surf, 1.5, np.full(surf.grid.n, zbar), 0.0)
    assert np.abs(full - physical).max() < SPHERE_FORCE_TOL


def test_unit_sphere_with_trick_is_exactly_zero():
    # the uniform tension enters as 2Z̄(H+1)N = 0 exactly (H = -1 in floating point); the
    # bending part is zero up to Δ_Σ of the rounding noise of the transforms
    surf = Surface.from_function(lambda x: 0.0 * x[:, 0], 8)
    assert np.all(surf.H == -1.0)
    assert np.all(tension_force(surf, np.zeros(surf.grid.n), 5.0) == 0.0)
    force = helfrich_force(surf, 2.0, np.zeros(surf.grid.n), 5.0)
    assert np.abs(force).max() < SPHERE_FORCE_TOL


def test_nonuniform_tension_on_unit_sphere():
    # F_Z = 2 Z H N + ∇_Σ Z = -2 Z x + ∇_S Z on the unit sphere
    surf = Surface.from_function(lambda x: 0.0 * x[:, 0], 5)
    e = np.zeros(surf.grid.ncoef)
    e[lm_index(3, -2)] = 0.4
    e[lm_index(5, 1)] = -0.3
    Z = surf.grid.synthesis(e)
    expect = -2 * Z[:, None] * surf.x + surf.grid.gradient(e)
    assert np.abs(tension_force(surf, Z, 0.0) - expect).max() < SPHERE_FORCE_TOL


@pytest.mark.parametrize("trick", [False, True])
def test_total_force_and_torque_vanish(trick):
    # F = -δE/δR of a translation and rotation invariant energy: ∫F dA = ∫R×F dA = 0 for any
    # shape and tension (odd degrees included); the trick adds 2Z̄N, which integrates to 0 too
    p = 6
    surf = Surface.from_coefficients(random_shape(2, p, 0.15), p, upsample=6 * p)
    Z = surf.grid.synthesis(random_shape(4, p, 0.5))
    parts = [bending_force(surf), tension_force(surf, Z, 2.0, uniform_tension_trick=trick)]
    for force in parts + [helfrich_force(surf, 0.8, Z, 2.0, uniform_tension_trick=trick)]:
        assert np.abs(force).max() > 0.1  # a genuinely nonzero force
        assert np.abs(surf.integrate(force)).max() < FORCE_BALANCE_TOL
        assert np.abs(surf.integrate(np.cross(surf.R, force))).max() < FORCE_BALANCE_TOL


@pytest.mark.parametrize("l", [1, 2, 3, 4, 5, 6, 7])
def test_linearisation_on_unit_sphere(l):
    # f = δ Y_lm: F = -δ[κ (l-1) l (l+1) (l+2) + Z̄ (l-1)(l+2)] Y_lm x + O(δ²) (with the
    # trick). Derivation: H = -1 + f + ½Δ_S f, K = 1 - 2f - Δ_S f, so H² - K = O(δ²) and
    # Δ_Σ H = δ l(l+1)(l(l+1) - 2)/2 Y, 2Z̄(H+1) = -Z̄ δ (l-1)(l+2) Y.
    # The complex step f = i h Y_lm gives dF/dδ at δ = 0 exactly.
    kappa, zbar, h = 1.3, 0.7, 1e-30
    p = max(l, 2)
    for m in sorted({-l, 0, l, (l + 1) // 2}):
        e = np.zeros((p + 1) ** 2)
        e[lm_index(l, m)] = 1.0
        surf = Surface.from_coefficients(1j * h * e, p)
        y = surf.grid.synthesis(e)
        dforce = helfrich_force(surf, kappa, np.zeros(surf.grid.n), zbar).imag / h
        rate = kappa * (l - 1) * l * (l + 1) * (l + 2) + zbar * (l - 1) * (l + 2)
        expect = -rate * y[:, None] * surf.x
        scale = max(rate * np.abs(y).max(), 1.0)
        assert np.abs(dforce - expect).max() < LINEARISATION_TOL * scale, (l, m)


def test_energy_variation():
    # F = -δE/δR: d/dt E(f + t g) = -∫ F·(x g) dA, E = (κ/2)∫(2H)² dA + ∫Z dA with Z(x) fixed
    p, kappa, zbar = 6, 0.8, 1.7
    q = 6 * p
    base = random_shape(2, p, 0.15)
    pert = random_shape(11, p, 0.2)
    z_coeffs = random_shape(4, p, 0.5)
    h = 1e-20

    def energy(coeffs):
        surf = Surface.from_coefficients(coeffs, p, upsample=q)
        tension = zbar + surf.grid.synthesis(z_coeffs)
        return kappa / 2 * surf.integrate((2 * surf.H) ** 2) + surf.integrate(tension)

    d_energy = energy(base + 1j * h * pert).imag / h
    surf = Surface.from_coefficients(base, p, upsample=q)
    Z = surf.grid.synthesis(z_coeffs)
    d_r = surf.x * surf.grid.synthesis(pert)[:, None]
    physical = helfrich_force(surf, kappa, Z, zbar, uniform_tension_trick=False)
    work = surf.integrate(np.einsum("ki,ki->k", physical, d_r))
    assert abs(d_energy) > 0.1
    assert abs(work + d_energy) < ENERGY_VARIATION_TOL * abs(d_energy)
    # the trick adds 2Z̄N: its work is 2Z̄ dV/dt
    trick = helfrich_force(surf, kappa, Z, zbar)
    d_volume = surf.integrate(np.einsum("ki,ki->k", surf.N, d_r))
    extra = surf.integrate(np.einsum("ki,ki->k", trick - physical, d_r))
    assert abs(extra - 2 * zbar * d_volume) < ENERGY_VARIATION_TOL * abs(d_energy)
    # sphere: bending energy 8πκ independent of the radius
    sphere = Surface.from_function(lambda x: np.full(len(x), 0.4), 4)
    assert abs(sphere.integrate((2 * sphere.H) ** 2) / 2 - 8 * np.pi) < SPHERE_ENERGY_TOL


def test_bad_input():
    surf = Surface.from_function(lambda x: 0.1 * x[:, 2], 3)
    with pytest.raises(ValueError):
        bending_force("not a surface")
    with pytest.raises(ValueError):
        tension_force(surf, np.zeros(surf.grid.n + 1))
    with pytest.raises(ValueError):
        tension_force(surf, np.full(surf.grid.n, np.nan))
    with pytest.raises(ValueError):
        tension_force(surf, np.zeros(surf.grid.n), tension_mean=np.ones(2))
    with pytest.raises(ValueError):
        helfrich_force(surf, np.inf, np.zeros(surf.grid.n))
