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
    "SHEAR_S_FACTOR",
    "PLANAR_S_FACTOR",
    "shear_s",
    "ca_from_shear_s",
    "planar_s_tilde",
    "ca_from_planar_s_tilde",
    "big_lambda_tilde",
]

LOT_SLOPE = 8.0 * math.sqrt(30.0 * math.pi) / 23.0
LOT_OFFSET = -32.0 / 23.0
LEBEDEV_SLOPE_C0 = 16.0 / 23.0 * math.sqrt(10.0 * math.pi)
LEBEDEV_SLOPE_CINF = 16.0 / 23.0 * math.sqrt(15.0 * math.pi)
LEBEDEV_OFFSET = -32.0 / 23.0
#: S = SHEAR_S_FACTOR · Ca/Δ, the shear parameter of the experiments' (S, Λ) plane: 7π/(3√3)
SHEAR_S_FACTOR = 7.0 * math.pi / (3.0 * math.sqrt(3.0))
#: S̃ = PLANAR_S_FACTOR · Ca/Δ in a planar flow (s0 = 1, κ = 1/Ca): 14π/(3√3), twice
#: :data:`SHEAR_S_FACTOR`, as simple shear of rate γ̇ = 1 has s0 = ½
PLANAR_S_FACTOR = 2.0 * SHEAR_S_FACTOR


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


def _positive(value, name) -> float:
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be finite and > 0, got {value}")
    return value


def shear_s(ca, delta) -> float:
    """S = 7π/(3√3) · Ca/Δ (:data:`SHEAR_S_FACTOR`), the shear parameter of the (S, Λ) plane
    in simple shear of rate γ̇ = 1 with κ = 1/Ca (S = 7π/(3√3) · γ̇/(κΔ))."""
    _eps(delta)
    return SHEAR_S_FACTOR * _positive(ca, "capillary number") / float(delta)


def ca_from_shear_s(s, delta) -> float:
    """The Ca of :func:`shear_s`: Ca = S Δ · 3√3/(7π)."""
    _eps(delta)
    return _positive(s, "S") * float(delta) / SHEAR_S_FACTOR


def planar_s_tilde(ca, delta) -> float:
    """S̃ = 14π/(3√3) · s0/(κΔ) (:data:`PLANAR_S_FACTOR`) of the planar flow
    u = ((s0 + ω0) y, (s0 − ω0) x, 0) with s0 = 1 and κ = 1/Ca: S̃ = 14π/(3√3) · Ca/Δ.
    At the same Ca it is twice :func:`shear_s` (Ca in shear is built on γ̇ = 2 s0)."""
    _eps(delta)
    return PLANAR_S_FACTOR * _positive(ca, "capillary number") / float(delta)


def ca_from_planar_s_tilde(s_tilde, delta) -> float:
    """The Ca of :func:`planar_s_tilde`: Ca = S̃ Δ · 3√3/(14π)."""
    _eps(delta)
    return _positive(s_tilde, "S_tilde") * float(delta) / PLANAR_S_FACTOR


def big_lambda_tilde(omega_ratio, lam, delta) -> float:
    """Λ̃ = 4ω0/(√(30π) s0) · (1 + 23λ/32) · √Δ = (ω0/s0) · :func:`big_lambda` (λ, Δ), the
    rotation parameter of a planar flow (Λ̃ = Λ in simple shear, ω0 = s0)."""
    w = float(omega_ratio)
    if not math.isfinite(w) or w < 0.0:
        raise ValueError(f"omega_ratio must be finite and >= 0, got {w}")
    return w * big_lambda(lam, delta)
