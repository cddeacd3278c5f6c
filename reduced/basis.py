"""Real orthonormal basis of the degree-2 and degree-4 spherical harmonics and a spherical cubature.

Conventions (fixed once here and tested in ``tests/test_reduced_basis.py``)
---------------------------------------------------------------------------
* Every basis function is a *harmonic homogeneous polynomial* of the Cartesian vector
  ``x = (x, y, z)`` (so "formal" derivatives, docs/conventions.md section 3, are plain polynomial
  derivatives),
  normalised on the unit sphere: ``∫ Y_a Y_b d²x = δ_ab`` (total solid angle 4π).
* Degree 2 (5 functions, index ``m = 0..4``): the standard real spherical harmonics in the order
  ``xy, yz, 3z²−r², xz, x²−y²`` (i.e. real m = −2, −1, 0, 1, 2)::

      Y2[0] = √(15/4π) xy          Y2[1] = √(15/4π) yz        Y2[2] = √(5/16π) (2z² − x² − y²)
      Y2[3] = √(15/4π) xz          Y2[4] = √(15/16π) (x² − y²)

  A degree-2 harmonic is ``f2(x) = xᵀ A x`` with ``A`` symmetric traceless; ``Y2[m] = xᵀ B_m x``
  with ``tr(B_m B_n) = 15/(8π) δ_mn``; so ``c_m = (8π/15) tr(A B_m)`` and ``A = Σ c_m B_m``.
* Degree 4 (9 functions, index ``m = 0..8`` for real m = −4..4): the standard real spherical
  harmonics as homogeneous quartics (``r² = x² + y² + z²`` kept, so they are harmonic in R³)::

      m=−4: (3/4)√(35/π)   xy(x²−y²)         m=−3: (3/4)√(35/2π) (3x²−y²)yz
      m=−2: (3/4)√(5/π)    xy(7z²−r²)        m=−1: (3/4)√(5/2π)  yz(7z²−3r²)
      m= 0: (3/16)√(1/π)   (35z⁴−30z²r²+3r⁴)
      m= 1: (3/4)√(5/2π)   xz(7z²−3r²)       m= 2: (3/8)√(5/π)   (x²−y²)(7z²−r²)
      m= 3: (3/4)√(35/2π)  (x²−3y²)xz        m= 4: (3/16)√(35/π) (x⁴−6x²y²+y⁴)

  A degree-4 harmonic is stored either as its 9 coefficients or as the 15 monomial coefficients of
  the quartic (exponents listed by :data:`MONOMIALS4`).
* The state vector of the reduced model is ``c = [c2 (5), c4 (9)]`` (14 real numbers).
* Cubature: Gauss–Legendre in ``cos θ`` times the uniform rule in ``φ``; with ``n`` Legendre nodes
  and ``m`` azimuthal nodes it is exact for polynomials of total degree ``≤ min(2n − 1, m − 1)``.
"""

from __future__ import annotations

from itertools import product

import numpy as np

__all__ = [
    "MONOMIALS4",
    "N2",
    "N4",
    "B2",
    "Y4_MONOMIALS",
    "sphere_cubature",
    "f2_matrix",
    "f2_coeffs_from_matrix",
    "f4_monomials",
    "f4_coeffs_from_monomials",
    "eval_y2",
    "eval_y4",
    "grad_y4",
    "eval_f2",
    "eval_f4",
    "project_callable",
    "split_state",
    "join_state",
]

N2 = 5
N4 = 9

#: exponents (a, b, c) of the monomials x^a y^b z^c of total degree 4, in a fixed order.
MONOMIALS4 = tuple((a, b, 4 - a - b) for a in range(4, -1, -1) for b in range(4 - a, -1, -1))


def _b2_matrices() -> np.ndarray:
    s2 = 1.0 / np.sqrt(2.0)
    unit = np.zeros((5, 3, 3))
    unit[0, 0, 1] = unit[0, 1, 0] = s2  # xy
    unit[1, 1, 2] = unit[1, 2, 1] = s2  # yz
    unit[2] = np.diag([-1.0, -1.0, 2.0]) / np.sqrt(6.0)  # 2z² − x² − y²
    unit[3, 0, 2] = unit[3, 2, 0] = s2  # xz
    unit[4] = np.diag([1.0, -1.0, 0.0]) * s2  # x² − y²
    # ∫(xᵀBx)(xᵀCx) d²x = (8π/15) tr(BC) for traceless B, C
    return unit * np.sqrt(15.0 / (8.0 * np.pi))


#: B2[m] is the symmetric traceless matrix with Y2[m](x) = xᵀ B2[m] x.
B2 = _b2_matrices()


