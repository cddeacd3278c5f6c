"""How the full equations' answers depend on the degree p: the resolution ladder and λ_c0.

Two studies of the truncation degree p of the radial graph:

- :func:`resolution_study`: at each Δ and each limit (Ca → 0 as κ̄ = 100, Ca → ∞ as
  κ̄ = 0.004, and Ca = 10; :data:`CASES`), the TT state at λ = 0.9 × the reduced model's λ_c
  is solved at increasing p (the first by following the branch, each next one by Newton from
  the state of the degree below) and its top-degree tail
  (:func:`validation.studies.shape.shape_tail`) recorded against
  :data:`validation.studies.shape.TAIL_TOL`; the ladder stops at the first resolved degree
  (``scripts/full_resolution.py``, data/full_resolution.json).
- :func:`lambda_c0_study`: λ_c0 (Ca → 0) at several Δ and degrees: λ_c at the κ̄ of
  :data:`validation.studies.fits.KAPPA_BAR_CA0` extrapolated in 1/κ̄², then
  :func:`lambda_c0_record` fits ``λ_c0 = s/ε + o + c·ε`` with the slope free and fixed at its
  closed form, at the highest degree of each Δ, the change from the next lower degree being
  the p error (``scripts/full_lambda_c0.py``, data/full_lambda_c0.json).
"""

from __future__ import annotations

import math
import time
import warnings

import numpy as np

__all__ = ["CASES", "RESOLUTION_LAMBDA_SHARE", "LAMBDA_C0_RTOL", "resolution_row",
           "resolution_study", "resolution_record", "lambda_c0_study",
           "lambda_c0_record", "lambda_c0_markdown"]

#: κ̄ of each case of the resolution ladder (None: κ̄ = ε/10, i.e. Ca = 10)
CASES = {"ca0": 100.0, "cainf": 0.004, "ca10": None}

#: the ladder's λ as a share of the reduced model's λ_c (the part of the branch λ_c depends on)
RESOLUTION_LAMBDA_SHARE = 0.9

#: relative tolerance of the λ_c location in :func:`lambda_c0_study`
LAMBDA_C0_RTOL = 1e-5


def resolution_row(case, delta, degrees, log=None) -> dict:
    """One ladder: the TT state of ``case`` at Δ solved at each degree until resolved.

    Parameters
    ----------
    case : {"ca0", "cainf", "ca10"}
        The limit (:data:`CASES`).
    delta : float
    degrees : sequence of int
        Increasing degrees; each starts from the state of the one below.
    log : callable, optional
        Called with one line per degree.

    Returns
    -------
    dict
        ``case``, ``delta``, ``kappa_bar``, ``lam``, ``reduced_lambda_c``, ``ladder`` (per
        degree: ``tail``, ``residual``, ``inclination``, ``seconds``, or a ``failure``) and
        ``resolved_degree`` (None when no degree resolved the shape).
    """
    import bim
    from reduced.units import eps_from_delta, kappa_bar_from_ca, kappa_from_kappa_bar
    from validation.studies.reduced_points import lambda_c_point
    from validation.studies.shape import TAIL_TOL, shape_tail

    eps = eps_from_delta(delta)
    kb = CASES[case] if CASES[case] is not None else kappa_bar_from_ca(10.0, eps)
    ca = 0.0 if case == "ca0" else (math.inf if case == "cainf" else 10.0)
    lc_red, _kind = lambda_c_point(delta, ca)
    lam = RESOLUTION_LAMBDA_SHARE * lc_red
    row = {"case": case, "delta": delta, "kappa_bar": kb, "lam": lam,
           "reduced_lambda_c": lc_red, "ladder": [], "resolved_degree": None}
    prev = None  # each degree starts from the state of the one below (one branch)
    for p in degrees:
        t0 = time.perf_counter()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                tt = bim.tank_treading(delta, lam, kappa_from_kappa_bar(kb, eps), p, guess=prev)
            prev = tt.surface
            tail = shape_tail(tt.surface)
            item = {"degree": p, "tail": tail, "residual": float(tt.residual),
                    "inclination": float(tt.inclination)}
        except Exception as exc:  # noqa: BLE001 - a failure is a result of the ladder
            item = {"degree": p, "tail": None, "failure": f"{type(exc).__name__}: {exc}"}
        item["seconds"] = time.perf_counter() - t0
        row["ladder"].append(item)
        if log is not None:
            log(f"{case} delta={delta:g} lam={lam:.3g} p={p}: tail={item['tail']} "
                f"({item['seconds']:.1f} s)")
        if item["tail"] is not None and item["tail"] <= TAIL_TOL:
            row["resolved_degree"] = p
            break
        if item["tail"] is None:  # no state: a higher degree will not find one
            break
    return row


