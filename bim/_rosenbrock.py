"""Kernels of the time integrator: one step of a Rosenbrock-W method, and the step control.

A Rosenbrock-W method for the autonomous system ``y' = F(y)`` with an approximate Jacobian
``J`` (Hairer & Wanner, Solving ODEs II, §IV.7 and §IV.11) computes s stages::

    W k_i = h F(y + Σ_{j<i} α_ij k_j) + h J Σ_{j<i} γ_ij k_j,    W = I − γ h J,
    y⁺ = y + Σ b_i k_i,    embedded ŷ⁺ = y + Σ b̂_i k_i,

and is a W-method when its order conditions hold for ANY J (J only enters the stability).
Two tableaus:

* ``"ros2"``: ROS2 (Verwer, Spee, Blom & Hundsdorfer, SIAM J. Sci. Comput. 20, 1456 (1999)),
  γ = 1 + 1/√2, two stages, order 2, embedded first order (``y + k1``, linearly implicit
  Euler), L-stable for the exact J. In the stiff range (h|J| >> 1 with J inexact) its order
  drops towards 1 (docs/evolve.md).
* ``"ros34pw2"``: ROS34PW2 (Rang & Angermann, BIT Numer. Math. 45, 761 (2005)), γ =
  0.4358665215084590, four stages, order 3 for any J, embedded order 2, L-stable and
  stiffly accurate (``b_i = α_si + γ_si``), built by its authors to limit the order
  reduction on stiff problems. Measured here (fixed steps, free tension): order 2.7–3.1
  where ROS2 falls to 0.8–1.2 (docs/evolve.md).

The first stage is F(y), already known (the previous step's evaluation at its new state), so
a step costs s − 1 right-hand sides plus the one at the new state that the next step
reuses. Here J is diagonal plus rank one (``D + u vᵀ``, :mod:`bim.evolve`), so W is
inverted by Sherman–Morrison in O(n) and a step needs no linear algebra.
"""

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["GAMMA", "Tableau", "TABLEAUS", "w_solver", "w_step",
           "error_norm", "next_step_factor"]

#: the ROS2 parameter γ = 1 + 1/√2
GAMMA = 1.0 + 1.0 / math.sqrt(2.0)


@dataclass(frozen=True)
class Tableau:
    """Coefficients of an s-stage Rosenbrock-W method (Hairer–Wanner form).

    alpha, gamma_off : (s, s) strictly lower triangular α_ij and γ_ij; gamma : the diagonal
    γ; b, b_hat : (s,) weights of the solution and of the embedded solution; order,
    embedded_order : their orders (the controller's exponent is 1/(embedded_order + 1)).
    """

    name: str
    gamma: float
    alpha: tuple
    gamma_off: tuple
    b: tuple
    b_hat: tuple
    order: int
    embedded_order: int

    @property
    def stages(self):
        return len(self.b)


#: ROS2 in this form: ``W k1 = h F(y)``, ``W k2 = h F(y + k1) − 2γ h J k1``,
#: ``y⁺ = y + (k1 + k2)/2``; embedded ``y + k1``, so ``err = (k2 − k1)/2``
ROS2 = Tableau(
    name="ros2", gamma=GAMMA, alpha=((0.0, 0.0), (1.0, 0.0)),
    gamma_off=((0.0, 0.0), (-2.0 * GAMMA, 0.0)), b=(0.5, 0.5), b_hat=(1.0, 0.0), order=2,
    embedded_order=1)

#: ROS34PW2 (Rang & Angermann 2005)
ROS34PW2 = Tableau(
    name="ros34pw2", gamma=0.43586652150845900,
    alpha=((0.0, 0.0, 0.0, 0.0),
           (0.87173304301691801, 0.0, 0.0, 0.0),
           (0.84457060015369423, -0.11299064236484185, 0.0, 0.0),
           (0.0, 0.0, 1.0, 0.0)),
    gamma_off=((0.0, 0.0, 0.0, 0.0),
               (-0.87173304301691801, 0.0, 0.0, 0.0),
               (-0.90338057013044082, 0.054180672388095326, 0.0, 0.0),
               (0.24212380706095346, -1.2232505839045147, 0.54526025533510214, 0.0)),
    b=(0.24212380706095346, -1.2232505839045147, 1.5452602553351020, 0.43586652150845900),
    b_hat=(0.37810903145819369, -0.096042292212423178, 0.5, 0.2179332607542295),
    order=3, embedded_order=2)

#: the methods by name
TABLEAUS = {t.name: t for t in (ROS2, ROS34PW2)}


def w_solver(h, jac_diag, u=None, v=None, gamma=GAMMA):
    """``b ↦ W⁻¹ b`` for ``W = I − γ h (D + u vᵀ)``, D = diag(jac_diag), by Sherman–Morrison
    (no rank-one term when u is None)."""
    a_inv = 1.0 / (1.0 - gamma * h * jac_diag)
    if u is None:
        return lambda b: a_inv * b
    au = a_inv * u
    denom = 1.0 - gamma * h * float(v @ au)
    return lambda b: a_inv * b + au * (gamma * h * float(v @ (a_inv * b)) / denom)


def w_step(tab, rhs, y, h, jac_diag, f0, u=None, v=None):
    """One step of the W-method ``tab`` from ``y`` with step ``h`` and J = ``D + u vᵀ``.

    Parameters
    ----------
    tab : Tableau
    rhs : callable, ``rhs(y) -> F(y)`` (may raise; the caller decides what that means)
    y : (n,) state; h : step; jac_diag : (n,) diagonal D of J (<= 0 for stability)
    f0 : (n,) ``F(y)``, already known
    u, v : (n,) optional rank-one part of J

    Returns
    -------
    y_new : (n,) the solution of order ``tab.order``
    err : (n,) ``y_new − ŷ_new``, the local error estimate of the embedded solution
    """
    w_inv = w_solver(h, jac_diag, u, v, tab.gamma)
    if u is None:
        def jac(x):
            return jac_diag * x
    else:
        def jac(x):
            return jac_diag * x + u * float(v @ x)
    ks = []
    for i in range(tab.stages):
        if i == 0:
            k = w_inv(h * f0)
        else:
            a, g = tab.alpha[i], tab.gamma_off[i]
            stage = y + sum(a[j] * ks[j] for j in range(i) if a[j] != 0.0)
            corr = sum(g[j] * ks[j] for j in range(i) if g[j] != 0.0)
            k = w_inv(h * (rhs(stage) + jac(corr)))
        ks.append(k)
    y_new = y + sum(b * k for b, k in zip(tab.b, ks, strict=True))
    err = sum((b - bh) * k for b, bh, k in zip(tab.b, tab.b_hat, ks, strict=True))
    return y_new, err


def error_norm(err, scale):
    """Scaled size of the local error: ``‖err‖₂ / scale`` (``scale`` an absolute length)."""
    return float(np.linalg.norm(err)) / scale


def next_step_factor(err, safety=0.9, fac_min=0.2, fac_max=5.0, embedded_order=1):
    """Step-size factor of the controller for a scaled error ``err`` (accept when <= 1):
    ``safety · err^(−1/(q+1))``, q the embedded order, clipped to ``[fac_min, fac_max]``."""
    if not np.isfinite(err):
        return fac_min
    if err == 0.0:
        return fac_max
    return min(fac_max, max(fac_min, safety * err ** (-1.0 / (embedded_order + 1))))
