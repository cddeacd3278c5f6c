"""Fig. 1 at Δ = 0.43 from the full equations beside the reduced model (issue 9 c).

Two parts, each a set of independent tasks (module-level functions of plain data returning
plain data, listed in :mod:`validation.tasks`, so :class:`validation.engine.sweep.Sweeper`
runs and stores them unchanged):

Border. The full equations' TT border λ_c(Ca) at each Ca of :data:`FIG1_STUDY` is one
:func:`validation.studies.full_points.full_lambda_c_kappa` task per degree (κ̄ = ε/Ca,
ε = √Δ; the march runs at p = 6 and the location at p). Each point records its kind
(fold/Hopf), its location error, the shape tail of the state below λ_c
(:func:`validation.studies.shape.shape_tail`, against :data:`validation.studies.shape.TAIL_TOL`)
and a degree error (the same point at a second degree). The border monitors the TT block
(symmetry class 0, the in-plane inversion-even modes) like ``QUICK_STUDY``; :func:`block_check`
computes the spectrum of all four classes at a state just below λ_c, so that a class that goes
unstable first would be seen. The reduced border is
:func:`validation.studies.reduced_points.phase_border` (``reduced.stability``), and beside it
the border of the reduced model with the f4 part of the excess area in its constraint
(:func:`reduced.figures.tt_border` with ``area_f4``; a few seconds, not a task).

Motion above the border: the tasks of :mod:`validation.studies.motion` at the points of
:data:`FIG1_STUDY` (:func:`evolution_study`).
"""

from __future__ import annotations

import time

import numpy as np

from reduced.units import ca_from_kappa_bar, eps_from_delta, kappa_bar_from_ca, kappa_from_ca
from validation.engine.output import settings_record
from validation.studies.full import pyplot
from validation.studies.full_points import full_lambda_c_kappa
from validation.studies.motion import check_point, full_evolution_point, reduced_start
from validation.studies.shape import TAIL_TOL, shape_tail

__all__ = ["DELTA", "FIG1_STUDY", "QUICK_FIG1", "block_check", "border_inputs", "border_study",
           "evolution_study", "run_fig1", "fig1_markdown", "plot_fig1"]

#: the paper's Fig. 1
DELTA = 0.43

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


# --------------------------------------------------------------------------- tasks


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

    delta, ca, lam = check_point(delta, ca, lam)
    t0 = time.perf_counter()
    lams = float(lam_start) * (lam / float(lam_start)) ** (np.arange(1, int(n_steps) + 1)
                                                          / int(n_steps))
    try:
        tt = bim.tank_treading(delta, float(lam_start), kappa_from_ca(ca), int(degree))
        for lm in lams:
            tt = bim.tank_treading(delta, float(lm), kappa_from_ca(ca), int(degree),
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


# --------------------------------------------------------------------------- studies


def _map(sweeper, fn, inputs, desc):
    if sweeper is None:
        return [fn(**kw) for kw in inputs]
    return sweeper.map(fn, inputs, desc=desc)


def border_inputs(settings=None) -> list:
    """The inputs of the full border's
    :func:`validation.studies.full_points.full_lambda_c_kappa` tasks: every Ca at ``degree``,
    then every Ca at ``check_degree``."""
    st = dict(FIG1_STUDY if settings is None else settings)
    delta = float(st["delta"])
    eps = eps_from_delta(delta)
    degrees = [int(st["degree"])] + ([int(st["check_degree"])]
                                     if int(st["check_degree"]) != int(st["degree"]) else [])
    return [{"delta": delta, "kappa_bar": kappa_bar_from_ca(ca, eps), "degree": p,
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
    ``reduced_curve_area_f4`` (the same Ca, the f4 area in the constraint),
    ``block_checks``, ``seconds``. ``lambda_c_results``: the full λ_c tasks' results, given
    (in the order of :func:`border_inputs`) instead of computed (e.g. read from a store
    written by an earlier code version).
    """
    from reduced.figures import tt_border
    from validation.studies.reduced_points import phase_border

    st = dict(FIG1_STUDY if settings is None else settings)
    t0 = time.perf_counter()
    delta = float(st["delta"])
    eps = eps_from_delta(delta)
    cas = [float(c) for c in st["cas"]]
    degrees = [int(st["degree"])] + ([int(st["check_degree"])]
                                     if int(st["check_degree"]) != int(st["degree"]) else [])

    inputs = border_inputs(st)
    res = (_map(sweeper, full_lambda_c_kappa, inputs, f"full border delta={delta:g}")
           if lambda_c_results is None else list(lambda_c_results))
    if len(res) != len(inputs):
        raise ValueError(f"{len(res)} lambda_c results given for {len(inputs)} tasks")
    by = {(r["degree"], round(ca_from_kappa_bar(r["kappa_bar"], eps), 12)): r for r in res}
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
        rows.append({"ca": ca, "kappa_bar": kappa_bar_from_ca(ca, eps), "full": f, "check": g,
                     "reduced": r,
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
            "reduced_curve": red, "reduced_curve_area_f4": tt_border(delta, rcas, area_f4=True),
            "block_checks": checks, "seconds": time.perf_counter() - t0}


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
    result = {"settings": settings_record(st),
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
    """Left: full and reduced borders in the (Ca, λ) plane (log Ca), the reduced one with the
    paper's constraint and with the f4 area (computed at the reduced curve's Ca when the result
    does not carry it: a few seconds), the evolution points marked by the full classification
    (filled) and the reduced one (open, offset). Right: ψ(t) of each full run (solid) and the
    reduced model from the same start (dashed)."""
    from reduced.figures import CONSTRAINT_LABELS, tt_border

    plt = pyplot()
    b, e = result["border"], result["evolution"]
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.8))
    ax = axes[0]
    f4 = b.get("reduced_curve_area_f4")
    if f4 is None:
        f4 = tt_border(b["delta"], sorted({r["ca"] for r in b["reduced_curve"]}), area_f4=True)
    for curve, area_f4, style in ((b["reduced_curve"], False, "k-"), (f4, True, "k--")):
        rc = sorted((r for r in curve if r["lambda_c"] is not None), key=lambda r: r["ca"])
        ax.plot([r["ca"] for r in rc], [r["lambda_c"] for r in rc], style, lw=1.2,
                label=f"reduced model: TT border, {CONSTRAINT_LABELS[area_f4]}")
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
