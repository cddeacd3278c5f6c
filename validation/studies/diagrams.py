"""The paper's phase diagrams across Δ ("Comparison with experiments"): the TT border in the
(S, Λ) plane of simple shear and in the (S̃, Λ̃) plane of a planar linear flow, from the full
equations and from the reduced model with both constraints (the paper's and ``area_f4``).

Parameters (:mod:`reduced.lot`): in shear (rate γ̇ = 1, κ = 1/Ca) ``S = 7π/(3√3)·Ca/Δ``
(:func:`~reduced.lot.shear_s`) and ``Λ = 4/√(30π)·(1 + 23λ/32)·√Δ``
(:func:`~reduced.lot.big_lambda`); in the planar flow ``u = ((s0 + ω0) y, (s0 − ω0) x, 0)``
(s0 = 1, κ = 1/Ca, Ca built on s0) ``S̃ = 14π/(3√3)·Ca/Δ`` (:func:`~reduced.lot.planar_s_tilde`)
and ``Λ̃ = (ω0/s0)·Λ`` (:func:`~reduced.lot.big_lambda_tilde`). One Ca grid serves both
diagrams: the Ca of each (Δ, S) of the shared S grid, so that S̃ = 2S at every point.

Per (Δ, S): the full TT border in shear, λ_c at ``degree`` and at ``check_degree``
(:func:`validation.studies.full_points.full_lambda_c_kappa`, two tasks, as
:func:`validation.studies.fig1.border_inputs`; the degree error is their difference) → Λ_c;
the full rotation border ω0/s0 at λ (:func:`~validation.studies.full_points.
full_critical_rotation`, one task with its check degree) → Λ̃_c; the reduced model's borders
(:func:`~validation.studies.reduced_points.lambda_c_point`,
:func:`reduced.stability.critical_rotation`, in process: seconds). A point whose computation
fails with a documented error (:class:`~validation.studies.shape.UnresolvedShapeError`,
:class:`bim.NoSteadyState`, a ValueError beyond a march's limit) keeps its row, with the value
None and the ``reason``.

The leading-order theory puts both borders at Λ = 1 (resp. Λ̃ = 1, :func:`bim.stability.
lot_omega_ratio`); the small-Δ limit of the rotation border measured from the full and the
reduced equations is Λ̃ = √2 (:data:`SMALL_DELTA_ROTATION_BORDER`, a Hopf; docs/FINDINGS.md §4).

The claims judged (:func:`diagram_verdicts`): (1) in shear "Δ matters beyond S and Λ"; (2) in
the planar flow "the TT borders of several Δ fall close together". Per S, the spread of the
borders over Δ (max − min) is compared with the combined error of its two ends: a spread above
:data:`SPREAD_FACTOR` times it means Δ matters there.
"""

from __future__ import annotations

import math
import time

from reduced.lot import (
    LEBEDEV_SLOPE_CINF,
    LOT_SLOPE,
    big_lambda,
    big_lambda_tilde,
    ca_from_shear_s,
    planar_s_tilde,
)
from reduced.units import eps_from_delta, kappa_bar_from_ca
from validation.engine.output import settings_record
from validation.studies.fits import combine_errors
from validation.studies.full import pyplot
from validation.studies.full_points import full_critical_rotation, full_lambda_c_kappa
from validation.studies.shape import TAIL_TOL, check_delta

__all__ = ["DIAGRAM_STUDY", "QUICK_DIAGRAMS", "SPREAD_FACTOR", "LOT_BORDER",
           "SMALL_DELTA_ROTATION_BORDER", "diagram_inputs", "diagrams_study",
           "diagram_verdicts", "diagrams_markdown", "plot_diagrams", "run_diagrams"]

