"""The full equations, the reduced model and the paper side by side (issue 9): the studies.

Three quantities are computed from the full boundary-integral equations (:mod:`bim`), from the
paper's reduced model (:mod:`reduced`) and, where it has one, from the leading-order theory
(LOT, :mod:`reduced.lot`):

- the tank-treading (TT) inclination ψ at (Δ, λ, Ca) (:func:`angle_study`);
- the critical viscosity contrast λ_c at (Δ, Ca), Ca a number or one of the limits Ca → 0 and
  Ca → ∞, taken as the reduced model takes them (extrapolation in κ̄ = εκ,
  docs/conventions.md §11; :func:`full_lambda_c`);
- the small-Δ fit ``λ_c = s/ε + o + c·ε`` of λ_c0 and λ_c∞ with standard errors, beside the
  closed-form slopes (Lebedev et al.) and the printed Tables 1 and 2 (:func:`lambda_c_study`).

The one-point tasks are in :mod:`validation.studies.full_points` and
:mod:`validation.studies.reduced_points`, the limits and fits in :mod:`validation.studies.fits`,
the resolution guard in :mod:`validation.studies.shape`. This module maps the tasks (through a
:class:`validation.engine.sweep.Sweeper` when one is given), assembles the studies
(:func:`short_study` for ``make run``, :func:`run_study`) and writes them as Markdown and plots.

Orders. The reduced model's F2 and F4 differ from the full equations' at O(ε³) (measured,
``convergence``). The TT state solves ``ε·(rotation of f2) = F2``: order ε^k of F2 sets order
ε^k of the angle's deviation from π/4, so the f2 angles differ at O(ε³) = O(Δ^(3/2)). The
volume's axis differs from the f2 axis by the degree-2 part of f2·f4 and f2³ (relative order
ε² of the second moments), i.e. by O(ε²) at most; :func:`angle_study` measures both.
"""

from __future__ import annotations

import math
import time

import numpy as np

from reduced.units import eps_from_delta, kappa_bar_from_ca
from validation.engine.output import settings_record
from validation.studies.fits import (
    closed_form_slopes,
    combine_errors,
    extrapolate_limit,
    fit_inverse_eps,
    limit_kappa_bars,
)
from validation.studies.full_points import full_branch_scan, full_lambda_c_kappa, full_tt_angle
from validation.studies.reduced_points import reduced_tt_angle
from validation.studies.shape import TAIL_TOL, check_delta

__all__ = ["full_lambda_c", "lambda_c_study", "angle_study", "SHORT_STUDY", "short_study",
           "short_study_markdown", "study_markdown", "plot_lambda_c_full", "plot_angles",
           "pyplot", "QUICK_STUDY", "FULL_STUDY", "run_study"]


def full_lambda_c(delta, ca, degree=8, sweeper=None, classes=None, rtol=1e-4,
                  lam_start=None, area_f4=False) -> dict:
    """The full equations' λ_c at (Δ, Ca) (Ca a number, 0 or inf), beside the reduced model's.

    The limits are several :func:`full_lambda_c_kappa` tasks (one per κ̄ of
    :func:`limit_kappa_bars`) combined by :func:`extrapolate_limit`; ``sweeper`` runs them
    (default: one after another here). ``lam_start`` defaults to half the reduced model's λ_c
    (the paper's model, whatever ``area_f4``: the full answer does not depend on the option).
    ``area_f4``: the reduced model reported beside has the f4 part of the excess area in its
    constraint.

    Returns
    -------
    dict
        ``lambda_c``, ``kind``, ``error_estimate`` (extrapolation + location), ``degree``,
        ``reduced`` {``lambda_c``, ``kind``, ``area_f4``}, ``points`` (the κ̄ tasks' results),
        ``delta``, ``ca``.
    """
    from reduced.tables import lambda_c as reduced_lambda_c

    delta = check_delta(delta)
    ca = float(ca)
    red = reduced_lambda_c(delta, ca)
    start = max(1.0, 0.5 * red["lambda_c"]) if lam_start is None else float(lam_start)
    if area_f4:
        red = reduced_lambda_c(delta, ca, area_f4=True)
    kbs = limit_kappa_bars(ca) or [kappa_bar_from_ca(ca, eps_from_delta(delta))]
    inputs = [{"delta": delta, "kappa_bar": float(k), "degree": int(degree), "lam_start": start,
               "classes": classes, "rtol": rtol, "check": False} for k in kbs]
    pts = _map(sweeper, full_lambda_c_kappa, inputs, f"full lambda_c delta={delta:g}")
    loc = max(p["error_estimate"] for p in pts)
    if len(pts) == 1:
        value, extra = pts[0]["lambda_c"], 0.0
    else:
        value, extra = extrapolate_limit("ca0" if ca == 0 else "cainf", kbs,
                                         [p["lambda_c"] for p in pts])
    last = pts[int(np.argmax(kbs))] if ca == 0 else pts[int(np.argmin(kbs))]
    return {"delta": delta, "ca": "inf" if math.isinf(ca) else ca, "degree": int(degree),
            "lambda_c": value, "kind": last["kind"], "block": last["block"],
            "error_estimate": extra + loc, "extrapolation_error": extra,
            "location_error": loc, "tail": max(p["tail"] for p in pts), "tail_tol": TAIL_TOL,
            "resolved": bool(max(p["tail"] for p in pts) <= TAIL_TOL),
            "reduced": {"lambda_c": red["lambda_c"], "kind": red["kind"],
                        "area_f4": bool(area_f4)},
            "points": pts, "lam_start": start,
            "seconds_tasks": sum(p["seconds"] for p in pts)}