def _poly_mul(p: dict, q: dict) -> dict:
    out: dict = {}
    for (ea, ca), (eb, cb) in product(p.items(), q.items()):
        e = (ea[0] + eb[0], ea[1] + eb[1], ea[2] + eb[2])
        out[e] = out.get(e, 0.0) + ca * cb
    return out


def _poly_add(*ps: tuple) -> dict:
    out: dict = {}
    for c, p in ps:
        for e, v in p.items():
            out[e] = out.get(e, 0.0) + c * v
    return out


def _y4_monomial_table() -> np.ndarray:
    x, y, z = {(1, 0, 0): 1.0}, {(0, 1, 0): 1.0}, {(0, 0, 1): 1.0}
    x2, y2, z2 = _poly_mul(x, x), _poly_mul(y, y), _poly_mul(z, z)
    r2 = _poly_add((1, x2), (1, y2), (1, z2))
    xy, yz, xz = _poly_mul(x, y), _poly_mul(y, z), _poly_mul(x, z)
    pi = np.pi
    polys = [
        (0.75 * np.sqrt(35 / pi), _poly_mul(xy, _poly_add((1, x2), (-1, y2)))),
        (0.75 * np.sqrt(35 / (2 * pi)), _poly_mul(yz, _poly_add((3, x2), (-1, y2)))),
        (0.75 * np.sqrt(5 / pi), _poly_mul(xy, _poly_add((7, z2), (-1, r2)))),
        (0.75 * np.sqrt(5 / (2 * pi)), _poly_mul(yz, _poly_add((7, z2), (-3, r2)))),
        (
            3 / 16 * np.sqrt(1 / pi),
            _poly_add(
                (35, _poly_mul(z2, z2)), (-30, _poly_mul(z2, r2)), (3, _poly_mul(r2, r2))
            ),
        ),
        (0.75 * np.sqrt(5 / (2 * pi)), _poly_mul(xz, _poly_add((7, z2), (-3, r2)))),
        (
            3 / 8 * np.sqrt(5 / pi),
            _poly_mul(_poly_add((1, x2), (-1, y2)), _poly_add((7, z2), (-1, r2))),
        ),
        (0.75 * np.sqrt(35 / (2 * pi)), _poly_mul(xz, _poly_add((1, x2), (-3, y2)))),
        (
            3 / 16 * np.sqrt(35 / pi),
            _poly_add((1, _poly_mul(x2, x2)), (-6, _poly_mul(x2, y2)), (1, _poly_mul(y2, y2))),
        ),
    ]
    table = np.zeros((9, len(MONOMIALS4)))
    for m, (norm, p) in enumerate(polys):
        for j, e in enumerate(MONOMIALS4):
            table[m, j] = norm * p.get(e, 0.0)
    return table


#: Y4_MONOMIALS[m, j]: coefficient of the monomial MONOMIALS4[j] in Y4[m].
Y4_MONOMIALS = _y4_monomial_table()
_EXP4 = np.array(MONOMIALS4, dtype=np.int64)