#: a spread over Δ larger than this many times the combined error of its ends: Δ matters
SPREAD_FACTOR = 3.0
#: the leading-order TT border in both planes: Λ = 1 (the fold of :func:`reduced.lot.
#: lot_lambda_c`) and Λ̃ = 1 (:func:`bim.stability.lot_omega_ratio`)
LOT_BORDER = 1.0
#: the Δ → 0 limit (κ̄ fixed) of the rotation border, full and reduced: Λ̃ = √2, the ratio of
#: the Ca → ∞ and LOT slopes (tests/test_reduced_stability.py, tests/test_bim_planar.py)
SMALL_DELTA_ROTATION_BORDER = LEBEDEV_SLOPE_CINF / LOT_SLOPE

#: the study of scripts/full_diagrams.py: three Δ, six log-spaced S from 15 to 900 (Ca from
#: 0.53 (Δ = 0.15, S = 15) to 91 (Δ = 0.43, S = 900), S̃ = 2S from 30 to 1800), p = 8 with the
#: degree error from p = 6, all four symmetry classes monitored, λ = 1 in the planar flow
DIAGRAM_STUDY = {"deltas": (0.15, 0.24, 0.43), "s_values": (15.0, 35.0, 80.0, 180.0, 400.0, 900.0),
                 "degree": 8, "check_degree": 6, "lam": 1.0, "lam_start": 1.0, "classes": None,
                 "rtol": 1e-4}
#: a smoke run for the tests: one Δ, two S, p = 6 without a check degree (no degree error)
QUICK_DIAGRAMS = dict(DIAGRAM_STUDY, deltas=(0.15,), s_values=(15.0, 80.0), degree=6,
                      check_degree=6)


def _checked(settings):
    """The settings completed from :data:`DIAGRAM_STUDY`, every value checked (ValueError)."""
    st = dict(DIAGRAM_STUDY, **(settings or {}))
    unknown = set(st) - set(DIAGRAM_STUDY)
    if unknown:
        raise ValueError(f"unknown diagram settings {sorted(unknown)}; "
                         f"expected {sorted(DIAGRAM_STUDY)}")
    deltas = [check_delta(d) for d in st["deltas"]]
    svals = [float(s) for s in st["s_values"]]
    if not deltas or not svals:
        raise ValueError("the diagram study needs at least one delta and one S value")
    if any(not (math.isfinite(s) and s > 0) for s in svals):
        raise ValueError(f"S values must be finite and > 0, got {svals}")
    p, q = int(st["degree"]), int(st["check_degree"])
    if p < 2 or q < 2 or q > p:
        raise ValueError(f"need 2 <= check_degree <= degree, got degree {p}, "
                         f"check_degree {q}")
    lam = float(st["lam"])
    if not (math.isfinite(lam) and lam >= 0):
        raise ValueError(f"lam must be finite and >= 0, got {st['lam']!r}")
    return dict(st, deltas=tuple(deltas), s_values=tuple(svals), degree=p, check_degree=q,
                lam=lam)


def diagram_inputs(settings=None) -> dict:
    """The full tasks' inputs: ``"shear"`` (:func:`full_lambda_c_kappa`: every (Δ, S) at
    ``degree``, then, unless equal, at ``check_degree``) and ``"rotation"``
    (:func:`full_critical_rotation`, every (Δ, S)); ``"points"``: the (Δ, S, Ca) in order."""
    st = _checked(settings)
    points = [(d, s, ca_from_shear_s(s, d)) for d in st["deltas"] for s in st["s_values"]]
    degrees = [st["degree"]] + ([st["check_degree"]] if st["check_degree"] != st["degree"]
                                else [])
    classes = None if st["classes"] is None else [int(c) for c in st["classes"]]
    shear = [{"delta": d, "kappa_bar": kappa_bar_from_ca(ca, eps_from_delta(d)), "degree": p,
              "lam_start": float(st["lam_start"]), "classes": classes,
              "rtol": float(st["rtol"]), "check": False, "record_failure": True}
             for p in degrees for d, _, ca in points]
    rotation = [{"delta": d, "ca": ca, "lam": st["lam"], "degree": st["degree"],
                 "check_degree": st["check_degree"] if st["check_degree"] != st["degree"]
                 else None} for d, _, ca in points]
    return {"points": points, "degrees": degrees, "shear": shear, "rotation": rotation}


