"""Time evolution of the full equations, ``∂t f = v·n``.

Conventions: docs/conventions.md §7 (kinematics) and §11 (dynamics of the full equations);
interface: docs/interface.md, "Dynamics".

State and right-hand side
-------------------------
The state is the vector c of real SH coefficients of f (degree ≤ p, index ``k = l*l + l + m``);
its right-hand side is :func:`bim.dfdt_coeffs`, the degree-≤ p projection of ``∂t f = v·n``
from the boundary-integral solver (free tension by default: area conserved by local
inextensibility, volume by incompressibility). Each evaluation re-assembles the layer
operators for the current shape.

Scheme
------
Bending makes the problem stiff: mode l relaxes at a rate growing like κ l³ (and like Z̄ l for a
large mean tension), so an explicit step is bounded by the stiffest mode. The integrator is a
Rosenbrock-W method (:mod:`bim._rosenbrock`), by default the four-stage ROS34PW2 (Rang &
Angermann 2005: order 3 for any approximate Jacobian, embedded order 2, L-stable, stiffly
accurate); ``method="ros2"`` selects the two-stage ROS2 used before, whose order falls to
0.8–1.2 where the steps are long against the stiff rates (h |r_max| ~ 3–11), while ROS34PW2
keeps 2.7–3.1 there (docs/evolve.md). The approximate Jacobian is
``J = diag(min(r_l, 0))``, ``r_l`` the unit-sphere relaxation rates (:func:`bim.sphere_rates`)
at the current mean tension Z̄ (that of the last solve with free tension, the prescribed
value otherwise; positive rates, Z̄ < −6κ, are clipped to 0 so that ``W = I − γ h J`` stays
invertible), with free tension plus the rank-one area-constraint term (:meth:`_Run.jacobian`).
A W-method keeps its order for any J; J only has to capture the stiff part, which the
unit-sphere rates do (the full linearisation differs from them at O(deformation)). W is
inverted in O(ncoef) (Sherman–Morrison), so a step costs s − 1 right-hand sides at the stages
plus the one at the new state (reused by the next step): 4 for ROS34PW2, 2 for ROS2.

Step control: the embedded solution gives the local error e (order q = 2 for ROS34PW2, 1 for
ROS2); a step is accepted when ``‖e‖₂ <= atol + rtol ‖c_{l≥1}‖₂`` (‖c‖₂ is the L2 norm of the
function over the unit sphere, so the tolerance is relative to the size of the deformation),
and the next step is scaled by ``0.9 err^(−1/(q+1))``. The steps do not stop at the output
times (only at t_end): an output inside a step is the cubic Hermite interpolant of the step's
end values and slopes (error O(h⁴), below the schemes' local error), so a dense output grid
costs no extra steps. With ``dt`` given the steps are fixed (at most dt, equal within each
output interval, landing on the output times) and no error control is done (the mode of the
order measurement).

Validity
--------
Each accepted state is checked: ``1 + f > 0`` on the grid (else the step is rejected and
retried smaller, and a shape that really stops being a radial graph ends with the step size
below ``h_min``), and the spectral tail, the L2 fraction of the deformation held in the top two
degrees p−1 and p, must stay below ``tail_tol``; both end the run with
:class:`bim.EvolutionError` naming the time and the cause (``err.trajectory`` holds what was
computed up to then).
"""

import math
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from . import _rosenbrock as ros
from ._checks import (
    check_choice,
    check_flow,
    check_integer,
    check_nonnegative,
    check_positive,
    check_real,
    check_surface,
)
from .diagnostics import degree_norms, inclination
from .errors import EvolutionError
from .rates import dfdt_coeffs, sphere_rates
from .sh import degree_order
from .surface import Surface

__all__ = ["evolve", "Trajectory", "DEFAULT_METHOD", "METHODS", "DEFAULT_RTOL",
           "DEFAULT_ATOL", "TAIL_TOL", "AREA_UPSAMPLE"]

