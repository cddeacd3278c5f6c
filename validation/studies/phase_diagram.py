"""The full equations' Fig. 1 at one excess area: the TT border and the VB/TB border in (Ca, λ),
beside the reduced model's with both constraints (the paper's and ``area_f4``).

One task per Ca (:func:`vbtb_border_point`): the TT border λ_c (:func:`bim.critical_lambda` at
``degree``, and at ``check_degree`` for its degree error), then the VB/TB border by bisection
on the kind of :func:`bim.motion`. The bracket starts at ``lam_lo`` (default above the TT
border, ``λ_c (1 + LO_MARGIN)``, 10% above it): TB there means that a VB band at this Ca, if
there is one, ends below ``lam_lo`` (it is not probed closer to the TT border, where transients
outlast ``t_max``); VB there opens a bracket ``[lam_lo,
lam_lo + lam_span]``, widened upwards while its top is VB, then halved until narrower than
``2·lam_tol``. The border is the bracket's middle, its error estimate the half-width; the
bracket ends are classified again at ``check_degree`` and the point is flagged
(``degree_flag``) when one changes kind. A classification that stays "undetermined" (a
transient longer than ``t_max``), or an evolution that leaves the degree's resolution
("unresolved", :class:`bim.EvolutionError`), stops the bisection, with the point flagged, never
guessed. The reduced model's borders are the same bisection on :func:`reduced_motion_point`
(seconds) and its continuation λ_c.

The paper's claim judged here (section "Discussion of TB/VB transition"): "The VB/TB
transition curve does not saturate upon increasing shear rate (or Ca), rather it exhibits a
striking widening."
"""

from __future__ import annotations

import math
import time

import numpy as np

from reduced.units import kappa_from_ca
from validation.studies.motion import check_point, full_motion_point, reduced_motion_point

__all__ = ["PHASE_STUDY", "QUICK_PHASE", "LO_MARGIN", "vbtb_border_point",
           "reduced_vbtb_border", "phase_diagram_study", "phase_diagram_markdown",
           "run_phase_diagram", "plot_phase_diagram_full"]

#: the VB/TB bracket starts this far (relative) above the TT border. Near a Hopf bifurcation a
#: VB cycle is approached at a rate ∝ λ − λ_c: 1% above it (Δ = 0.43, Ca = 1.07, p = 8:
#: λ_c = 8.536) the return map had not converged after 600 strain units (37 cycles)
LO_MARGIN = 0.1

#: the study of ``python -m validation full-phase-diagram --delta 0.43``: 8 log-spaced Ca from
#: 0.5 to 100, the VB/TB border to 0.05 in λ at p = 8 with the TT border and the bracket ends
#: checked at p = 6
PHASE_STUDY = {"cas": tuple(float(c) for c in np.geomspace(0.5, 100.0, 8)), "degree": 8,
               "check_degree": 6, "lam_lo": None, "lam_span": 3.0, "lam_tol": 0.05,
               "t_max": 600.0, "max_widen": 4}
#: a short version (one Ca, p = 6, a wide tolerance, short runs): a smoke run of the machinery
QUICK_PHASE = dict(PHASE_STUDY, cas=(10.0,), degree=6, check_degree=6, lam_tol=1.0,
                   t_max=150.0, max_widen=1)


def _bisect(classify, lam_lo, lam_span, lam_tol, max_widen):
    """Bisection of the VB/TB border on ``classify(lam) -> kind`` from ``lam_lo``: the border
    (or None), the bracket, the evaluations in order and why it stopped."""
    evals = []

    def kind(lam):
        k = classify(lam)
        evals.append({"lam": float(lam), "kind": k})
        return k

    lo = float(lam_lo)
    k_lo = kind(lo)
    if k_lo == "TB":
        return None, (lo, lo), evals, (f"TB already at lambda = {lo:g}, the start of the "
                                       f"bracket: a VB band, if any, ends below it")
    if k_lo != "VB":
        return None, (lo, lo), evals, f"{k_lo} at lambda = {lo:g}, the start of the bracket"
    hi = lo + float(lam_span)
    k_hi = kind(hi)
    widen = 0
    while k_hi == "VB" and widen < max_widen:
        lo, hi = hi, hi + float(lam_span) * 2 ** (widen + 1)
        k_hi = kind(hi)
        widen += 1
    if k_hi != "TB":
        return None, (lo, hi), evals, (f"no VB/TB bracket: VB at lambda = {lo:g}, {k_hi} at "
                                       f"lambda = {hi:g}")
    while hi - lo > 2.0 * float(lam_tol):
        mid = 0.5 * (lo + hi)
        k = kind(mid)
        if k == "VB":
            lo = mid
        elif k == "TB":
            hi = mid
        else:
            return None, (lo, hi), evals, f"{k} at lambda = {mid:g}: the bisection stops"
    return 0.5 * (lo + hi), (lo, hi), evals, ""