def _map(sweeper, fn, inputs, desc):
    if sweeper is None:
        return [fn(**kw) for kw in inputs]
    return sweeper.map(fn, inputs, desc=desc)


# --------------------------------------------------------------------------- studies

#: the short version run by ``make run`` (``python -m validation run``): two Δ for the angle
#: exponent is not enough, so the angle uses four small Δ at one (λ, Ca); λ_c uses three Δ
QUICK_STUDY = {"lc_deltas": (0.01, 0.02, 0.05), "degrees": (6,), "lc_classes": (0,),
               "angle_deltas": (0.005, 0.01, 0.02, 0.05), "angle_lams": (1.0,),
               "angle_cas": (10.0,), "angle_degree": 6, "curve_deltas": (),
               "curve_cas": (), "curve_n": 0}

#: the full study (scripts/full_study.py)
FULL_STUDY = {"lc_deltas": (0.01, 0.015, 0.02, 0.03, 0.05, 0.07, 0.1), "degrees": (6, 8),
              "lc_classes": None,
              "angle_deltas": (0.0025, 0.005, 0.01, 0.02, 0.05, 0.1),
              "angle_lams": (0.0, 1.0, 4.0), "angle_cas": (10.0, 100.0), "angle_degree": 8,
              "curve_deltas": (0.02, 0.05, 0.15, 0.24, 0.42), "curve_cas": (10.0, 100.0),
              "curve_n": 8, "curve_degree": 12}


