"""The right-hand side of the full dynamics in coefficients, and the unit-sphere rates.

The shape ``R = x(1 + f)`` evolves by ``∂t f = v·n`` (docs/conventions.md §7, §11). In the
solver's real orthonormal SH basis (index ``k = l*l + l + m``, :mod:`bim.sh`) the state is the
coefficient vector ``c`` of f (degree ≤ p), and the right-hand side is the degree-≤ p
projection of ``∂t f``, :func:`dfdt_coeffs`.

On the unit sphere with mean tension Z̄, bending rigidity κ and viscosity contrast λ the
linearised dynamics is diagonal, mode (l, m) relaxing at the classical rate
(:func:`sphere_rates`)::

    r_l = −(l−1) l (l+1) (l+2) (Z̄ + κ l(l+1)) / [(2l³ + 3l² − 5) λ + 2l³ + 3l² + 4],

0 for l = 0, 1 (l = 2 gives −24(Z̄ + 6κ)/(23λ + 32), the appendix's a1). It captures the
stiff part of the full linearisation (the rates grow like κ l³) and serves as the
approximate Jacobian of the time integrator and as the preconditioner of the Newton solves.
"""

import warnings

import numpy as np

from .sh import degree_order
from .solver import ConvergenceWarning, solve
from .surface import Surface

__all__ = ["sphere_rates", "dfdt_coeffs"]


def sphere_rates(p, lam, kappa, zbar):
    """Classical relaxation rates r_l of every coefficient (ncoef,) on the unit sphere.

    Parameters
    ----------
    p : int, degree; lam : viscosity contrast; kappa : bending rigidity; zbar : mean tension
    """
    l_of, _ = degree_order(p)
    l = l_of.astype(float)
    num = (l - 1) * l * (l + 1) * (l + 2) * (zbar + kappa * l * (l + 1))
    den = (2 * l**3 + 3 * l**2 - 5) * lam + 2 * l**3 + 3 * l**2 + 4
    return np.where(l_of >= 2, -num / den, 0.0)


def dfdt_coeffs(coeffs, degree, lam, kappa, flow, tension_mean=None, quiet=True,
                **solve_kw):
    """SH coefficients of ∂t f for the shape with coefficients ``coeffs`` (degree p).

    Parameters
    ----------
    coeffs : (ncoef,) real or complex coefficients of f
    degree : int, p
    lam, kappa, flow, tension_mean : as in :func:`bim.solve`
    quiet : bool
        Silence the solver's resolution warnings (ConvergenceWarning): the dynamics checks
        the resolution itself, on the real shape, and complex-step Jacobian columns are
        "all tail" by construction. Other warnings pass.
    **solve_kw : passed to :func:`bim.solve` (``method``, ``symmetry``, ...)

    Returns
    -------
    (ncoef,) coefficients of ∂t f, and the :class:`bim.Solution`
    """
    surf = Surface(coeffs, degree)
    with warnings.catch_warnings():
        if quiet:
            warnings.simplefilter("ignore", ConvergenceWarning)
        sol = solve(surf, lam, kappa, flow, tension_mean, **solve_kw)
    return surf.grid.analysis(sol.dfdt), sol