def sphere_cubature(degree: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """Product cubature on the unit sphere exact for polynomials of total degree ``<= degree``.

    Parameters
    ----------
    degree : int
        Polynomial degree integrated exactly (>= 0).

    Returns
    -------
    points : (n, 3) ndarray
        Unit vectors.
    weights : (n,) ndarray
        Positive weights summing to 4π.
    """
    degree = int(degree)
    if degree < 0:
        raise ValueError(f"degree must be >= 0, got {degree}")
    n_theta = degree // 2 + 1  # 2n − 1 >= degree
    n_phi = degree + 1  # uniform rule exact for trigonometric degree < n_phi
    t, wt = np.polynomial.legendre.leggauss(n_theta)
    phi = 2.0 * np.pi * np.arange(n_phi) / n_phi
    st = np.sqrt(1.0 - t * t)
    pts = np.stack(
        [
            np.outer(st, np.cos(phi)).ravel(),
            np.outer(st, np.sin(phi)).ravel(),
            np.repeat(t, n_phi),
        ],
        axis=1,
    )
    w = np.repeat(wt, n_phi) * (2.0 * np.pi / n_phi)
    return pts, w


def _as_points(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if x.ndim != 2 or x.shape[1] != 3:
        raise ValueError(f"points must have shape (n, 3), got {x.shape}")
    return x


def f2_matrix(c2) -> np.ndarray:
    """Symmetric traceless ``A`` with ``f2(x) = xᵀAx`` from the 5 coefficients ``c2``."""
    c2 = np.asarray(c2, dtype=float)
    if c2.shape != (N2,):
        raise ValueError(f"c2 must have shape (5,), got {c2.shape}")
    return np.einsum("m,mij->ij", c2, B2)


def f2_coeffs_from_matrix(A) -> np.ndarray:
    """The 5 coefficients of ``xᵀAx`` (``A`` symmetric traceless, 3x3)."""
    A = np.asarray(A, dtype=float)
    if A.shape != (3, 3):
        raise ValueError(f"A must be 3x3, got {A.shape}")
    if not np.allclose(A, A.T, rtol=0, atol=1e-14 * max(1.0, np.abs(A).max())):
        raise ValueError("A must be symmetric")
    if abs(np.trace(A)) > 1e-13 * max(1.0, np.abs(A).max()):
        raise ValueError("A must be traceless (a degree-2 harmonic)")
    return (8.0 * np.pi / 15.0) * np.einsum("ij,mij->m", A, B2)


def f4_monomials(c4) -> np.ndarray:
    """The 15 monomial coefficients (order :data:`MONOMIALS4`) of ``Σ c4[m] Y4[m]``."""
    c4 = np.asarray(c4, dtype=float)
    if c4.shape != (N4,):
        raise ValueError(f"c4 must have shape (9,), got {c4.shape}")
    return c4 @ Y4_MONOMIALS


def f4_coeffs_from_monomials(mono) -> np.ndarray:
    """The 9 coefficients of the degree-4 harmonic part of a homogeneous quartic.

    For a harmonic quartic this is the exact inverse of :func:`f4_monomials`; otherwise it returns
    the orthogonal projection P_4 of the quartic restricted to the unit sphere.
    """
    mono = np.asarray(mono, dtype=float)
    if mono.shape != (len(MONOMIALS4),):
        raise ValueError(f"mono must have shape (15,), got {mono.shape}")
    pts, w = sphere_cubature(8)
    vals = np.prod(pts[:, None, :] ** _EXP4[None, :, :], axis=2) @ mono
    return eval_y4(pts).T @ (w * vals)


def eval_y2(x) -> np.ndarray:
    """Values ``(n, 5)`` of the degree-2 basis at points ``x`` (n, 3)."""
    x = _as_points(x)
    return np.einsum("ni,mij,nj->nm", x, B2, x)


def eval_y4(x) -> np.ndarray:
    """Values ``(n, 9)`` of the degree-4 basis (as homogeneous quartics) at points ``x`` (n, 3)."""
    x = _as_points(x)
    mono = np.prod(x[:, None, :] ** _EXP4[None, :, :], axis=2)
    return mono @ Y4_MONOMIALS.T


def grad_y4(x) -> np.ndarray:
    """Formal gradients ``(n, 9, 3)`` of the degree-4 basis quartics at points ``x`` (n, 3)."""
    x = _as_points(x)
    out = np.zeros((x.shape[0], N4, 3))
    for k in range(3):
        e = _EXP4.copy()
        fac = e[:, k].astype(float)
        e[:, k] = np.maximum(e[:, k] - 1, 0)
        mono = np.prod(x[:, None, :] ** e[None, :, :], axis=2) * fac
        out[:, :, k] = mono @ Y4_MONOMIALS.T
    return out


def eval_f2(c2, x) -> np.ndarray:
    """Point values of ``f2 = Σ c2[m] Y2[m]`` at ``x`` (n, 3)."""
    return eval_y2(x) @ np.asarray(c2, dtype=float)


def eval_f4(c4, x) -> np.ndarray:
    """Point values of ``f4 = Σ c4[m] Y4[m]`` at ``x`` (n, 3)."""
    return eval_y4(x) @ np.asarray(c4, dtype=float)


def project_callable(func, degree: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients of P_2[g] and P_4[g] for a function ``g`` given as a callable on the sphere.

    Parameters
    ----------
    func : callable
        Takes an (n, 3) array of unit vectors, returns (n,) real values.
    degree : int
        The projection is exact when ``g`` is a polynomial of degree ``<= degree - 4``
        (the cubature integrates ``g * Y4`` exactly up to total degree ``degree``).

    Returns
    -------
    c2 : (5,) ndarray
    c4 : (9,) ndarray
    """
    pts, w = sphere_cubature(degree)
    vals = np.asarray(func(pts), dtype=float)
    if vals.shape != (pts.shape[0],):
        raise ValueError(f"func must return shape ({pts.shape[0]},), got {vals.shape}")
    if not np.all(np.isfinite(vals)):
        raise ValueError("func returned non-finite values")
    return eval_y2(pts).T @ (w * vals), eval_y4(pts).T @ (w * vals)


def split_state(c) -> tuple[np.ndarray, np.ndarray]:
    """Split the 14-vector state into ``(c2, c4)``."""
    c = np.asarray(c, dtype=float)
    if c.shape != (N2 + N4,):
        raise ValueError(f"state must have shape (14,), got {c.shape}")
    return c[:N2], c[N2:]


def join_state(c2, c4) -> np.ndarray:
    """Concatenate ``(c2, c4)`` into the 14-vector state."""
    return np.concatenate([np.asarray(c2, dtype=float), np.asarray(c4, dtype=float)])