def _documented():
    """The errors a full task raises by design (UnresolvedShapeError is a ValueError)."""
    import bim

    return (ValueError, bim.NoSteadyState, bim.EvolutionError)


def _map(sweeper, fn, inputs, desc):
    """``fn(**kw)`` for each input: the results in order, with ``{"failure": cause}`` where a
    task failed with a documented error (:func:`_documented`), in process or in the sweep (its
    cause as the sweep reports it; such a task is not stored, a rerun computes it again). Any
    other failure raises (in a sweep: the :class:`SweepError`, once the other tasks are
    stored)."""
    if sweeper is None:
        out = []
        for kw in inputs:
            try:
                out.append(fn(**kw))
            except _documented() as exc:
                out.append({"failure": f"{type(exc).__name__}: {exc}"})
        return out
    from validation.engine.sweep import SweepError, Task

    try:
        return sweeper.map(fn, inputs, desc=desc)
    except SweepError as exc:
        names = {c.__name__ for c in _documented()} | {"UnresolvedShapeError"}
        if len(exc.results) != len(inputs) or any(
                cause.split(":", 1)[0] not in names for _, cause in exc.failures):
            raise
        cause = dict(exc.failures)
        return [r if r is not None else
                {"failure": cause.get(Task(fn, dict(kw)).label(), "failed in the sweep")}
                for kw, r in zip(inputs, exc.results, strict=True)]


def _reduced(fn):
    """``fn()`` or ``(None, reason)`` on the reduced model's documented errors."""
    try:
        return fn()
    except (ValueError, RuntimeError) as exc:
        return None, f"{type(exc).__name__}: {exc}"


def _reduced_shear(delta, ca, lam_tol):
    from validation.studies.reduced_points import lambda_c_point

    out = {}
    for name, a4 in (("paper", False), ("area_f4", True)):
        got = _reduced(lambda a4=a4: lambda_c_point(delta, ca, area_f4=a4))
        lc, kind = got if got[0] is not None else (None, None)
        big = None if lc is None else big_lambda(lc, delta)
        out[name] = {"lambda": lc, "Lambda": big, "kind": kind,
                     "error_estimate": None if lc is None else lam_tol,
                     "Lambda_error": None if lc is None else
                     big_lambda(lc + lam_tol, delta) - big,
                     "reason": "" if lc is not None else got[1]}
    return out


def _reduced_rotation(delta, ca, lam):
    from reduced.stability import OMEGA_TOL, critical_rotation

    out = {}
    for name, a4 in (("paper", False), ("area_f4", True)):
        got = _reduced(lambda a4=a4: (critical_rotation(delta, ca, lam, area_f4=a4), ""))
        r = got[0]
        out[name] = {"omega_ratio": None if r is None else float(r.omega_ratio),
                     "Lambda_tilde": None if r is None else float(r.lambda_tilde),
                     "kind": None if r is None else r.kind,
                     "error_estimate": None if r is None else OMEGA_TOL,
                     "Lambda_tilde_error": None if r is None else
                     OMEGA_TOL * big_lambda(lam, delta),
                     "reason": got[1]}
    return out


def _shear_full(f, g, delta):
    """One shear row's full part from the tasks at ``degree`` (f) and ``check_degree`` (g)."""
    if f.get("lambda_c") is None:
        return {"lambda": None, "Lambda": None, "Lambda_error": None, "kind": None,
                "error_estimate": None, "location_error": None, "degree_error": None,
                "check_lambda": None, "tail": None, "resolved": None,
                "reason": f.get("failure", "no result")}
    lc, loc = float(f["lambda_c"]), float(f["error_estimate"])
    derr = note = None
    if g is not None:
        if g.get("lambda_c") is None:
            note = f"check degree {g.get('degree')}: {g.get('failure', 'no result')}"
        else:
            derr = abs(lc - float(g["lambda_c"]))
    err = loc + (derr or 0.0)
    big = big_lambda(lc, delta)
    return {"lambda": lc, "Lambda": big, "Lambda_error": big_lambda(lc + err, delta) - big,
            "kind": f["kind"], "error_estimate": err, "location_error": loc,
            "degree_error": derr, "check_lambda": None if g is None else g.get("lambda_c"),
            "tail": f["tail"], "resolved": bool(f["tail"] <= TAIL_TOL), "reason": note or ""}


