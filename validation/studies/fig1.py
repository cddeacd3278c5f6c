"""Fig. 1 at Δ = 0.43 from the full equations beside the reduced model (issue 9 c).

Two parts, each a set of independent tasks (module-level functions of plain data returning
plain data, with a ``sweep_deps`` attribute, so :class:`validation.engine.sweep.Sweeper` runs and stores
them unchanged):

Border. The full equations' TT border λ_c(Ca) at each Ca of :data:`FIG1_STUDY` is one
:func:`validation.studies.full.full_lambda_c_kappa` task per degree (κ̄ = ε/Ca, ε = √Δ; the march
runs at p = 6 and the location at p). Each point records its kind (fold/Hopf), its location
error, the shape tail of the state below λ_c (:func:`validation.studies.full.shape_tail`, against
:data:`validation.studies.full.TAIL_TOL`) and a degree error (the same point at a second degree). The
border monitors the TT block (symmetry class 0, the in-plane inversion-even modes) like
``QUICK_STUDY``; :func:`block_check` computes the spectrum of all four classes at a state just
below λ_c, so that a class that goes unstable first would be seen. The reduced border is
:func:`validation.tasks.phase_border` (``reduced.stability``).

Motion above the border. :func:`reduced_start` integrates the reduced model (as
:func:`reduced.dynamics.classify` does for the phase diagram) and returns its classification
and the state the full run starts from: its attractor (the state at the end of the
transient), or, where the reduced model blows up, its own initial state, so that the full
equations are run from the same shape the reduced model diverges from. :func:`full_evolution_point`
maps that state into the full shape's SH coefficients (:func:`reduced_to_full`: ``f = ε²f0 +
εf2 + ε²f4`` sampled and then put on the manifold V = 4π/3, A = 4π + Δ by
:func:`bim.steady.to_manifold`), runs :func:`bim.evolve` and classifies the motion by the
paper's criteria (:func:`classify_motion`, the same rule as :func:`reduced.dynamics.classify`):
TB when the in-plane direction of the maximum of f passes through the gradient direction y
(a jump of more than π/2 between samples of the direction, kept in [−π/2, π/2)), VB when it
oscillates about the flow direction (changes sign and turns back) without passing, TT when it
is steady.
"""

from __future__ import annotations

import math
import re
import time

import numpy as np

__all__ = ["DELTA", "FIG1_STUDY", "QUICK_FIG1", "ANGLE_STEADY_TOL", "inplane_max_direction",
           "classify_motion", "reduced_to_full", "reduced_start", "full_evolution_point",
           "block_check", "border_inputs", "border_study", "evolution_study", "run_fig1",
           "fig1_markdown", "plot_fig1"]

#: the paper's Fig. 1
DELTA = 0.43
#: the in-plane direction counts as steady (TT) when it moves by less than this (radians) over
#: the classification window
ANGLE_STEADY_TOL = 1e-3
_N_CIRCLE = 1440
_FULL_DEPS = ("bim", "reduced", "validation.studies.fig1")
_REDUCED_DEPS = ("reduced", "validation.studies.fig1")

