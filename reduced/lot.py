"""Leading-order theory (LOT, Misbah 2006) and the earlier closed forms printed in Tables 1, 2.

At leading order the in-plane dynamics is ``ε(u' − v) = a1 u``, ``ε(v' + u) = a1 v + b1 h`` for
``f2 = u Y2[4] + v Y2[0]`` (``Y2[4] ∝ x² − y²``, ``Y2[0] ∝ xy``, ``E2 = h Y2[0]``,
``h = ½√(4π/15)``) with ``u² + v² = ½``; eliminating Z0 gives the inclination ψ of the long axis
(measured from the flow direction towards the extensional axis) as ``cos 2ψ = Λ`` with
``Λ = (4/√(30π))(1 + 23λ/32) ε``. Tank-treading exists for ``Λ <= 1`` and disappears at a
saddle-node (fold) at ``λ_c = (8/23)√(30π)/ε − 32/23``, independent of Ca.
"""

from __future__ import annotations

import math

from .units import eps_from_delta

__all__ = [
    "LOT_SLOPE",
    "LOT_OFFSET",
    "LEBEDEV_SLOPE_C0",
    "LEBEDEV_SLOPE_CINF",
    "LEBEDEV_OFFSET",
    "lot_lambda_c",
    "lot_tt_angle",
    "big_lambda",
]

LOT_SLOPE = 8.0 * math.sqrt(30.0 * math.pi) / 23.0
LOT_OFFSET = -32.0 / 23.0
LEBEDEV_SLOPE_C0 = 16.0 / 23.0 * math.sqrt(10.0 * math.pi)
LEBEDEV_SLOPE_CINF = 16.0 / 23.0 * math.sqrt(15.0 * math.pi)
LEBEDEV_OFFSET = -32.0 / 23.0


def _eps(delta) -> float:
    delta = float(delta)
    if not math.isfinite(delta) or delta <= 0.0 or delta >= 4.0 * math.pi:
        raise ValueError(f"excess area delta must be finite with 0 < delta < 4*pi, got {delta}")
    return eps_from_delta(delta)


def big_lambda(lam, delta) -> float:
    """Λ = (4/√(30π)) (1 + 23λ/32) √Δ (Lebedev et al.'s parameter)."""
    lam = float(lam)
    if not math.isfinite(lam) or lam < 0.0:
        raise ValueError(f"lam must be finite and >= 0, got {lam}")
    return 4.0 / math.sqrt(30.0 * math.pi) * (1.0 + 23.0 * lam / 32.0) * _eps(delta)


def lot_lambda_c(delta) -> float:
    """LOT critical viscosity contrast (fold), the same for every Ca."""
    return LOT_SLOPE / _eps(delta) + LOT_OFFSET


def lot_tt_angle(lam, delta) -> float:
    """LOT tank-treading inclination ψ = ½ arccos Λ (radians); NaN where TT does not exist."""
    L = big_lambda(lam, delta)
    return 0.5 * math.acos(L) if L <= 1.0 else math.nan