def vbtb_border_point(delta, ca, degree=8, lam_lo=None, lam_span=3.0, lam_tol=0.05,
                      t_max=600.0, check_degree=None, max_widen=4) -> dict:
    """The full equations' TT and VB/TB borders at (Δ, Ca) (module docstring).

    Returns
    -------
    dict
        ``tt`` (the TT border: ``lambda_c``, ``kind``, ``error_estimate`` (location plus the
        degree error), ``check`` (λ_c at ``check_degree``); None with ``lam_lo`` given),
        ``lambda`` (the VB/TB border, None where not located), ``error_estimate`` (the
        bracket's half-width), ``bracket``, ``evaluations`` (every λ classified, with its full
        result), ``reason``, ``check`` (the bracket ends' kinds at ``check_degree``),
        ``degree_flag``, ``shape_tail`` (largest over the evaluations), the inputs, ``seconds``.
    """
    import bim

    delta, ca, _ = check_point(delta, ca, 0.0)
    t0 = time.perf_counter()
    p = int(degree)
    q = None if check_degree is None or int(check_degree) == p else int(check_degree)
    tt = None
    if lam_lo is None:
        cr = bim.critical_lambda(delta, kappa_from_ca(ca), p)
        chk = bim.critical_lambda(delta, kappa_from_ca(ca), q) if q is not None else None
        derr = abs(cr.lambda_c - chk.lambda_c) if chk is not None else None
        tt = {"lambda_c": float(cr.lambda_c), "kind": cr.kind,
              "location_error": float(cr.error_estimate), "degree_error": derr,
              "error_estimate": float(cr.error_estimate) + (derr or 0.0),
              "check": None if chk is None else float(chk.lambda_c)}
        lam_lo = round(cr.lambda_c * (1.0 + LO_MARGIN), 6)
    results = {}

    def classify(lam, deg=p):
        try:
            r = full_motion_point(delta, ca, lam, degree=deg, t_max=t_max)
        except bim.EvolutionError as exc:  # not resolved at this degree: a flagged point
            r = {"kind": "unresolved", "reason": str(exc), "shape_tail": None}
        results[(deg, float(lam))] = r
        return r["kind"]

    lam, (lo, hi), evals, why = _bisect(classify, lam_lo, lam_span, lam_tol, max_widen)
    for e in evals:
        e["full"] = results[(p, e["lam"])]
    check = flag = None
    if lam is not None and q is not None:
        check = {"degree": q, "lo": classify(lo, q), "hi": classify(hi, q)}
        flag = not (check["lo"] == "VB" and check["hi"] == "TB")
    tails = [r["shape_tail"] for r in results.values() if r.get("shape_tail") is not None]
    return {"delta": delta, "ca": ca, "degree": p, "tt": tt, "lambda": lam,
            "error_estimate": None if lam is None else 0.5 * (hi - lo), "bracket": [lo, hi],
            "evaluations": evals, "reason": why, "check": check, "degree_flag": flag,
            "shape_tail": max(tails) if tails else None, "lam_lo": float(lam_lo),
            "lam_tol": float(lam_tol), "t_max": float(t_max),
            "seconds": time.perf_counter() - t0}


def reduced_vbtb_border(delta, ca, area_f4=False, lam_lo=None, lam_span=3.0, lam_tol=0.01,
                        max_widen=8) -> dict:
    """The reduced model's TT border (:func:`validation.studies.reduced_points.phase_border`)
    and VB/TB border at (Δ, Ca), by the same bisection on :func:`reduced_motion_point` from
    just above its TT border (a blow-up stops it, as an undetermined kind does)."""
    from validation.studies.reduced_points import phase_border

    delta, ca, _ = check_point(delta, ca, 0.0)
    tt = phase_border(delta, ca, area_f4=area_f4)
    if lam_lo is None:
        lam_lo = (round(tt["lambda_c"] * (1.0 + LO_MARGIN), 6) if tt["lambda_c"] is not None
                  else 1.0)
    lam, (lo, hi), evals, why = _bisect(
        lambda lm: reduced_motion_point(delta, ca, lm, area_f4=area_f4)["kind"],
        lam_lo, lam_span, lam_tol, max_widen)
    return {"delta": delta, "ca": ca, "area_f4": bool(area_f4), "tt": tt, "lambda": lam,
            "error_estimate": None if lam is None else 0.5 * (hi - lo), "bracket": [lo, hi],
            "evaluations": evals, "reason": why}


