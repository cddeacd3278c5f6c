"""Helfrich membrane force, exerted by the membrane on the fluid (docs/conventions.md §4).

    F = −2(κ[2H(H² − K) + Δ_Σ H] − Z H) N + ∇_Σ Z,

with H = −½ div_Σ N (−1 on the unit sphere), K the Gaussian curvature, Δ_Σ and ∇_Σ the
Laplace–Beltrami operator and surface gradient of the deformed surface (:mod:`bim.surface`).
F = −δE/δR for E = (κ/2)∫(2H)² dA + ∫Z dA (Z attached to the material points x).

Uniform-tension trick
---------------------
The tension is split as ``Z = tension_mean + Z_values``. A uniform normal load ``c N``
produces no single-layer flow on a closed surface (``∫ G(R−R')·N' dA' = 0``), so the uniform
part may enter as ``2 tension_mean (H + 1) N`` instead of the physical ``2 tension_mean H N``:
the returned force then differs from the physical one by ``2 tension_mean N``, which changes
neither the flow nor the total force and torque (``∫N dA = ∫R×N dA = 0``). This removes the
O(1/ε) cancellation between a large mean tension and ``H ≈ −1`` (on the unit sphere the
tension force is then exactly 0). Pass ``uniform_tension_trick=False`` for the physical force.
"""

import numpy as np

from ._checks import check_scalar, check_surface

__all__ = ["bending_force", "tension_force", "helfrich_force"]


def _check_tension(surf, Z_values, tension_mean):
    Z_values = np.asarray(Z_values)
    if Z_values.shape != (surf.grid.n,):
        raise ValueError(f"Z_values must have shape ({surf.grid.n},) (grid values), "
                         f"got {Z_values.shape}")
    if not np.all(np.isfinite(Z_values)):
        raise ValueError("Z_values contain non-finite values")
    check_scalar("tension_mean", tension_mean)
    return Z_values


def bending_force(surf):
    """The κ = 1 bending force ``−2[2H(H² − K) + Δ_Σ H] N``, shape (n, 3).

    ``Δ_Σ H`` analyses H with the grid's band limit q (``Surface(..., upsample=q)``); H is
    not band limited, so a finer grid resolves it better.
    """
    check_surface(surf)
    H, K = surf.H, surf.K
    normal = 2.0 * H * (H * H - K) + surf.laplace_beltrami(H)
    return -2.0 * normal[:, None] * surf.N


def tension_force(surf, Z_values, tension_mean=0.0, uniform_tension_trick=True):
    """Tension force, linear in the tension, shape (n, 3).

    Parameters
    ----------
    surf : Surface
    Z_values : array (n,)
        Non-uniform part of the tension on the grid (real or complex).
    tension_mean : scalar
        Uniform part Z̄ (real or complex).
    uniform_tension_trick : bool
        True (default): ``2 Z H N + ∇_Σ Z + 2 Z̄ (H + 1) N`` (differs from the physical
        force by ``2 Z̄ N``, which drives no flow); False: the physical
        ``2 (Z̄ + Z) H N + ∇_Σ Z``.
    """
    check_surface(surf)
    Z_values = _check_tension(surf, Z_values, tension_mean)
    H = surf.H
    uniform = H + 1.0 if uniform_tension_trick else H
    normal = 2.0 * Z_values * H + 2.0 * tension_mean * uniform
    return normal[:, None] * surf.N + surf.surface_gradient(Z_values)


def helfrich_force(surf, kappa, Z_values, tension_mean=0.0, uniform_tension_trick=True):
    """Membrane force ``κ·bending_force + tension_force``, shape (n, 3); see the module doc."""
    check_scalar("kappa", kappa)
    return kappa * bending_force(surf) + tension_force(
        surf, Z_values, tension_mean, uniform_tension_trick=uniform_tension_trick)
