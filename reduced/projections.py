"""Exact projections P_2, P_4 of the polynomial terms of F2, F4 and of the rotation terms.

The highest integrand is a degree-6 term times a degree-4 test harmonic (degree 10); the
cubature used (:data:`CUBATURE_DEGREE` = 12) integrates it exactly, so these projections are exact
up to rounding. Derivatives are formal (docs/conventions.md §3): ``∂_i`` acts on ``f2 = xᵀAx``,
``E2 = ½xᵀSx`` and the quartic ``f4`` as polynomials of x ∈ R³, evaluated on ``|x| = 1``.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from . import _kernels
from .basis import B2, N2, N4, eval_y2, eval_y4, grad_y4, sphere_cubature

__all__ = ["CUBATURE_DEGREE", "TERM_NAMES", "node_data", "project_terms", "rotation_generators"]

#: polynomial degree integrated exactly by the cubature of the kernels.
CUBATURE_DEGREE = 12

TERM_NAMES = (
    "f2",
    "f2^2",
    "f2^3",
    "f2 f4",
    "E2",
    "E2 f2",
    "f2 di f2 di E2",
    "di f2 dij f2 dj E2",
    "di f2 dij E2 dj f2",
    "E2 f4",
    "f4",
    "f2^2 E2",
    "rot f2",
    "rot f4",
)


@lru_cache(maxsize=4)
def node_data(degree: int = CUBATURE_DEGREE):
    """Cubature nodes, weights and basis values/gradients there (computed once, read-only)."""
    pts, w = sphere_cubature(degree)
    data = (pts, w, eval_y2(pts), eval_y4(pts), grad_y4(pts), B2.copy())
    for a in data:
        a.setflags(write=False)
    return data


def _vec(v, n, name):
    v = np.ascontiguousarray(v, dtype=float)
    if v.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} holds non-finite values")
    return v


def project_terms(c2, c4, S, omega=(0.0, 0.0, 0.0)) -> dict:
    """P_2 and P_4 coefficients of every term of F2, F4 and of the rotation terms.

    Parameters
    ----------
    c2 : (5,) array_like
        Coefficients of f2 in the basis of ``reduced.basis``.
    c4 : (9,) array_like
        Coefficients of f4.
    S : (3, 3) array_like
        Strain matrix; ``E2 = ½ xᵀSx``.
    omega : (3,) array_like
        Rotation vector used in the terms ``(∇f_k × x)·ω``.

    Returns
    -------
    dict
        ``TERM_NAMES[t] -> (p2 (5,), p4 (9,))``. The term ``f2 ∂iE2 ∂if2`` of F4 is the same
        polynomial as ``f2 di f2 di E2``; ``f4 E2`` is ``E2 f4``.
    """
    c2 = _vec(c2, N2, "c2")
    c4 = _vec(c4, N4, "c4")
    S = np.ascontiguousarray(S, dtype=float)
    if S.shape != (3, 3) or not np.all(np.isfinite(S)):
        raise ValueError("S must be a finite 3x3 matrix")
    om = _vec(omega, 3, "omega")
    pts, w, Y2, Y4, dY4, b2 = node_data()
    out2 = np.zeros((_kernels.N_TERMS, N2))
    out4 = np.zeros((_kernels.N_TERMS, N4))
    _kernels.project_terms(c2, c4, S, om, pts, w, Y2, Y4, dY4, b2, out2, out4)
    return {name: (out2[t].copy(), out4[t].copy()) for t, name in enumerate(TERM_NAMES)}


def rotation_generators(omega) -> tuple[np.ndarray, np.ndarray]:
    """Matrices ``R2`` (5x5), ``R4`` (9x9) with ``P_k[(∇f_k × x)·ω] = R_k c_k``.

    Rotations keep the degree, so these are the full (antisymmetric) generators.
    """
    om = _vec(omega, 3, "omega")
    R2 = np.zeros((N2, N2))
    R4 = np.zeros((N4, N4))
    for m in range(N2):
        e = np.zeros(N2)
        e[m] = 1.0
        R2[:, m] = project_terms(e, np.zeros(N4), np.zeros((3, 3)), om)["rot f2"][0]
    for m in range(N4):
        e = np.zeros(N4)
        e[m] = 1.0
        R4[:, m] = project_terms(np.zeros(N2), e, np.zeros((3, 3)), om)["rot f4"][1]
    return R2, R4
