"""Taylor coefficients in ε by a Cauchy integral on a circle in the complex ε plane.

``F(ε)`` (here: the full solver's F2_num, F4_num at fixed state, λ, κ̄, Z0, flow) is analytic near
ε = 0. With ``M`` equispaced points ``ε_j = r exp(2πi j/M)`` the trapezoidal rule gives

    c_n ≈ (1/M) Σ_j F(ε_j) ε_j^(−n),

which is exact up to aliasing ``c_{n+M} r^M + c_{n+2M} r^{2M} + ...`` (geometric in ``r/ρ``, ρ the
radius of analyticity) and the rounding error ``δ·max|F| / r^n``. Both are estimated. Aliasing:
the ``M/2``-point rule on the even-index subset (no new solves) has error ``e_half ≈ |c_{n+M/2}|
r^{M/2}``; under geometric decay of the Taylor coefficients the ``M``-point error is then
``≈ e_half² / |c_n|`` (reported as ``alias_error``; ``e_half`` itself is the pessimistic bound
``alias_error_half``). Rounding: ``10·(machine ε)·max|F| / r^n``, and the imaginary part of the
coefficients, which must be real (F is real for real ε).
"""

from __future__ import annotations

import numpy as np

__all__ = ["circle_points", "taylor_coefficients", "TaylorResult"]


def circle_points(radius: float, n_points: int) -> np.ndarray:
    """The ``n_points`` equispaced points of the circle ``|ε| = radius`` (n_points even, >= 4)."""
    if not (np.isfinite(radius) and radius > 0):
        raise ValueError(f"radius must be positive and finite, got {radius}")
    if n_points < 4 or n_points % 2:
        raise ValueError(f"n_points must be even and >= 4, got {n_points}")
    return radius * np.exp(2j * np.pi * np.arange(n_points) / n_points)


class TaylorResult:
    """Taylor coefficients ``coeffs[n]`` (real parts) with error estimates.

    Attributes
    ----------
    coeffs : (n_orders, ...) ndarray
        Real parts of the Cauchy estimates of c_0 .. c_{n_orders-1}.
    alias_error : (n_orders,) ndarray
        ``max |c_n(M) − c_n(M/2)|`` over the trailing axes: an upper estimate of the aliasing
        error of the M/2-point rule, hence (geometrically) a pessimistic one for M points.
    imag_error : (n_orders,) ndarray
        ``max |Im c_n|``: the rounding/solver noise (the exact coefficients are real).
    """

    def __init__(self, coeffs, alias_error, imag_error, alias_error_half=None, rounding_error=None):
        self.coeffs = coeffs
        self.alias_error = alias_error
        self.imag_error = imag_error
        self.alias_error_half = alias_error if alias_error_half is None else alias_error_half
        self.rounding_error = (np.zeros_like(alias_error) if rounding_error is None
                               else rounding_error)

    @property
    def error(self) -> np.ndarray:
        """Combined estimate per order: aliasing (geometric) + rounding, or the imaginary part."""
        return np.maximum(self.alias_error + self.rounding_error, self.imag_error)


def taylor_coefficients(values, points, n_orders: int) -> TaylorResult:
    """Taylor coefficients from samples ``values[j] = F(points[j])`` on a circle.

    Parameters
    ----------
    values : (M, ...) array_like, complex
        F at the points of :func:`circle_points` (same order).
    points : (M,) ndarray
        The points ε_j.
    n_orders : int
        Number of coefficients c_0..c_{n_orders-1} returned (< M/2).
    """
    values = np.asarray(values)
    points = np.asarray(points)
    M = points.shape[0]
    if values.shape[0] != M:
        raise ValueError("values and points must have the same length")
    if n_orders >= M // 2:
        raise ValueError(f"n_orders={n_orders} needs more than {2 * n_orders} points, got {M}")
    tail = (1,) * (values.ndim - 1)

    def cauchy(v, z):
        return np.stack([np.mean(v * z.reshape(-1, *tail) ** (-n), axis=0)
                         for n in range(n_orders)])

    full = cauchy(values, points)
    half = cauchy(values[::2], points[::2])
    axes = tuple(range(1, full.ndim))

    def amax(a):
        return np.abs(a).max(axis=axes) if axes else np.abs(a)

    e_half = amax(full - half)
    scale = np.maximum(amax(full), np.finfo(float).tiny)
    radius = np.abs(points[0])
    rounding = 10 * np.finfo(float).eps * np.abs(values).max() / radius ** np.arange(n_orders)
    return TaylorResult(full.real, e_half**2 / scale, amax(full.imag), e_half, rounding)