def lambda_c_study(sweeper=None, deltas=QUICK_STUDY["lc_deltas"],
                   degrees=QUICK_STUDY["degrees"], classes=QUICK_STUDY["lc_classes"],
                   rtol=1e-5, area_f4=False) -> dict:
    """λ_c0 and λ_c∞ from the full equations at each Δ and degree, the reduced model's at the
    same Δ, the fits ``s/ε + o + c·ε`` of both, and the printed Tables 1 and 2. ``area_f4``:
    the reduced model with the f4 part of the excess area in its constraint (``present``
    says so in its ``area_f4``).

    Every (Δ, κ̄, p) is one :func:`full_lambda_c_kappa` task, all in one sweep. The shapes'
    tails are recorded, not enforced (each row's ``tail`` against :data:`TAIL_TOL`; the
    markdown says which rows meet it), so that a modest degree still gives its numbers and
    its p-error. The full fit's
    error bars: ``*_error_fit`` (point errors propagated; the residual-scaled one when larger),
    ``*_error_degree`` (change from the next lower degree), ``*_error_window`` (change when the
    largest Δ is dropped), ``*_error_order`` (the fit's truncation: change when its last term
    is dropped, :func:`fit_inverse_eps`); ``*_error`` combines them in quadrature.

    Returns
    -------
    dict with ``lambda_c0``, ``lambda_cinf`` (each: ``full``, ``full_by_degree``, ``present``,
    ``paper``, ``closed_form_slope``, ``gaps``), ``settings``, ``seconds``.
    """
    from reduced.tables import paper_tables
    from validation.studies.reduced_points import lambda_c_point

    t0 = time.perf_counter()
    deltas = [float(d) for d in deltas]
    for d in deltas:
        check_delta(d)
    degrees = sorted(int(p) for p in degrees)
    # the reduced model's (``area_f4``: with the f4 part of the excess area in its constraint;
    # the key only where set, so that the paper model's stored tasks keep theirs)
    f4 = {"area_f4": True} if area_f4 else {}
    red = _map(sweeper, lambda_c_point, [{"delta": d, "ca": ca, **f4} for ca in (0.0, math.inf)
                                         for d in deltas], "reduced lambda_c")
    red = dict(zip([(ca, d) for ca in (0.0, math.inf) for d in deltas], red, strict=True))
    inputs, where = [], []
    for ca in (0.0, math.inf):
        for d in deltas:
            start = max(1.0, 0.5 * red[(ca, d)][0])
            for p in degrees:
                for k in limit_kappa_bars(ca):
                    inputs.append({"delta": d, "kappa_bar": float(k), "degree": p,
                                   "lam_start": start,
                                   "classes": None if classes is None else list(classes),
                                   "rtol": rtol, "record_failure": True,
                                   "check": False})
                    where.append((ca, d, p))
    found = _map(sweeper, full_lambda_c_kappa, inputs, "full lambda_c")
    groups = {}
    for w, r in zip(where, found, strict=True):
        groups.setdefault(w, []).append(r)
    paper = paper_tables()
    slopes = closed_form_slopes()
    out = {"settings": {"deltas": deltas, "degrees": degrees, "classes": classes, "rtol": rtol,
                        "kappa_bar_ca0": limit_kappa_bars(0.0),
                        "kappa_bar_cainf": limit_kappa_bars(math.inf),
                        "tail_tol": TAIL_TOL}}
    failures = []
    out["failures"] = failures
    for key, ca, limit in (("lambda_c0", 0.0, "ca0"), ("lambda_cinf", math.inf, "cainf")):
        by_p = {}
        for p in degrees:
            rows = []
            for d in deltas:
                g = groups[(ca, d, p)]
                bad = [r for r in g if r["lambda_c"] is None]
                if bad:
                    failures.append({"table": key, "delta": d, "degree": p,
                                     "kappa_bar": [r["kappa_bar"] for r in bad],
                                     "failure": bad[0]["failure"]})
                    continue
                val, extra = extrapolate_limit(limit, [r["kappa_bar"] for r in g],
                                               [r["lambda_c"] for r in g])
                loc = max(r["error_estimate"] for r in g)
                last = g[int(np.argmax([r["kappa_bar"] for r in g]))] if ca == 0 else \
                    g[int(np.argmin([r["kappa_bar"] for r in g]))]
                rows.append({"delta": d, "lambda_c": val, "extrapolation_error": extra,
                             "location_error": loc, "kind": last["kind"],
                             "block": last["block"], "tail": max(r["tail"] for r in g),
                             "seconds": sum(r["seconds"] for r in g),
                             "by_kappa_bar": [[r["kappa_bar"], r["lambda_c"]] for r in g]})
            by_p[p] = rows
        top = by_p[degrees[-1]]
        low = {r["delta"]: r for r in by_p[degrees[-2]]} if len(degrees) > 1 else {}
        for r in top:
            if r["delta"] in low:
                r["degree_error"] = abs(r["lambda_c"] - low[r["delta"]]["lambda_c"])
        dd = [r["delta"] for r in top]
        rlc = [red[(ca, d)][0] for d in deltas]
        present = fit_inverse_eps(deltas, rlc) if len(deltas) >= 3 else None
        if present is not None:
            present["points"] = [[d, v] for d, v in zip(deltas, rlc, strict=True)]
            present["kind"] = sorted({red[(ca, d)][1] for d in deltas})
            present["area_f4"] = bool(area_f4)
        point_err = [combine_errors(r["extrapolation_error"], r["location_error"]) for r in top]
        fit = None
        if len(top) >= 3:
            fit = fit_inverse_eps(dd, [r["lambda_c"] for r in top], point_err)
            both = [r for r in top if r["delta"] in low]
            fit_low = (fit_inverse_eps([r["delta"] for r in both],
                                       [low[r["delta"]]["lambda_c"] for r in both])
                       if len(degrees) > 1 and len(both) == len(top) else None)
            for n in ("slope", "offset", "eps_coeff"):
                f_err = max(v for v in (fit[f"{n}_error_points"], fit[f"{n}_error_residual"])
                            if v is not None)
                fit[f"{n}_error_fit"] = f_err
                fit[f"{n}_error_degree"] = None if fit_low is None else abs(fit[n] - fit_low[n])
                fit[f"{n}_error"] = combine_errors(f_err, fit[f"{n}_error_degree"],
                                             fit[f"{n}_error_window"], fit[f"{n}_error_order"])
            fit["points"] = [[r["delta"], r["lambda_c"]] for r in top]
            fit["degree"] = degrees[-1]
        gaps = [{"delta": r["delta"], "full": r["lambda_c"], "reduced": red[(ca, r["delta"])][0],
                 "gap": r["lambda_c"] - red[(ca, r["delta"])][0],
                 "gap_error": combine_errors(point_err[i], r.get("degree_error")),
                 "kind": r["kind"],
                 "reduced_kind": red[(ca, r["delta"])][1], "tail": r["tail"]}
                for i, r in enumerate(top)]
        out[key] = {"full": fit, "full_by_degree": {str(p): rows for p, rows in by_p.items()},
                    "present": present, "paper": paper[key],
                    "closed_form_slope": slopes[key], "gaps": gaps,
                    "slope_within_error": None if fit is None else
                    bool(abs(fit["slope"] - slopes[key]) <= fit["slope_error"])}
    out["seconds"] = time.perf_counter() - t0
    return out


