"""Input checks of the public functions of :mod:`bim`, written once.

Every check raises ValueError with a message naming the parameter and the value given, and
returns the value in the form the caller computes with (a float, an int, a 3x3 array).
"""

import math
import numbers

import numpy as np

from .surface import Surface

__all__ = ["FLOW_TRACE_TOL", "check_surface", "check_flow", "check_real", "check_nonnegative",
           "check_positive", "check_scalar", "check_integer", "check_choice"]

#: |tr G| allowed relative to the Frobenius norm of the velocity gradient.
FLOW_TRACE_TOL = 1e-12


def check_surface(surf):
    """``surf`` itself, when it is a :class:`bim.Surface`."""
    if not isinstance(surf, Surface):
        raise ValueError(f"surf must be a bim.Surface, got {type(surf).__name__}")
    return surf


def check_flow(flow, real=False):
    """The velocity gradient G (3, 3) of a linear flow ``u∞ = G X``.

    Parameters
    ----------
    flow : (3, 3) array or None
        None: no imposed flow (zeros).
    real : bool
        Refuse complex entries and return G as floats; otherwise G is returned as given
        (real or complex, integers kept).

    Raises
    ------
    ValueError
        Not a 3x3 array of finite numbers, or not traceless (incompressible) to
        :data:`FLOW_TRACE_TOL` of its Frobenius norm.
    """
    if flow is None:
        return np.zeros((3, 3))
    try:
        G = np.asarray(flow)
    except Exception:  # noqa: BLE001 - anything that is not an array is a bad input
        raise ValueError(f"flow must be a 3x3 velocity gradient, got "
                         f"{type(flow).__name__}") from None
    kinds = (np.integer, np.floating) if real else (np.integer, np.floating, np.complexfloating)
    if G.shape != (3, 3) or not any(np.issubdtype(G.dtype, k) for k in kinds):
        raise ValueError(f"flow must be a 3x3 {'real ' if real else ''}velocity gradient, got "
                         f"{G.dtype} of shape {G.shape}")
    if not np.all(np.isfinite(G)):
        raise ValueError(f"flow must contain finite numbers, got {G.tolist()!r}")
    if abs(np.trace(G)) > FLOW_TRACE_TOL * np.sqrt(np.sum(np.abs(G) ** 2)):
        raise ValueError(f"flow must be traceless (incompressible): tr G = {np.trace(G)!r}")
    return G.astype(float) if real else G


def _unwrap(value):
    """A 0-d array as its scalar; anything else as it is."""
    return value[()] if isinstance(value, np.ndarray) and value.ndim == 0 else value


def check_real(name, value, minimum=None, strict=False):
    """``value`` as a float: a finite real number (not a bool), ``>= minimum`` (``>`` with
    ``strict``) when a minimum is given."""
    v = _unwrap(value)
    bound = "" if minimum is None else f" {'>' if strict else '>='} {minimum:g}"
    bad = ValueError(f"{name} must be a finite real number{bound}, got {value!r}")
    if (isinstance(v, (bool, np.bool_)) or not isinstance(v, (numbers.Real, np.number))
            or np.iscomplexobj(v)):
        raise bad
    v = float(v)
    if not math.isfinite(v):
        raise bad
    if minimum is not None and (v <= minimum if strict else v < minimum):
        raise bad
    return v


def check_nonnegative(name, value):
    """``value`` as a float: a finite real number >= 0."""
    return check_real(name, value, minimum=0.0)


def check_positive(name, value):
    """``value`` as a float: a finite real number > 0."""
    return check_real(name, value, minimum=0.0, strict=True)


def check_scalar(name, value, nonnegative=False):
    """``value`` as given: a finite real or complex number; with ``nonnegative``, >= 0 when
    real (a complex value is a complex-step perturbation and has no sign)."""
    v = _unwrap(value)
    if (isinstance(v, (bool, np.bool_)) or not isinstance(v, (numbers.Number, np.number))
            or not np.isfinite(v)):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    if nonnegative and not np.iscomplexobj(v) and v < 0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return value


def check_integer(name, value, minimum):
    """``value`` as an int: an integer (not a bool) >= ``minimum``."""
    v = _unwrap(value)
    ok = isinstance(v, (numbers.Integral, np.integer)) or (
        isinstance(v, (numbers.Real, np.floating)) and math.isfinite(v) and int(v) == v)
    if isinstance(v, (bool, np.bool_)) or not ok or v < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(v)


def check_choice(name, value, choices):
    """``value``, when it is one of ``choices``."""
    if value not in choices:
        names = [repr(c) for c in choices]
        listed = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " or " + names[-1]
        raise ValueError(f"{name} must be {listed}, got {value!r}")
    return value
