"""The paper's cubic-order reduced model: ε Df2/Dt = P2[F2], ε² Df4/Dt = P4[F4].

* State: ``c = [c2 (5), c4 (9)]`` in the orthonormal basis of ``reduced.basis``; the shape is
  ``f = ε² f0 + ε f2 + ε² f4`` (docs/conventions.md §2).
* ``Df_k/Dt = ∂t f_k + P_k[(∇f_k × x)·ω]`` with ``ω = Ω + (ε/2) e_jkl ∂_ik E2 ∂_il f2``
  (docs/conventions.md §8); ``omega_in_f4=False`` uses the plain Ω in the f4 equation (the ω
  correction is formally O(ε³) there but changes λ_c∞ at O(1), see the report).
* ``Z0`` is fixed at every instant by d/dt of the excess-area normalisation
  ``N = 2∫f2² − (2ε/3)∫f2³`` being zero (F2 is affine in Z0). ``f0`` follows from the volume.
  ``area_f4=True`` adds the next order's f4 part of the excess area, ``ε²(9∫f4² − 2∫f2² f4)``,
  to N (not the paper's model; it sets the Ca → ∞ offset, docs/FINDINGS.md §3.3).
* Units (docs/conventions.md §1): ``ε = √Δ``, ``κ̄ = ε/Ca`` (``Ca = inf`` gives κ̄ = 0).
"""

from __future__ import annotations

import math

import numpy as np

from . import _kernels
from ._checks import check_delta, check_lam, check_nonnegative
from .basis import N2, N4, eval_f2, eval_f4, eval_y2, eval_y4, f2_matrix, sphere_cubature
from .coefficients import CoefficientSet
from .flows import decompose, simple_shear
from .projections import node_data
from .units import ca_from_kappa_bar, eps_from_delta
from .units import kappa_bar_from_ca as _kappa_bar_from_ca

__all__ = ["ReducedModel", "check_delta", "check_lam", "kappa_bar_from_ca", "FOUR_PI",
           "model_options"]

FOUR_PI = 4.0 * math.pi


def model_options(omega_in_f4=True, area_f4=False, leading_order=False) -> dict:
    """The :class:`ReducedModel` options as one dict, in the form :mod:`reduced.stability` takes
    them in its ``omega_in_f4`` argument: the paper's ω (or the plain Ω) in the f4 equation, the
    f4 part of the excess area in the constraint (``area_f4``; default off, the paper's model),
    the leading-order model."""
    return {"omega_in_f4": bool(omega_in_f4), "leading_order": bool(leading_order),
            "area_f4": bool(area_f4)}
_PTS6, _W6 = sphere_cubature(6)  # exact for ∫ f2³
_Y2_PTS6 = eval_y2(_PTS6)
_PTS8, _W8 = sphere_cubature(8)  # exact for ∫ f2² f4, ∫ f2² Y4, ∫ f2 f4 Y2
_Y2_PTS8, _Y4_PTS8 = eval_y2(_PTS8), eval_y4(_PTS8)


def kappa_bar_from_ca(ca, eps) -> float:
    """κ̄ = ε/Ca; ``Ca = inf`` gives 0. Ca must be > 0 (use ``kappa_bar`` for the limit Ca → 0)."""
    ca = float(ca)
    if math.isnan(ca) or ca <= 0.0:
        raise ValueError(f"capillary number Ca must be > 0 (or inf), got {ca}")
    return _kappa_bar_from_ca(ca, eps)