def phase_diagram_study(delta, sweeper=None, settings=None, finished_only=False) -> dict:
    """The full Fig. 1 at ``delta``: per Ca, the TT border and the VB/TB border
    (:func:`vbtb_border_point`, one task each), and the reduced model's with both constraints.

    ``finished_only``: compute nothing of the full equations; take the tasks already in the
    ``sweeper``'s store (a study still running, or stopped), matched by function and inputs,
    and leave the other Ca out (``missing`` lists them). An entry made by another code version
    than the current one is taken too and says so (``code_version``, ``current_code`` in each
    ``vb_tb_points`` row): the store of a long study may outlive edits of its sources.

    Returns
    -------
    dict
        ``tt_border`` and ``vb_tb_border``: lists of ``{"ca", "lambda", "kind",
        "error_estimate", ...}``; ``reduced``: the same keys for the paper's constraint;
        ``reduced_constraints``: both, under ``"paper"`` and ``"area_f4"``; ``vb_tb_points``
        (the tasks' results in full), ``settings``, ``seconds``.
    """
    st = dict(PHASE_STUDY if settings is None else settings)
    delta = float(delta)
    t0 = time.perf_counter()
    cas = [float(c) for c in st["cas"]]
    inputs = [{"delta": delta, "ca": ca, "degree": int(st["degree"]),
               "lam_span": float(st["lam_span"]), "lam_tol": float(st["lam_tol"]),
               "t_max": float(st["t_max"]), "check_degree": int(st["check_degree"]),
               "max_widen": int(st["max_widen"]),
               **({} if st.get("lam_lo") is None else {"lam_lo": float(st["lam_lo"])})}
              for ca in cas]
    missing = []
    if finished_only:
        from validation.engine.store import canonical_inputs
        from validation.engine.sweep import Task

        if sweeper is None or sweeper.store is None:
            raise ValueError("finished_only needs a sweeper with a result store")
        store = sweeper.store
        entries = []
        for key in store.keys():
            try:
                value, prov = store.read(key)
            except Exception:  # noqa: BLE001 - a corrupt or foreign entry is no result here
                continue
            if prov.get("fn") == Task(vbtb_border_point, {}).name:
                entries.append((prov, value))
        vb = []
        for kw in inputs:
            want = Task(vbtb_border_point, kw)
            same = [(p, v) for p, v in entries if p.get("inputs") == canonical_inputs(kw)]
            if not same:
                missing.append(kw["ca"])
                continue
            prov, value = max(same, key=lambda e: (e[0].get("code_version") ==
                                                    want.code_version(), e[0].get("stored", 0)))
            vb.append(dict(value, code_version=prov.get("code_version"),
                           current_code=prov.get("code_version") == want.code_version(),
                           task_seconds=prov.get("seconds")))
        cas = [r["ca"] for r in vb]
    else:
        vb = ([vbtb_border_point(**kw) for kw in inputs] if sweeper is None else
              sweeper.map(vbtb_border_point, inputs, desc=f"Fig. 1 borders delta={delta:g}"))
    tt = [{"ca": r["ca"], "lambda": r["tt"]["lambda_c"], "kind": r["tt"]["kind"],
           "error_estimate": r["tt"]["error_estimate"], "degree_error": r["tt"]["degree_error"]}
          for r in vb if r["tt"] is not None]
    vb_rows = [{"ca": r["ca"], "lambda": r["lambda"], "kind": "VB/TB",
                "error_estimate": r["error_estimate"], "degree_flag": r["degree_flag"],
                "shape_tail": r["shape_tail"], "reason": r["reason"]} for r in vb]
    reduced = {}
    for name, a4 in (("paper", False), ("area_f4", True)):
        red = [reduced_vbtb_border(delta, c, area_f4=a4, lam_span=float(st["lam_span"]))
               for c in cas]
        reduced[name] = {
            "tt_border": [{"ca": r["ca"], "lambda": r["tt"]["lambda_c"], "kind": r["tt"]["kind"],
                           "error_estimate": None} for r in red],
            "vb_tb_border": [{"ca": r["ca"], "lambda": r["lambda"], "kind": "VB/TB",
                              "error_estimate": r["error_estimate"], "reason": r["reason"]}
                             for r in red]}
    return {"delta": delta, "tt_border": tt, "vb_tb_border": vb_rows,
            "reduced": reduced["paper"], "reduced_constraints": reduced,
            "vb_tb_points": vb, "missing": missing,
            "settings": {k: (list(v) if isinstance(v, tuple) else v) for k, v in st.items()},
            "seconds": time.perf_counter() - t0}