def _rotation_full(r, delta, lam):
    if r.get("omega_ratio") is None:
        return {"omega_ratio": None, "Lambda_tilde": None, "Lambda_tilde_error": None,
                "kind": None, "error_estimate": None, "location_error": None,
                "degree_error": None, "check_omega_ratio": None, "tail": None,
                "resolved": None, "reason": r.get("failure", "no result")}
    w, err = float(r["omega_ratio"]), float(r["error_estimate"])
    return {"omega_ratio": w, "Lambda_tilde": big_lambda_tilde(w, lam, delta),
            "Lambda_tilde_error": err * big_lambda(lam, delta), "kind": r["kind"],
            "error_estimate": err, "location_error": r["location_error"],
            "degree_error": r["degree_error"], "check_omega_ratio": r["check"],
            "tail": r["tail"], "resolved": bool(r["tail"] <= TAIL_TOL), "reason": ""}


def diagrams_study(sweeper=None, settings=None) -> dict:
    """The TT borders of both diagrams at every (Δ, S) of ``settings`` (default
    :data:`DIAGRAM_STUDY`), full and reduced (module docstring).

    Parameters
    ----------
    sweeper : :class:`validation.engine.sweep.Sweeper` or None
        Runs the full tasks (default: one after another in this process).
    settings : dict, optional
        Keys of :data:`DIAGRAM_STUDY`; those given replace the defaults.

    Returns
    -------
    dict
        ``"shear"``: per (Δ, S) ``{delta, S, ca, full: {lambda, Lambda, Lambda_error, kind,
        error_estimate (location + degree error, in λ), location_error, degree_error,
        check_lambda, tail, resolved, reason}, reduced: {paper, area_f4: {lambda, Lambda,
        kind, error_estimate (the continuation's tolerance, in λ), Lambda_error, reason}}}``;
        ``"rotation"``: per (Δ, S) ``{delta, S, S_tilde,
        ca, full: {omega_ratio, Lambda_tilde, Lambda_tilde_error, ...}, reduced: {...}}``;
        ``"verdicts"`` (:func:`diagram_verdicts`), ``"settings"``, ``"seconds"``.

    Raises
    ------
    ValueError
        Invalid settings (before anything is computed).
    """
    from reduced.stability import LAMBDA_TOL

    t0 = time.perf_counter()
    st = _checked(settings)
    inp = diagram_inputs(st)
    pts, n = inp["points"], len(inp["points"])
    sh = _map(sweeper, full_lambda_c_kappa, inp["shear"], "diagrams: shear borders")
    ro = _map(sweeper, full_critical_rotation, inp["rotation"],
                       "diagrams: rotation borders")
    shear, rotation = [], []
    for i, (d, s, ca) in enumerate(pts):
        g = sh[n + i] if len(inp["degrees"]) > 1 else None
        shear.append({"delta": d, "S": s, "ca": ca, "full": _shear_full(sh[i], g, d),
                      "reduced": _reduced_shear(d, ca, LAMBDA_TOL)})
        rotation.append({"delta": d, "S": s, "S_tilde": planar_s_tilde(ca, d), "ca": ca,
                         "full": _rotation_full(ro[i], d, st["lam"]),
                         "reduced": _reduced_rotation(d, ca, st["lam"])})
    return {"shear": shear, "rotation": rotation,
            "verdicts": diagram_verdicts(shear, rotation),
            "settings": settings_record(st), "tail_tol": TAIL_TOL,
            "seconds": time.perf_counter() - t0}