def _exponent(x, y):
    """Least-squares slope of log|y| against log x."""
    x, y = np.asarray(x, float), np.abs(np.asarray(y, float))
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def angle_study(sweeper=None, deltas=QUICK_STUDY["angle_deltas"],
                lams=QUICK_STUDY["angle_lams"], cas=QUICK_STUDY["angle_cas"],
                degree=QUICK_STUDY["angle_degree"], curve_deltas=(), curve_cas=(),
                curve_n=0, curve_degree=None) -> dict:
    """TT inclination from the full equations, the reduced model and LOT.

    ``deltas`` × ``lams`` × ``cas``: the small-Δ convergence, with the fitted exponents (in Δ)
    of full-minus-reduced for the f2 angles (theory: 3/2) and for the volume's axis. The
    curves: at each Δ of ``curve_deltas`` and Ca of ``curve_cas``, ``curve_n`` λ from 0 to 0.9
    of the reduced λ_c, against λ and Λ, at ``curve_degree`` (default ``degree``), each curve
    one :func:`full_branch_scan` (a λ where the branch ended has no full value).

    Returns
    -------
    dict with ``convergence`` (per (λ, Ca): rows and ``exponent_f2``, ``exponent_volume``),
    ``curves``, ``limit_check`` ((π/4 − ψ)/ε against (23λ+32)/(16√(30π))), ``seconds``.
    """
    from reduced.lot import big_lambda
    from validation.studies.reduced_points import lambda_c_point

    t0 = time.perf_counter()
    conv_in = [{"delta": float(d), "lam": float(lam), "ca": float(ca)} for lam in lams
               for ca in cas for d in deltas]
    curve_in, scans_in = [], []
    cdeg = int(degree if curve_degree is None else curve_degree)
    for d in curve_deltas:
        for ca in curve_cas:
            lc = lambda_c_point(float(d), float(ca))[0]
            grid = [float(x) for x in np.linspace(0.0, 0.9 * lc, int(curve_n))]
            curve_in += [{"delta": float(d), "lam": lam, "ca": float(ca)} for lam in grid]
            scans_in.append({"delta": float(d),
                             "kappa_bar": kappa_bar_from_ca(ca, eps_from_delta(d)),
                             "degree": cdeg, "lams": grid, "classes": []})
    allin = conv_in + curve_in
    full = _map(sweeper, full_tt_angle, [dict(kw, degree=int(degree), check=False)
                                         for kw in conv_in], "full TT angle")
    # a curve is one branch (one task per (Δ, Ca)): each λ starts from the one below
    scans = _map(sweeper, full_branch_scan, scans_in, "full TT angle curves")
    for sc in scans:
        by_lam = {r["lam"]: r for r in sc["rows"]}
        for lam in sc["lams"]:
            r = by_lam.get(lam)
            full.append({"inclination": None, "f2_inclination": None,
                         "tail": None, "residual": None} if r is None else r)
    red = _map(sweeper, reduced_tt_angle, allin, "reduced TT angle")
    rows = []
    for kw, f, r in zip(allin, full, red, strict=True):
        eps = eps_from_delta(kw["delta"])
        lim = (23 * kw["lam"] + 32) / (16 * math.sqrt(30 * math.pi))
        none = r["reduced"] is None or f["inclination"] is None
        rows.append(dict(kw, full=f["inclination"], full_f2=f["f2_inclination"],
                         reduced=r["reduced"], lot=r["lot"], tail=f["tail"],
                         residual=f["residual"], Lambda=big_lambda(kw["lam"], kw["delta"]),
                         diff_f2=None if none else f["f2_inclination"] - r["reduced"],
                         diff_volume=None if none else f["inclination"] - r["reduced"],
                         scaled_deviation=None if f["inclination"] is None else
                         (math.pi / 4 - f["inclination"]) / eps - lim))
    n_conv = len(conv_in)
    conv = []
    for lam in lams:
        for ca in cas:
            rs = [r for r in rows[:n_conv] if r["lam"] == float(lam) and r["ca"] == float(ca)]
            ok = [r for r in rs if r["reduced"] is not None]
            dd = [r["delta"] for r in ok]
            item = {"lam": float(lam), "ca": float(ca), "rows": rs,
                    "exponent_f2": _exponent(dd, [r["diff_f2"] for r in ok]) if len(ok) > 1
                    else None,
                    "exponent_volume": _exponent(dd, [r["diff_volume"] for r in ok])
                    if len(ok) > 1 else None,
                    "exponent_scaled_deviation": _exponent(dd, [r["scaled_deviation"]
                                                                for r in ok]) if len(ok) > 1
                    else None}
            conv.append(item)
    return {"degree": int(degree), "curve_degree": cdeg, "convergence": conv,
            "curves": rows[n_conv:],
            "theory_exponent_f2": 1.5, "seconds": time.perf_counter() - t0}


# --------------------------------------------------------------------------- output


def _fmt(v, spec=".4g"):
    return "—" if v is None else format(v, spec)


