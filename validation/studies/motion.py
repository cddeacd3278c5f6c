"""The motion of a vesicle above the TT border: the reduced model, the full equations from the
same shape, and one rule that classifies both (TT, TB, VB).

:func:`reduced_start` integrates the reduced model (as :func:`reduced.dynamics.classify` does
for the phase diagram) and returns its classification and the state the full run starts from:
its attractor (the state at the end of the transient), or, where the reduced model blows up, its
own initial state, so that the full equations are run from the same shape the reduced model
diverges from. :func:`full_evolution_point` maps that state into the full shape's SH
coefficients (:func:`reduced_to_full`: ``f = ε²f0 + εf2 + ε²f4`` sampled and then put on the
manifold V = 4π/3, A = 4π + Δ by :func:`bim.linearisation.to_manifold`), runs :func:`bim.evolve` and
classifies the motion by the paper's criteria (:func:`classify_motion`, the same rule as
:func:`reduced.dynamics.classify`): TB when the in-plane direction of the maximum of f passes
through the gradient direction y (a jump of more than π/2 between samples of the direction, kept
in [−π/2, π/2)), VB when it oscillates about the flow direction (changes sign and turns back)
without passing, TT when it is steady.
"""

from __future__ import annotations

import math
import re
import time

import numpy as np

from reduced.units import kappa_from_ca
from validation.studies.shape import shape_tail

__all__ = ["ANGLE_STEADY_TOL", "inplane_max_direction", "classify_motion", "check_point",
           "reduced_to_full", "reduced_start", "full_evolution_point", "flow_of",
           "full_motion_point", "reduced_motion_point"]

#: the in-plane direction counts as steady (TT) when it moves by less than this (radians) over
#: the classification window
ANGLE_STEADY_TOL = 1e-3

_N_CIRCLE = 1440


# --------------------------------------------------------------------------- classification


def _circle(n=_N_CIRCLE):
    phi = np.linspace(-np.pi, np.pi, n, endpoint=False)
    return phi, np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], axis=1)


def inplane_max_direction(coeffs, degree=None, n=_N_CIRCLE) -> np.ndarray:
    """Direction (radians, in [−π/2, π/2)) of the maximum of f on the shear-plane circle.

    ``coeffs``: real SH coefficients of f (one shape (ncoef,), or a stack (k, ncoef)). The
    direction is taken modulo π (a long axis has no sign), as the reduced model's
    :func:`reduced.dynamics.inplane_axis_angle`.
    """
    from bim.sh import get_grid

    c = np.atleast_2d(np.asarray(coeffs, dtype=float))
    p = int(round(math.sqrt(c.shape[1]))) - 1 if degree is None else int(degree)
    if c.shape[1] != (p + 1) ** 2:
        raise ValueError(f"expected {(p + 1) ** 2} coefficients per shape, got {c.shape[1]}")
    phi, x = _circle(n)
    grid = get_grid(p)
    f = grid.evaluate(c.T, x)  # (n, k)
    psi = phi[np.argmax(f, axis=0)]
    psi = np.mod(psi + 0.5 * np.pi, np.pi) - 0.5 * np.pi
    return psi if np.ndim(coeffs) > 1 else float(psi[0])


def _extrema(psi):
    """Indices of the turning points of a sampled angle (local maxima and minima)."""
    d = np.sign(np.diff(psi))
    nz = np.flatnonzero(d != 0)
    if nz.size < 2:
        return np.empty(0, dtype=int)
    dd = d[nz]
    turn = np.flatnonzero(dd[1:] != dd[:-1])
    return nz[turn + 1]