#: default time integrator: the four-stage third-order W-method ROS34PW2
DEFAULT_METHOD = "ros34pw2"
#: the time integrators (:data:`bim._rosenbrock.TABLEAUS`)
METHODS = tuple(ros.TABLEAUS)

#: default relative local-error tolerance (relative to the L2 norm of the deformation)
DEFAULT_RTOL = 1e-3
#: default absolute local-error tolerance (L2 norm of f over the unit sphere)
DEFAULT_ATOL = 1e-10
#: largest allowed L2 fraction of the deformation in the top two degrees p−1, p
TAIL_TOL = 0.05
#: area and volume of the output shapes are integrated on a grid of degree AREA_UPSAMPLE·p
#: (Gauss–Bonnet to ~4e-12 for 15% deformations at 4p, bim.surface), so that their drift is the
#: integrator's and not the quadrature's
AREA_UPSAMPLE = 4


@dataclass
class Trajectory:
    """Result of :func:`evolve`: the shape and its diagnostics at the output times.

    Attributes
    ----------
    times : (k,) output times, first 0, last t_end (time unit 1/γ̇)
    surfaces : k :class:`bim.Surface` objects, the shape at each output time
    area, volume : (k,) area and enclosed volume (quadrature of degree AREA_UPSAMPLE·p)
    area_drift, volume_drift : (k,) relative change since t = 0, ``area/area[0] − 1``
    inclination : (k,) angle (radians) of the long axis in the (x, y) plane from x towards y
        (:func:`bim.diagnostics.inclination`)
    f2, f4 : (k,) L2 norms of the degree-2 and degree-4 parts of f
    tension_mean : (k,) Z̄ of the solve at each output shape (the prescribed value when given;
        interpolated linearly between the step's ends where an output falls inside a step)
    spectral_tail : (k,) L2 fraction of the deformation in the degrees p−1, p
    steps, rejected, rhs_calls : (k,) accepted steps, rejected steps and right-hand sides
        evaluated up to the step that reached each output time (cumulative)
    seconds : wall time of the run
    lam, kappa, flow, tension_prescribed : the parameters (tension_prescribed None: free)
    rtol, atol, dt : the step control (dt None: adaptive)
    method : the time integrator (:data:`METHODS`)
    """

    times: np.ndarray
    surfaces: list
    area: np.ndarray
    volume: np.ndarray
    area_drift: np.ndarray
    volume_drift: np.ndarray
    inclination: np.ndarray
    f2: np.ndarray
    f4: np.ndarray
    tension_mean: np.ndarray
    spectral_tail: np.ndarray
    steps: np.ndarray
    rejected: np.ndarray
    rhs_calls: np.ndarray
    seconds: float = 0.0
    lam: float = 1.0
    kappa: float = 1.0
    flow: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    tension_prescribed: float = None
    rtol: float = DEFAULT_RTOL
    atol: float = DEFAULT_ATOL
    dt: float = None
    method: str = DEFAULT_METHOD

    @property
    def coeffs(self):
        """(k, ncoef) SH coefficients of f at the output times."""
        return np.array([s.coeffs for s in self.surfaces])


class _StageError(Exception):
    """A right-hand side could not be evaluated (invalid shape, failed solve)."""


def _output_times(t_end, t_out, n_out):
    if t_out is not None and n_out is not None:
        raise ValueError("give t_out or n_out, not both")
    if t_out is None:
        n = 10 if n_out is None else n_out
        n = check_integer("n_out", n, 1)
        return np.linspace(0.0, t_end, n + 1)
    t = np.asarray(t_out, dtype=float).ravel()
    if not np.all(np.isfinite(t)) or np.any(t < 0) or np.any(t > t_end):
        raise ValueError(f"t_out must hold finite times in [0, t_end = {t_end}]")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t_out must be strictly increasing")
    return np.unique(np.concatenate([[0.0], t, [t_end]]))


