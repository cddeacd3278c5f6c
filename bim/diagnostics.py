"""Shape diagnostics of the dynamics: inclination and degree content.

Inclination. The long axis of a shape is the principal axis of largest extent of its
volume's second-moment tensor ``M_ij = ∫_V X_i X_j dV = (1/5) ∫ (1+f)^5 x_i x_j d²x``
(defined for any shape, not only at small deformation). In simple shear (flow along x,
gradient along y) the inclination is the angle, in the (x, y) shear plane, of the long axis
of the (x, y) block of M from x towards y: ``ψ = ½ atan2(2 M_xy, M_xx − M_yy)`` in
(−π/2, π/2]. To leading order in the deformation this is the orientation of the degree-2
part f2 = xᵀAx (``½ atan2(2A_xy, A_xx − A_yy)``), the paper's angle.
"""

import numpy as np

from .sh import degree_order, get_grid

__all__ = ["second_moments", "inclination", "degree_norms"]


def second_moments(surf):
    """Second-moment tensor (3, 3) of the enclosed volume of a :class:`bim.Surface`
    (real part for a complex surface), exact: the integrand is a polynomial of degree
    5p + 2, integrated on a grid of degree ⌈(5p + 2)/2⌉."""
    p = surf.degree
    grid = get_grid(p, (5 * p + 3) // 2 + 1, 5 * p + 4)
    x = grid.points
    u = 1.0 + grid.synthesis(np.real(surf.coeffs))
    w = grid.weights * u**5 / 5.0
    return np.einsum("n,ni,nj->ij", w, x, x)


def inclination(surf):
    """Angle (radians) in the (x, y) plane of the long axis from x towards y."""
    M = second_moments(surf)
    return 0.5 * float(np.arctan2(2.0 * M[0, 1], M[0, 0] - M[1, 1]))


def degree_norms(coeffs):
    """L2 norm ``sqrt(Σ_m c_lm²)`` of each degree l of real SH coefficients, (p+1,)."""
    c = np.asarray(coeffs)
    p = int(round(np.sqrt(c.shape[0]))) - 1
    l_of, _ = degree_order(p)
    return np.sqrt(np.bincount(l_of, weights=np.abs(c) ** 2, minlength=p + 1))
