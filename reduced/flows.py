"""Imposed linear flows u∞(X) = G X and their strain / rotation parts.

Sign convention (docs/conventions.md §3): ``S = (G + Gᵀ)/2``, ``W = (G − Gᵀ)/2`` and the
rotation vector ``Ω`` is defined by ``x × Ω = W x`` for every x, i.e. ``W_ij = e_ijk Ω_k`` and
``Ω = −½ curl u∞``. (The paper prints ``Ω_i = e_ijk ∂_j U_k / 2`` = +½ curl: a sign typo. With the
sign used here a shape in a purely rotational flow rotates with the fluid; tested.)
For simple shear ``u∞ = (y, 0, 0)``: ``Ω = (0, 0, +½)`` and ``E2(x) = ½ xᵀSx = xy/2``.
"""

from __future__ import annotations

import numpy as np

from ._checks import check_gradient

__all__ = ["simple_shear", "planar_flow", "rotation_flow", "decompose", "strain_rotation"]


def simple_shear(rate: float = 1.0) -> np.ndarray:
    """Velocity gradient of simple shear ``u = (rate*y, 0, 0)``."""
    G = np.zeros((3, 3))
    G[0, 1] = float(rate)
    return G


def planar_flow(s0: float, omega0: float) -> np.ndarray:
    """General planar linear flow ``u_x = (s0 + ω0) y``, ``u_y = (s0 − ω0) x``, ``u_z = 0``.

    ``s0 = ω0 = ½`` is simple shear; ``s0 = 0`` a pure rotation with rate ``ω0`` (clockwise seen
    from +z for ``ω0 > 0``).
    """
    G = np.zeros((3, 3))
    G[0, 1] = float(s0) + float(omega0)
    G[1, 0] = float(s0) - float(omega0)
    return G


def rotation_flow(omega) -> np.ndarray:
    """Velocity gradient of the rigid rotation ``u = w × X`` with angular velocity vector ``w``."""
    w = np.asarray(omega, dtype=float)
    if w.shape != (3,):
        raise ValueError("omega must be a 3-vector")
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def decompose(G) -> tuple[np.ndarray, np.ndarray]:
    """Strain ``S`` (3x3 symmetric) and rotation vector ``Ω`` with ``x × Ω = W x``."""
    G = check_gradient(G)
    S = 0.5 * (G + G.T)
    W = 0.5 * (G - G.T)
    # W_ij = e_ijk Ω_k  ->  Ω_1 = W_23, Ω_2 = W_31, Ω_3 = W_12
    Om = np.array([W[1, 2], W[2, 0], W[0, 1]])
    return S, Om


strain_rotation = decompose