# ------------------------------------------------------------------ the evolution
def evolve(surf, lam, kappa, flow, t_end, tension_mean=None, *, rtol=DEFAULT_RTOL,
           atol=DEFAULT_ATOL, dt=None, t_out=None, n_out=None, tail_tol=TAIL_TOL,
           h_init=None, h_min=None, max_steps=100_000, jacobian="constrained",
           method=DEFAULT_METHOD, progress=False, solve_kw=None):
    """Evolve the shape by the full equations ``∂t f = v·n`` over ``[0, t_end]``.

    Parameters
    ----------
    surf : Surface
        Initial shape (real); its degree p is kept throughout.
    lam : float
        Viscosity contrast λ >= 0.
    kappa : float
        Bending rigidity κ = 1/Ca >= 0.
    flow : (3, 3) array or None
        Traceless velocity gradient G of the imposed flow ``u∞ = G X`` (None: no flow).
    t_end : float
        Final time > 0 (time unit 1/γ̇).
    tension_mean : None or float
        None: free tension (the physical dynamics, area conserved); a number: prescribed mean
        tension Z̄ (docs/conventions.md §6; the area is then not conserved).
    rtol, atol : float
        Local-error tolerance of the adaptive steps: ``‖e‖₂ <= atol + rtol ‖c_{l≥1}‖₂``.
    dt : float, optional
        Fixed step (no error control): each output interval is cut into equal steps of at
        most dt.
    t_out : array, optional
        Output times in [0, t_end] (0 and t_end are added); default ``n_out`` equal intervals.
    n_out : int, optional
        Number of equal output intervals (default 10).
    tail_tol : float
        Largest L2 fraction of the deformation allowed in the top two degrees.
    h_init, h_min : float, optional
        First step (default: the time in which the shape moves by the tolerance) and the
        smallest step before the run is declared failed (default ``1e-10 · t_end``).
    max_steps : int
        Cap on the accepted plus rejected steps.
    jacobian : {"constrained", "sphere", "none"}
        Approximate Jacobian of the W-method: "constrained" (default), the unit-sphere rates
        plus, with free tension, the rank-one area-constraint term; "sphere", the rates only;
        "none", J = 0 (the explicit method of the same tableau, for comparison).
    method : {"ros34pw2", "ros2"}
        Time integrator: "ros34pw2" (default), the four-stage W-method of order 3 with an
        embedded second-order error estimate; "ros2", the two-stage W-method of order 2 (first
        order in the stiff range, docs/evolve.md), kept for comparison.
    progress : bool
        Show a tqdm progress bar (simulated time) on stderr; off by default.
    solve_kw : dict, optional
        Keyword arguments for :func:`bim.solve` (``method``, ``symmetry``, ...).

    Returns
    -------
    Trajectory

    Raises
    ------
    ValueError
        Invalid input (types, negative or non-finite parameters, non-traceless flow).
    EvolutionError
        The shape stopped being a resolved radial graph, or a step failed; the message
        names the time, ``err.time`` and ``err.cause`` hold them, ``err.trajectory`` the
        outputs up to then.
    """
    check_surface(surf)
    if surf.is_complex:
        raise ValueError("evolve needs a real surface")
    lam = check_nonnegative("lam", lam)
    kappa = check_nonnegative("kappa", kappa)
    t_end = check_positive("t_end", t_end)
    G = check_flow(flow, real=True)
    if tension_mean is not None:
        tension_mean = check_real("tension_mean", tension_mean)
    rtol = check_positive("rtol", rtol)
    atol = check_nonnegative("atol", atol)
    tail_tol = check_positive("tail_tol", tail_tol)
    if dt is not None:
        dt = check_positive("dt", dt)
    h_min = 1e-10 * t_end if h_min is None else check_positive("h_min", h_min)
    if h_init is not None:
        h_init = check_positive("h_init", h_init)
    max_steps = check_integer("max_steps", max_steps, 1)
    check_choice("jacobian", jacobian, ("constrained", "sphere", "none"))
    check_choice("method", method, METHODS)
    if solve_kw is not None and not isinstance(solve_kw, dict):
        raise ValueError("solve_kw must be a dict of bim.solve keyword arguments")
    solve_kw = dict(solve_kw or {})
    outputs = _output_times(t_end, t_out, n_out)

    tail0 = _tail_fraction(surf.coeffs, surf.degree)
    if tail0 > tail_tol:
        raise ValueError(f"the initial shape is not resolved at degree {surf.degree}: its top "
                         f"two degrees hold {tail0:.2e} > tail_tol = {tail_tol:.1e} of the "
                         f"deformation (raise the degree)")
    run = _Run(surf.degree, lam, kappa, G, tension_mean, tail_tol, solve_kw, jacobian,
               ros.TABLEAUS[method])
    t0 = time.perf_counter()
    bar = _progress_bar(t_end) if progress else None
    try:
        y = surf.coeffs.astype(float)
        try:
            f0, zbar = run.rhs_state(y)
        except _StageError as err:
            raise EvolutionError(f"evolution failed at t = 0: {err}", time=0.0,
                                 cause=str(err)) from None
        run.record(0.0, y, zbar)

        def reached(t):
            if bar is not None:
                bar.update(t - bar.n)

        if dt is None:
            run.adaptive_steps(y, f0, zbar, outputs, h_init, rtol, atol, h_min, max_steps,
                               reached)
        else:
            t = 0.0
            for t_next in outputs[1:]:
                y, f0, zbar = run.fixed_steps(y, f0, zbar, t, t_next, dt)
                t = float(t_next)
                run.record(t, y, zbar)
                reached(t)
    except EvolutionError as err:
        err.trajectory = run.trajectory(time.perf_counter() - t0, rtol, atol, dt)
        raise
    finally:
        if bar is not None:
            bar.close()
    return run.trajectory(time.perf_counter() - t0, rtol, atol, dt)