def resolution_study(cases, deltas, degrees, on_row=None, log=None):
    """:func:`resolution_row` for every case and Δ (cases outermost).

    Parameters
    ----------
    cases, deltas, degrees : sequence
    on_row : callable, optional
        ``on_row(rows, seconds)`` after each ladder (for partial writes).
    log : callable, optional
        As :func:`resolution_row`.

    Returns
    -------
    rows : list of dict
    seconds : float
        Wall seconds of the whole study.
    """
    rows = []
    t_all = time.perf_counter()
    for case in cases:
        for delta in deltas:
            row = resolution_row(case, delta, degrees, log)
            rows.append(row)
            if on_row is not None:
                on_row(rows, time.perf_counter() - t_all)
            if log is not None and row["resolved_degree"] is None and \
                    all(it["tail"] is None for it in row["ladder"][:1]):
                log(f"  {case} delta={delta:g}: {row['ladder'][0].get('failure')}")
    return rows, time.perf_counter() - t_all


def resolution_record(rows, seconds, command, machine, old=None, done=()) -> dict:
    """The content of data/full_resolution.json.

    Parameters
    ----------
    rows : list of dict
    seconds : float
    command : str
    machine : str
    old : dict, optional
        A stored record (``--merge``): its rows of the (case, Δ) not in ``done`` are kept,
        the seconds summed, the commands listed.
    done : iterable of (str, float)
        The (case, Δ) of this run's grid.
    """
    from validation.engine.output import command_history
    from validation.studies.shape import TAIL_TOL

    if old is not None:
        done = set(done)
        rows = [r for r in old["rows"] if (r["case"], float(r["delta"])) not in done] + rows
        seconds += old.get("seconds", 0.0)
        command = command_history(old["command"], command)
    return {"tail_tol": TAIL_TOL, "rows": rows, "seconds": seconds, "command": command,
            "script": "scripts/full_resolution.py", "machine": machine}


def lambda_c0_study(sweeper, deltas, degrees, coarse_degree=None, log=None):
    """λ_c0 of the full equations at each (Δ, p), through ``sweeper``.

    Parameters
    ----------
    sweeper : validation.engine.sweep.Sweeper
    deltas : sequence of float
    degrees : sequence of int
    coarse_degree : int, optional
        Degree of the bracketing march of :func:`bim.critical_lambda` (default its own, 6).
    log : callable, optional
        Told of each (Δ, p) without a λ_c.

    Returns
    -------
    rows : list of dict
        Per (Δ, p) with a λ_c at every κ̄: ``lambda_c0`` and its ``error`` (extrapolation +
        location), ``tail``, ``reduced``, ``points`` (κ̄, λ_c) and ``seconds``.
    reduced : dict
        The reduced model's λ_c0 at each Δ.
    """
    from validation.studies.fits import KAPPA_BAR_CA0, extrapolate_limit
    from validation.studies.full_points import full_lambda_c_kappa
    from validation.studies.reduced_points import lambda_c_point

    deltas = [float(d) for d in deltas]
    red = {d: lambda_c_point(d, 0.0)[0] for d in deltas}
    inputs, where = [], []
    for d in deltas:
        for p in degrees:
            for k in KAPPA_BAR_CA0:
                inputs.append({"delta": d, "kappa_bar": float(k), "degree": p,
                               "lam_start": max(1.0, 0.5 * red[d]), "classes": [0],
                               "rtol": LAMBDA_C0_RTOL, "record_failure": True, "check": False,
                               **({} if coarse_degree is None
                                  else {"coarse_degree": coarse_degree})})
                where.append((d, p))
    found = sweeper.map(full_lambda_c_kappa, inputs, desc="full lambda_c0")
    groups = {}
    for w, r in zip(where, found, strict=True):
        groups.setdefault(w, []).append(r)
    rows = []
    for p in degrees:
        for d in deltas:
            g = groups[(d, p)]
            bad = [r for r in g if r["lambda_c"] is None]
            if bad:
                if log is not None:
                    log(f"Δ = {d:g}, p = {p}: no λ_c ({bad[0]['failure']})")
                continue
            v, ex = extrapolate_limit("ca0", [r["kappa_bar"] for r in g],
                                      [r["lambda_c"] for r in g])
            loc = max(r["error_estimate"] for r in g)
            rows.append(dict(delta=d, degree=p, lambda_c0=v, error=ex + loc,
                             extrapolation_error=ex, location_error=loc,
                             tail=max(r["tail"] for r in g), reduced=red[d],
                             points=[(r["kappa_bar"], r["lambda_c"]) for r in g],
                             seconds=sum(r["seconds"] for r in g)))
    return rows, red