#: the study of scripts/full_fig1.py. Border: 7 log-spaced Ca from 0.1 to 100 at p = 10 (the
#: degree error from p = 8), from λ = 4 (TT stable there at every Ca: the reduced border is
#: above 7.9), the TT block monitored; the reduced border also on a finer Ca grid for its curve.
#: Block check (all four classes) at Ca = 0.1 (a fold) and 100 (a Hopf). Motion: points above
#: the border where the reduced model says VB (Ca = 1, λ = 9.6; Ca = 30, λ = 8.3), TB (Ca = 1,
#: λ = 12) and blow-up (Ca = 30, λ = 12: Z0 diverges at t = 41 from its initial state), evolved
#: at p = 8 for 60 strain units, classified on t >= 20.
FIG1_STUDY = {
    "delta": DELTA,
    "cas": tuple(float(c) for c in np.geomspace(0.1, 100.0, 7)),
    "degree": 10, "check_degree": 8, "lam_start": 4.0, "classes": (0,), "rtol": 1e-4,
    "reduced_cas": tuple(float(c) for c in np.geomspace(0.1, 100.0, 19)),
    "block_check_cas": (0.1, 100.0), "block_check_fraction": 0.99,
    "block_check_degree": 8,
    "points": ({"ca": 1.0, "lam": 9.6}, {"ca": 30.0, "lam": 8.3}, {"ca": 1.0, "lam": 12.0},
               {"ca": 30.0, "lam": 12.0}),
    "evolve_degree": 8, "t_end": 60.0, "dt_out": 0.2, "t_skip": 20.0, "rtol_evolve": 1e-3,
    "t_transient": 300.0, "t_window": 150.0,
}
#: a short version for smoke runs (two Ca, one point, a few strain units)
QUICK_FIG1 = dict(FIG1_STUDY, cas=(1.0, 100.0), reduced_cas=(1.0, 100.0), degree=6,
                  check_degree=6, block_check_cas=(), points=({"ca": 1.0, "lam": 12.0},),
                  evolve_degree=6, t_end=4.0, t_skip=0.0)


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
        (|Δpsi| between successive turning points: their trend shows a growing or a decaying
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


def _check_point(delta, ca, lam):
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
    (:func:`bim.steady.to_manifold`: the reduced shape's area differs from 4π + Δ at O(ε⁴)).
    Returns the coefficients ((degree + 1)²,).
    """
    import bim
    from bim.steady import to_manifold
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

    delta, ca, lam = _check_point(delta, ca, lam)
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

    delta, ca, lam = _check_point(delta, ca, lam)
    degree, t_end, dt_out = int(degree), float(t_end), float(dt_out)
    if degree < 4:
        raise ValueError(f"degree must be >= 4 (the reduced shape has degree 4), got {degree}")
    if not (t_end > 0 and dt_out > 0 and dt_out <= t_end):
        raise ValueError(f"need 0 < dt_out <= t_end, got dt_out = {dt_out}, t_end = {t_end}")
    t0 = time.perf_counter()
    coeffs = reduced_to_full(delta, c0, degree)
    surf = bim.Surface(coeffs, degree)
    from validation.studies.full import shape_tail

    n = int(round(t_end / dt_out))
    t_out = np.linspace(dt_out, t_end, n)[:-1]
    status, error = "ok", None
    try:
        traj = bim.evolve(surf, lam, 1.0 / ca, bim.SHEAR, t_end, rtol=float(rtol), t_out=t_out)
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


def block_check(delta, ca, lam, degree=8, lam_start=4.0, n_steps=6) -> dict:
    """The spectrum of the TT state at (Δ, λ, Ca) in all four symmetry classes.

    Run at a λ just below the border found in class 0: if another class has a leading
    eigenvalue with Re σ > 0 there, the class-0 border is not the TT border. The state is
    reached along the branch as :func:`bim.critical_lambda` reaches it: from ``lam_start``
    in ``n_steps`` geometric steps, each TT solve started from the previous state. A branch
    that cannot be followed is a result (``failure``), not an exception.

    Returns
    -------
    dict
        ``leading`` {class: [re, im]}, ``leading_class``, ``neutral`` (translation
        eigenvalues, [re, im] pairs), ``tail``, ``inclination``, the inputs, ``seconds``
        (or ``failure`` and ``seconds``).
    """
    import bim

    delta, ca, lam = _check_point(delta, ca, lam)
    from validation.studies.full import shape_tail

    t0 = time.perf_counter()
    lams = float(lam_start) * (lam / float(lam_start)) ** (np.arange(1, int(n_steps) + 1)
                                                          / int(n_steps))
    try:
        tt = bim.tank_treading(delta, float(lam_start), 1.0 / ca, int(degree))
        for lm in lams:
            tt = bim.tank_treading(delta, float(lm), 1.0 / ca, int(degree),
                                   guess=tt.surface.coeffs)
    except (RuntimeError, ValueError) as exc:
        return {"delta": delta, "ca": ca, "lam": lam, "degree": int(degree),
                "failure": f"{type(exc).__name__}: {exc}", "seconds": time.perf_counter() - t0}
    sp = bim.spectrum(tt)
    lead = {}
    for b in sorted(set(int(x) for x in sp.blocks)):
        ev = sp.eigenvalues[sp.blocks == b]
        lead[str(b)] = [float(np.real(ev[0])), float(np.imag(ev[0]))]
    return {"delta": delta, "ca": ca, "lam": lam, "degree": int(degree), "leading": lead,
            "leading_class": sp.leading_block,
            "neutral": [[float(np.real(v)), float(np.imag(v))] for v in sp.neutral],
            "tail": shape_tail(tt.surface), "inclination": float(tt.inclination),
            "seconds": time.perf_counter() - t0}


reduced_start.sweep_deps = _REDUCED_DEPS
full_evolution_point.sweep_deps = block_check.sweep_deps = _FULL_DEPS


# --------------------------------------------------------------------------- studies


def _map(sweeper, fn, inputs, desc):
    if sweeper is None:
        return [fn(**kw) for kw in inputs]
    return sweeper.map(fn, inputs, desc=desc)


def border_inputs(settings=None) -> list:
    """The inputs of the full border's :func:`validation.studies.full.full_lambda_c_kappa` tasks:
    every Ca at ``degree``, then every Ca at ``check_degree``."""
    st = dict(FIG1_STUDY if settings is None else settings)
    delta, eps = float(st["delta"]), math.sqrt(float(st["delta"]))
    degrees = [int(st["degree"])] + ([int(st["check_degree"])]
                                     if int(st["check_degree"]) != int(st["degree"]) else [])
    return [{"delta": delta, "kappa_bar": eps / float(ca), "degree": p,
             "lam_start": float(st["lam_start"]), "classes": [int(c) for c in st["classes"]],
             "rtol": float(st["rtol"]), "check": False, "record_failure": True}
            for p in degrees for ca in st["cas"]]


def border_study(sweeper=None, settings=None, lambda_c_results=None) -> dict:
    """The full border (at ``degree`` and ``check_degree``) and the reduced one at each Ca;
    the reduced border on ``reduced_cas`` too; :func:`block_check` at ``block_check_cas``.

    Returns
    -------
    dict with ``rows`` (per Ca: ``full`` (at ``degree``), ``check`` (at ``check_degree``),
    ``reduced``, ``degree_error``, ``full_minus_reduced``), ``reduced_curve``,
    ``block_checks``, ``seconds``. ``lambda_c_results``: the full λ_c tasks' results, given
    (in the order of :func:`border_inputs`) instead of computed (e.g. read from a store
    written by an earlier code version).
    """
    from validation.studies.full import TAIL_TOL, full_lambda_c_kappa
    from validation.tasks import phase_border

    st = dict(FIG1_STUDY if settings is None else settings)
    t0 = time.perf_counter()
    delta, eps = float(st["delta"]), math.sqrt(float(st["delta"]))
    cas = [float(c) for c in st["cas"]]
    degrees = [int(st["degree"])] + ([int(st["check_degree"])]
                                     if int(st["check_degree"]) != int(st["degree"]) else [])

    inputs = border_inputs(st)
    res = (_map(sweeper, full_lambda_c_kappa, inputs, f"full border delta={delta:g}")
           if lambda_c_results is None else list(lambda_c_results))
    if len(res) != len(inputs):
        raise ValueError(f"{len(res)} lambda_c results given for {len(inputs)} tasks")
    by = {(r["degree"], round(eps / r["kappa_bar"], 12)): r for r in res}
    rcas = sorted(set(cas) | {float(c) for c in st["reduced_cas"]})
    red = _map(sweeper, phase_border, [{"delta": delta, "ca": c} for c in rcas],
               f"reduced border delta={delta:g}")
    red_by = {round(r["ca"], 12): r for r in red}
    rows = []
    for ca in cas:
        f = by[(degrees[0], round(ca, 12))]
        g = by.get((degrees[-1], round(ca, 12))) if len(degrees) > 1 else None
        r = red_by[round(ca, 12)]
        derr = (abs(f["lambda_c"] - g["lambda_c"]) if g is not None and
                f.get("lambda_c") is not None and g.get("lambda_c") is not None else None)
        gap = (f["lambda_c"] - r["lambda_c"] if f.get("lambda_c") is not None and
               r["lambda_c"] is not None else None)
        rows.append({"ca": ca, "kappa_bar": eps / ca, "full": f, "check": g, "reduced": r,
                     "degree_error": derr, "full_minus_reduced": gap,
                     "resolved": (f.get("tail") is not None and f["tail"] <= TAIL_TOL)})
    checks = []
    if st.get("block_check_cas"):
        want = []
        for ca in st["block_check_cas"]:
            row = next((r for r in rows if abs(r["ca"] - float(ca)) < 1e-9 * float(ca)), None)
            if row is None or row["full"].get("lambda_c") is None:
                continue
            lam = round(float(st["block_check_fraction"]) * row["full"]["lambda_c"], 6)
            want.append({"delta": delta, "ca": float(ca), "lam": lam,
                         "degree": int(st["block_check_degree"])})
        checks = _map(sweeper, block_check, want, "block check")
    return {"delta": delta, "degrees": degrees, "tail_tol": TAIL_TOL, "rows": rows,
            "reduced_curve": red, "block_checks": checks, "seconds": time.perf_counter() - t0}


def evolution_study(sweeper=None, settings=None) -> dict:
    """At each point of ``points``: :func:`reduced_start`, then :func:`full_evolution_point`
    from its start state. Returns ``{"points": [{"reduced", "full"}, ...], "seconds"}``."""
    st = dict(FIG1_STUDY if settings is None else settings)
    t0 = time.perf_counter()
    delta = float(st["delta"])
    pts = [(float(p["ca"]), float(p["lam"])) for p in st["points"]]
    red = _map(sweeper, reduced_start,
               [{"delta": delta, "ca": ca, "lam": lam, "t_transient": float(st["t_transient"]),
                 "t_window": float(st["t_window"]), "t_follow": float(st["t_end"]),
                 "dt_out": float(st["dt_out"])} for ca, lam in pts], "reduced starts")
    full = _map(sweeper, full_evolution_point,
                [{"delta": delta, "ca": ca, "lam": lam, "c0": r["c0"],
                  "degree": int(st["evolve_degree"]), "t_end": float(st["t_end"]),
                  "dt_out": float(st["dt_out"]), "t_skip": float(st["t_skip"]),
                  "rtol": float(st["rtol_evolve"])} for (ca, lam), r in zip(pts, red,
                                                                           strict=True)],
                "full evolution")
    return {"points": [{"ca": ca, "lam": lam, "reduced": r, "full": f}
                       for (ca, lam), r, f in zip(pts, red, full, strict=True)],
            "seconds": time.perf_counter() - t0}


def run_fig1(sweeper=None, settings=None, out=None, progress_log=None,
             lambda_c_results=None) -> dict:
    """The whole study (:func:`border_study`, :func:`evolution_study`) with ``settings``
    (default :data:`FIG1_STUDY`); with ``out``, writes ``full_fig1.md`` and ``full_fig1.png``
    there. Returns the result (plain data)."""
    import os

    st = dict(FIG1_STUDY if settings is None else settings)
    say = progress_log or (lambda msg: None)
    t0 = time.perf_counter()
    say(f"full equations: TT border at Delta = {st['delta']}, Ca = "
        f"{[round(c, 4) for c in st['cas']]}, p = {st['degree']} and {st['check_degree']}")
    border = border_study(sweeper, st, lambda_c_results)
    say(f"full equations: evolution at {len(st['points'])} points, p = {st['evolve_degree']}")
    evo = evolution_study(sweeper, st)
    result = {"settings": {k: (list(v) if isinstance(v, tuple) else v) for k, v in st.items()},
              "border": border, "evolution": evo, "seconds": time.perf_counter() - t0}
    if out:
        os.makedirs(out, exist_ok=True)
        with open(os.path.join(out, "full_fig1.md"), "w") as fh:
            fh.write(fig1_markdown(result))
        plot_fig1(os.path.join(out, "full_fig1.png"), result)
    return result


# --------------------------------------------------------------------------- output


def _fmt(v, spec=".4f"):
    return "—" if v is None else format(v, spec)


def fig1_markdown(result) -> str:
    """The border table and the evolution table of a :func:`run_fig1` result (Markdown)."""
    b, e = result["border"], result["evolution"]
    p, q = b["degrees"][0], (b["degrees"][1] if len(b["degrees"]) > 1 else None)
    lines = [f"# Fig. 1 at Δ = {b['delta']:g}: full equations beside the reduced model", "",
             f"TT border λ_c(Ca), full equations at p = {p}"
             + (f" (degree error: |λ_c(p={p}) − λ_c(p={q})|)" if q else "")
             + f"; tail: fraction of the TT shape's L2 norm in its two top degrees at λ_c "
               f"(resolved when ≤ {b['tail_tol']:.0e}).", "",
             f"| Ca | full λ_c (p={p}) | kind | location error | degree error | tail | "
             + (f"λ_c (p={q}) | tail (p={q}) | " if q else "")
             + "reduced λ_c | kind | full − reduced | seconds |",
             "|---|---|---|---|---|---|" + ("---|---|" if q else "") + "---|---|---|---|"]
    for r in b["rows"]:
        f, g, rd = r["full"], r["check"], r["reduced"]
        if f.get("lambda_c") is None:
            lines.append(f"| {r['ca']:.4g} | not found: {f.get('failure')} |")
            continue
        secs = f["seconds"] + (g["seconds"] if g else 0.0)
        lines.append(
            f"| {r['ca']:.4g} | {f['lambda_c']:.4f} | {f['kind']} | "
            f"{f['error_estimate']:.1e} | {_fmt(r['degree_error'], '.1e')} | {f['tail']:.1e} | "
            + (f"{_fmt(g.get('lambda_c'), '.4f')} | {_fmt(g.get('tail'), '.1e')} | " if q
               else "")
            + f"{_fmt(rd['lambda_c'])} | {rd['kind']} | {_fmt(r['full_minus_reduced'], '+.4f')}"
              f" | {secs:.0f} |")
    if b["block_checks"]:
        lines += ["", "Spectrum in all four symmetry classes at λ just below the class-0 "
                  "border (leading eigenvalue of each class, Re + i Im):", "",
                  "| Ca | λ | p | class 0 | class 1 | class 2 | class 3 | leading class | "
                  "seconds |", "|---|---|---|---|---|---|---|---|---|"]
        for c in b["block_checks"]:
            if c.get("failure"):
                lines.append(f"| {c['ca']:.4g} | {c['lam']:.4f} | {c['degree']} | not computed: "
                             f"{c['failure']} |")
                continue
            cells = []
            for k in ("0", "1", "2", "3"):
                v = c["leading"].get(k)
                cells.append("—" if v is None else f"{v[0]:+.2e} {v[1]:+.3f}i")
            lines.append(f"| {c['ca']:.4g} | {c['lam']:.4f} | {c['degree']} | "
                         + " | ".join(cells) + f" | {c['leading_class']} | {c['seconds']:.0f} |")
    lines += ["", "Motion above the border: full time evolution (free tension, shear) from the "
              "reduced model's state, classified by the in-plane direction ψ of the maximum of "
              "f (TB: passes through ±π/2; VB: oscillates about 0).", "",
              "| Ca | λ | reduced | full | start | p | run (strain units) | window | ψ range "
              "(full) | passes (full) | half-swings: first, last (n) | status | steps / RHS | "
              "seconds | s / unit |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for pt in e["points"]:
        r, f = pt["reduced"], pt["full"]
        cl = f["classification"]
        rng = cl.get("angle_range")
        sw = cl.get("half_swings") or []
        win = cl.get("window")
        lines.append(
            f"| {pt['ca']:g} | {pt['lam']:g} | {r['kind']} | {f['kind']} | {r['start']} | "
            f"{f['degree']} | {f['t_reached']:g} of {f['t_end']:g} | "
            + (f"{win[0]:g}–{win[1]:g}" if win else "—") + " | "
            + (f"{rng[0]:+.3f} … {rng[1]:+.3f}" if rng else "—") + " | "
            + f"{len(cl.get('passes', []))} | "
            + (f"{sw[0]:.3f}, {sw[-1]:.3f} ({len(sw)})" if sw else "—") + " | "
            + (f["status"] if f["error"] is None else f"{f['status']}: {f['error']}")
            + f" | {f['steps']} / {f['rhs_calls']} | {f['seconds']:.0f} | "
              f"{_fmt(f['seconds_per_unit'], '.2f')} |")
    lines += ["", "Reduced model at the same points (phase-diagram rule, and followed from the "
              "start state over the same time):", "",
              "| Ca | λ | reduced kind | message | followed: kind | followed: status |",
              "|---|---|---|---|---|---|"]
    for pt in e["points"]:
        r = pt["reduced"]
        fo = r["follow"]
        fk = fo["classification"]["kind"] if fo.get("classification") else "—"
        lines.append(f"| {pt['ca']:g} | {pt['lam']:g} | {r['kind']} | {r['message'] or '—'} | "
                     f"{fk} | {fo['status']}{(': ' + fo['message']) if fo['message'] else ''} |")
    lines.append("")
    return "\n".join(lines)


_MARK = {"TB": "^", "VB": "s", "TT": "o", "undecided": "x"}


def plot_fig1(path, result):
    """Left: full and reduced borders in the (Ca, λ) plane (log Ca), the evolution points
    marked by the full classification (filled) and the reduced one (open, offset). Right: ψ(t)
    of each full run (solid) and the reduced model from the same start (dashed)."""
    from validation.studies.full import _pyplot

    plt = _pyplot()
    b, e = result["border"], result["evolution"]
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.8))
    ax = axes[0]
    rc = sorted((r for r in b["reduced_curve"] if r["lambda_c"] is not None),
                key=lambda r: r["ca"])
    ax.plot([r["ca"] for r in rc], [r["lambda_c"] for r in rc], "k-", lw=1.2,
            label="reduced model: TT border")
    ok = [r for r in b["rows"] if r["full"].get("lambda_c") is not None]
    err = [max(r["degree_error"] or 0.0, r["full"]["error_estimate"]) for r in ok]
    ax.errorbar([r["ca"] for r in ok], [r["full"]["lambda_c"] for r in ok], yerr=err,
                fmt="C0o-", ms=5, capsize=3,
                label=f"full equations: TT border (p = {b['degrees'][0]})")
    for r in ok:
        ax.annotate(r["full"]["kind"], (r["ca"], r["full"]["lambda_c"]), fontsize=6,
                    textcoords="offset points", xytext=(3, -9), color="C0")
    colors = {"TB": "C3", "VB": "C2", "TT": "C0", "undecided": "C7"}
    seen = set()
    for pt in e["points"]:
        fk, rk = pt["full"]["kind"], pt["reduced"]["kind"]
        lab = f"full: {fk}" if ("f", fk) not in seen else None
        seen.add(("f", fk))
        ax.plot(pt["ca"], pt["lam"], _MARK.get(fk, "x"), color=colors.get(fk, "C7"), ms=9,
                label=lab)
        rlab = f"reduced: {rk}" if ("r", rk) not in seen else None
        seen.add(("r", rk))
        ax.plot(pt["ca"] * 1.25, pt["lam"], _MARK.get(rk, "*"), mfc="none",
                color=colors.get(rk, "C4"), ms=9, label=rlab)
    ax.set_xscale("log")
    ax.set_xlabel("Ca")
    ax.set_ylabel(r"$\lambda$")
    ax.set_title(f"Fig. 1 at $\\Delta$ = {b['delta']:g}: full equations and reduced model")
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3)
    ax = axes[1]
    for i, pt in enumerate(e["points"]):
        f, fo = pt["full"], pt["reduced"]["follow"]
        ax.plot(f["times"], f["psi"], f"C{i}-", lw=1,
                label=f"Ca={pt['ca']:g}, λ={pt['lam']:g}: full {f['kind']}")
        if fo["times"]:
            ax.plot(fo["times"], fo["psi"], f"C{i}--", lw=0.7)
    ax.set_xlabel("t (strain units)")
    ax.set_ylabel(r"$\psi$: direction of max f in the shear plane (rad)")
    ax.set_title("full (solid), reduced from the same start (dashed)")
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
