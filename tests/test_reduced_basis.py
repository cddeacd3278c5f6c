"""Basis, cubature and conversions of reduced.basis (independent checks via scipy's harmonics)."""

import math

import numpy as np
import pytest
from scipy.special import gamma, sph_harm_y

from reduced import basis

ROUNDOFF_TOL = 1e-13  # products of O(1) numbers summed over ~100 nodes
FD_GRAD_TOL = 1e-8  # central differences with h = 1e-5 on quartics


def monomial_integral(a, b, c):
    """∫ x^a y^b z^c over the unit sphere (closed form)."""
    if a % 2 or b % 2 or c % 2:
        return 0.0
    return 2 * gamma((a + 1) / 2) * gamma((b + 1) / 2) * gamma((c + 1) / 2) / gamma(
        (a + b + c + 3) / 2)


@pytest.mark.parametrize("degree", [4, 8, 12])
def test_cubature_exact_for_monomials(degree):
    pts, w = basis.sphere_cubature(degree)
    assert abs(w.sum() - 4 * math.pi) < ROUNDOFF_TOL * 10
    for a in range(degree + 1):
        for b in range(degree + 1 - a):
            for c in range(degree + 1 - a - b):
                q = w @ (pts[:, 0] ** a * pts[:, 1] ** b * pts[:, 2] ** c)
                assert abs(q - monomial_integral(a, b, c)) < ROUNDOFF_TOL * 10


def test_cubature_not_exact_beyond_degree():
    pts, w = basis.sphere_cubature(4)  # 3 Legendre nodes: exact to degree 5 in z only
    q = w @ pts[:, 2] ** 6
    assert abs(q - monomial_integral(0, 0, 6)) > 1e-4


def test_orthonormality():
    pts, w = basis.sphere_cubature(8)
    Y = np.hstack([basis.eval_y2(pts), basis.eval_y4(pts)])
    gram = Y.T @ (w[:, None] * Y)
    assert np.abs(gram - np.eye(14)).max() < ROUNDOFF_TOL


def test_y4_harmonic_polynomials():
    # the Laplacian of each quartic (from the monomial table) vanishes identically
    exps = basis.MONOMIALS4
    for m in range(9):
        lap: dict = {}
        for coef, (a, b, c) in zip(basis.Y4_MONOMIALS[m], exps, strict=True):
            for k, e in enumerate((a, b, c)):
                if e >= 2:
                    ne = [a, b, c]
                    ne[k] -= 2
                    lap[tuple(ne)] = lap.get(tuple(ne), 0.0) + coef * e * (e - 1)
        assert max(abs(v) for v in lap.values()) < ROUNDOFF_TOL * 100


@pytest.mark.parametrize("ell, ncoef", [(2, 5), (4, 9)])
def test_spans_scipy_harmonics(ell, ncoef):
    """Each of scipy's complex Y_lm lies in the span of our degree-l basis (same space)."""
    pts, w = basis.sphere_cubature(2 * ell + 2)
    theta = np.arccos(np.clip(pts[:, 2], -1, 1))
    phi = np.arctan2(pts[:, 1], pts[:, 0])
    Y = basis.eval_y2(pts) if ell == 2 else basis.eval_y4(pts)
    for m in range(-ell, ell + 1):
        ref = sph_harm_y(ell, m, theta, phi)
        for part in (ref.real, ref.imag):
            coef = Y.T @ (w * part)
            assert np.abs(Y @ coef - part).max() < ROUNDOFF_TOL * 10


def test_f2_matrix_round_trip_and_values():
    rng = np.random.default_rng(1)
    c2 = rng.standard_normal(5)
    A = basis.f2_matrix(c2)
    assert abs(np.trace(A)) < ROUNDOFF_TOL and np.allclose(A, A.T, atol=0)
    assert np.abs(basis.f2_coeffs_from_matrix(A) - c2).max() < ROUNDOFF_TOL
    x = rng.standard_normal((7, 3))
    x /= np.linalg.norm(x, axis=1)[:, None]
    assert np.abs(np.einsum("ni,ij,nj->n", x, A, x) - basis.eval_f2(c2, x)).max() < ROUNDOFF_TOL


def test_f2_coeffs_reject_non_harmonic():
    with pytest.raises(ValueError):
        basis.f2_coeffs_from_matrix(np.eye(3))
    with pytest.raises(ValueError):
        basis.f2_coeffs_from_matrix(np.array([[0, 1, 0], [0, 0, 0], [0, 0, 0.0]]))


def test_f4_monomial_round_trip():
    rng = np.random.default_rng(2)
    c4 = rng.standard_normal(9)
    assert np.abs(basis.f4_coeffs_from_monomials(basis.f4_monomials(c4)) - c4).max() < \
        ROUNDOFF_TOL * 10


def test_project_callable_round_trip():
    rng = np.random.default_rng(3)
    c2, c4 = rng.standard_normal(5), rng.standard_normal(9)
    # a constant and the harmonic pieces: P2, P4 recover c2, c4 exactly
    p2, p4 = basis.project_callable(
        lambda x: 0.7 + basis.eval_f2(c2, x) + basis.eval_f4(c4, x), degree=8)
    assert np.abs(p2 - c2).max() < ROUNDOFF_TOL * 10
    assert np.abs(p4 - c4).max() < ROUNDOFF_TOL * 10


def test_grad_y4_matches_finite_differences():
    rng = np.random.default_rng(4)
    x = rng.standard_normal((5, 3))
    g = basis.grad_y4(x)
    h = 1e-5
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        fd = (basis.eval_y4(x + e) - basis.eval_y4(x - e)) / (2 * h)
        assert np.abs(fd - g[:, :, k]).max() < FD_GRAD_TOL * max(1.0, np.abs(x).max() ** 3)


def test_bad_inputs():
    with pytest.raises(ValueError):
        basis.sphere_cubature(-1)
    with pytest.raises(ValueError):
        basis.f2_matrix(np.zeros(4))
    with pytest.raises(ValueError):
        basis.project_callable(lambda x: np.full(x.shape[0], np.nan))