def phase_diagram_markdown(result) -> str:
    """The borders per Ca as a Markdown table: full TT and VB/TB (with the VB/TB error or why it
    is missing), the reduced model's (``result["reduced"]``: the constraint it names)."""
    def f(v):
        return "-" if v is None else f"{v:.4g}"

    red = result["reduced"]
    tt = {r["ca"]: r for r in result["tt_border"]}
    rtt = {r["ca"]: r for r in red["tt_border"]}
    rvb = {r["ca"]: r for r in red["vb_tb_border"]}
    lines = [f"Fig. 1 at Delta = {result['delta']:g}; reduced model: "
             f"{result.get('reduced_constraint', 'paper')}'s constraint", "",
             "| Ca | full TT | full VB/TB | error | reduced TT | reduced VB/TB | note |",
             "|---|---|---|---|---|---|---|"]
    for r in result["vb_tb_border"]:
        ca = r["ca"]
        note = r.get("reason") or ("degree check failed" if r.get("degree_flag") else "")
        lines.append(f"| {ca:.4g} | {f(tt.get(ca, {}).get('lambda'))} | {f(r['lambda'])} | "
                     f"{f(r['error_estimate'])} | {f(rtt.get(ca, {}).get('lambda'))} | "
                     f"{f(rvb.get(ca, {}).get('lambda'))} | {note} |")
    if result.get("missing"):
        left = ", ".join(f"{c:.4g}" for c in result["missing"])
        lines += ["", f"Not finished (left out): Ca = {left}"]
    return "\n".join(lines) + "\n"


def run_phase_diagram(sweeper, delta, settings, out, command, finished_only=False,
                      store=None) -> dict:
    """:func:`phase_diagram_study` with its record: the command, the store, the wall time and
    the sweep's counts; writes ``full_phase_diagram_delta{Δ}.md`` and ``.png`` under ``out``."""
    import os

    t0 = time.perf_counter()
    result = phase_diagram_study(delta, sweeper=sweeper, settings=settings,
                                 finished_only=finished_only)
    result["reduced_constraint"] = "paper"
    result.update(command=command, store=store, finished_only=bool(finished_only),
                  wall_seconds=time.perf_counter() - t0,
                  sweep=dict(sweeper.stats) if sweeper is not None else None,
                  task_seconds=sum(float(r.get("task_seconds") or r.get("seconds") or 0.0)
                                   for r in result["vb_tb_points"]))
    os.makedirs(out, exist_ok=True)
    name = f"full_phase_diagram_delta{float(delta):g}"
    with open(os.path.join(out, name + ".md"), "w") as fh:
        fh.write(phase_diagram_markdown(result))
    plot_phase_diagram_full(os.path.join(out, name + ".png"), result)
    return result


def plot_phase_diagram_full(path, result):
    """The full Fig. 1 (TT border, VB/TB border) beside the reduced model's with both
    constraints and the leading-order theory's TT border, in (Ca, λ)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from reduced.lot import lot_lambda_c

    fig, ax = plt.subplots(figsize=(6.4, 4.6))

    def curve(rows, **kw):
        pts = [(r["ca"], r["lambda"]) for r in rows if r.get("lambda") is not None]
        if pts:
            x, y = zip(*pts, strict=True)
            ax.plot(x, y, **kw)

    tt = [r for r in result["tt_border"] if r.get("lambda") is not None]
    if tt:
        ax.errorbar([r["ca"] for r in tt], [r["lambda"] for r in tt],
                    yerr=[r.get("error_estimate") or 0.0 for r in tt], color="C0", marker="o",
                    capsize=2, label="full: TT border (error: location + degree)")
    curve(result["vb_tb_border"], color="C3", marker="s", label="full: VB/TB border")
    # a motion at the bracket's start already tumbling: any VB band ends below that λ
    ends = [(p["ca"], p["lam_lo"]) for p in result.get("vb_tb_points", [])
            if p.get("lambda") is None and p.get("lam_lo") is not None
            and [e["kind"] for e in p.get("evaluations", [])][:1] == ["TB"]]
    if ends:
        x, y = zip(*ends, strict=True)
        ax.plot(x, y, "v", color="C3", mfc="none", ms=8,
                label="full: TB there (a VB band ends below)")
    for name, ls in (("paper", "--"), ("area_f4", ":")):
        red = result["reduced_constraints"].get(name, {})
        lab = "paper's constraint" if name == "paper" else "f4 area in the constraint"
        curve(red.get("tt_border", []), color="C0", ls=ls, label=f"reduced ({lab}): TT")
        curve(red.get("vb_tb_border", []), color="C3", ls=ls, label=f"reduced ({lab}): VB/TB")
    cas = [r["ca"] for r in result["vb_tb_border"]] or [1.0]
    lot = lot_lambda_c(result["delta"])
    if math.isfinite(lot):
        ax.axhline(lot, color="0.5", lw=0.8, label="leading order: TT border")
    ax.set_xscale("log")
    ax.set_xlim(min(cas) / 1.5, max(cas) * 1.5)
    ax.set_xlabel("Ca")
    ax.set_ylabel(r"$\lambda$")
    ax.set_title(f"Fig. 1 from the full equations, $\\Delta$ = {result['delta']:g}")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
