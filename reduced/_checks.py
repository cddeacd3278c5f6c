"""Input checks of the reduced model, written once.

Each check raises ValueError with a message naming the parameter and the value given, and
returns the value as the model computes with it (a float, a float 3x3 array).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["check_delta", "check_lam", "check_nonnegative", "check_gradient",
           "GRADIENT_TRACE_TOL"]

#: |tr G| allowed relative to ``max(1, max|G_ij|)`` in a velocity gradient.
GRADIENT_TRACE_TOL = 1e-12


def _real(what, value) -> float:
    """``value`` as a float (ValueError naming ``what`` when it is not a real number)."""
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be a real number, got {value!r}") from None


def check_delta(delta) -> float:
    """Validate the excess area Δ: finite, 0 < Δ < 4π."""
    delta = _real("excess area delta", delta)
    if not math.isfinite(delta):
        raise ValueError(f"excess area delta must be finite, got {delta}")
    if delta <= 0.0:
        raise ValueError(f"excess area delta must be > 0, got {delta}")
    if delta >= 4.0 * math.pi:
        raise ValueError(f"excess area delta must be < 4*pi (area of the unit sphere), got {delta}")
    return delta


def check_nonnegative(what, value) -> float:
    """Validate a finite real number >= 0 (``what`` names it in the message)."""
    value = _real(what, value)
    if not math.isfinite(value) or value < 0.0:
        raise ValueError(f"{what} must be finite and >= 0, got {value}")
    return value


def check_lam(lam) -> float:
    """Validate the viscosity contrast λ: finite, >= 0."""
    return check_nonnegative("viscosity contrast lam", lam)


def check_gradient(G) -> np.ndarray:
    """Validate a velocity gradient G: a finite, traceless (incompressible) 3x3 real matrix,
    returned as floats."""
    try:
        G = np.asarray(G, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"velocity gradient must be a real 3x3 matrix, got {G!r}") from None
    if G.shape != (3, 3):
        raise ValueError(f"velocity gradient must be 3x3, got {G.shape}")
    if not np.all(np.isfinite(G)):
        raise ValueError(f"velocity gradient holds non-finite values: {G.tolist()}")
    if abs(np.trace(G)) > GRADIENT_TRACE_TOL * max(1.0, np.abs(G).max()):
        raise ValueError(f"velocity gradient must be traceless (incompressible flow): "
                         f"tr G = {np.trace(G)!r}")
    return G
