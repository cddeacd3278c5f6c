"""Kernel of the time integrator: one step of the two-stage Rosenbrock-W method ROS2.

ROS2 (Verwer, Spee, Blom & Hundsdorfer, SIAM J. Sci. Comput. 20, 1456 (1999)) for the
autonomous system ``y' = F(y)`` with an approximate Jacobian ``J``::

    γ = 1 + 1/√2,   W = I − γ h J,
    W k1 = F(y),
    W k2 = F(y + h k1) − 2 k1,
    y⁺ = y + (3/2) h k1 + (1/2) h k2.

It is a W-method: second order for ANY J (the order conditions do not involve J), and
L-stable when J is the exact Jacobian. The embedded first-order solution is ``y + h k1``
(linearly implicit Euler), so ``e = y⁺ − (y + h k1) = (h/2)(k1 + k2)`` estimates the local
error of the first-order solution (O(h²)); the step controller uses it with exponent 1/2.

Here J is diagonal (the unit-sphere relaxation rates, :func:`bim.sphere_rates`), so W is
inverted elementwise and a step costs two right-hand sides and no linear algebra.
"""

import math

import numpy as np

__all__ = ["GAMMA", "w_solver", "ros2_step", "error_norm", "next_step_factor"]

#: the ROS2 parameter γ = 1 + 1/√2
GAMMA = 1.0 + 1.0 / math.sqrt(2.0)


def w_solver(h, jac_diag, u=None, v=None):
    """``b ↦ W⁻¹ b`` for ``W = I − γ h (D + u vᵀ)``, D = diag(jac_diag), by Sherman–Morrison
    (no rank-one term when u is None)."""
    a_inv = 1.0 / (1.0 - GAMMA * h * jac_diag)
    if u is None:
        return lambda b: a_inv * b
    au = a_inv * u
    denom = 1.0 - GAMMA * h * float(v @ au)
    return lambda b: a_inv * b + au * (GAMMA * h * float(v @ (a_inv * b)) / denom)


def ros2_step(rhs, y, h, jac_diag, f0, u=None, v=None):
    """One ROS2 step from ``y`` with step ``h`` and approximate Jacobian ``D + u vᵀ``.

    Parameters
    ----------
    rhs : callable, ``rhs(y) -> F(y)`` (may raise; the caller decides what that means)
    y : (n,) state; h : step; jac_diag : (n,) diagonal D of J (<= 0 for stability)
    f0 : (n,) ``F(y)``, already known (it is the previous step's last evaluation)
    u, v : (n,) optional rank-one part of J

    Returns
    -------
    y_new : (n,) the second-order solution
    err : (n,) ``y_new − (y + h k1)``, the local error estimate of the embedded solution
    """
    w_inv = w_solver(h, jac_diag, u, v)
    k1 = w_inv(f0)
    k2 = w_inv(rhs(y + h * k1) - 2.0 * k1)
    return y + h * (1.5 * k1 + 0.5 * k2), 0.5 * h * (k1 + k2)


def error_norm(err, scale):
    """Scaled size of the local error: ``‖err‖₂ / scale`` (``scale`` an absolute length)."""
    return float(np.linalg.norm(err)) / scale


def next_step_factor(err, safety=0.9, fac_min=0.2, fac_max=5.0):
    """Step-size factor of the controller for a scaled error ``err`` (accept when <= 1):
    ``safety · err^(−1/2)`` clipped to ``[fac_min, fac_max]`` (embedded order 1)."""
    if not np.isfinite(err):
        return fac_min
    if err == 0.0:
        return fac_max
    return min(fac_max, max(fac_min, safety * err ** -0.5))