def classify_motion(times, psi, t_skip=0.0, steady_tol=ANGLE_STEADY_TOL) -> dict:
    """The motion of a sampled in-plane direction ``psi(t)`` of the maximum of f.

    The paper's criteria (section "Discussion of TB/VB transition"; the rule of
    :func:`reduced.dynamics.classify`), on the samples with ``t >= t_skip``:

    - TB: the direction passes through the gradient direction y (±π/2): between two samples it
      jumps by more than π/2 (``psi`` is kept in [−π/2, π/2));
    - TT: it moves by less than ``steady_tol`` (radians) over the window;
    - VB: it oscillates about the flow direction: it changes sign and turns back (at least one
      maximum and one minimum) without passing through ±π/2;
    - "undecided": none of these in the window (e.g. a drift too slow for the window).

    Returns
    -------
    dict
        ``kind``, ``passes`` (times of the passes through ±π/2), ``angle_range`` [min, max]
        over the window, ``extrema`` (times and values of the turning points), ``half_swings``
        (``|Δpsi|`` between successive turning points: their trend shows a growing or a decaying
        oscillation), ``window`` [t0, t1], ``n_samples``.

    Raises
    ------
    ValueError
        Arrays of different lengths, fewer than 3 samples in the window, non-finite values.
    """
    t = np.asarray(times, dtype=float)
    a = np.asarray(psi, dtype=float)
    if t.ndim != 1 or a.shape != t.shape:
        raise ValueError(f"times and psi must be 1-d arrays of one length, got {t.shape} and "
                         f"{a.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(a))):
        raise ValueError("times and psi must be finite")
    if np.any(np.diff(t) <= 0):
        raise ValueError("times must be strictly increasing")
    w = t >= float(t_skip)
    if int(w.sum()) < 3:
        raise ValueError(f"fewer than 3 samples at t >= t_skip = {t_skip} (have {int(w.sum())})")
    t, a = t[w], a[w]
    jumps = np.flatnonzero(np.abs(np.diff(a)) > 0.5 * np.pi)
    passes = [float(0.5 * (t[j] + t[j + 1])) for j in jumps]
    ext = _extrema(a) if not jumps.size else np.empty(0, dtype=int)
    out = {"window": [float(t[0]), float(t[-1])], "n_samples": int(t.size),
           "angle_range": [float(a.min()), float(a.max())], "passes": passes,
           "extrema": [[float(t[i]), float(a[i])] for i in ext],
           "half_swings": [float(abs(a[j] - a[i])) for i, j in zip(ext[:-1], ext[1:],
                                                                    strict=True)]}
    if jumps.size:
        out["kind"] = "TB"
    elif float(a.max() - a.min()) < steady_tol:
        out["kind"] = "TT"
    elif a.min() < 0.0 < a.max() and np.any(a[ext] > 0) and np.any(a[ext] < 0):
        out["kind"] = "VB"
    else:
        out["kind"] = "undecided"
    return out


# --------------------------------------------------------------------------- tasks


def check_point(delta, ca, lam):
    """``(delta, ca, lam)`` as floats: finite, Δ > 0, Ca > 0, λ >= 0 (a ValueError names the
    input otherwise)."""
    vals = {"delta": delta, "ca": ca, "lam": lam}
    out = {}
    for name, v in vals.items():
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
            raise ValueError(f"{name} must be a real number, got {v!r}")
        v = float(v)
        if not math.isfinite(v):
            raise ValueError(f"{name} must be finite, got {v!r}")
        out[name] = v
    if out["delta"] <= 0:
        raise ValueError(f"delta (excess area) must be > 0, got {delta!r}")
    if out["ca"] <= 0:
        raise ValueError(f"ca (capillary number) must be > 0, got {ca!r}")
    if out["lam"] < 0:
        raise ValueError(f"lam (viscosity contrast) must be >= 0, got {lam!r}")
    return out["delta"], out["ca"], out["lam"]


def reduced_to_full(delta, c, degree):
    """The reduced state ``c`` (14,) as the full shape's SH coefficients at ``degree``.

    ``f = ε²f0 + εf2 + ε²f4`` (:meth:`reduced.model.ReducedModel.shape`; f0 from the volume)
    is sampled and truncated at ``degree``, then brought onto V = 4π/3, A = 4π + Δ
    (:func:`bim.linearisation.to_manifold`: the reduced shape's area differs from 4π + Δ at O(ε⁴)).
    Returns the coefficients ((degree + 1)²,).
    """
    import bim
    from bim.linearisation import to_manifold
    from reduced.model import ReducedModel

    c = np.asarray(c, dtype=float)
    if c.shape != (14,) or not np.all(np.isfinite(c)):
        raise ValueError(f"c must be a finite reduced state of 14 numbers, got shape {c.shape}")
    m = ReducedModel(float(delta), lam=1.0, ca=1.0)  # shape() depends on Δ only
    s = bim.Surface.from_function(lambda x: m.shape(c, x), int(degree))
    return to_manifold(s.coeffs, int(degree), float(delta))


def reduced_start(delta, ca, lam, t_transient=300.0, t_window=150.0, t_follow=60.0,
                  dt_out=0.2) -> dict:
    """The reduced model at (Δ, Ca, λ): its motion and the state a full run starts from.

    The motion is :func:`reduced.dynamics.classify` from its default initial state (the
    phase diagram's rule: transient ``t_transient``, window ``t_window``). The start is the
    state at ``t_transient`` (its attractor), or the initial state itself where the reduced
    model blows up (``start = "initial"``). From the start the reduced model is followed for
    ``t_follow`` (its in-plane direction every ``dt_out``, until a blow-up), for the plot
    beside the full run.

    Returns
    -------
    dict
        ``kind``, ``status``, ``message`` (classify's), ``start`` ("attractor" or
        "initial"), ``c0`` (14 floats), ``follow`` {``times``, ``psi``, ``status``,
        ``message``, ``classification`` (:func:`classify_motion` of the reduced direction)},
        the inputs and ``seconds``.
    """
    from reduced.dynamics import classify, initial_state, inplane_axis_angle, integrate
    from reduced.model import ReducedModel

    delta, ca, lam = check_point(delta, ca, lam)
    t0 = time.perf_counter()
    m = ReducedModel(delta, lam=lam, ca=ca)
    cl = classify(m, t_transient=float(t_transient), t_window=float(t_window))
    c_init = initial_state(m)
    if cl["status"] == "ok":
        tr = integrate(m, c_init, float(t_transient), t_eval=[float(t_transient)], rtol=1e-7,
                       atol=1e-9)
        c0, start = tr.c[-1], "attractor"
    else:
        c0, start = c_init, "initial"
    n = int(round(float(t_follow) / float(dt_out)))
    times = np.linspace(0.0, n * float(dt_out), n + 1)
    fol = integrate(m, c0, float(times[-1]), t_eval=times, rtol=1e-7, atol=1e-9)
    follow = {"status": fol.status, "message": fol.message}
    if fol.ok:
        psi = inplane_axis_angle(m, fol.c)
        follow.update(times=times.tolist(), psi=psi.tolist(),
                      classification=classify_motion(times, psi))
    else:  # a blow-up returns no samples: follow again up to just before it
        follow.update(times=[], psi=[], classification=None)
        hit = re.search(r"at t=([0-9.eE+-]+)", fol.message)
        if fol.status == "blowup" and hit:
            tb = times[times < float(hit.group(1)) - float(dt_out)]
            if tb.size >= 3:
                again = integrate(m, c0, float(tb[-1]), t_eval=tb, rtol=1e-7, atol=1e-9)
                if again.ok:
                    follow.update(times=tb.tolist(),
                                  psi=inplane_axis_angle(m, again.c).tolist(),
                                  t_blowup=float(hit.group(1)))
    return {"delta": delta, "ca": ca, "lam": lam, "kind": cl["kind"], "status": cl["status"],
            "message": cl["message"], "angle_range": list(cl["angle_range"]),
            "start": start, "c0": [float(v) for v in c0], "follow": follow,
            "seconds": time.perf_counter() - t0}


def full_evolution_point(delta, ca, lam, c0, degree=8, t_end=60.0, dt_out=0.2, t_skip=20.0,
                         rtol=1e-3) -> dict:
    """Full time evolution (:func:`bim.evolve`, free tension, simple shear, κ = 1/Ca) from the
    reduced state ``c0`` (mapped by :func:`reduced_to_full`), classified by
    :func:`classify_motion` on ``t >= t_skip``.

    A run that ends early (:class:`bim.EvolutionError`: the shape stops being a resolved radial
    graph, or a step fails) is a result: ``status = "EvolutionError"``, ``error`` its message,
    and the outputs reached are classified if the window holds them.

    Returns
    -------
    dict
        ``kind``, ``classification``, ``status`` ("ok" or "EvolutionError"), ``error``,
        ``times``, ``psi`` (direction of the maximum of f), ``inclination`` (volume's long
        axis), ``f2``, ``f4``, ``tension_mean``, ``spectral_tail``, ``max_area_drift``,
        ``max_volume_drift``, ``t_reached``, ``steps``, ``rejected``, ``rhs_calls``,
        ``seconds``, ``seconds_per_unit``, ``start_tail``, the inputs.
    """
    import bim

    delta, ca, lam = check_point(delta, ca, lam)
    degree, t_end, dt_out = int(degree), float(t_end), float(dt_out)
    if degree < 4:
        raise ValueError(f"degree must be >= 4 (the reduced shape has degree 4), got {degree}")
    if not (t_end > 0 and dt_out > 0 and dt_out <= t_end):
        raise ValueError(f"need 0 < dt_out <= t_end, got dt_out = {dt_out}, t_end = {t_end}")
    t0 = time.perf_counter()
    coeffs = reduced_to_full(delta, c0, degree)
    surf = bim.Surface(coeffs, degree)
    n = int(round(t_end / dt_out))
    t_out = np.linspace(dt_out, t_end, n)[:-1]
    status, error = "ok", None
    try:
        traj = bim.evolve(surf, lam, kappa_from_ca(ca), bim.SHEAR, t_end, rtol=float(rtol),
                          t_out=t_out)
    except bim.EvolutionError as exc:
        status, error, traj = "EvolutionError", str(exc), exc.trajectory
    times = np.asarray(traj.times, dtype=float)
    psi = (inplane_max_direction(traj.coeffs, degree) if times.size else np.empty(0))
    try:
        cls = classify_motion(times, psi, t_skip=t_skip)
    except ValueError as exc:  # too few outputs in the window (an early end)
        cls = {"kind": "undecided", "reason": str(exc)}
    t_reached = float(times[-1]) if times.size else 0.0

    def last(a):
        return int(a[-1]) if len(a) else 0

    def amax(a):
        return float(np.abs(a).max()) if len(a) else None
    secs = time.perf_counter() - t0
    return {"delta": delta, "ca": ca, "lam": lam, "degree": degree, "t_end": t_end,
            "dt_out": dt_out, "t_skip": float(t_skip), "rtol": float(rtol),
            "kind": cls["kind"], "classification": cls, "status": status, "error": error,
            "times": times.tolist(), "psi": psi.tolist(),
            "inclination": np.asarray(traj.inclination).tolist(),
            "f2": np.asarray(traj.f2).tolist(), "f4": np.asarray(traj.f4).tolist(),
            "tension_mean": np.asarray(traj.tension_mean).tolist(),
            "spectral_tail": np.asarray(traj.spectral_tail).tolist(),
            "max_area_drift": amax(traj.area_drift),
            "max_volume_drift": amax(traj.volume_drift),
            "t_reached": t_reached, "steps": last(traj.steps),
            "rejected": last(traj.rejected), "rhs_calls": last(traj.rhs_calls),
            "start_tail": shape_tail(surf), "seconds": secs,
            "seconds_per_unit": secs / t_reached if t_reached > 0 else None}


# --------------------------------------------------------------------------- bim.motion tasks


def flow_of(omega_ratio=None):
    """The imposed flow of a motion task: simple shear (``omega_ratio`` None; rate 1, κ = 1/Ca),
    or the planar flow ``s0 = 1, ω0 = omega_ratio`` (κ = 1/Ca with Ca built on s0,
    docs/conventions.md §15). The same gradient goes to ``bim`` and to ``reduced``."""
    import bim

    if omega_ratio is None:
        return np.array(bim.SHEAR)
    return bim.planar_flow(1.0, float(omega_ratio))


def full_motion_point(delta, ca, lam, degree=8, omega_ratio=None, t_max=600.0,
                      rtol=1e-3) -> dict:
    """:func:`bim.motion` at (Δ, Ca, λ) from its default start, as plain data.

    Returns
    -------
    dict
        ``kind``, ``period``, ``inclination`` [min, max], ``converged``, ``reason``,
        ``out_of_plane``, ``out_of_plane_growth``, ``out_of_plane_stable``, ``t_end``,
        ``shape_tail`` (:func:`validation.studies.shape.shape_tail` of the last shape),
        ``timings``, the inputs and ``seconds``.
    """
    import bim

    delta, ca, lam = check_point(delta, ca, lam)
    t0 = time.perf_counter()
    m = bim.motion(delta, lam, kappa_from_ca(ca), int(degree), flow=flow_of(omega_ratio),
                   t_max=float(t_max), rtol=float(rtol))
    out = m.as_dict()
    out.update(delta=delta, ca=ca, lam=lam, degree=int(degree), omega_ratio=omega_ratio,
               t_max=float(t_max), shape_tail=shape_tail(m.trajectory.surfaces[-1]),
               seconds=time.perf_counter() - t0)
    return out


def reduced_motion_point(delta, ca, lam, omega_ratio=None, area_f4=False, t_transient=400.0,
                         t_window=200.0, dt_out=0.1) -> dict:
    """The reduced model's attractor at (Δ, Ca, λ) from its default start
    (:func:`reduced.dynamics.initial_state`), read by the same return map as the full
    equations' (:func:`bim.motion.return_map` on the in-plane direction of the maximum of f
    over the window after ``t_transient``). TT when the state is steady
    (:func:`reduced.dynamics.classify`'s rule); a blow-up of the model is its own kind.

    Returns
    -------
    dict
        ``kind`` ("TT", "VB", "TB", "blowup", ...), ``period``, ``inclination`` [min, max],
        ``area_f4``, the inputs and ``seconds``.
    """
    from bim.motion import return_map
    from reduced.dynamics import STEADY_TOL, initial_state, inplane_axis_angle, integrate
    from reduced.model import ReducedModel

    delta, ca, lam = check_point(delta, ca, lam)
    t0 = time.perf_counter()
    m = ReducedModel(delta, lam=lam, ca=ca, flow=flow_of(omega_ratio), area_f4=bool(area_f4))
    t_end = float(t_transient) + float(t_window)
    n = int(round(float(t_window) / float(dt_out)))
    t_eval = np.linspace(float(t_transient), t_end, n + 1)
    tr = integrate(m, initial_state(m), t_end, t_eval=t_eval, rtol=1e-7, atol=1e-9)
    out = {"delta": delta, "ca": ca, "lam": lam, "omega_ratio": omega_ratio,
           "area_f4": bool(area_f4), "kind": tr.status, "period": None, "inclination": None,
           "message": tr.message}
    if tr.ok:
        psi = inplane_axis_angle(m, tr.c)
        if float(np.abs(tr.c - tr.c[-1]).max()) < STEADY_TOL:
            out.update(kind="TT", inclination=[float(psi[-1])] * 2)
        else:
            rmap = return_map(tr.t, psi)
            out["kind"] = rmap["kind"] if rmap["kind"] != "none" else "undetermined"
            if rmap["periods"]:
                out["period"] = float(rmap["periods"][-1])
            out["inclination"] = ([-0.5 * math.pi, 0.5 * math.pi] if rmap["kind"] == "TB" else
                                  [float(psi.min()), float(psi.max())])
    out["seconds"] = time.perf_counter() - t0
    return out
