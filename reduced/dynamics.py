"""Time integration of the reduced model and classification of the motion (TT / VB / TB).

* :func:`integrate` runs scipy's ``solve_ivp`` (LSODA by default: the f4 equation is stiff when
  κ̄ is large) on the numba right-hand side with a finite-difference Jacobian. It never hangs or
  returns garbage: a state whose f4 grows past :data:`BLOWUP_C4` (the runaway of the f4 harmonics
  at large Δ, paper section "Discussion of the tank-treading phase borders"), a non-finite state,
  an undetermined Z0, or more than ``max_rhs_calls`` evaluations stops the run with
  ``status = "blowup"`` (or ``"budget"``) and a message.
* :func:`classify` follows the paper's section "Discussion of TB/VB transition": after a
  transient, the in-plane direction of the maximum of f on the shear-plane circle is followed over
  a window; the motion is TT if the state is steady, TB if that direction passes through the
  direction perpendicular to the flow (f has its maximum along y at some instant), VB otherwise
  (the long axis oscillates about the flow direction).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .basis import N2, N4, eval_y2, eval_y4, f2_matrix
from .model import ReducedModel

__all__ = [
    "BLOWUP_C4",
    "Trajectory",
    "BlowUpError",
    "integrate",
    "inplane_axis_angle",
    "classify",
    "initial_state",
    "tt_angle",
]

#: |c4| (max norm) beyond which f4 is declared to blow up (f4 is O(1) wherever the theory holds;
#: the normalised f2 has |c2| <= 1/√2).
BLOWUP_C4 = 5.0
#: |Z0| beyond Z0_BLOWUP*(1 + κ̄) means d(excess area)/dZ0 -> 0: the finite-time singularity
#: that ends an f4 runaway.
Z0_BLOWUP = 1.0e3
#: a trajectory is steady (TT) when the state varies by less than this over the window (max norm).
STEADY_TOL = 1e-5

_EXPLICIT = ("RK45", "DOP853")
_PHI = np.linspace(-0.5 * np.pi, 0.5 * np.pi, 721)[:-1]
_CIRCLE = np.stack([np.cos(_PHI), np.sin(_PHI), np.zeros_like(_PHI)], axis=1)
_Y2_CIRCLE = eval_y2(_CIRCLE)
_Y4_CIRCLE = eval_y4(_CIRCLE)


class BlowUpError(RuntimeError):
    """Raised by the right-hand side wrapper when the state leaves the range of the theory."""


@dataclass
class Trajectory:
    """Result of :func:`integrate`.

    Attributes
    ----------
    t : (n,) ndarray
    c : (n, 14) ndarray
    status : str
        ``"ok"``, ``"blowup"`` (f4 runaway / non-finite / Z0 undetermined), ``"budget"`` (too many
        RHS evaluations) or ``"failed"`` (integrator failure).
    message : str
    """

    t: np.ndarray
    c: np.ndarray
    status: str
    message: str

    @property
    def ok(self) -> bool:
        return self.status == "ok"


def initial_state(model: ReducedModel, angle: float = math.pi / 4, tilt: float = 1e-3):
    """Normalised f2 elongated at ``angle`` in the shear plane, plus a small out-of-plane tilt."""
    c = np.zeros(N2 + N4)
    c[4] = math.cos(2 * angle)  # x² − y²
    c[0] = math.sin(2 * angle)  # xy
    c[3] = tilt  # xz: breaks the z -> −z symmetry so out-of-plane motion can develop
    return model.normalize(c)


def integrate(model: ReducedModel, c0, t_end: float, t_eval=None, method: str = "LSODA",
              rtol: float = 1e-8, atol: float = 1e-10, max_rhs_calls: int = 2_000_000
              ) -> Trajectory:
    """Integrate the reduced model from ``c0`` over ``[0, t_end]``.

    Parameters
    ----------
    model : ReducedModel
    c0 : (14,) array_like
        Initial state (normalised with :meth:`ReducedModel.normalize` if it is not).
    t_end : float
        Final time (> 0), in units of 1/shear rate.
    t_eval : array_like, optional
        Output times (default: 2001 equispaced).
    method : str
        ``"LSODA"``, ``"Radau"`` or ``"BDF"`` (stiff-aware; finite-difference Jacobian), or the
        explicit ``"RK45"``/``"DOP853"`` (faster where f4 is weakly damped, i.e. κ̄ small).
    max_rhs_calls : int
        Budget of right-hand-side evaluations; exceeded -> ``status = "budget"``.
    """
    t_end = float(t_end)
    if not math.isfinite(t_end) or t_end <= 0:
        raise ValueError(f"t_end must be finite and > 0, got {t_end}")
    if method not in ("LSODA", "Radau", "BDF") + _EXPLICIT:
        raise ValueError(f"method must be LSODA, Radau, BDF, RK45 or DOP853, got {method!r}")
    c0 = np.asarray(c0, dtype=float)
    if c0.shape != (N2 + N4,) or not np.all(np.isfinite(c0)):
        raise ValueError("c0 must be a finite (14,) state")
    if abs(model.excess_area_norm(c0) - 1.0) > 1e-12:
        c0 = model.normalize(c0)
    if t_eval is None:
        t_eval = np.linspace(0.0, t_end, 2001)
    calls = [0]
    z0_max = Z0_BLOWUP * (1.0 + model.kappa_bar)

    def fun(t, c):
        calls[0] += 1
        if calls[0] > max_rhs_calls:
            raise _BudgetError()
        if not np.all(np.isfinite(c)) or np.abs(c[N2:]).max() > BLOWUP_C4:
            raise BlowUpError(f"f4 runaway at t={t:.4g} (max |c4| = {np.abs(c[N2:]).max():.3g})")
        try:
            d, z0 = model.rhs_z0(c)
        except ValueError:
            raise BlowUpError(f"Z0 undetermined at t={t:.4g}") from None
        if abs(z0) > z0_max:
            raise BlowUpError(f"Z0 diverges at t={t:.4g} (Z0 = {z0:.3g}, max |c4| = "
                              f"{np.abs(c[N2:]).max():.3g})")
        return d

    def jac(t, c):
        return model.jacobian(c)

    try:
        opts = {} if method in _EXPLICIT else {"jac": jac}
        sol = solve_ivp(fun, (0.0, t_end), c0, method=method, t_eval=t_eval, rtol=rtol,
                        atol=atol, **opts)
    except BlowUpError as exc:
        return Trajectory(np.empty(0), np.empty((0, N2 + N4)), "blowup", str(exc))
    except _BudgetError:
        return Trajectory(np.empty(0), np.empty((0, N2 + N4)), "budget",
                          f"more than {max_rhs_calls} RHS evaluations")
    if not sol.success:
        return Trajectory(sol.t, sol.y.T, "failed", sol.message)
    return Trajectory(sol.t, sol.y.T, "ok", "")


class _BudgetError(Exception):
    pass


def inplane_axis_angle(model: ReducedModel, c) -> np.ndarray:
    """Direction (radians, in [−π/2, π/2)) of the maximum of f on the shear-plane circle.

    ``c`` is one state (14,) or a stack (n, 14); the constant ε² f0 does not move the maximum.
    """
    c = np.asarray(c, dtype=float)
    e = model.eps
    f = (e * _Y2_CIRCLE @ c[..., :N2].T + e * e * _Y4_CIRCLE @ c[..., N2:].T)
    return _PHI[np.argmax(f, axis=0)]


def tt_angle(c) -> float:
    """Inclination of the long axis of f2 (largest eigenvalue of A) from the flow direction.

    The angle of its projection on the shear plane, in (−π/2, π/2] radians, positive towards
    the extensional axis (x = y) of simple shear.
    """
    A = f2_matrix(np.asarray(c, dtype=float)[:N2])
    axis = np.linalg.eigh(A)[1][:, -1]
    ang = math.atan2(axis[1], axis[0])
    if ang > math.pi / 2:
        ang -= math.pi
    elif ang <= -math.pi / 2:
        ang += math.pi
    return float(ang)


def classify(model: ReducedModel, c0=None, t_transient: float = 400.0, t_window: float = 200.0,
             n_window: int = 2000, method: str = "LSODA", max_rhs_calls: int = 300_000) -> dict:
    """Classify the long-time motion as ``"TT"``, ``"VB"`` or ``"TB"`` (or report a blow-up).

    Returns
    -------
    dict
        ``kind`` ("TT", "VB", "TB", "blowup", "budget", "failed"), ``status``, ``message``,
        ``angle``
        (TT inclination in radians, else NaN), ``angle_range`` (min, max of the in-plane axis
        direction over the window, radians), ``z0_range``.
    """
    c0 = initial_state(model) if c0 is None else np.asarray(c0, dtype=float)
    t_end = t_transient + t_window
    t_eval = np.linspace(t_transient, t_end, n_window)
    tr = integrate(model, c0, t_end, t_eval=t_eval, method=method, rtol=1e-7, atol=1e-9,
                   max_rhs_calls=max_rhs_calls)
    out = {"kind": tr.status if not tr.ok else None, "status": tr.status, "message": tr.message,
           "angle": math.nan, "angle_range": (math.nan, math.nan), "z0_range": (math.nan, math.nan)}
    if not tr.ok:
        return out
    psi = inplane_axis_angle(model, tr.c)
    z0 = np.array([model.rhs_z0(c)[1] for c in tr.c[:: max(1, len(tr.c) // 200)]])
    out["angle_range"] = (float(psi.min()), float(psi.max()))
    out["z0_range"] = (float(z0.min()), float(z0.max()))
    if float(np.abs(tr.c - tr.c[-1]).max()) < STEADY_TOL:
        out["kind"] = "TT"
        out["angle"] = tt_angle(tr.c[-1])
        return out
    # a jump of the in-plane axis by more than π/2 between samples is a pass through ±π/2
    # (perpendicular to the flow): the maximum of f lies along y at that instant -> TB
    jumps = np.abs(np.diff(psi)) > 0.5 * np.pi
    out["kind"] = "TB" if bool(jumps.any()) else "VB"
    return out