# --------------------------------------------------------------------------- verdicts


def _spreads(rows, part, key, err_key):
    """Per S: the Δ with a value, the spread over Δ, the combined error of its ends (in
    quadrature, :func:`combine_errors`), whether Δ matters, and the points without a value."""
    out = []
    for s in sorted({r["S"] for r in rows}):
        have, missing = [], []
        for r in rows:
            if r["S"] != s:
                continue
            v = r[part] if part == "full" else r["reduced"][part]
            (have if v.get(key) is not None else missing).append((r["delta"], v))
        row = {"S": s, "deltas": [d for d, _ in have], "missing": [d for d, _ in missing],
               "values": [v[key] for _, v in have], "spread": None, "combined_error": None,
               "delta_matters": None,
               "unresolved": [d for d, v in have if v.get("resolved") is False]}
        if len(have) >= 2:
            lo = min(have, key=lambda e: e[1][key])[1]
            hi = max(have, key=lambda e: e[1][key])[1]
            row["spread"] = hi[key] - lo[key]
            row["combined_error"] = combine_errors(lo.get(err_key) or 0.0,
                                                   hi.get(err_key) or 0.0)
            row["delta_matters"] = bool(row["spread"] > SPREAD_FACTOR * row["combined_error"])
        out.append(row)
    return out


def _summary(spreads):
    judged = [r for r in spreads if r["delta_matters"] is not None]
    return {"n_judged": len(judged), "n_delta_matters": sum(r["delta_matters"] for r in judged),
            "max_spread": max((r["spread"] for r in judged), default=None),
            "min_spread": min((r["spread"] for r in judged), default=None)}


def _gap(rows, part, key):
    """The largest absolute difference reduced − full of ``key`` over rows with both."""
    gaps = [abs(r["reduced"][part][key] - r["full"][key]) for r in rows
            if r["full"][key] is not None and r["reduced"][part][key] is not None]
    return max(gaps) if gaps else None


def diagram_verdicts(shear, rotation) -> dict:
    """The numbers that judge the two claims, from the rows of :func:`diagrams_study`.

    Returns
    -------
    dict
        ``"shear"`` and ``"rotation"``, each with ``"full"``, ``"paper"``, ``"area_f4"``:
        ``{"per_s": [{S, deltas, values (Λ_c or Λ̃_c per Δ), spread, combined_error,
        delta_matters (spread > SPREAD_FACTOR · combined_error), missing, unresolved}],
        "summary": {n_judged, n_delta_matters, max_spread, min_spread}}``; and
        ``"gap_reduced_full"`` (the largest absolute difference reduced − full of the border,
        per constraint),
        ``"range"`` ([min, max] of the full border), ``"lot_border"``, and for the rotation
        ``"small_delta_border"`` (√2).
    """
    out = {}
    for name, rows, key, err in (("shear", shear, "Lambda", "Lambda_error"),
                                 ("rotation", rotation, "Lambda_tilde", "Lambda_tilde_error")):
        v = {}
        for part in ("full", "paper", "area_f4"):
            per = _spreads(rows, part, key, err)
            v[part] = {"per_s": per, "summary": _summary(per)}
        vals = [r["full"][key] for r in rows if r["full"][key] is not None]
        v["range"] = [min(vals), max(vals)] if vals else None
        v["gap_reduced_full"] = {p: _gap(rows, p, key) for p in ("paper", "area_f4")}
        v["lot_border"] = LOT_BORDER
        if name == "rotation":
            v["small_delta_border"] = SMALL_DELTA_ROTATION_BORDER
        out[name] = v
    return out


# --------------------------------------------------------------------------- output


def _f(v, spec=".4g"):
    return "-" if v is None else format(v, spec)