def study_markdown(result) -> str:
    """The study (``lambda_c`` and/or ``angles`` parts) as Markdown tables."""
    lines = ["# Full equations, reduced model and paper side by side", ""]
    lc = result.get("lambda_c")
    if lc:
        st = lc["settings"]
        lines += [f"λ_c from the full equations at degrees p = {st['degrees']} (the fit uses "
                  f"p = {st['degrees'][-1]}), symmetry classes monitored: "
                  f"{'all four' if st['classes'] is None else st['classes']}; limits by "
                  f"extrapolation from κ̄ = {st['kappa_bar_ca0']} (Ca → 0) and "
                  f"{st['kappa_bar_cainf']} (Ca → ∞); TT shapes resolved to tail ≤ "
                  f"{st['tail_tol']:.0e}.", "",
                  "| table | source | slope | offset | ε coeff |", "|---|---|---|---|---|"]
        for key, name in (("lambda_c0", "λ_c0 (Ca → 0)"), ("lambda_cinf", "λ_c∞ (Ca → ∞)")):
            e = lc[key]
            f = e["full"]
            if f is None:
                lines.append(f"| {name} | full equations | fewer than 3 excess areas computed "
                             "(see failures) | — | — |")
            else:
                lines.append(f"| {name} | full equations | {f['slope']:.4f} ± "
                             f"{_fmt(f['slope_error'], '.2g')} | {f['offset']:.3f} ± "
                             f"{_fmt(f['offset_error'], '.2g')} | {f['eps_coeff']:.3g} ± "
                             f"{_fmt(f['eps_coeff_error'], '.2g')} |")
            pr = e["present"]
            if pr is not None:
                what = ("reduced model (f4 area in the constraint), same Δ and fit"
                        if pr.get("area_f4") else "reduced model, same Δ and fit")
                lines.append(f"| {name} | {what} | {pr['slope']:.4f} | "
                             f"{pr['offset']:.3f} | {pr['eps_coeff']:.3g} |")
            lines.append(f"| {name} | closed form (Lebedev et al.) | {e['closed_form_slope']:.4f}"
                         f" | — | — |")
            pp = e["paper"]["Present"]
            lines.append(f"| {name} | printed (paper, 'Present') | {pp['slope']} | "
                         f"{pp['offset']} | — |")
        lines += ["", f"Tail: fraction of the TT shape's L2 norm in its two top degrees at λ_c; "
                  f"resolved to the criterion when ≤ {TAIL_TOL:.0e}.", "",
                  "| table | Δ | full λ_c | ± | reduced λ_c | full − reduced | kind | tail |",
                  "|---|---|---|---|---|---|---|---|"]
        for key in ("lambda_c0", "lambda_cinf"):
            for g in lc[key]["gaps"]:
                lines.append(f"| {key} | {g['delta']:g} | {g['full']:.5f} | "
                             f"{_fmt(g['gap_error'], '.1e')} | {g['reduced']:.5f} | "
                             f"{g['gap']:+.4f} | {g['kind']} | {g['tail']:.1e} |")
        for fl in lc.get("failures", []):
            lines.append(f"\n- not computed: {fl['table']} at Δ = {fl['delta']:g}, p = "
                         f"{fl['degree']}, κ̄ = {fl['kappa_bar']}: {fl['failure']}")
        lines.append("")
    an = result.get("angles")
    if an:
        lines += [f"TT inclination (radians) at p = {an['degree']}: full (volume's long axis), "
                  "full f2 axis, reduced model (f2 axis), LOT; theory: the f2 angles differ "
                  f"as Δ^{an['theory_exponent_f2']}.", "",
                  "| λ | Ca | Δ | full | full f2 | reduced | LOT | full f2 − reduced | "
                  "full − reduced |", "|---|---|---|---|---|---|---|---|---|"]
        for c in an["convergence"]:
            for r in c["rows"]:
                lines.append(f"| {r['lam']:g} | {r['ca']:g} | {r['delta']:g} | {r['full']:.7f} | "
                             f"{r['full_f2']:.7f} | {_fmt(r['reduced'], '.7f')} | "
                             f"{_fmt(r['lot'], '.7f')} | {_fmt(r['diff_f2'], '.2e')} | "
                             f"{_fmt(r['diff_volume'], '.2e')} |")
        lines += ["", "| λ | Ca | exponent in Δ, f2 angles | exponent, volume axis |",
                  "|---|---|---|---|"]
        for c in an["convergence"]:
            lines.append(f"| {c['lam']:g} | {c['ca']:g} | {_fmt(c['exponent_f2'], '.3f')} | "
                         f"{_fmt(c['exponent_volume'], '.3f')} |")
        if an["curves"]:
            lines += ["", f"TT inclination (radians) against λ, curves at p = "
                          f"{an.get('curve_degree', an['degree'])} (tail: top-degree fraction, "
                          f"resolved at ≤ {TAIL_TOL:.0e}; — where the branch ended):", "",
                      "| Δ | Ca | λ | Λ | full | reduced | LOT | tail |",
                      "|---|---|---|---|---|---|---|---|"]
            for r in an["curves"]:
                lines.append(f"| {r['delta']:g} | {r['ca']:g} | {r['lam']:.3g} | "
                             f"{r['Lambda']:.3f} | {_fmt(r['full'], '.5f')} | "
                             f"{_fmt(r['reduced'], '.5f')} | {_fmt(r['lot'], '.5f')} | "
                             f"{_fmt(r['tail'], '.1e')} |")
        lines.append("")
    return "\n".join(lines)


