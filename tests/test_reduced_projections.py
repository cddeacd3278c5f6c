"""Exact projections of every term vs brute-force quadrature with scipy's complex harmonics."""

import numpy as np
import pytest
from scipy.special import sph_harm_y

from reduced import basis
from reduced.projections import TERM_NAMES, project_terms, rotation_generators

PROJ_TOL = 1e-12  # exact cubature vs a 40x80 Gauss-Legendre x trapezoid rule (both ~exact)


def brute_rule(n_theta=40, n_phi=80):
    t, wt = np.polynomial.legendre.leggauss(n_theta)
    phi = 2 * np.pi * (np.arange(n_phi) + 0.5) / n_phi  # shifted: a different node set
    T, P = np.meshgrid(np.arccos(t), phi, indexing="ij")
    W = np.outer(wt, np.full(n_phi, 2 * np.pi / n_phi))
    x = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1).reshape(-1, 3)
    return x, W.ravel(), T.ravel(), P.ravel()


def term_values(x, A, S, f4, g4, om):
    """The terms evaluated directly from their definitions (numpy, formal derivatives)."""
    f2 = np.einsum("ni,ij,nj->n", x, A, x)
    g2 = 2 * x @ A  # ∂_i f2
    E2 = 0.5 * np.einsum("ni,ij,nj->n", x, S, x)
    gE = x @ S  # ∂_i E2
    rot = lambda g: np.einsum("ni,i->n", np.cross(g, x), om)  # noqa: E731
    return {
        "f2": f2, "f2^2": f2**2, "f2^3": f2**3, "f2 f4": f2 * f4, "E2": E2, "E2 f2": E2 * f2,
        "f2 di f2 di E2": f2 * np.einsum("ni,ni->n", g2, gE),
        "di f2 dij f2 dj E2": np.einsum("ni,ij,nj->n", g2, 2 * A, gE),
        "di f2 dij E2 dj f2": np.einsum("ni,ij,nj->n", g2, S, g2),
        "E2 f4": E2 * f4, "f4": f4, "f2^2 E2": f2**2 * E2,
        "rot f2": rot(g2), "rot f4": rot(g4),
    }


def scipy_projection(vals, w, T, P, ell, x_out):
    """P_l[g] at x_out from the complex scipy basis (normalised to 1 on the sphere)."""
    th = np.arccos(np.clip(x_out[:, 2], -1, 1))
    ph = np.arctan2(x_out[:, 1], x_out[:, 0])
    out = np.zeros(len(x_out))
    for m in range(-ell, ell + 1):
        coef = np.sum(w * vals * np.conj(sph_harm_y(ell, m, T, P)))
        out += (coef * sph_harm_y(ell, m, th, ph)).real
    return out


@pytest.mark.parametrize("seed", [0, 1])
def test_projections_vs_brute_force(seed):
    rng = np.random.default_rng(seed)
    c2, c4 = rng.standard_normal(5), rng.standard_normal(9)
    G = rng.standard_normal((3, 3))
    G -= np.trace(G) / 3 * np.eye(3)
    S = 0.5 * (G + G.T)
    om = rng.standard_normal(3)
    ours = project_terms(c2, c4, S, om)
    x, w, T, P = brute_rule()
    mono = basis.f4_monomials(c4)
    f4 = np.prod(x[:, None, :] ** np.array(basis.MONOMIALS4)[None], axis=2) @ mono
    g4 = np.einsum("nmk,m->nk", basis.grad_y4(x), c4)
    vals = term_values(x, basis.f2_matrix(c2), S, f4, g4, om)
    x_out = rng.standard_normal((6, 3))
    x_out /= np.linalg.norm(x_out, axis=1)[:, None]
    for name in TERM_NAMES:
        p2, p4 = ours[name]
        ref2 = scipy_projection(vals[name], w, T, P, 2, x_out)
        ref4 = scipy_projection(vals[name], w, T, P, 4, x_out)
        scale = max(1.0, np.abs(vals[name]).max())
        assert np.abs(basis.eval_f2(p2, x_out) - ref2).max() < PROJ_TOL * scale, name
        assert np.abs(basis.eval_f4(p4, x_out) - ref4).max() < PROJ_TOL * scale, name


def test_rotation_generators_antisymmetric_and_rigid():
    from scipy.linalg import expm

    rng = np.random.default_rng(5)
    om = rng.standard_normal(3)
    R2, R4 = rotation_generators(om)
    assert np.abs(R2 + R2.T).max() < PROJ_TOL and np.abs(R4 + R4.T).max() < PROJ_TOL
    # ∂t c = −R c rotates f rigidly: f(x, t) = f(Q(t)ᵀ x) with Q(t) = exp(−t [Ω]×)... check via
    # the rotated function projected back on the basis
    c4 = rng.standard_normal(9)
    t = 0.37
    ct = expm(-t * R4) @ c4
    K = np.array([[0, -om[2], om[1]], [om[2], 0, -om[0]], [-om[1], om[0], 0]])  # K v = ω × v
    Q = expm(-t * K)  # (∇f × x)·ω = −(x × ∇f)·ω: material points move with x' = −ω × x
    _, p4 = basis.project_callable(lambda x: basis.eval_f4(c4, x @ Q), degree=10)
    assert np.abs(p4 - ct).max() < 1e-11
