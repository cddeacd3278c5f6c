"""Loud failures of the full solver under stress (docs/bim.md, scripts/bim_stress.py)."""

import warnings

import numpy as np
import pytest

import bim
from validation.bench import SHEAR, reduced_shape

# relaxation rate of f = δ Y_3,-2 at δ = 1e-6 (real, no self-coupling at O(δ) for odd l):
# round-off of 1 + δ limits it to ~1e-16/δ; measured 7.2e-12 relative
SMALL_MODE_TOL = 5e-11
# near-sphere free tension, δ = 1e-6 vs 1e-8: the limits Z̄·δ and ∂t f agree, measured
# 3.6e-4 relative (Z̄·δ: the O(δ) correction); direct vs GMRES ≤ 9.7e-8 (Z̄), 5.1e-9 (∂t f)
NEAR_SPHERE_LIMIT_TOL = 1e-3
NEAR_SPHERE_METHOD_TOL = 1e-6


def _quiet_solve(*args, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("error", bim.ConvergenceWarning)
        return bim.solve(*args, **kw)


def test_radial_graph_failure_is_loud():
    bim.Surface.from_function(reduced_shape(1.0, 2024), 16)  # still a radial graph
    with pytest.raises(ValueError, match="radial graph"):
        bim.Surface.from_function(reduced_shape(1.25, 2024), 16)


def test_underresolved_large_deformation_warns():
    surf = bim.Surface.from_function(reduced_shape(1.0, 2024), 12)
    with pytest.warns(bim.ConvergenceWarning, match="under-resolved"):
        sol = bim.solve(surf, 5.0, 1.0, SHEAR)
    assert sol.spectral_tail > bim.solver.SPECTRAL_TAIL_WARN
    # a resolved case is quiet and reports a small tail
    sol = _quiet_solve(bim.Surface.from_function(reduced_shape(0.2, 2024), 16), 5.0, 1.0,
                       SHEAR)
    assert sol.spectral_tail < 1e-3


def test_memory_limit_is_loud():
    surf = bim.Surface.from_function(reduced_shape(0.2, 2024), 8)
    # the reduced model's shapes are centro-symmetric: half the targets are stored
    need = bim.solver.memory_estimate(8, 5.0, method="gmres", symmetric=True)
    with pytest.raises(ValueError, match="GB"):
        bim.prepare(surf, 5.0, method="gmres", memory_limit=need - 1)
    P = bim.prepare(surf, 5.0, method="gmres", memory_limit=need)
    # the estimate counts exactly the stored layer functionals (6 + 6 components per target,
    # on the degree p + 1 Cartesian coefficients) plus the working memory
    stored = bim.solver._stored_bytes(8, 5.0, False, P.ops.sym)
    assert P.ops.S_fun.nbytes + P.ops.D_fun.nbytes == stored
    assert stored < need < stored + 0.3e9
    # p = 64, real, two layers: the degrees ≤ 40 (41² columns of 66²) in double precision,
    # the others in single (mixed storage): 2.5 GB; 1.2 GB for a centro-symmetric shape
    per_target = 6 * (41**2 * 8 + (66**2 - 41**2) * 4)
    assert bim.solver._stored_bytes(64, 5.0, False, False) == 2 * per_target * 65 * 130
    assert bim.solver._stored_bytes(64, 5.0, False, True) == 2 * per_target * 33 * 130


def test_large_viscosity_contrast_warns():
    surf = bim.Surface.from_function(reduced_shape(0.2, 2024), 6)
    with pytest.warns(bim.ConvergenceWarning, match="lam"):
        bim.prepare(surf, 1e4)
    _quiet_solve(surf, 1e3, 1.0, SHEAR)


def test_small_mode_relaxation_real_step():
    p, lam, kappa, zbar, l, m, delta = 7, 0.3, 0.8, 2.5, 3, -2, 1e-6
    grid = bim.SHGrid(p)
    k = l * l + l + m
    a = np.zeros(grid.ncoef)
    a[k] = delta
    sol = _quiet_solve(bim.Surface.from_coefficients(a, p), lam, kappa, None, zbar)
    rate = grid.analysis(sol.dfdt)[k] / delta
    L = l * (l + 1)
    want = -(l - 1) * L * (l + 2) * (zbar + kappa * L) / (
        (2 * l**3 + 3 * l**2 - 5) * lam + 2 * l**3 + 3 * l**2 + 4)
    assert abs(rate - want) < SMALL_MODE_TOL * abs(want)


def test_near_sphere_free_tension():
    """Z̄ ~ 1/δ: the scaled mean-tension unknown keeps GMRES and LU on the true limit."""
    f = reduced_shape(1.0, 2024)
    res = {}
    for delta in (1e-6, 1e-8):
        surf = bim.Surface.from_function(lambda x, d=delta: d * f(x), 10)
        for method in ("direct", "gmres"):
            res[delta, method] = _quiet_solve(surf, 5.0, 1.0, SHEAR, None, method=method)
    for delta in (1e-6, 1e-8):
        a, b = res[delta, "direct"], res[delta, "gmres"]
        assert abs(a.tension_mean - b.tension_mean) < NEAR_SPHERE_METHOD_TOL * abs(
            a.tension_mean)
        assert np.abs(a.dfdt - b.dfdt).max() < NEAR_SPHERE_METHOD_TOL * np.abs(a.dfdt).max()
    z6 = res[1e-6, "direct"].tension_mean * 1e-6
    z8 = res[1e-8, "direct"].tension_mean * 1e-8
    assert abs(z6 - z8) < NEAR_SPHERE_LIMIT_TOL * abs(z8)
    # the limit is not the sphere's answer: the O(1/δ) tension reshapes ∂t f at O(1)
    S = 0.5 * (SHEAR + SHEAR.T)
    pts = res[1e-8, "direct"].points
    E2 = 0.5 * np.einsum("ni,ij,nj->n", pts, S, pts)
    b1 = 120.0 / (23.0 * 5.0 + 32.0)
    assert np.abs(res[1e-8, "direct"].dfdt - b1 * E2).max() > 1e-3
    # closer to the sphere the mean tension is not computable: a warning, not a number
    surf = bim.Surface.from_function(lambda x: 1e-11 * f(x), 10)
    with pytest.warns(bim.ConvergenceWarning, match="near-sphere"):
        bim.solve(surf, 5.0, 1.0, SHEAR, None)