def pyplot():
    """matplotlib.pyplot on the Agg backend (files only, no display)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_lambda_c_full(path, lc):
    """λ_c against Δ^(−1/2): full points with error bars and fit, the reduced model's with the
    paper's constraint and with the f4 area (:func:`reduced.figures.limit_points` at the same
    Δ, a few seconds each, unless the gaps carry ``reduced_area_f4``), printed lines."""
    from reduced.figures import CONSTRAINT_LABELS, limit_points

    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.5))
    for ax, key, title in ((axes[0], "lambda_c0", "Ca → 0"), (axes[1], "lambda_cinf", "Ca → ∞")):
        e = lc[key]
        x = np.array([g["delta"] for g in e["gaps"]]) ** -0.5
        y = np.array([g["full"] for g in e["gaps"]])
        err = [g["gap_error"] or 0.0 for g in e["gaps"]]
        xr = np.array([g["delta"] for g in e["gaps"]] or [1.0]) ** -0.5
        xs = np.linspace(0.0, 1.1 * max(xr.max(), 1.0), 100)
        ax.errorbar(x, y, yerr=err, fmt="o", label="full equations")
        f = e["full"]
        if f is not None:  # the fit over the range of its data only (no extrapolation)
            xf = np.linspace(0.9 * x.min(), 1.05 * x.max(), 50) if x.size else xs[1:]
            ax.plot(xf, f["slope"] * xf + f["offset"] + f["eps_coeff"] / xf, "C0-",
                    lw=0.8, label=f"full fit {f['slope']:.3f}/ε + {f['offset']:.2f} + c ε")
        ax.plot(x, [g["reduced"] for g in e["gaps"]], "s", mfc="none",
                label=f"reduced model, {CONSTRAINT_LABELS[False]}")
        need = [g["delta"] for g in e["gaps"] if g.get("reduced_area_f4") is None]
        got = ({p["delta"]: p["lambda_c"]
                for p in limit_points(need, area_f4=True, limits=(key,))[key]} if need else {})
        r4 = [g["reduced_area_f4"] if g.get("reduced_area_f4") is not None else got[g["delta"]]
              for g in e["gaps"]]
        ax.plot(x, r4, "^", mfc="none", label=f"reduced model, {CONSTRAINT_LABELS[True]}")
        pp = e["paper"]["Present"]
        ax.plot(xs, pp["slope"] * xs + pp["offset"], "k--", lw=0.8,
                label=f"printed {pp['slope']}/ε + {pp['offset']}")
        ax.set_xlabel(r"$\Delta^{-1/2}$")
        ax.set_ylabel(r"$\lambda_c$")
        ax.set_title(title)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_angles(path, an):
    """``|full − reduced|`` angle against Δ (log-log), and the curves against Λ."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.5))
    ax = axes[0]
    for i, c in enumerate(an["convergence"]):
        ok = [r for r in c["rows"] if r["reduced"] is not None]
        d = [r["delta"] for r in ok]
        ax.loglog(d, [abs(r["diff_f2"]) for r in ok], f"C{i}o-",
                  label=f"f2 axes, λ={c['lam']:g}, Ca={c['ca']:g} "
                        f"(Δ^{_fmt(c['exponent_f2'], '.2f')})")
        ax.loglog(d, [abs(r["diff_volume"]) for r in ok], f"C{i}x:",
                  label=f"volume axis (Δ^{_fmt(c['exponent_volume'], '.2f')})")
    ax.set_xlabel(r"$\Delta$")
    ax.set_ylabel("|full − reduced| TT angle (rad)")
    ax.legend(fontsize=7)
    ax = axes[1]
    curves = {}
    for r in an["curves"]:
        curves.setdefault((r["delta"], r["ca"]), []).append(r)
    def deg(v):
        return np.degrees([np.nan if x is None else x for x in v])

    for i, ((d, ca), rs) in enumerate(sorted(curves.items())):
        lam = [r["lam"] for r in rs]
        L = [r["Lambda"] for r in rs]
        for a, x in ((axes[1], lam), (axes[2], L)):
            a.plot(x, deg([r["full"] for r in rs]), f"C{i % 10}o-", ms=3,
                   label=f"full Δ={d:g} Ca={ca:g}")
            a.plot(x, deg([r["reduced"] for r in rs]), f"C{i % 10}--")
            a.plot(x, deg([r["lot"] for r in rs]), f"C{i % 10}:", lw=0.8)
    axes[1].set_xlabel(r"$\lambda$")
    axes[1].set_ylabel("TT inclination (degrees); dashed: reduced, dotted: LOT")
    axes[1].legend(fontsize=6)
    ax = axes[2]
    Ls = np.linspace(0, 1, 100)
    ax.plot(Ls, np.degrees(0.5 * np.arccos(Ls)), "k:", label="LOT")
    ax.set_xlabel(r"$\Lambda$")
    ax.set_ylabel("TT inclination (degrees); dashed: reduced")
    ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


