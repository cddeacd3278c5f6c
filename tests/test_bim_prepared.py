"""bim.prepare / solve(prepared=...): reuse across right-hand sides, dense direct solves and
the right-hand-side shortcuts, each against the general path."""

import warnings

import numpy as np
import pytest

import bim
from bim.saddle import _full_ops, _schur_ops

SHEAR = bim.SHEAR
STRAIN = np.array([[0.3, 0.1, 0.0], [0.1, -0.5, 0.2], [0.0, 0.2, 0.2]])

# prepared vs fresh solve (same algorithm, assembly reused): measured 0 (bitwise equal)
PREPARED_TOL = 1e-13
# dense matrix against the matrix-free operator on random vectors: measured ≤ 1.8e-15
MATRIX_TOL = 1e-14
# dense LU against GMRES (tol 1e-13): measured ≤ 8.4e-13 relative (∂t f and tension)
DIRECT_VS_GMRES_TOL = 3e-12
# shortcuts (skipped zero terms) against computing them: measured 0 (bitwise equal)
SHORTCUT_TOL = 1e-14
# free tension against the prescribed mode at the free solution's Z̄: measured 5.7e-16
FREE_VS_PRESCRIBED_TOL = 1e-14


def shape(eps, seed, complex_factor=1.0):
    """Seeded ``ε f2 + ε² (f3 + f4)``-type shape with odd degrees (real or complex)."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((3, 3))
    A = A + A.T - 2 * np.trace(A) / 3 * np.eye(3)
    B = rng.standard_normal(4)

    def f(x):
        X, Y, Z = x.T
        f2 = np.einsum("ni,ij,nj->n", x, A, x) / 4
        f34 = B[0] * X * Y * Z + B[1] * (X**4 - 3 * X**2 * Y**2) / 2 + B[2] * Z**3 + B[3] * X
        return complex_factor * (eps * f2 + eps**2 * 0.3 * f34)

    return f


def rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


CASES = [(kappa, tm, G) for kappa, tm, G in [
    (1.0, None, SHEAR), (0.3, 2.0, SHEAR), (0.0, -1.5, STRAIN), (2.0, None, None),
    (0.5, 0.0, STRAIN)]]


@pytest.mark.parametrize("cplx", [False, True])
@pytest.mark.parametrize("lam", [1.0, 4.0])
@pytest.mark.parametrize("method", ["direct", "gmres"])
def test_prepared_equals_plain(cplx, lam, method):
    p = 8
    f = shape(0.2, 1, 1.0 + 0.4j if cplx else 1.0)
    surf = bim.Surface.from_function(f, p)
    P = bim.prepare(surf, lam, method=method)
    for kappa, tm, G in CASES + CASES[::-1]:  # reuse in both orders: no state leaks
        if cplx and tm is not None:
            tm = tm * (1 - 0.2j)
        a = bim.solve(surf, lam, kappa, G, tm, prepared=P)
        b = bim.solve(surf, lam, kappa, G, tm, method=method)
        assert rel(a.dfdt, b.dfdt) < PREPARED_TOL
        assert rel(a.tension, b.tension) < PREPARED_TOL
        assert a.timings["method"] == method


@pytest.mark.parametrize("cplx", [False, True])
@pytest.mark.parametrize("lam", [1.0, 0.0, 4.0])
@pytest.mark.parametrize("free", [True, False])
def test_system_matrix_matches_operator(cplx, lam, free):
    f = shape(0.3, 2, 1.0 - 0.5j if cplx else 1.0)
    P = bim.prepare(bim.Surface.from_function(f, 6), lam, method="direct")
    A = bim.system_matrix(P, free)
    apply_A = (_schur_ops if P.shortcut else _full_ops)(P, free)[0]
    x = np.random.default_rng(3).standard_normal(A.shape[0]).astype(A.dtype)
    assert rel(A @ x, apply_A(x)) < MATRIX_TOL


@pytest.mark.parametrize("lam", [0.0, 1.0, 5.0])
@pytest.mark.parametrize("tm", [None, 1.5])
def test_direct_matches_gmres(lam, tm):
    surf = bim.Surface.from_function(shape(0.3, 4), 10)
    a = bim.solve(surf, lam, 0.7, SHEAR, tm, method="direct")
    b = bim.solve(surf, lam, 0.7, SHEAR, tm, method="gmres")
    assert a.timings["method"] == "direct" and a.iterations == 0
    assert rel(a.dfdt, b.dfdt) < DIRECT_VS_GMRES_TOL
    assert rel(a.tension, b.tension) < DIRECT_VS_GMRES_TOL
    assert a.residual < 1e-13


def test_auto_method_by_degree():
    lo = bim.prepare(bim.Surface.from_function(shape(0.1, 5), bim.DIRECT_MAX_DEGREE), 2.0)
    hi = bim.prepare(bim.Surface.from_function(shape(0.1, 5), bim.DIRECT_MAX_DEGREE + 1), 2.0)
    assert (lo.method, hi.method) == ("direct", "gmres")
    p1 = bim.DIRECT_MAX_DEGREE_SINGLE
    a = bim.solve(bim.Surface.from_function(shape(0.1, 5), p1), 2.0, 1.0, SHEAR)
    b = bim.solve(bim.Surface.from_function(shape(0.1, 5), p1 + 1), 2.0, 1.0, SHEAR)
    assert (a.timings["method"], b.timings["method"]) == ("direct", "gmres")


def test_sphere_free_tension_is_singular_and_falls_back():
    """Unit sphere, free tension: Z̄ is arbitrary (its column vanishes), LU is skipped."""
    surf = bim.Surface.from_function(lambda x: 0.0 * x[:, 0], 6)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sol = bim.solve(surf, 2.0, 1.0, SHEAR, None, method="direct")
    assert sol.timings["method"] == "gmres"
    assert np.all(np.isfinite(sol.dfdt))


# the p = 6 shape is under-resolved (spectral tail 0.23): only the mismatch checks are tested
@pytest.mark.filterwarnings("ignore:under-resolved:bim.ConvergenceWarning")
def test_prepared_mismatch_raises():
    s1 = bim.Surface.from_function(shape(0.2, 6), 6)
    s2 = bim.Surface.from_function(shape(0.2, 7), 6)
    P = bim.prepare(s1, 2.0)
    same = bim.Surface.from_function(shape(0.2, 6), 6)  # equal coefficients: accepted
    bim.solve(same, 2.0, 1.0, SHEAR, prepared=P)
    with pytest.raises(ValueError, match="another surface"):
        bim.solve(s2, 2.0, 1.0, SHEAR, prepared=P)
    with pytest.raises(ValueError, match="another surface"):
        bim.solve(s1, 3.0, 1.0, SHEAR, prepared=P)
    with pytest.raises(ValueError, match="another surface"):
        bim.solve(bim.Surface(s1.coeffs, 6, upsample=9), 2.0, 1.0, SHEAR, prepared=P)
    with pytest.raises(ValueError, match="quad_degree"):
        bim.solve(s1, 2.0, 1.0, SHEAR, prepared=P, quad_degree=8)
    with pytest.raises(ValueError, match="method"):
        bim.solve(s1, 2.0, 1.0, SHEAR, prepared=P, method="gmres")
    with pytest.raises(ValueError, match="bim.prepare"):
        bim.solve(s1, 2.0, prepared="nope")
    with pytest.raises(ValueError, match="method"):
        bim.prepare(s1, 2.0, method="lu")
    with pytest.raises(ValueError, match="lam"):
        bim.prepare(s1, -1.0)


@pytest.mark.parametrize("lam, method", [(1.0, "direct"), (3.0, "direct"), (3.0, "gmres")])
@pytest.mark.parametrize("kappa, tm, G", [(0.0, None, SHEAR), (0.8, 1.2, None),
                                          (0.8, 0.0, STRAIN), (0.0, 0.0, None)])
def test_zero_term_shortcuts(lam, method, kappa, tm, G):
    surf = bim.Surface.from_function(shape(0.1, 8), 8)
    P = bim.prepare(surf, lam, method=method)
    a = bim.solve(surf, lam, kappa, G, tm, prepared=P)
    b = bim.solve(surf, lam, kappa, G, tm, prepared=P, skip_zero_terms=False)
    scale = max(np.abs(b.dfdt).max(), 1e-300)
    assert np.abs(a.dfdt - b.dfdt).max() <= SHORTCUT_TOL * scale
    assert np.abs(a.tension - b.tension).max() <= SHORTCUT_TOL * max(np.abs(b.tension).max(),
                                                                      1e-300)


@pytest.mark.parametrize("lam", [1.0, 3.0])
def test_free_tension_equals_prescribed_at_its_mean(lam):
    """The free solution satisfies the prescribed-mode system at its own Z̄."""
    surf = bim.Surface.from_function(shape(0.25, 9), 8)
    P = bim.prepare(surf, lam)
    a = bim.solve(surf, lam, 0.6, SHEAR, None, prepared=P)
    b = bim.solve(surf, lam, 0.6, SHEAR, a.tension_mean.real, prepared=P)
    assert rel(b.dfdt, a.dfdt) < FREE_VS_PRESCRIBED_TOL
    assert rel(b.tension, a.tension) < FREE_VS_PRESCRIBED_TOL
