"""The TT shape of the full equations: is it resolved, and which way does it point.

Resolution. A radial graph of degree p resolves a TT shape when the fraction of the
deformation's L2 norm (degree 0 excluded) held by its two top degrees is at most
:data:`TAIL_TOL`; :func:`check_resolved` raises :class:`UnresolvedShapeError` (a ValueError)
otherwise, naming the tail and asking for a larger degree. :func:`check_delta` refuses an
excess area beyond what the radial graph can represent, :func:`preflight` is the guard of
``full-lambda-c`` (one TT solve).

Inclination. The full shape's own f2 axis (:func:`f2_inclination`) is the quantity the reduced
model's angle approximates term by term; the volume's long axis is
:func:`bim.diagnostics.inclination`.
"""

from __future__ import annotations

import math

import numpy as np

from reduced.units import kappa_from_ca

__all__ = ["TAIL_TOL", "UnresolvedShapeError", "shape_tail", "f2_inclination",
           "check_resolved", "check_delta", "preflight"]


#: largest fraction of the deformation's L2 norm (degree 0 excluded) in the two top degrees of
#: a TT shape accepted as resolved by the radial graph of that degree
TAIL_TOL = 1e-4


class UnresolvedShapeError(ValueError):
    """The TT shape is not resolved by the requested degree (or Δ is beyond the radial graph)."""


def shape_tail(surface) -> float:
    """Fraction of the L2 norm of f's non-constant part held by its two top degrees."""
    from bim.diagnostics import degree_norms

    n = degree_norms(np.real(surface.coeffs))[1:]
    total = float(np.sqrt(np.sum(n**2)))
    return float(np.sqrt(np.sum(n[-2:] ** 2)) / total) if total > 0 else 0.0


def f2_inclination(surface) -> float:
    """Inclination (radians) of the long axis of the degree-2 part of f in the shear plane.

    With f2 = xᵀAx, ``A_ij = 15/(8π) ∫ f x_i x_j d²x`` (the degree-0 part of f only shifts the
    trace), and the angle is ``½ atan2(2A_xy, A_xx − A_yy)``.
    """
    g = surface.grid
    f = g.synthesis(np.real(surface.coeffs))
    x = g.points
    axy = np.sum(g.weights * f * x[:, 0] * x[:, 1])
    dxy = np.sum(g.weights * f * (x[:, 0] ** 2 - x[:, 1] ** 2))
    return 0.5 * float(np.arctan2(2.0 * axy, dxy))


def check_resolved(surface, degree, what="the TT shape") -> float:
    """The shape's :func:`shape_tail`; :class:`UnresolvedShapeError` above :data:`TAIL_TOL`."""
    tail = shape_tail(surface)
    if not tail <= TAIL_TOL:
        raise UnresolvedShapeError(
            f"{what} is not resolved by the radial graph at degree p = {degree}: its two top "
            f"degrees hold {tail:.1e} of the deformation's L2 norm (> {TAIL_TOL:.0e}); raise "
            f"the degree (--degree)")
    return tail


def check_delta(delta) -> float:
    """``delta`` as a float, if the full solver's radial graph can take it.

    Raises
    ------
    ValueError
        Not finite and > 0.
    UnresolvedShapeError
        Above :data:`bim.steady.MAX_EXCESS_AREA`.
    """
    from bim.steady import MAX_EXCESS_AREA

    delta = float(delta)
    if not (math.isfinite(delta) and delta > 0):
        raise ValueError(f"excess area must be finite and > 0, got {delta!r}")
    if delta > MAX_EXCESS_AREA:
        raise UnresolvedShapeError(
            f"excess area {delta:g} > {MAX_EXCESS_AREA:g}: beyond what the full solver's radial "
            f"graph can represent (bim.steady.MAX_EXCESS_AREA)")
    return delta


def preflight(delta, ca, degree, lam=1.0) -> float:
    """The guard of ``full-lambda-c``: Δ within the radial graph's range and the TT shape at
    (Δ, ``lam``, Ca; κ = 1 for the limits) resolved at ``degree`` (:func:`check_resolved`).
    One TT solve. Returns the tail.

    Raises
    ------
    UnresolvedShapeError
        Δ above :data:`bim.steady.MAX_EXCESS_AREA`, or a tail above :data:`TAIL_TOL`.
    """
    import bim

    delta = check_delta(delta)
    ca = float(ca)
    kappa = 1.0 if ca == 0 or math.isinf(ca) else kappa_from_ca(ca)  # κ = 1 for the limits
    try:
        tt = bim.tank_treading(delta, float(lam), kappa, int(degree))
    except bim.NoSteadyState as exc:
        raise UnresolvedShapeError(f"no TT state of the full equations at Δ = {delta:g}, "
                                   f"λ = {lam:g}, p = {degree}: {exc}") from None
    return check_resolved(tt.surface, degree, f"the TT shape at Δ = {delta:g}, λ = {lam:g}")