#: the short full-equation part of ``make run`` (``python -m validation run``), sized for its
#: 10-minute budget on 2 cores: (a) the TT angle at four small Δ (p = 6, λ = 1, Ca = 10) and
#: its exponent; (b) λ_c at Δ = 0.02 and 0.05 (p = 6, the TT block) at one κ̄ near each limit,
#: κ̄ = 100 for Ca → 0 (within 0.03 of the extrapolated limit at these Δ, stored study) and
#: κ̄ = 2e-3 for Ca → ∞ (Re σ/κ̄ does not depend on κ̄ there: κ̄ = 5e-4 moves λ_c by 3e-3),
#: each beside the reduced model at the same κ̄; the stored full study is quoted beside it
SHORT_STUDY = {"angle_deltas": (0.005, 0.01, 0.02, 0.05), "angle_lams": (1.0,),
               "angle_cas": (10.0,), "angle_degree": 6,
               "lc_points": ((0.02, 100.0), (0.05, 100.0), (0.02, 2e-3), (0.05, 2e-3)),
               "lc_degree": 6}


def short_study(sweeper=None, settings=None) -> dict:
    """The short full-equation study of ``make run`` (:data:`SHORT_STUDY`).

    Returns
    -------
    dict with ``angles`` (:func:`angle_study`), ``lambda_c`` (per point: the inputs, the full
    result of :func:`full_lambda_c_kappa`, ``reduced`` λ_c at the same κ̄ and its kind,
    ``gap``), ``settings``, ``seconds``.
    """
    from reduced.stability import lambda_c_at_kappa

    st = dict(SHORT_STUDY if settings is None else settings)
    t0 = time.perf_counter()
    an = angle_study(sweeper, deltas=st["angle_deltas"], lams=st["angle_lams"],
                     cas=st["angle_cas"], degree=st["angle_degree"])
    pts = []
    inputs = []
    area_f4 = {"omega_in_f4": True, "leading_order": False, "area_f4": True}
    for d, kb in st["lc_points"]:
        red = lambda_c_at_kappa(float(d), float(kb))
        # the reduced model with the f4 part of the excess area in its constraint (FINDINGS §3.3)
        red4 = lambda_c_at_kappa(float(d), float(kb), omega_in_f4=area_f4)
        pts.append({"delta": float(d), "kappa_bar": float(kb),
                    "limit": "ca0" if kb >= 1.0 else "cainf",
                    "reduced": float(red.lambda_c), "reduced_kind": red.kind,
                    "reduced_area_f4": float(red4.lambda_c)})
        inputs.append({"delta": float(d), "kappa_bar": float(kb),
                       "degree": int(st["lc_degree"]),
                       "lam_start": max(1.0, 0.5 * float(red.lambda_c)), "classes": [0],
                       "rtol": 1e-5, "record_failure": True, "check": False})
    found = _map(sweeper, full_lambda_c_kappa, inputs, "full lambda_c (short)")
    for p, f in zip(pts, found, strict=True):
        p["full"] = f
        p["gap"] = None if f["lambda_c"] is None else f["lambda_c"] - p["reduced"]
        p["gap_area_f4"] = (None if f["lambda_c"] is None
                            else f["lambda_c"] - p["reduced_area_f4"])
    return {"angles": an, "lambda_c": pts,
            "settings": settings_record(st),
            "seconds": time.perf_counter() - t0}


