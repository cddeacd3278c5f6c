"""The project's four parameters of shape and rigidity, and the conversions between them.

- ε = √Δ: the small parameter, from the excess area Δ (docs/conventions.md §1);
- Ca: the capillary number (flow over bending);
- κ = 1/Ca: the bending rigidity in flow units, the parameter of the full solver (:mod:`bim`);
- κ̄ = ε/Ca = εκ: the scaled rigidity, the parameter of the reduced model.

The limits are values, not errors: Ca = 0 is κ = κ̄ = ∞ and Ca = ∞ is κ = κ̄ = 0 (and back).
What the limits *mean* for λ_c (an extrapolation in κ̄, docs/conventions.md §11) is decided by
the callers, not here. A negative or NaN value raises :class:`ValueError`.

Each conversion is the one floating-point operation written in its docstring (``eps / ca``,
``kappa_bar / eps``, ...), so that results keyed by these numbers stay bitwise the same. The
functions take scalars; :func:`eps_from_delta` also takes arrays.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["eps_from_delta", "delta_from_eps", "kappa_from_ca", "ca_from_kappa",
           "kappa_bar_from_ca", "ca_from_kappa_bar", "kappa_from_kappa_bar",
           "kappa_bar_from_kappa"]


def _nonnegative(name, value) -> float:
    v = float(value)
    if math.isnan(v) or v < 0.0:
        raise ValueError(f"{name} must be >= 0 (or inf), got {value!r}")
    return v


def eps_from_delta(delta):
    """ε = √Δ (``math.sqrt``; a numpy array or a list gives an array, ``np.sqrt`` elementwise:
    the same values).

    Raises
    ------
    ValueError
        Δ negative or NaN.
    """
    if isinstance(delta, (np.ndarray, list, tuple)):
        d = np.asarray(delta, dtype=float)
        if np.any(np.isnan(d)) or np.any(d < 0.0):
            raise ValueError(f"excess areas must be >= 0, got {delta!r}")
        return np.sqrt(d)
    return math.sqrt(_nonnegative("the excess area delta", delta))


def delta_from_eps(eps) -> float:
    """Δ = ε² (``eps * eps``)."""
    e = _nonnegative("eps", eps)
    return e * e


def kappa_from_ca(ca) -> float:
    """κ = 1/Ca (``1.0 / ca``); Ca = 0 gives κ = inf, Ca = inf gives κ = 0."""
    ca = _nonnegative("the capillary number Ca", ca)
    return math.inf if ca == 0.0 else 1.0 / ca


def ca_from_kappa(kappa) -> float:
    """Ca = 1/κ (``1.0 / kappa``); κ = 0 gives Ca = inf, κ = inf gives Ca = 0."""
    kappa = _nonnegative("the bending rigidity kappa", kappa)
    return math.inf if kappa == 0.0 else 1.0 / kappa


def kappa_bar_from_ca(ca, eps) -> float:
    """κ̄ = ε/Ca (``eps / ca``); Ca = 0 gives κ̄ = inf, Ca = inf gives κ̄ = 0."""
    ca = _nonnegative("the capillary number Ca", ca)
    eps = _nonnegative("eps", eps)
    return math.inf if ca == 0.0 else eps / ca


def ca_from_kappa_bar(kappa_bar, eps) -> float:
    """Ca = ε/κ̄ (``eps / kappa_bar``); κ̄ = 0 gives Ca = inf, κ̄ = inf gives Ca = 0."""
    kappa_bar = _nonnegative("kappa_bar", kappa_bar)
    eps = _nonnegative("eps", eps)
    return math.inf if kappa_bar == 0.0 else eps / kappa_bar


def kappa_from_kappa_bar(kappa_bar, eps) -> float:
    """κ = κ̄/ε (``kappa_bar / eps``); ε must be > 0."""
    kappa_bar = _nonnegative("kappa_bar", kappa_bar)
    if not _nonnegative("eps", eps) > 0.0:
        raise ValueError("kappa = kappa_bar/eps needs eps > 0")
    return kappa_bar / float(eps)


def kappa_bar_from_kappa(kappa, eps) -> float:
    """κ̄ = εκ (``eps * kappa``)."""
    return _nonnegative("eps", eps) * _nonnegative("the bending rigidity kappa", kappa)