def _tail_fraction(y, p):
    """L2 fraction of the deformation (degrees >= 1) held in the degrees p−1 and p."""
    body = np.linalg.norm(y[1:])
    return float(np.linalg.norm(y[(p - 1) ** 2:]) / body) if body > 0 else 0.0


def _hermite(y0, f0, y1, f1, h, theta):
    """Cubic Hermite interpolant of a step of length h at the fraction theta: the value and
    slope at both ends (error O(h⁴), below the schemes' local error)."""
    t2, t3 = theta * theta, theta * theta * theta
    return ((2 * t3 - 3 * t2 + 1) * y0 + (t3 - 2 * t2 + theta) * h * f0
            + (3 * t2 - 2 * t3) * y1 + (t3 - t2) * h * f1)


def _progress_bar(t_end):
    from tqdm import tqdm

    return tqdm(total=t_end, desc="evolve", unit="t", file=sys.stderr, leave=False,
                bar_format="{l_bar}{bar}| t = {n:.3g}/{total:.3g} [{elapsed}<{remaining}]")


class _Run:
    """The state of one evolution: parameters, counters and the recorded outputs."""

    def __init__(self, p, lam, kappa, G, tension_mean, tail_tol, solve_kw, jac_mode, tab):
        self.p, self.lam, self.kappa, self.G = p, lam, kappa, G
        self.tension_mean, self.tail_tol, self.solve_kw = tension_mean, tail_tol, solve_kw
        l_of, _ = degree_order(p)
        self.jac_mode, self.tab = jac_mode, tab
        self.d_rates = sphere_rates(p, lam, 0.0, 1.0)  # ∂r_l/∂Z̄ (r is affine in Z̄)
        self.area_weight = ((l_of - 1) * (l_of + 2)).astype(float)
        self.steps = self.rejected = self.rhs_calls = 0
        self.rows = []
        self.t = 0.0

    # -------------------------------------------------------------- right-hand sides
    def rhs(self, y):
        """∂t f coefficients, or _StageError."""
        return self.rhs_state(y)[0]

    def rhs_state(self, y):
        """(∂t f coefficients, mean tension of the solve) at coefficients y."""
        self.rhs_calls += 1
        if not np.all(np.isfinite(y)):
            raise _StageError("non-finite shape coefficients")
        try:
            dfdt, sol = dfdt_coeffs(y, self.p, self.lam, self.kappa, self.G,
                                    self.tension_mean, **self.solve_kw)
        except (ValueError, np.linalg.LinAlgError) as err:
            raise _StageError(str(err)) from None
        if not np.all(np.isfinite(dfdt)):
            raise _StageError("the solver returned non-finite ∂t f")
        zbar = self.tension_mean if self.tension_mean is not None else float(
            np.real(sol.tension_mean))
        return dfdt, zbar

    def jacobian(self, y, zbar):
        """Approximate Jacobian ``(D, u, v)``, ``J = D + u vᵀ`` (u, v None: diagonal).

        D: unit-sphere rates at Z̄, positive ones clipped to 0. Free tension: Z̄ is slaved to
        the area, which adds the rank-one term of the unit-sphere linearisation
        ``J = (I − u wᵀ/(wᵀu)) D``: ``u = (∂r_l/∂Z̄) c`` (how Z̄ moves the shape),
        ``w = (l−1)(l+2) c`` (gradient of the excess area ½Σ(l−1)(l+2)c²), so that J keeps
        the area-conserving direction slow instead of relaxing it at the rate r_2(Z̄).
        """
        rates = sphere_rates(self.p, self.lam, self.kappa, zbar)
        D = np.minimum(rates, 0.0) if self.jac_mode != "none" else np.zeros_like(rates)
        if self.tension_mean is not None or self.jac_mode != "constrained":
            return D, None, None
        u = self.d_rates * y
        w = self.area_weight * y
        wu = float(w @ u)
        if not wu < -1e-300:  # no degree >= 2 content: nothing to constrain
            return D, None, None
        return D, u, -(D * w) / wu

    # -------------------------------------------------------------- checks
    def tail(self, y):
        return _tail_fraction(y, self.p)

    def check_resolved(self, t, y):
        tail = self.tail(y)
        if tail > self.tail_tol:
            cause = (f"the shape is no longer resolved at degree p = {self.p}: the top two "
                     f"degrees hold {tail:.2e} > tail_tol = {self.tail_tol:.1e} of the "
                     f"deformation")
            raise EvolutionError(f"evolution stopped at t = {t:.6g}: {cause}", time=t,
                                 cause=cause)

    # -------------------------------------------------------------- stepping
    def fixed_steps(self, y, f0, zbar, t, t_next, dt):
        n = max(1, math.ceil((t_next - t) / dt - 1e-9))
        h = (t_next - t) / n
        for i in range(n):
            try:
                D, u, v = self.jacobian(y, zbar)
                y_new, _ = ros.w_step(self.tab, self.rhs, y, h, D, f0, u, v)
                f0, zbar = self.rhs_state(y_new)
            except _StageError as err:
                tt = t + i * h
                raise EvolutionError(f"step failed at t = {tt:.6g} (fixed dt = {h:.3g}): "
                                     f"{err}", time=tt, cause=str(err)) from None
            y = y_new
            self.steps += 1
            self.check_resolved(t + (i + 1) * h, y)
        return y, f0, zbar

    def adaptive_steps(self, y, f0, zbar, outputs, h, rtol, atol, h_min, max_steps, reached):
        """Adaptive steps over ``[0, outputs[-1]]``, recording the state at each output time
        (dense output inside a step, :func:`_hermite`) and calling ``reached(t)`` there."""
        t, t_end, nxt = 0.0, float(outputs[-1]), 1
        if h is None:  # the time in which the shape moves by the tolerance
            scale = atol + rtol * np.linalg.norm(y[1:])
            speed = np.linalg.norm(f0)
            h = t_end if speed == 0 else max(h_min, scale / speed)
        last_failure = None
        q = self.tab.embedded_order
        while t < t_end:
            if self.steps + self.rejected >= max_steps:
                raise EvolutionError(f"evolution stopped at t = {t:.6g}: max_steps = "
                                     f"{max_steps} reached", time=t, cause="max_steps")
            if h < h_min:
                cause = (f"step size {h:.2e} below h_min = {h_min:.2e}"
                         + (f" (last failure: {last_failure})" if last_failure else ""))
                raise EvolutionError(f"step failed at t = {t:.6g}: {cause}", time=t,
                                     cause=cause)
            remaining = t_end - t
            clipped = h >= remaining * (1 - 1e-12)
            hh = remaining if clipped else h
            try:
                D, u, v = self.jacobian(y, zbar)
                y_new, e = ros.w_step(self.tab, self.rhs, y, hh, D, f0, u, v)
                err = ros.error_norm(e, atol + rtol * np.linalg.norm(y[1:]))
                if not err <= 1.0:
                    self.rejected += 1
                    h = hh * ros.next_step_factor(err, embedded_order=q)
                    continue
                f_new, z_new = self.rhs_state(y_new)
            except _StageError as failure:
                self.rejected += 1
                last_failure = str(failure)
                h = 0.25 * hh
                continue
            self.steps += 1
            t_new = t_end if clipped else t + hh
            self.check_resolved(t_new, y_new)
            while nxt < len(outputs) and outputs[nxt] <= t_new + 1e-12 * t_end:
                t_out = float(outputs[nxt])
                theta = (t_out - t) / hh
                if theta >= 1.0 - 1e-12:
                    self.record(t_out, y_new, z_new)
                else:
                    self.record(t_out, _hermite(y, f0, y_new, f_new, hh, theta),
                                zbar + theta * (z_new - zbar))
                reached(t_out)
                nxt += 1
            t, y, f0, zbar = t_new, y_new, f_new, z_new
            h = hh * ros.next_step_factor(err, embedded_order=q)

    # -------------------------------------------------------------- outputs
    def record(self, t, y, zbar):
        surf = Surface(y, self.p)
        fine = Surface(y, self.p, upsample=AREA_UPSAMPLE * self.p)
        norms = degree_norms(y)
        self.rows.append(dict(
            time=t, surface=surf, area=float(fine.area()), volume=float(fine.volume()),
            inclination=inclination(surf), f2=norms[2] if self.p >= 2 else 0.0,
            f4=norms[4] if self.p >= 4 else 0.0, tension_mean=zbar, tail=self.tail(y),
            steps=self.steps, rejected=self.rejected, rhs_calls=self.rhs_calls))

    def trajectory(self, seconds, rtol, atol, dt):
        col = {k: np.array([r[k] for r in self.rows]) for k in self.rows[0] if k != "surface"}
        return Trajectory(
            times=col["time"], surfaces=[r["surface"] for r in self.rows], area=col["area"],
            volume=col["volume"], area_drift=col["area"] / col["area"][0] - 1.0,
            volume_drift=col["volume"] / col["volume"][0] - 1.0,
            inclination=col["inclination"], f2=col["f2"], f4=col["f4"],
            tension_mean=col["tension_mean"], spectral_tail=col["tail"],
            steps=col["steps"], rejected=col["rejected"], rhs_calls=col["rhs_calls"],
            seconds=seconds, lam=self.lam, kappa=self.kappa, flow=self.G.copy(),
            tension_prescribed=self.tension_mean, rtol=rtol, atol=atol, dt=dt,
            method=self.tab.name)