def _sentence(verdict, plane, symbol):
    full = verdict["full"]["summary"]
    if full["n_judged"] == 0:
        return (f"- {plane}: no S has a full border at two or more Delta; "
                f"no spread to judge.")
    parts = [f"- {plane}: the full {symbol}_c spreads over Delta by {_f(full['min_spread'])}"
             f" to {_f(full['max_spread'])} per S; Delta matters (spread > "
             f"{SPREAD_FACTOR:g} x combined error) at {full['n_delta_matters']} of "
             f"{full['n_judged']} S"]
    for p, lab in (("paper", "paper's constraint"), ("area_f4", "f4 area")):
        s = verdict[p]["summary"]
        if s["n_judged"]:
            parts.append(f"reduced ({lab}): spread {_f(s['min_spread'])} to "
                         f"{_f(s['max_spread'])}, Delta matters at {s['n_delta_matters']} of "
                         f"{s['n_judged']}")
    rng = verdict["range"]
    parts.append(f"full {symbol}_c from {_f(rng[0])} to {_f(rng[1])} (leading order: "
                 f"{verdict['lot_border']:g}"
                 + (f"; small-Delta limit {verdict['small_delta_border']:.4f}"
                    if "small_delta_border" in verdict else "") + ")")
    gap = verdict["gap_reduced_full"]
    parts.append(f"largest |reduced - full|: {_f(gap['paper'])} (paper's constraint), "
                 f"{_f(gap['area_f4'])} (f4 area)")
    return "; ".join(parts) + "."


