"""F2 and F4 extracted from the full solver, next to the reduced model's, for the same input.

Definitions (docs/conventions.md section 8). For a state ``(c2, c4)`` (coefficients in the
orthonormal basis of :mod:`reduced.basis`), the shape is ``f = ε² f0 + ε f2 + ε² f4`` with ``f0``
fixed by the EXACT volume ``V = 4π/3`` (not its truncated expansion). The full solver runs at
``κ = κ̄/ε`` and prescribed mean tension ``Z̄ = Z0/ε`` and gives ``∂t f``; then

    F2_num = P_2[∂t f] + ε   P_2[(∇f2 × x)·ω],
    F4_num = P_4[∂t f] + ε²  P_4[(∇f4 × x)·ω],      ω = Ω + ε e_jkl (S A)_kl  (f2 = xᵀAx),

which the theory claims equal ``P_2[F2]`` and ``P_4[F4]`` up to O(ε³). Everything here is analytic
in ε, so ``eps`` may be complex (order extraction by Cauchy integrals); ``c2``, ``c4``, ``Z0``,
``κ̄`` and the flow are real.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from reduced.basis import B2, N2, N4, eval_f2, eval_f4, eval_y2, eval_y4, sphere_cubature
from reduced.coefficients import CoefficientSet
from reduced.flows import decompose
from reduced.projections import project_terms

__all__ = [
    "ShapeState",
    "exact_f0",
    "shape_function",
    "full_projections",
    "reduced_projections",
    "project_grid",
]

_PTS12, _W12 = sphere_cubature(12)  # exact for ∫ g³ with g of degree 4
_VOLUME_NEWTON_TOL = 1e-15


@dataclass(frozen=True)
class ShapeState:
    """A reduced-model state: f2 and f4 coefficients (real) in the basis of :mod:`reduced.basis`."""

    c2: np.ndarray
    c4: np.ndarray

    def __post_init__(self):
        for name, n in (("c2", N2), ("c4", N4)):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (n,):
                raise ValueError(f"{name} must have shape ({n},), got {v.shape}")
            if not np.all(np.isfinite(v)):
                raise ValueError(f"{name} holds non-finite values")
            object.__setattr__(self, name, v)

    @classmethod
    def random(cls, rng, f4_scale=1.0) -> ShapeState:
        """A random state with the excess-area normalisation 2∫f2² = 1 (leading order)."""
        c2 = rng.standard_normal(N2)
        c2 /= math.sqrt(2.0 * float(c2 @ c2))
        c4 = f4_scale * rng.standard_normal(N4) / 3.0
        return cls(c2, c4)

    @property
    def A(self) -> np.ndarray:
        """Symmetric traceless matrix of f2 = xᵀAx."""
        return np.einsum("m,mij->ij", self.c2, B2)


def exact_f0(state: ShapeState, eps) -> complex | float:
    """The constant ε²f0 that makes the volume of ``1 + ε²f0 + εf2 + ε²f4`` exactly 4π/3.

    With ``g = εf2 + ε²f4`` (no degree-0 part) and ``u = 1 + ε²f0``:
    ``∫(u + g)³ d²x = 4π u³ + 3u ∫g² + ∫g³ = 4π``, solved by Newton from u = 1 (complex ε allowed).

    Returns
    -------
    The shift ``ε² f0 = u − 1`` (same type as ``eps``).
    """
    g = eps * eval_f2(state.c2, _PTS12) + eps * eps * eval_f4(state.c4, _PTS12)
    return volume_shift(_W12 @ (g * g), _W12 @ (g * g * g), eps)


def volume_shift(i2, i3, eps=0.0):
    """The constant c with ``∫(1 + c + g)³ d²x = 4π`` for a ``g`` without degree-0 part.

    ``i2 = ∫g² d²x`` and ``i3 = ∫g³ d²x``; then ``∫(u + g)³ = 4π u³ + 3u i2 + i3`` with
    ``u = 1 + c``, solved by Newton from u = 1 (complex values allowed; ``eps`` only sets the
    type). This is the one volume Newton of the project (the benchmark's shapes use it too).

    Raises
    ------
    ValueError
        If Newton does not converge (the shape is too far from the sphere).
    """
    u = 1.0 + 0.0 * eps + 0.0 * i2
    four_pi = 4.0 * math.pi
    for _ in range(60):
        res = four_pi * u**3 + 3.0 * u * i2 + i3 - four_pi
        du = res / (3.0 * four_pi * u * u + 3.0 * i2)
        u = u - du
        if abs(du) <= _VOLUME_NEWTON_TOL * abs(u):
            break
    else:
        raise ValueError("volume constraint: Newton for f0 did not converge (is eps too large?)")
    return u - 1.0


def shape_function(state: ShapeState, eps):
    """Callable ``f(x)``, ``x`` of shape (n, 3): the shape ``ε²f0 + εf2 + ε²f4``, exact volume."""
    shift = exact_f0(state, eps)
    c2, c4 = state.c2, state.c4

    def f(x):
        return shift + eps * eval_f2(c2, x) + eps * eps * eval_f4(c4, x)

    return f


def project_grid(points, weights, values) -> tuple[np.ndarray, np.ndarray]:
    """P_2 and P_4 coefficients of grid ``values`` with the grid quadrature (points, weights)."""
    wv = np.asarray(weights) * np.asarray(values)
    return eval_y2(points).T @ wv, eval_y4(points).T @ wv


def _omega_parts(state: ShapeState, G):
    """Ω and the ε-coefficient a of ω = Ω + ε a, a_j = e_jkl (S A)_kl."""
    S, Om = decompose(G)
    SA = S @ state.A
    a = np.array([SA[1, 2] - SA[2, 1], SA[2, 0] - SA[0, 2], SA[0, 1] - SA[1, 0]])
    return S, Om, a


def full_projections(state: ShapeState, eps, lam, kappa_bar, z0, flow, degree, solve_kw=None,
                     cache=None):
    """``F2_num`` (5,) and ``F4_num`` (9,) from the full boundary-integral solver.

    Parameters
    ----------
    state : ShapeState
    eps : float or complex
        Expansion parameter (``|eps| > 0``).
    lam : float
        Viscosity contrast.
    kappa_bar, z0 : float
        Scaled bending rigidity and mean tension: the solver runs at κ = κ̄/ε, Z̄ = Z0/ε.
    flow : (3, 3) array_like
        Traceless velocity gradient.
    degree : int
        Spherical-harmonic degree p of the solver.
    cache : dict, optional
        Reuse of the shape's assembled operators across calls at the same (state, eps, lam,
        degree): the solve is linear in (κ̄, Z0, flow), so several parts share one
        :func:`bim.prepare`. The caller owns the dict (clear it to free memory).

    Returns
    -------
    dict with ``F2``, ``F4`` (complex when eps is complex) and ``solution``.
    """
    import bim

    if eps == 0 or not np.isfinite(eps):
        raise ValueError(f"eps must be finite and non-zero, got {eps}")
    G = np.asarray(flow, dtype=float)
    S, Om, a = _omega_parts(state, G)
    key = (id(state), complex(eps), float(lam), int(degree))
    if cache is not None and key in cache:
        surf, prepared = cache[key]
    else:
        surf = bim.Surface.from_function(shape_function(state, eps), degree)
        prepared = bim.prepare(surf, lam) if cache is not None else None
        if cache is not None:
            cache[key] = (surf, prepared)
    kw = dict(solve_kw or {})
    if prepared is not None:
        kw["prepared"] = prepared
    sol = bim.solve(surf, lam=lam, kappa=kappa_bar / eps, flow=G, tension_mean=z0 / eps, **kw)
    p2, p4 = project_grid(sol.points, sol.weights, sol.dfdt)
    # P_k[(∇f_k × x)·ω] is linear in ω = Ω + ε a: project the two real parts separately
    zero = np.zeros((3, 3))
    rot_o = project_terms(state.c2, state.c4, zero, Om)
    rot_a = project_terms(state.c2, state.c4, zero, a)
    F2 = p2 + eps * (rot_o["rot f2"][0] + eps * rot_a["rot f2"][0])
    F4 = p4 + eps * eps * (rot_o["rot f4"][1] + eps * rot_a["rot f4"][1])
    return {"F2": F2, "F4": F4, "solution": sol}


def reduced_projections(state: ShapeState, eps, coeffs: CoefficientSet, kappa_bar, z0, flow,
                        max_order=2):
    """The reduced model's ``P_2[F2]`` and ``P_4[F4]`` at prescribed ``Z0``
    (docs/conventions.md section 8).

    Parameters
    ----------
    max_order : {0, 1, 2}
        Keep the terms of F2 up to ε^max_order and of F4 up to ε^max_order (``max_order=1`` is the
        truncated theory used to show that the convergence study can see a missing order).
    """
    if max_order not in (0, 1, 2):
        raise ValueError("max_order must be 0, 1 or 2")
    G = np.asarray(flow, dtype=float)
    S, _ = decompose(G)
    t = project_terms(state.c2, state.c4, S)
    values = [zp * z0 + kp * kappa_bar
              for zp, kp in zip(coeffs.z0_parts, coeffs.kappa_parts, strict=True)]
    z = dict(zip(("a1", "a2", "a3", "a4", "c1", "c2", "c3", "c4"), values, strict=True))
    b1, b2, b3, b4, b5, b6, d1, d2, d3, d5 = coeffs.plain
    e = eps
    F2 = z["a1"] * state.c2 + b1 * t["E2"][0]
    F4 = 0.0 * e * state.c4
    if max_order >= 1:
        F2 = F2 + e * (z["a2"] * t["f2^2"][0] + b2 * t["E2 f2"][0])
        F4 = F4 + e * (z["c1"] * state.c4 + z["c2"] * t["f2^2"][1] + d1 * t["E2 f2"][1])
    if max_order >= 2:
        F2 = F2 + e * e * (z["a3"] * t["f2^3"][0] + z["a4"] * t["f2 f4"][0]
                           + b3 * t["f2 di f2 di E2"][0] + b4 * t["di f2 dij f2 dj E2"][0]
                           + b5 * t["di f2 dij E2 dj f2"][0] + b6 * t["E2 f4"][0])
        F4 = F4 + e * e * (z["c3"] * t["f2^3"][1] + z["c4"] * t["f2 f4"][1]
                           + d2 * t["E2 f4"][1] + d3 * t["f2^2 E2"][1]
                           + d5 * t["f2 di f2 di E2"][1])
    return {"F2": F2, "F4": F4}
