"""Imposed linear flows of the solver: ``u∞(X) = G X`` with a traceless 3x3 gradient ``G``.

Conventions: docs/conventions.md §15 (general planar linear flows). The reduced model has its
own (:func:`reduced.flows.simple_shear`): ``bim`` imports neither ``reduced`` nor
``validation`` (docs/interface.md, layering).
"""

import numpy as np

from ._checks import check_real

__all__ = ["SHEAR", "planar_flow"]

#: simple shear ``u∞ = (y, 0, 0)`` (unit rate, flow along x, gradient along y); read-only.
SHEAR = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
SHEAR.setflags(write=False)


def planar_flow(s0, omega0):
    """The general planar linear flow ``u∞ = ((s0 + ω0) y, (s0 − ω0) x, 0)``.

    ``s0`` is the strain rate (the symmetric part of G is ``s0 (e_x e_y + e_y e_x)``, its
    extensional axis along (1, 1, 0)/√2 for s0 > 0) and ``ω0`` the rotation rate (the vorticity
    is −2ω0 e_z; the antisymmetric part of G is ``ω0 (e_x e_y − e_y e_x)``). ``s0 = ω0 = 1/2``
    is :data:`SHEAR` exactly (bitwise), ``ω0 = 0`` pure strain, ``s0 = 0`` a rigid rotation,
    ``ω0 = s0`` simple shear at the rate 2 s0.

    Parameters
    ----------
    s0, omega0 : real numbers (finite)

    Returns
    -------
    (3, 3) float array, a new writable copy

    Raises
    ------
    ValueError
        Non-real or non-finite input, or s0 = ω0 = 0 (no flow).
    """
    s, w = check_real("s0", s0), check_real("omega0", omega0)
    if s == 0.0 and w == 0.0:
        raise ValueError("s0 = omega0 = 0 is no flow")
    G = np.zeros((3, 3))
    G[0, 1] = s + w
    G[1, 0] = s - w
    return G