class ReducedModel:
    """Right-hand side and diagnostics of the reduced model at fixed parameters.

    Parameters
    ----------
    delta : float
        Excess area Δ (0 < Δ < 4π); ε = √Δ.
    lam : float, optional
        Viscosity contrast; required unless ``coeffs`` is given (then ``coeffs.lam`` is used).
    ca : float, optional
        Capillary number (> 0, ``inf`` allowed). Exactly one of ``ca`` / ``kappa_bar``.
    kappa_bar : float, optional
        Scaled bending rigidity κ̄ = ε/Ca (>= 0).
    coeffs : CoefficientSet, optional
        Coefficients; the appendix's at ``lam`` by default.
    flow : (3, 3) array_like, optional
        Velocity gradient G (simple shear by default).
    omega_in_f4 : bool
        Use the paper's ω (True, default) or the plain Ω (False) in the f4 equation.
    leading_order : bool
        Drop the O(ε) shape correction of ω and the cubic term of the excess-area normalisation
        (with a coefficient set holding only a1, b1 this is the LOT); default False.
    area_f4 : bool
        Add the f4 part of the excess area at the next order, ``ε²(9∫f4² − 2∫f2² f4)``, to the
        normalisation N and hence to the constraint that fixes Z0 (not in the paper's model;
        default False). It changes λ_c∞ by O(1) and λ_c0 by O(ε) (docs/FINDINGS.md §3.3).
    """

    def __init__(self, delta, lam=None, ca=None, kappa_bar=None, coeffs=None, flow=None,
                 omega_in_f4=True, leading_order=False, area_f4=False):
        self.delta = check_delta(delta)
        self.eps = eps_from_delta(self.delta)
        if coeffs is None:
            if lam is None:
                raise ValueError("give lam or coeffs")
            coeffs = CoefficientSet.paper(check_lam(lam))
        elif not isinstance(coeffs, CoefficientSet):
            raise ValueError("coeffs must be a CoefficientSet")
        elif lam is not None and abs(float(lam) - coeffs.lam) > 1e-12 * max(1.0, coeffs.lam):
            raise ValueError(f"lam={lam} does not match coeffs.lam={coeffs.lam}")
        self.coeffs = coeffs
        self.lam = coeffs.lam
        if (ca is None) == (kappa_bar is None):
            raise ValueError("give exactly one of ca and kappa_bar")
        if kappa_bar is None:
            kappa_bar = kappa_bar_from_ca(ca, self.eps)
        self.kappa_bar = kappa_bar = check_nonnegative("kappa_bar", kappa_bar)
        self.ca = ca_from_kappa_bar(kappa_bar, self.eps)
        self.G = simple_shear() if flow is None else np.asarray(flow, dtype=float)
        self.S, self.Omega = decompose(self.G)
        self.omega_in_f4 = bool(omega_in_f4)
        self.leading_order = bool(leading_order)
        self._eps_corr = 0.0 if self.leading_order else self.eps
        self.area_f4 = bool(area_f4)
        self._area4 = self.delta if self.area_f4 else 0.0  # ε² in front of the f4 terms
        self._base, self._zpart, self._plain = coeffs.kernel_arrays(kappa_bar)
        self._nodes = node_data()
        self._out = np.empty(N2 + N4)

    # -- right-hand side ---------------------------------------------------------------------
    def rhs_z0(self, c) -> tuple[np.ndarray, float]:
        """``(dc/dt, Z0)`` at state ``c`` (14,). Raises ValueError if Z0 is undetermined."""
        c = np.ascontiguousarray(c, dtype=float)
        if c.shape != (N2 + N4,):
            raise ValueError(f"state must have shape (14,), got {c.shape}")
        out = np.empty(N2 + N4)
        try:
            z0 = _kernels.rhs(c, self.eps, self._eps_corr, self._eps_corr, self._area4, self.S,
                              self.Omega, self._base, self._zpart, self._plain, self.omega_in_f4,
                              *self._nodes, out)
        except ZeroDivisionError:
            raise ValueError("Z0 undetermined: d(excess area)/dZ0 vanishes at this state") from None
        return out, z0

    def rhs(self, t, c) -> np.ndarray:
        """``dc/dt`` (signature of scipy's solve_ivp); no input validation (hot path)."""
        out = np.empty(N2 + N4)
        _kernels.rhs(c, self.eps, self._eps_corr, self._eps_corr, self._area4, self.S, self.Omega,
                     self._base, self._zpart, self._plain, self.omega_in_f4, *self._nodes, out)
        return out

    def jacobian(self, c, step: float = 1e-3) -> np.ndarray:
        """Jacobian ``∂(dc/dt)/∂c`` (14x14) by Richardson-extrapolated central differences.

        The RHS is a low-degree polynomial in c apart from the rational Z0(c), so the
        extrapolated difference (error O(h⁴)) allows a large step and keeps the round-off
        (which grows like 1/(ε² h) from cancellations in the f4 equation) small; eigenvalue
        real parts of size κ̄ ~ 1e-3 must be resolved near Ca = ∞.
        """
        c = np.asarray(c, dtype=float)
        J = np.empty((N2 + N4, N2 + N4))
        for k in range(N2 + N4):
            h = step * max(1.0, abs(c[k]))
            d = []
            for hh in (h, 2 * h):
                cp = c.copy()
                cm = c.copy()
                cp[k] += hh
                cm[k] -= hh
                d.append((self.rhs(0.0, cp) - self.rhs(0.0, cm)) / (2 * hh))
            J[:, k] = (4.0 * d[0] - d[1]) / 3.0
        return J

    def z0(self, c) -> float:
        """The mean tension Z0 fixed by the excess-area constraint at state ``c``."""
        return self.rhs_z0(c)[1]

    # -- constraint and shape ----------------------------------------------------------------
    def _f4_area(self, c):
        """(9∫f4² − 2∫f2² f4, P2[f2 f4], P4[f2²]): the f4 part of the next order of N."""
        c = np.asarray(c, dtype=float)
        c2, c4 = c[:N2], c[N2:]
        f2 = eval_f2(c2, _PTS8)
        f4 = eval_f4(c4, _PTS8)
        q4 = _Y4_PTS8.T @ (_W8 * f2 * f2)
        s2 = _Y2_PTS8.T @ (_W8 * f2 * f4)
        return 9.0 * float(c4 @ c4) - 2.0 * float(c4 @ q4), s2, q4

    def excess_area_norm(self, c) -> float:
        """``N = 2∫f2² − (2ε/3)∫f2³`` (equal to 1 on the physical manifold); with
        ``area_f4``, ``N + ε²(9∫f4² − 2∫f2² f4)``."""
        c2 = np.asarray(c, dtype=float)[:N2]
        f2 = eval_f2(c2, _PTS6)
        n = 2.0 * float(c2 @ c2) - 2.0 * self._eps_corr / 3.0 * float(_W6 @ f2**3)
        if self._area4:
            n += self._area4 * self._f4_area(c)[0]
        return n

    def excess_area_gradient(self, c) -> np.ndarray:
        """Gradient of :meth:`excess_area_norm` with respect to the 14-vector state."""
        c = np.asarray(c, dtype=float)
        c2 = c[:N2]
        f2 = eval_f2(c2, _PTS6)
        g = np.zeros(N2 + N4)
        g[:N2] = 4.0 * c2 - 2.0 * self._eps_corr * (_Y2_PTS6.T @ (_W6 * f2**2))
        if self._area4:
            _, s2, q4 = self._f4_area(c)
            g[:N2] -= 4.0 * self._area4 * s2
            g[N2:] = self._area4 * (18.0 * c[N2:] - 2.0 * q4)
        return g

    def normalize(self, c) -> np.ndarray:
        """Rescale f2 so that the excess-area normalisation equals 1 (f4 unchanged)."""
        c = np.array(c, dtype=float)
        c2 = c[:N2]
        i2 = float(c2 @ c2)
        if i2 == 0.0:
            raise ValueError("f2 = 0 cannot be normalised")
        i3 = float(_W6 @ eval_f2(c2, _PTS6) ** 3)
        a2, a0 = 2.0 * i2, 1.0
        if self._area4:  # ε²(9∫f4² − 2 s² ∫f2² f4): f4 fixed, f2 scaled by s
            _, _, q4 = self._f4_area(c)
            c4 = c[N2:]
            a2 -= 2.0 * self._area4 * float(c4 @ q4)
            a0 -= 9.0 * self._area4 * float(c4 @ c4)
        s = 1.0 / math.sqrt(2.0 * i2)
        for _ in range(50):  # Newton on a2 s² − (2ε/3) i3 s³ = a0
            g = a2 * s * s - 2 * self._eps_corr / 3 * i3 * s**3 - a0
            dg = 2 * a2 * s - 2 * self._eps_corr * i3 * s * s
            ds = g / dg
            s -= ds
            if abs(ds) < 1e-15 * abs(s):
                break
        c[:N2] *= s
        return c

    def f0(self, c) -> float:
        """Constant f0 from the volume: 4π f0 = −∫f2² − (ε/3)∫f2³."""
        c2 = np.asarray(c, dtype=float)[:N2]
        i3 = float(_W6 @ eval_f2(c2, _PTS6) ** 3)
        return (-float(c2 @ c2) - self.eps / 3.0 * i3) / FOUR_PI

    def shape(self, c, x) -> np.ndarray:
        """Shape function ``f(x) = ε² f0 + ε f2 + ε² f4`` at unit vectors ``x`` (n, 3)."""
        c = np.asarray(c, dtype=float)
        e = self.eps
        return e * e * self.f0(c) + e * eval_f2(c[:N2], x) + e * e * eval_f4(c[N2:], x)

    def effective_rotation(self, c) -> np.ndarray:
        """ω = Ω + ε e_jkl (S A)_kl at state ``c``."""
        A = f2_matrix(np.asarray(c, dtype=float)[:N2])
        return _kernels.effective_rotation(A, self.S, self.Omega, self._eps_corr)
