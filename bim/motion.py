"""The attractor of the full dynamics from a start: TT, VB, TB or a motion out of the shear plane.

Conventions: docs/conventions.md §15 (the motions and how they are read); interface:
docs/interface.md, "Motion and general flows".

What is followed
----------------
:func:`motion` runs :func:`bim.evolve` in chunks of ``chunk`` time units from the start and,
after each chunk, reads three signals off the trajectory, sampled every ``dt_out``:

- the in-plane direction ``ψ(t)`` of the maximum of f on the circle of the shear plane
  (:func:`inplane_direction`, in [−π/2, π/2), the paper's criterion, section "Discussion of
  TB/VB transition");
- the out-of-plane fraction ``z(t)``: the L2 norm of the part of f odd under z -> −z (the
  coefficients with l + m odd) over that of the whole deformation (degrees ≥ 1). The default
  start holds ``START_TILT`` of it, so that an instability out of the plane shows;
- the distance of the shape to a TT state, where one is tried (below).

The return map
--------------
A periodic motion is judged on its return map (:func:`return_map`): TB, the long axis passes
through the gradient direction (ψ jumps by more than π/2 between samples; the sections are the
passes); VB, it oscillates about the flow direction without passing (the sections are the
upward crossings of the mean level; each cycle gives its maximum and minimum of ψ). The section
values (the intervals between sections, and for VB the extremes of each cycle) must converge:
:func:`sequence_converged` asks the last three differences to shrink geometrically (ratio below
``CONTRACTION_MAX``) and the remaining change they extrapolate to, ``|d| q/(1 − q)``, to lie
below the tolerance (``tol`` relative for the period, ``tol`` radians for the extremes), or
the differences to lie at the sampling noise (:data:`SECTION_NOISE`). A motion whose sections
keep scattering about a stationary mean (quasi-periodic: a second frequency beats with the swing)
is read from the means over the last cycles instead (:func:`sequence_stationary`, with looser,
named tolerances; the reason says so). Transients near the TT
border last hundreds of cycles: until the map has converged the answer is not given, and at
``t_max`` it is ``"undetermined"``, with the reason.

TT is decided by the state itself: once the swings of ψ shrink from one chunk to the next, a
Newton solve (:func:`bim.tank_treading`) from the current shape looks for the steady state (and,
where that state is unstable or not found, the TT branch's own state: at large Δ Newton from a
shape far from the state can land on another steady state); the motion is TT when that state
exists, is linearly stable (:func:`bim.spectrum`, every symmetry
class: in the plane and out of it) and the trajectory is at it (within the integrator's rtol)
or its oscillation about it decays geometrically to zero (:func:`decays_to_zero`: the VB
cycles' swings fall at a steady ratio and extrapolate to zero). A slowly damped oscillation
about a stable TT state is thus called TT without waiting for it to die out; a VB orbit about
an unstable TT state is not, nor is one whose swing converges to a finite value (VB also needs
its converged swing to exceed :data:`VB_AMPLITUDE_SIGMA` times its error).

Out of the plane
----------------
The attractor leaves the plane when ``z`` exceeds ``OUT_OF_PLANE_TOL``. Its kind is then read
from the long axis n of the second-moment tensor (:func:`bim.diagnostics.second_moments`) over
the last chunk: ``"spinning"`` when n lies within 30° of the vorticity axis (the vesicle rolls
about it), ``"kayaking"`` otherwise (the tilted long axis precesses about it). These are given
only once ``z`` has settled (its chunk means differ by less than ``tol`` relative); else
``"undetermined"``. For an in-plane attractor ``out_of_plane_growth`` is the growth rate of
``z`` (a least-squares fit of ``log z`` over the last chunk; for TT the leading eigenvalue of
the out-of-plane symmetry classes) and ``out_of_plane_stable`` its sign.

Time is in units of the imposed flow's G (for simple shear, strain units ``γ̇ t``).
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from ._checks import check_flow, check_integer, check_nonnegative, check_positive, check_surface
from .diagnostics import second_moments
from .errors import NoSteadyState
from .evolve import DEFAULT_RTOL, Trajectory, evolve
from .flows import SHEAR
from .linearisation import symmetry_classes, to_manifold
from .sh import degree_order, get_grid
from .steady import tank_treading
from .surface import Surface

__all__ = ["motion", "Motion", "default_start", "inplane_direction", "return_map",
           "sequence_converged", "decays_to_zero", "out_of_plane_fraction", "KINDS",
           "MOTION_TOL", "CONTRACTION_MAX", "SECTION_NOISE", "OUT_OF_PLANE_TOL", "START_TILT",
           "START_ANGLE", "TT_APPROACH_TOL", "VB_AMPLITUDE_SIGMA", "DECAY_RATIO_SPREAD",
           "DECAY_ZERO_FRACTION", "sequence_stationary", "STATIONARY_CYCLES",
           "STATIONARY_PERIOD_RTOL", "STATIONARY_ANGLE_TOL"]

#: the kinds :func:`motion` answers
KINDS = ("TT", "VB", "TB", "kayaking", "spinning", "undetermined")
#: return-map convergence: extrapolated remaining change of the period (relative) and of the
#: extremes of ψ (radians) below which the motion has converged
MOTION_TOL = 2e-3
#: successive differences of a section value must shrink at least by this ratio
CONTRACTION_MAX = 0.9
#: differences of section values at or below this count as converged whatever their trend: the
#: sampling noise of the sections (the extremes of ψ are refined by a parabola through three
#: samples, the crossings interpolated linearly; both ~1e-4 at the default dt_out)
SECTION_NOISE = 3e-4
#: out-of-plane fraction z above which the attractor has left the shear plane
OUT_OF_PLANE_TOL = 0.05
#: out-of-plane fraction of the default start (its long axis tilted out of the plane by this
#: angle, radians)
START_TILT = 1e-3
#: in-plane direction of the default start's long axis (the extensional axis of simple shear)
START_ANGLE = math.pi / 4
#: the trajectory counts as approaching a TT state when its distance to it (relative to the
#: state's deformation) fell over the last chunk, or is below the larger of this and the
#: integrator's rtol (the trajectory settles within about rtol of the state)
TT_APPROACH_TOL = 1e-4
#: the angle (degrees) of the long axis from the vorticity axis below which a motion that left
#: the plane is "spinning"
SPIN_ANGLE = 30.0
#: out-of-plane fractions below this are at the integrator's noise and left out of the growth
#: fit
Z_FLOOR = 1e-10
#: a VB cycle's converged swing must exceed this many times its estimated error (else it may be
#: a damped oscillation converging to zero swing)
VB_AMPLITUDE_SIGMA = 5.0
#: decays_to_zero: the successive amplitude ratios agree to this fraction, and the extrapolated
#: limit lies below this fraction of the last amplitude
DECAY_RATIO_SPREAD = 0.2
DECAY_ZERO_FRACTION = 0.1
#: a cycle that does not converge to a fixed point of the return map but keeps a stationary
#: mean (quasi-periodic) is read over the last 2 × this many cycles: the means of the two halves
#: must agree to these (relative for the period, radians for the extremes)
STATIONARY_CYCLES = 4
STATIONARY_PERIOD_RTOL = 0.01
STATIONARY_ANGLE_TOL = 0.02

_N_CIRCLE = 720


# --------------------------------------------------------------------------- signals


def inplane_direction(coeffs, degree=None):
    """Direction (radians, in [−π/2, π/2)) of the maximum of f on the circle of the shear plane.

    ``coeffs``: real SH coefficients of f, one shape (ncoef,) or a stack (k, ncoef). The maximum
    is found on 720 points and refined by the parabola through the best point and its two
    neighbours (an error ~1e-5 rad for smooth shapes); the direction is taken modulo π (a long
    axis has no sign).
    """
    c = np.atleast_2d(np.asarray(coeffs, dtype=float))
    p = int(round(math.sqrt(c.shape[1]))) - 1 if degree is None else int(degree)
    if c.shape[1] != (p + 1) ** 2:
        raise ValueError(f"expected {(p + 1) ** 2} coefficients per shape, got {c.shape[1]}")
    n = _N_CIRCLE
    phi = np.linspace(-np.pi, np.pi, n, endpoint=False)
    x = np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], axis=1)
    f = get_grid(p).evaluate(c.T, x)  # (n, k)
    j = np.argmax(f, axis=0)
    cols = np.arange(f.shape[1])
    fm, f0, fp = f[(j - 1) % n, cols], f[j, cols], f[(j + 1) % n, cols]
    den = fm - 2.0 * f0 + fp
    shift = np.where(den < 0, 0.5 * (fm - fp) / np.where(den < 0, den, -1.0), 0.0)
    psi = phi[j] + np.clip(shift, -1.0, 1.0) * (2.0 * np.pi / n)
    psi = np.mod(psi + 0.5 * np.pi, np.pi) - 0.5 * np.pi
    return psi if np.ndim(coeffs) > 1 else float(psi[0])


def _zodd_mask(p):
    """The coefficients odd under z -> −z (symmetry classes 1 and 3) and those of degree ≥ 1."""
    l_of, _ = degree_order(p)
    return symmetry_classes(p) % 2 == 1, l_of >= 1


def out_of_plane_fraction(coeffs, degree=None):
    """L2 norm of the part of f odd under z -> −z over that of the deformation (degrees ≥ 1)."""
    c = np.atleast_2d(np.asarray(coeffs, dtype=float))
    p = int(round(math.sqrt(c.shape[1]))) - 1 if degree is None else int(degree)
    odd, body = _zodd_mask(p)
    num = np.linalg.norm(c[:, odd], axis=1)
    den = np.maximum(np.linalg.norm(c[:, body], axis=1), 1e-300)
    z = num / den
    return z if np.ndim(coeffs) > 1 else float(z[0])


# --------------------------------------------------------------------------- the return map


def _crossings(t, a, level):
    """Times where ``a`` crosses ``level`` upwards (linear interpolation)."""
    s = a - level
    j = np.flatnonzero((s[:-1] < 0) & (s[1:] >= 0))
    return t[j] + (t[j + 1] - t[j]) * (-s[j]) / (s[j + 1] - s[j])


def _refined_extremum(t, a, i):
    """Value of the extremum of ``a`` at sample i, refined by the parabola through i−1, i, i+1."""
    if i <= 0 or i >= a.size - 1:
        return float(a[i])
    am, a0, ap = a[i - 1], a[i], a[i + 1]
    den = am - 2.0 * a0 + ap
    if den == 0.0:
        return float(a0)
    s = 0.5 * (am - ap) / den
    return float(a0 - 0.25 * (am - ap) * s)


def return_map(times, psi) -> dict:
    """The sections of a sampled in-plane direction ``ψ(t)`` and their values.

    - ``"TB"`` when ψ passes through ±π/2 (a jump of more than π/2 between two samples): the
      sections are the passes (their times by linear interpolation of the unwrapped angle), the
      intervals are half-turns, and the period is the time of a full turn of the long axis
      (two passes: Jeffery's ``2π(r + 1/r)`` for a rigid spheroid);
    - ``"VB"`` otherwise, when ψ oscillates: the sections are its upward crossings of the mean
      of ψ, each interval a period, and each cycle gives its maximum and minimum of ψ;
    - ``"none"`` with fewer than two sections.

    Returns
    -------
    dict
        ``kind``, ``sections`` (times), ``periods`` (one per complete cycle, time units),
        ``maxima``, ``minima`` (per VB cycle, radians; empty for TB).
    """
    t = np.asarray(times, dtype=float)
    a = np.asarray(psi, dtype=float)
    if t.ndim != 1 or a.shape != t.shape:
        raise ValueError(f"times and psi must be 1-d arrays of one length, got {t.shape} and "
                         f"{a.shape}")
    if t.size < 3 or not (np.all(np.isfinite(t)) and np.all(np.isfinite(a))):
        raise ValueError("return_map needs at least 3 finite samples")
    if np.any(np.diff(t) <= 0):
        raise ValueError("times must be strictly increasing")
    out = {"kind": "none", "sections": [], "periods": [], "maxima": [], "minima": []}
    if np.any(np.abs(np.diff(a)) > 0.5 * np.pi):
        u = 0.5 * np.unwrap(2.0 * a)  # continuous angle of the axis
        sgn = -1.0 if u[-1] < u[0] else 1.0
        v = sgn * u  # increasing through the passes
        k0 = math.floor((v[0] - 0.5 * np.pi) / np.pi) + 1
        levels = 0.5 * np.pi + np.pi * np.arange(k0, k0 + int((v[-1] - v[0]) / np.pi) + 2)
        secs = []
        for lev in levels:
            secs.extend(_crossings(t, v, lev).tolist())
        secs = sorted(secs)
        out["kind"] = "TB"
        out["sections"] = secs
        half = np.diff(secs)
        out["periods"] = (half[1:] + half[:-1]).tolist() if half.size >= 2 else []
        return out
    level = float(np.mean(a))
    secs = _crossings(t, a, level)
    if secs.size < 2:
        return out
    out["kind"] = "VB"
    out["sections"] = secs.tolist()
    out["periods"] = np.diff(secs).tolist()
    for t0, t1 in zip(secs[:-1], secs[1:], strict=True):
        i = np.flatnonzero((t >= t0) & (t <= t1))
        if i.size < 3:
            continue
        imax, imin = i[np.argmax(a[i])], i[np.argmin(a[i])]
        out["maxima"].append(_refined_extremum(t, a, imax))
        out["minima"].append(_refined_extremum(t, a, imin))
    return out


def sequence_converged(values, tol, relative=False, noise=SECTION_NOISE):
    """Whether a sequence of section values has converged, and the estimated remaining change.

    Converged when the last difference is at the noise (``noise``, relative to the last value if
    ``relative``), or the last three differences shrink geometrically (each ratio below
    :data:`CONTRACTION_MAX`) and extrapolate to a remaining change ``|d| q/(1 − q)`` below
    ``tol`` (relative to the last value if ``relative``). Fewer than four values: not converged.

    Returns
    -------
    (bool, float)
        The verdict and the estimated remaining change (inf where it cannot be estimated).
    """
    x = np.asarray(values, dtype=float)
    if x.size < 4:
        return False, math.inf
    scale = abs(x[-1]) if relative else 1.0
    d = np.abs(np.diff(x[-4:]))
    if d[-1] <= noise * scale and d[-2] <= noise * scale:
        return True, float(d[-1])
    if d[-2] == 0.0 or d[-3] == 0.0:
        return False, math.inf
    q1, q2 = d[-2] / d[-3], d[-1] / d[-2]
    if max(q1, q2) >= CONTRACTION_MAX:
        return False, math.inf
    q = max(q1, q2)
    rest = float(d[-1] * q / (1.0 - q))
    return rest <= tol * scale, rest


# --------------------------------------------------------------------------- result


@dataclass
class Motion:
    """Result of :func:`motion`: the attractor reached from the start.

    Attributes
    ----------
    kind : one of :data:`KINDS`
    period : time of one cycle (None for TT and where undetermined): VB, one oscillation; TB,
        one full turn of the long axis (two passes through the gradient direction)
    inclination : (min, max) of the in-plane direction ψ over the last cycle (radians; TT: the
        state's ψ twice; TB: (−π/2, π/2))
    trajectory : the :class:`bim.Trajectory` it was read from (all chunks, one trajectory)
    out_of_plane : whether the attractor leaves the shear plane
    out_of_plane_growth : for an in-plane attractor, the growth rate of the out-of-plane part
        (per time unit; TT: the leading eigenvalue's real part in the out-of-plane classes)
    out_of_plane_stable : ``out_of_plane_growth < 0`` (None where not measured)
    converged : whether the kind rests on a converged return map (or a stable TT state)
    reason : how the kind was decided, or why it is "undetermined"
    return_map : the last :func:`return_map` of ψ
    state : the stable TT state (:class:`bim.TankTreading`) for TT, else None
    tilt : for a motion out of the plane, the mean angle (degrees) of the long axis from the
        vorticity axis over the last chunk
    excess_area, lam, kappa, degree, flow : the problem
    timings : seconds in the evolution, the TT checks and in all
    """

    kind: str
    period: float | None
    inclination: tuple
    trajectory: Trajectory
    out_of_plane: bool
    out_of_plane_growth: float | None
    out_of_plane_stable: bool | None
    converged: bool
    reason: str
    return_map: dict
    state: object
    tilt: float | None
    excess_area: float
    lam: float
    kappa: float
    degree: int
    flow: np.ndarray
    timings: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        """The plain-data part (no trajectory, no state): for JSON."""
        return {"kind": self.kind, "period": self.period,
                "inclination": [float(v) for v in self.inclination],
                "out_of_plane": self.out_of_plane,
                "out_of_plane_growth": self.out_of_plane_growth,
                "out_of_plane_stable": self.out_of_plane_stable, "converged": self.converged,
                "reason": self.reason, "tilt": self.tilt,
                "t_end": float(self.trajectory.times[-1]), "timings": dict(self.timings)}


# --------------------------------------------------------------------------- start


def default_start(excess_area, degree, angle=START_ANGLE, tilt=START_TILT):
    """The documented start of :func:`motion`: an axisymmetric degree-2 shape
    ``f ∝ 3(x·n)² − 1`` with its long axis n in the direction ``angle`` of the shear plane,
    tilted out of the plane by ``tilt`` radians, on the manifold V = 4π/3, A = 4π + Δ
    (:func:`bim.linearisation.to_manifold`). Returns a :class:`bim.Surface`."""
    p = check_integer("degree", degree, 2)
    excess_area = check_positive("excess_area", excess_area)
    n = np.array([math.cos(angle) * math.cos(tilt), math.sin(angle) * math.cos(tilt),
                  math.sin(tilt)])
    grid = get_grid(p)
    x = grid.points
    f = 0.5 * (3.0 * (x @ n) ** 2 - 1.0)
    f *= math.sqrt(excess_area) / math.sqrt(2.0 * np.sum(grid.weights * f**2))
    return Surface(to_manifold(grid.analysis(f), p, excess_area), p)


# --------------------------------------------------------------------------- the driver


def _concatenate(parts):
    """One :class:`bim.Trajectory` from consecutive chunks (times and counters continued)."""
    if len(parts) == 1:
        return parts[0]
    first = parts[0]
    t_off = s_off = r_off = c_off = 0.0
    cols = {k: [] for k in ("times", "area", "volume", "inclination", "f2", "f4",
                            "tension_mean", "spectral_tail", "steps", "rejected",
                            "rhs_calls")}
    surfaces = []
    for i, tr in enumerate(parts):
        sl = slice(0, None) if i == 0 else slice(1, None)
        cols["times"].append(tr.times[sl] + t_off)
        cols["steps"].append(tr.steps[sl] + s_off)
        cols["rejected"].append(tr.rejected[sl] + r_off)
        cols["rhs_calls"].append(tr.rhs_calls[sl] + c_off)
        for k in ("area", "volume", "inclination", "f2", "f4", "tension_mean",
                  "spectral_tail"):
            cols[k].append(getattr(tr, k)[sl])
        surfaces.extend(tr.surfaces[sl])
        t_off += tr.times[-1]
        s_off += tr.steps[-1]
        r_off += tr.rejected[-1]
        c_off += tr.rhs_calls[-1]
    arr = {k: np.concatenate(v) for k, v in cols.items()}
    return Trajectory(times=arr["times"], surfaces=surfaces, area=arr["area"],
                      volume=arr["volume"], area_drift=arr["area"] / arr["area"][0] - 1.0,
                      volume_drift=arr["volume"] / arr["volume"][0] - 1.0,
                      inclination=arr["inclination"], f2=arr["f2"], f4=arr["f4"],
                      tension_mean=arr["tension_mean"], spectral_tail=arr["spectral_tail"],
                      steps=arr["steps"], rejected=arr["rejected"],
                      rhs_calls=arr["rhs_calls"], seconds=float(sum(p.seconds for p in parts)),
                      lam=first.lam, kappa=first.kappa, flow=first.flow,
                      tension_prescribed=first.tension_prescribed, rtol=first.rtol,
                      atol=first.atol, dt=first.dt, method=first.method)


def _long_axis_tilt(coeffs, p):
    """Angle (degrees) of the long axis (second moments) from the z axis."""
    M = second_moments(Surface(coeffs, p))
    n = np.linalg.eigh(M)[1][:, -1]
    return math.degrees(math.acos(min(1.0, abs(float(n[2])))))


def _growth_rate(t, z, floor=Z_FLOOR):
    """Least-squares slope of log z against t over the samples above ``floor`` (None with
    fewer than 3 of them)."""
    keep = z > floor
    if int(keep.sum()) < 3:
        return None
    return float(np.polyfit(t[keep] - t[keep][0], np.log(z[keep]), 1)[0])


class _Follow:
    """The state of one :func:`motion` run: the samples so far and the TT attempts."""

    def __init__(self, excess_area, lam, kappa, p, G, tol, rtol, say):
        self.delta, self.lam, self.kappa, self.p, self.G = excess_area, lam, kappa, p, G
        self.tol, self.rtol, self.say = tol, rtol, say
        self.parts, self.t_tt, self.tt_tries = [], 0.0, 0
        self.last_swing = math.inf
        self.tt_distance = None
        self.branch_state = None

    def samples(self, window=None):
        tr = _concatenate(self.parts)
        c = tr.coeffs
        t = tr.times
        if window is not None:
            keep = t >= t[-1] - window - 1e-12
            t, c = t[keep], c[keep]
        return tr, t, c

    def try_tt(self, c_now):
        """A stable TT state: Newton from the current shape, else the TT branch's state
        (:func:`bim.tank_treading` without a guess, once per run: at large Δ Newton from a
        shape far from the state may land on another steady state). (state, "") or
        (None, why)."""
        t0 = time.perf_counter()
        self.tt_tries += 1
        whys = []
        for where in ("near the trajectory", "of the TT branch"):
            if where == "of the TT branch":
                if self.branch_state is None:
                    try:
                        self.branch_state = tank_treading(self.delta, self.lam, self.kappa,
                                                          self.p, flow=self.G)
                    except NoSteadyState as err:
                        self.branch_state = err
                st = self.branch_state
                if isinstance(st, NoSteadyState):
                    whys.append(f"no steady state {where} ({st})")
                    continue
            else:
                try:
                    st = tank_treading(self.delta, self.lam, self.kappa, self.p, flow=self.G,
                                       guess=c_now)
                except NoSteadyState as err:
                    whys.append(f"no steady state {where} ({err})")
                    continue
            lead = st.spectrum().leading
            if lead.real < 0:
                self.t_tt += time.perf_counter() - t0
                return st, ""
            whys.append(f"the steady state {where} is unstable (leading eigenvalue "
                        f"{lead:.3g}, class {st.spectrum().leading_block})")
        self.t_tt += time.perf_counter() - t0
        return None, "; ".join(whys)


def motion(excess_area, lam, kappa, degree, flow=None, start=None, *, t_max=1000.0,
           chunk=None, dt_out=0.25, tol=MOTION_TOL, rtol=DEFAULT_RTOL, progress=None):
    """The attractor of the full dynamics reached from ``start`` (see the module docstring).

    Parameters
    ----------
    excess_area : float, Δ > 0 (V = 4π/3, A = 4π + Δ)
    lam : float, viscosity contrast λ >= 0
    kappa : float, bending rigidity κ = 1/Ca > 0
    degree : int, SH degree p >= 2
    flow : (3, 3) array, optional; default simple shear :data:`bim.SHEAR`
    start : bim.Surface, optional
        The initial shape (its degree must be ``degree``; it is put on the manifold of Δ);
        default :func:`default_start`.
    t_max : float, the longest time followed before the answer is "undetermined"
    chunk : float, the time between two analyses (default ``10/|G|``: 10 strain units in
        shear, several cycles near the TT border)
    dt_out : float, sampling interval of the signals (at most a tenth of a tumbling half-turn)
    tol : return-map tolerance (:data:`MOTION_TOL`)
    rtol : local-error tolerance of :func:`bim.evolve`
    progress : callable(message) or None; ``True`` prints to stderr

    Returns
    -------
    Motion

    Raises
    ------
    ValueError
        Invalid input (a ``start`` of another degree, non-positive times, ...).
    bim.EvolutionError
        The shape stopped being a resolved radial graph at this degree (raise it).
    """
    excess_area = check_positive("excess_area", excess_area)
    lam = check_nonnegative("lam", lam)
    kappa = check_positive("kappa", kappa)
    p = check_integer("degree", degree, 2)
    G = SHEAR if flow is None else check_flow(flow, real=True)
    if not np.any(G):
        raise ValueError("flow must not vanish: at rest there is no motion to classify")
    t_max = check_positive("t_max", t_max)
    scale = float(np.linalg.norm(G, 2))
    chunk = 10.0 / scale if chunk is None else check_positive("chunk", chunk)
    dt_out = check_positive("dt_out", dt_out)
    if dt_out > chunk / 10:
        raise ValueError(f"dt_out = {dt_out} must be at most chunk/10 = {chunk / 10}")
    tol = check_positive("tol", tol)
    rtol = check_positive("rtol", rtol)
    if start is None:
        surf = default_start(excess_area, p)
    else:
        check_surface(start)
        if start.degree != p:
            raise ValueError(f"start has degree {start.degree}, not degree = {p}")
        surf = Surface(to_manifold(np.real(start.coeffs), p, excess_area), p)
    if progress is True:
        def say(msg):
            print(msg, file=sys.stderr, flush=True)
    else:
        say = progress or (lambda msg: None)
    t0 = time.perf_counter()
    run = _Follow(excess_area, lam, kappa, p, G, tol, rtol, say)
    c = surf.coeffs
    verdict = None
    t_done = 0.0
    while verdict is None:
        length = min(chunk, t_max - t_done) if t_max - t_done > 0.5 * dt_out else chunk
        tr = evolve(Surface(c, p), lam, kappa, G, length, rtol=rtol,
                    n_out=max(1, int(round(length / dt_out))))
        t_done += float(tr.times[-1])
        run.parts.append(tr)
        # back onto the manifold of Δ: the integrator's area drift (~rtol per chunk) would
        # otherwise carry the trajectory away from the states of Δ
        c = to_manifold(tr.surfaces[-1].coeffs, p, excess_area)
        verdict = _analyse(run, c, t_max)
    kind, period, incl, conv, reason, rmap, state, growth, tilt = verdict
    traj = _concatenate(run.parts)
    say(f"motion: {kind} at t = {traj.times[-1]:.4g} ({reason})")
    out_of_plane = kind in ("kayaking", "spinning")
    stable = None if growth is None or out_of_plane else bool(growth < 0)
    total = time.perf_counter() - t0
    return Motion(kind=kind, period=period, inclination=incl, trajectory=traj,
                  out_of_plane=out_of_plane, out_of_plane_growth=growth,
                  out_of_plane_stable=stable, converged=conv, reason=reason, return_map=rmap,
                  state=state, tilt=tilt, excess_area=excess_area, lam=lam, kappa=kappa,
                  degree=p, flow=G.copy(),
                  timings=dict(total=total, tt_checks=run.t_tt,
                               evolve=float(sum(q.seconds for q in run.parts)),
                               tt_tries=run.tt_tries))


def _analyse(run, c_now, t_max):
    """One analysis after a chunk: None (go on) or the verdict tuple."""
    tr, t, c = run.samples()
    p, tol = run.p, run.tol
    t_end = float(t[-1])
    chunk = float(run.parts[-1].times[-1])
    psi = inplane_direction(c, p)
    z = out_of_plane_fraction(c, p)
    last = t >= t_end - chunk - 1e-12
    # 1. out of the plane
    if z[-1] > OUT_OF_PLANE_TOL:
        tilt = float(np.mean([_long_axis_tilt(ci, p) for ci in c[last][::4]]))
        kind = "spinning" if tilt < SPIN_ANGLE else "kayaking"
        prev = (t >= t_end - 2 * chunk - 1e-12) & ~last
        settled = (np.any(prev) and abs(np.mean(z[last]) - np.mean(z[prev]))
                   <= tol * np.mean(z[last]))
        if settled:
            return (kind, None, (float(psi[last].min()), float(psi[last].max())), True,
                    f"out of the plane (z = {z[-1]:.3g}), settled over the last two chunks",
                    {}, None, None, tilt)
        if t_end >= t_max - 1e-9 * t_max:
            return ("undetermined", None, (float(psi[last].min()), float(psi[last].max())),
                    False, f"left the plane (z = {z[-1]:.3g}) but had not settled by "
                    f"t_max = {t_max}", {}, None, None, tilt)
        run.say(f"t = {t_end:.4g}: out of the plane, z = {z[-1]:.3g}")
        return None
    growth = _growth_rate(t[last], z[last])
    if growth is None:  # decayed below the floor within the last chunk: fit where it was above
        growth = _growth_rate(t, z)
    # the return map from the end of the first chunk on, or from the last pass through the
    # gradient direction where the latter half has none (a transient tumble before a VB)
    t_w = min(chunk, 0.5 * t_end)
    passes = t[1:][np.abs(np.diff(psi)) > 0.5 * np.pi]
    if passes.size and passes[-1] < 0.5 * t_end:
        t_w = max(t_w, float(passes[-1]))
    recent = t >= t_w
    rmap = return_map(t[recent], psi[recent])
    # 2. periodic in the plane: a converged return map
    if rmap["kind"] in ("TB", "VB"):
        seqs = [(rmap["periods"], True)]
        if rmap["kind"] == "VB":
            seqs += [(rmap["maxima"], False), (rmap["minima"], False)]
        checks = [sequence_converged(v, tol, relative=r) for v, r in seqs]
        amps = _amplitudes(rmap)
        if rmap["kind"] == "VB":  # a cycle of non-vanishing amplitude, not a damped focus
            ok, rest = sequence_converged(amps, tol)
            checks.append((ok and amps[-1] > VB_AMPLITUDE_SIGMA * max(rest, SECTION_NOISE),
                           rest))
        if all(ok for ok, _ in checks):
            period = float(rmap["periods"][-1])
            if rmap["kind"] == "TB":
                incl = (-0.5 * math.pi, 0.5 * math.pi)
            else:
                incl = (float(rmap["minima"][-1]), float(rmap["maxima"][-1]))
            rest = max(r for _, r in checks)
            return (rmap["kind"], period, incl, True,
                    f"return map converged after {len(rmap['periods'])} cycles (remaining "
                    f"change {rest:.1e})", rmap, None, growth, None)
        stat = _stationary(rmap)
        if stat is not None:
            period, incl, why = stat
            return (rmap["kind"], period, incl, True, why, rmap, None, growth, None)
    # 3. TT: the swings of ψ shrink -> look for the stable steady state nearby
    swing = float(psi[last].max() - psi[last].min())
    shrinking = swing < run.last_swing < math.inf or swing <= SECTION_NOISE
    if rmap["kind"] != "TB" and shrinking:
        st, why = run.try_tt(c_now)
        if st is not None:
            d_now = _distance(c_now, st.coeffs, p)
            at_state = d_now < max(TT_APPROACH_TOL, run.rtol)
            decaying, limit = decays_to_zero(_amplitudes(rmap))
            run.tt_distance = d_now
            if at_state or decaying:
                sp = st.spectrum()
                zodd = [b for b in (1, 3) if np.any(sp.blocks == b)]
                g = (float(max(sp.by_block(b)[0].real for b in zodd)) if zodd else None)
                psi_tt = inplane_direction(st.coeffs, p)
                how = ("the trajectory is at it" if at_state else
                       f"the oscillation about it decays geometrically to {limit:.1e} rad")
                return ("TT", None, (psi_tt, psi_tt), True,
                        f"a stable TT state lies at distance {d_now:.2e}; {how}", rmap, st, g,
                        None)
            why = (f"a stable TT state lies at distance {d_now:.2e}; no geometric decay of "
                   f"the oscillation about it yet")
        run.say(f"t = {t_end:.4g}: not TT yet: {why}")
    run.last_swing = swing
    if t_end >= t_max - 1e-9 * t_max:
        seen = rmap["kind"] if rmap["kind"] != "none" else "no cycle"
        return ("undetermined", None, (float(psi[last].min()), float(psi[last].max())),
                False, f"not converged by t_max = {t_max}: {seen} with "
                f"{len(rmap['periods'])} cycles, the return map not contracting below "
                f"tol = {tol}", rmap, None, growth, None)
    run.say(f"t = {t_end:.4g}: {rmap['kind']}, {len(rmap['periods'])} cycles, swing "
            f"{swing:.3g}")
    return None


def sequence_stationary(values, tol, relative=False, window=STATIONARY_CYCLES):
    """Whether the last ``2·window`` values of a section sequence have a stationary mean: the
    means of the two halves differ by at most ``tol`` (relative to the last mean if
    ``relative``). Fewer values: not stationary. Returns (bool, the difference)."""
    x = np.asarray(values, dtype=float)
    if x.size < 2 * window:
        return False, math.inf
    a, b = x[-2 * window:-window].mean(), x[-window:].mean()
    scale = abs(b) if relative else 1.0
    return abs(b - a) <= tol * scale, float(abs(b - a))


def _stationary(rmap):
    """(period, inclination, reason) of a statistically stationary cycle, or None.

    A motion whose sections do not converge to a fixed point but keep a stationary mean (a
    quasi-periodic VB or TB: a second frequency beats with the swing, as measured at Δ = 0.43,
    Ca = 1.07, λ = 9.39, where periods scatter by ±1% and extremes by ±0.015 rad cycle to cycle)
    is read from the means over the last :data:`STATIONARY_CYCLES` cycles, once they agree
    with those of the cycles before to :data:`STATIONARY_PERIOD_RTOL` and
    :data:`STATIONARY_ANGLE_TOL`. A VB also needs every extreme of the window to stay
    :data:`STATIONARY_ANGLE_TOL` away from ±π/2, and a mean swing above
    ``VB_AMPLITUDE_SIGMA`` times that tolerance (not a damped focus)."""
    w = STATIONARY_CYCLES
    ok, dp = sequence_stationary(rmap["periods"], STATIONARY_PERIOD_RTOL, relative=True)
    if not ok:
        return None
    period = float(np.mean(rmap["periods"][-w:]))
    spread = float(np.ptp(rmap["periods"][-w:]))
    if rmap["kind"] == "TB":
        return (period, (-0.5 * math.pi, 0.5 * math.pi),
                f"stationary over the last {2 * w} cycles: mean period {period:.4g} (spread "
                f"{spread:.2g}, halves differ by {dp:.2g})")
    ok_hi, d_hi = sequence_stationary(rmap["maxima"], STATIONARY_ANGLE_TOL)
    ok_lo, d_lo = sequence_stationary(rmap["minima"], STATIONARY_ANGLE_TOL)
    hi, lo = rmap["maxima"][-w:], rmap["minima"][-w:]
    swing = float(np.mean(np.subtract(hi, lo)))
    clear = (max(hi) < 0.5 * math.pi - STATIONARY_ANGLE_TOL
             and min(lo) > -0.5 * math.pi + STATIONARY_ANGLE_TOL)
    if not (ok_hi and ok_lo and clear and swing > VB_AMPLITUDE_SIGMA * STATIONARY_ANGLE_TOL):
        return None
    return (period, (float(np.mean(lo)), float(np.mean(hi))),
            f"stationary over the last {2 * w} cycles: mean period {period:.4g} (spread "
            f"{spread:.2g}), mean swing {swing:.3g} rad (extremes' halves differ by "
            f"{max(d_hi, d_lo):.2g})")


def _amplitudes(rmap):
    """Peak-to-peak swing of ψ in each VB cycle of a return map (empty for TB)."""
    return [hi - lo for hi, lo in zip(rmap["maxima"], rmap["minima"], strict=True)]


def decays_to_zero(amplitudes):
    """Whether a sequence of oscillation amplitudes decays geometrically to zero (a damped
    oscillation about a stable focus), and its extrapolated limit.

    The last four amplitudes must fall with ratios in (0, 1) that agree to ``DECAY_RATIO_SPREAD``
    (a linear decay, whatever its rate: near a Hopf bifurcation the ratio is close to 1), and
    their Aitken extrapolation must lie below ``DECAY_ZERO_FRACTION`` of the last amplitude (a
    limit cycle of finite amplitude extrapolates to that amplitude instead).

    Returns
    -------
    (bool, float)
    """
    a = np.asarray(amplitudes, dtype=float)
    if a.size < 4 or np.any(a[-4:] <= 0):
        return False, math.inf
    q = a[-3:] / a[-4:-1]
    if not (np.all(q < 1.0) and q.max() / q.min() < 1.0 + DECAY_RATIO_SPREAD):
        return False, math.inf
    d1, d2 = a[-2] - a[-3], a[-1] - a[-2]
    limit = float(a[-1] - d2 * d2 / (d2 - d1)) if d2 != d1 else float(a[-1])
    return abs(limit) < DECAY_ZERO_FRACTION * a[-1], limit


def _distance(c, c_ref, p):
    """‖c − c_ref‖ relative to the deformation of c_ref (degrees ≥ 1)."""
    _, body = _zodd_mask(p)
    return float(np.linalg.norm(c - c_ref) / max(np.linalg.norm(c_ref[body]), 1e-300))