def short_study_markdown(result, stored=None) -> str:
    """The short study as Markdown; ``stored`` (the stored summary,
    :func:`validation.studies.summary.load_stored_summary`; None when absent, which is said) is
    quoted beside it, labelled as stored with the command that remakes it."""
    an = result["angles"]
    lines = ["# Full equations in this run (short study) beside the reduced model", "",
             f"TT inclination at λ = 1, Ca = 10, p = {an['degree']} (full: f2 axes; the theory "
             "says full − reduced = O(Δ^1.5)):", "",
             "| Δ | full (f2 axes) | reduced | full − reduced | tail |", "|---|---|---|---|---|"]
    for c in an["convergence"]:
        for r in c["rows"]:
            lines.append(f"| {r['delta']:g} | {_fmt(r['full_f2'], '.7f')} | "
                         f"{_fmt(r['reduced'], '.7f')} | {_fmt(r['diff_f2'], '.2e')} | "
                         f"{_fmt(r['tail'], '.1e')} |")
        lines += ["", f"Fitted exponent of |full − reduced| in Δ: "
                      f"{_fmt(c['exponent_f2'], '.3f')} (f2 axes), "
                      f"{_fmt(c['exponent_volume'], '.3f')} (volume axis); theory 1.5 "
                      f"(p = {an['degree']} is below the resolved degree: the stored study "
                      "uses p = 8).", ""]
    lines += [f"λ_c at one κ̄ near each limit (p = {result['settings']['lc_degree']}, TT block; "
              "not extrapolated). \"f4 area\": the reduced model with the f4 part of the "
              "excess area in its constraint (`ReducedModel(area_f4=True)`, docs/FINDINGS.md "
              "§3.3):", "",
              "| limit | Δ | κ̄ | full λ_c | ± (location) | kind | reduced, same κ̄ | "
              "full − reduced | reduced, f4 area | full − that | task s |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for p in result["lambda_c"]:
        f = p["full"]
        r4 = p.get("reduced_area_f4")
        r4s = _fmt(r4, ".4f")
        if f["lambda_c"] is None:
            lines.append(f"| {p['limit']} | {p['delta']:g} | {p['kappa_bar']:g} | failed: "
                         f"{f['failure']} | | | {p['reduced']:.4f} | | {r4s} | | "
                         f"{f['seconds']:.0f} |")
            continue
        g4 = p.get("gap_area_f4")
        lines.append(f"| {p['limit']} | {p['delta']:g} | {p['kappa_bar']:g} | "
                     f"{f['lambda_c']:.4f} | {f['error_estimate']:.1e} | {f['kind']} | "
                     f"{p['reduced']:.4f} | {p['gap']:+.4f} | {r4s} | "
                     f"{'—' if g4 is None else format(g4, '+.4f')} | {f['seconds']:.0f} |")
    for limit in ("ca0", "cainf"):
        ok = [p for p in result["lambda_c"] if p["limit"] == limit and p.get("gap") is not None
              and p.get("gap_area_f4") is not None]
        if ok:
            a = max(abs(p["gap"]) for p in ok)
            b = max(abs(p["gap_area_f4"]) for p in ok)
            lines += ["", f"{limit}: largest |full − reduced| {a:.3f}; with the f4 area in the "
                          f"reduced model's constraint {b:.3f} (this run, p = "
                          f"{result['settings']['lc_degree']})."]
    if stored:
        lines += ["", f"Stored full study (not recomputed here; `{stored['command']}` from the "
                      "stored studies, each with its own command in data/):", ""]
        for key in ("lambda_c0", "lambda_cinf"):
            v = stored.get("verdict", {}).get(key)
            if v:
                lines.append(f"- stored: {v}")
    else:
        lines += ["", "No stored full study to quote: the package data "
                      "validation/data/full_summary.json is absent (`python "
                      "scripts/full_summary.py` makes it from the stored studies in data/)."]
    lines.append("")
    return "\n".join(lines)


def run_study(out, sweeper=None, settings=None, progress_log=None) -> dict:
    """Both parts ((a) angles, (b) λ_c) with ``settings`` (default :data:`QUICK_STUDY`);
    writes ``full_study.md``, ``full_study.json``, ``full_lambda_c.png`` and
    ``full_tt_angle.png`` under ``out`` (when given) and returns the result."""
    import json
    import os

    from validation.engine.output import to_jsonable

    st = dict(QUICK_STUDY if settings is None else settings)
    say = progress_log or (lambda msg: None)
    t0 = time.perf_counter()
    an = lc = None
    if st["angle_deltas"] or st["curve_deltas"]:
        say("full equations: TT inclination against the reduced model and LOT")
        an = angle_study(sweeper, deltas=st["angle_deltas"], lams=st["angle_lams"],
                         cas=st["angle_cas"], degree=st["angle_degree"],
                         curve_deltas=st["curve_deltas"], curve_cas=st["curve_cas"],
                         curve_n=st["curve_n"], curve_degree=st.get("curve_degree"))
    if st["lc_deltas"]:
        say(f"full equations: lambda_c0 and lambda_cinf at Delta = {list(st['lc_deltas'])}, "
            f"p = {list(st['degrees'])}")
        lc = lambda_c_study(sweeper, deltas=st["lc_deltas"], degrees=st["degrees"],
                            classes=st["lc_classes"])
    result = {"settings": settings_record(st),
              "angles": an, "lambda_c": lc, "seconds": time.perf_counter() - t0}
    if out:
        os.makedirs(out, exist_ok=True)
        with open(os.path.join(out, "full_study.md"), "w") as fh:
            fh.write(study_markdown(result))
        with open(os.path.join(out, "full_study.json"), "w") as fh:
            json.dump(to_jsonable(result), fh, indent=1)
        if lc is not None:
            plot_lambda_c_full(os.path.join(out, "full_lambda_c.png"), lc)
        if an is not None:
            plot_angles(os.path.join(out, "full_tt_angle.png"), an)
    return result