def lambda_c0_record(rows, red, wall_seconds, command, machine, old=None) -> dict:
    """The content of data/full_lambda_c0.json: the rows and the small-Δ fits.

    Parameters
    ----------
    rows, red
        From :func:`lambda_c0_study`.
    wall_seconds : float
    command : str
    machine : str
    old : dict, optional
        A stored record (``--merge``): its rows of the (Δ, p) not computed now are kept, its
        wall seconds added and its command(s) listed before ``command``.

    Returns
    -------
    dict
        ``rows``; ``best`` (the highest degree at each Δ, with ``degree_error`` the change
        from the next lower degree); ``fits`` (``best``: over every Δ, and ``small_delta``:
        Δ ≤ 0.05 when there are at least three such and more Δ in all), each with the slope
        free (:func:`validation.studies.fits.fit_inverse_eps`) and fixed
        (:func:`validation.studies.fits.fit_fixed_slope_residual`); the reduced model's
        fixed-slope fit over the same Δ.
    """
    from validation.engine.output import command_history, merge_rows
    from validation.studies.fits import (
        KAPPA_BAR_CA0,
        closed_form_slopes,
        fit_fixed_slope_residual,
        fit_inverse_eps,
    )

    red = dict(red)
    slope = closed_form_slopes()["lambda_c0"]
    old_wall = 0.0
    if old is not None:
        rows = merge_rows(old["rows"], rows, lambda r: (r["delta"], r["degree"]))
        old_wall = float(old.get("wall_seconds", 0.0))
        command = command_history(old["command"], command)
    rows.sort(key=lambda r: (r["delta"], r["degree"]))
    all_deltas = sorted({r["delta"] for r in rows})
    top = {}
    for r in rows:  # the highest degree at each Δ, with the change from the next lower one
        top.setdefault(r["delta"], []).append(r)
    best = []
    for d in all_deltas:
        rs = sorted(top[d], key=lambda r: r["degree"])
        b = dict(rs[-1])
        b["degree_error"] = abs(rs[-1]["lambda_c0"] - rs[-2]["lambda_c0"]) if len(rs) > 1 \
            else None
        best.append(b)
    errs = [math.hypot(b["error"], b["degree_error"] or 0.0) for b in best]
    vals = [b["lambda_c0"] for b in best]
    fits = {}
    free = fit_inverse_eps(all_deltas, vals, errs)
    o, c, oerr = fit_fixed_slope_residual(all_deltas, vals, slope)
    e = np.sqrt(np.asarray(all_deltas))
    A = np.stack([np.ones_like(e), e], axis=1) / np.asarray(errs)[:, None]
    oerr_points = float(np.sqrt(np.linalg.inv(A.T @ A)[0, 0]))
    fits["best"] = dict(free=free, fixed_slope=dict(
        slope=slope, offset=o, eps_coeff=c, offset_error_residual=oerr,
        offset_error_points=oerr_points), degrees=[b["degree"] for b in best],
        deltas=all_deltas)
    small = [i for i, d in enumerate(all_deltas) if d <= 0.05]
    if len(small) >= 3 and len(small) < len(all_deltas):
        fs = fit_inverse_eps([all_deltas[i] for i in small], [vals[i] for i in small],
                             [errs[i] for i in small])
        os_, cs, oerrs = fit_fixed_slope_residual([all_deltas[i] for i in small],
                                         [vals[i] for i in small], slope)
        fits["small_delta"] = dict(free=fs, fixed_slope=dict(slope=slope, offset=os_,
                                                             eps_coeff=cs,
                                                             offset_error_residual=oerrs),
                                   deltas=[all_deltas[i] for i in small])
    red.update({r["delta"]: r["reduced"] for r in rows if r["delta"] not in red})  # stored rows
    red_fit = fit_fixed_slope_residual(all_deltas, [red[d] for d in all_deltas], slope)
    return dict(deltas=all_deltas, degrees=sorted({r["degree"] for r in rows}),
                kappa_bars=list(KAPPA_BAR_CA0), rows=rows, best=best, fits=fits,
                reduced_fixed_slope=dict(offset=red_fit[0], eps_coeff=red_fit[1]),
                closed_form_slope=slope, printed=dict(slope=3.89, offset=1.54),
                wall_seconds=old_wall + wall_seconds, command=command, machine=machine)


def lambda_c0_markdown(out) -> str:
    """The table of a :func:`lambda_c0_record` (per (Δ, p): full λ_c0, its error, the reduced
    model's, the difference, the tail) and one line per fit."""
    lines = ["| Δ | p | full λ_c0 | ± | reduced | full − reduced | tail |",
             "|---|---|---|---|---|---|---|"]
    for r in out["rows"]:
        lines.append(f"| {r['delta']:g} | {r['degree']} | {r['lambda_c0']:.4f} | "
                     f"{r['error']:.1e} | {r['reduced']:.4f} | "
                     f"{r['lambda_c0'] - r['reduced']:+.4f} | {r['tail']:.1e} |")
    slope = out["closed_form_slope"]
    for name, f in out["fits"].items():
        fr, fx = f["free"], f["fixed_slope"]
        lines.append(f"{name} (Δ = {f['deltas']}): free fit slope {fr['slope']:.4f} "
                     f"± {fr['slope_error_points']:.2g}, offset {fr['offset']:.3f}; slope fixed "
                     f"at {slope:.4f}: offset {fx['offset']:.3f} "
                     f"(± {fx['offset_error_residual'] or math.nan:.2g} from the residual)")
    lines.append(f"reduced model, same Δ, slope fixed: offset "
                 f"{out['reduced_fixed_slope']['offset']:.3f}")
    return "\n".join(lines) + "\n"