def _table(rows, full_keys, red_key, title, s_key):
    val, big, err = full_keys
    lines = [f"### {title}", "",
             f"| Delta | {s_key} | Ca | full {val} | {big} | +- | kind | degree error | tail | "
             f"reduced {big} (paper) | reduced {big} (f4 area) | note |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        f, rp, ra = r["full"], r["reduced"]["paper"], r["reduced"]["area_f4"]
        note = "; ".join(x for x in (f["reason"], rp["reason"] and f"paper: {rp['reason']}",
                                     ra["reason"] and f"f4: {ra['reason']}",
                                     "unresolved (tail)" if f["resolved"] is False else "")
                         if x)
        lines.append(f"| {r['delta']:g} | {r[s_key]:.4g} | {r['ca']:.4g} | {_f(f[val])} | "
                     f"{_f(f[big], '.5f')} | {_f(f[err], '.2g')} | {f['kind'] or '-'} | "
                     f"{_f(f['degree_error'], '.2g')} | {_f(f['tail'], '.1e')} | "
                     f"{_f(rp[red_key], '.5f')} | {_f(ra[red_key], '.5f')} | {note} |")
    return lines


def diagrams_markdown(result) -> str:
    """Both diagrams' borders as Markdown tables, and the verdicts as sentences built from the
    computed numbers (:func:`diagram_verdicts`)."""
    st, v = result["settings"], result["verdicts"]
    lines = [f"## Phase diagrams across Delta: TT borders, full (p = {st['degree']}, degree "
             f"error from p = {st['check_degree']}) vs reduced", "",
             f"S = 7pi/(3 sqrt 3) Ca/Delta, Lambda = 4/sqrt(30 pi) (1 + 23 lambda/32) sqrt "
             f"Delta; planar flow at lambda = {st['lam']:g}: S~ = 2S at the same Ca, "
             f"Lambda~ = (omega0/s0) Lambda. Tail above {result['tail_tol']:g}: unresolved.",
             ""]
    lines += _table(result["shear"], ("lambda", "Lambda", "Lambda_error"), "Lambda",
                    "Shear: (S, Lambda_c)", "S")
    lines += [""] + _table(result["rotation"], ("omega_ratio", "Lambda_tilde",
                                                "Lambda_tilde_error"), "Lambda_tilde",
                           "Planar flow: (S~, Lambda~_c)", "S_tilde")
    lines += ["", "### Verdicts", "",
              _sentence(v["shear"], "Claim 1, shear, (S, Lambda)", "Lambda"),
              _sentence(v["rotation"], "Claim 2, planar flow, (S~, Lambda~)", "Lambda~")]
    for name, sym in (("shear", "Lambda"), ("rotation", "Lambda~")):
        lines += ["", f"Per S ({name}, full): spread of {sym}_c over Delta vs "
                      f"{SPREAD_FACTOR:g} x combined error", "",
                  "| S | Delta | spread | combined error | Delta matters | missing |",
                  "|---|---|---|---|---|---|"]
        for r in v[name]["full"]["per_s"]:
            lines.append(f"| {r['S']:.4g} | {', '.join(f'{d:g}' for d in r['deltas'])} | "
                         f"{_f(r['spread'])} | {_f(r['combined_error'], '.2g')} | "
                         f"{'-' if r['delta_matters'] is None else r['delta_matters']} | "
                         f"{', '.join(f'{d:g}' for d in r['missing']) or '-'} |")
    return "\n".join(lines) + "\n"


def plot_diagrams(path, result):
    """Two panels, (S, Λ_c) and (S̃, Λ̃_c): the full borders per Δ with error bars, the
    reduced model's dashed (paper's constraint) and dotted (f4 area), the leading-order
    border (and, for the rotation, its small-Δ limit √2)."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11.0, 4.4))
    deltas = sorted({r["delta"] for r in result["shear"]})
    for ax, rows, s_key, key, err, title in (
            (axes[0], result["shear"], "S", "Lambda", "Lambda_error", "shear"),
            (axes[1], result["rotation"], "S_tilde", "Lambda_tilde", "Lambda_tilde_error",
             f"planar flow, $\\lambda$ = {result['settings']['lam']:g}")):
        for i, d in enumerate(deltas):
            mine = sorted((r for r in rows if r["delta"] == d), key=lambda r: r[s_key])
            pts = [(r[s_key], r["full"][key], r["full"][err]) for r in mine
                   if r["full"][key] is not None]
            if pts:
                x, y, e = zip(*pts, strict=True)
                ax.errorbar(x, y, yerr=e, color=f"C{i}", marker="o", ls="none", capsize=3,
                            label=f"full, $\\Delta$ = {d:g}")
            for part, ls in (("paper", "--"), ("area_f4", ":")):
                red = [(r[s_key], r["reduced"][part][key]) for r in mine
                       if r["reduced"][part][key] is not None]
                if red:
                    x, y = zip(*red, strict=True)
                    lab = "paper's constraint" if part == "paper" else "f4 area"
                    ax.plot(x, y, color=f"C{i}", ls=ls, label=f"reduced ({lab}), {d:g}")
        ax.axhline(LOT_BORDER, color="0.4", lw=0.8, label="leading order")
        if key == "Lambda_tilde":
            ax.axhline(SMALL_DELTA_ROTATION_BORDER, color="0.6", lw=0.8, ls="-.",
                       label=r"small-$\Delta$ limit $\sqrt{2}$")
        ax.set_xscale("log")
        ax.set_xlabel(r"$\tilde S$" if s_key == "S_tilde" else "$S$")
        ax.set_ylabel(r"$\tilde\Lambda_c$" if s_key == "S_tilde" else r"$\Lambda_c$")
        ax.set_title(f"TT border, {title}")
        ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def run_diagrams(sweeper, settings, out, command, name="full_diagrams") -> dict:
    """:func:`diagrams_study` with its record (the command, the wall time, the sweep's
    counts, the tasks' seconds); writes ``{name}.md`` and ``{name}.png`` under ``out``."""
    import os

    t0 = time.perf_counter()
    result = diagrams_study(sweeper=sweeper, settings=settings)
    result.update(command=command, wall_seconds=time.perf_counter() - t0,
                  sweep=dict(sweeper.stats) if sweeper is not None else None)
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, name + ".md"), "w") as fh:
        fh.write(diagrams_markdown(result))
    plot_diagrams(os.path.join(out, name + ".png"), result)
    return result
