"""The full equations' Fig. 1 at one excess area: the TT border and the VB/TB border in (Ca, λ),
beside the reduced model's with both constraints (the paper's and ``area_f4``).

The TT border is :mod:`validation.studies.fig1`'s (``critical_lambda`` at each Ca). The VB/TB
border is located at each Ca by bisection on the classification of :func:`bim.motion`
(:func:`vbtb_border_point`): from a bracket ``[lam_lo, lam_hi]`` whose ends are VB and TB
(widened upwards while the top is not TB), halved until narrower than ``2·lam_tol``; the
border is the bracket's middle, its error estimate the half-width plus, where the ends were
also classified at ``check_degree``, nothing more when they keep their kinds there (else the
point is flagged ``degree_flag``). A classification that stays "undetermined" (a transient
longer than ``t_max``) ends the bisection with that point flagged, never guessed. The
reduced model's border is the same bisection on :func:`reduced_motion_point` (seconds).

The paper's claim judged here (section "Discussion of TB/VB transition"): "The VB/TB
transition curve does not saturate upon increasing shear rate (or Ca), rather it exhibits a
striking widening."
"""

from __future__ import annotations

import math
import time

import numpy as np

from validation.studies.motion import check_point, full_motion_point, reduced_motion_point

__all__ = ["PHASE_STUDY", "QUICK_PHASE", "vbtb_border_point", "reduced_vbtb_border",
           "phase_diagram_study", "plot_phase_diagram_full"]

#: the study of ``python -m validation full-phase-diagram --delta 0.43``: 8 log-spaced Ca from
#: 0.5 to 100, the VB/TB border to 0.05 in λ at p = 8 with the bracket ends checked at p = 6
PHASE_STUDY = {"cas": tuple(float(c) for c in np.geomspace(0.5, 100.0, 8)), "degree": 8,
               "check_degree": 6, "lam_lo": 8.0, "lam_hi": 12.0, "lam_tol": 0.05,
               "t_max": 600.0, "max_widen": 4}
#: a short version (one Ca, p = 6, a wide tolerance, short runs): a smoke run of the machinery
QUICK_PHASE = dict(PHASE_STUDY, cas=(10.0,), degree=6, check_degree=6, lam_tol=1.0,
                   t_max=150.0, max_widen=1)


def _bisect(classify, lam_lo, lam_hi, lam_tol, max_widen):
    """Bisection of the VB/TB border on ``classify(lam) -> kind``; the evaluations in order."""
    evals = []

    def kind(lam):
        k = classify(lam)
        evals.append({"lam": float(lam), "kind": k})
        return k

    lo, hi = float(lam_lo), float(lam_hi)
    k_lo, k_hi = kind(lo), kind(hi)
    widen = 0
    while k_hi == "VB" and widen < max_widen:
        lo, k_lo = hi, k_hi
        hi = hi + (hi - float(lam_lo))
        k_hi = kind(hi)
        widen += 1
    if k_lo != "VB" or k_hi != "TB":
        return None, (lo, hi), evals, (f"no VB/TB bracket: {k_lo} at lambda = {lo:g}, "
                                       f"{k_hi} at lambda = {hi:g}")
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


def vbtb_border_point(delta, ca, degree=8, lam_lo=8.0, lam_hi=12.0, lam_tol=0.05,
                      t_max=600.0, check_degree=None, max_widen=4) -> dict:
    """The full equations' VB/TB border at (Δ, Ca): bisection on the kind of
    :func:`bim.motion` (module docstring).

    Returns
    -------
    dict
        ``lambda`` (None where not located), ``error_estimate`` (the bracket's half-width),
        ``bracket``, ``evaluations`` (every λ classified, with its full result), ``reason``,
        ``check`` (the bracket ends at ``check_degree``: their kinds), ``degree_flag`` (an end
        changed kind at ``check_degree``), ``shape_tail`` (largest over the evaluations),
        the inputs and ``seconds``.
    """
    delta, ca, _ = check_point(delta, ca, 0.0)
    t0 = time.perf_counter()
    results = {}

    def classify(lam, p=int(degree)):
        r = full_motion_point(delta, ca, lam, degree=p, t_max=t_max)
        results[(p, float(lam))] = r
        return r["kind"]

    lam, (lo, hi), evals, why = _bisect(classify, lam_lo, lam_hi, lam_tol, max_widen)
    for e in evals:
        e["full"] = results[(int(degree), e["lam"])]
    check, flag = None, None
    if lam is not None and check_degree is not None and int(check_degree) != int(degree):
        check = {"degree": int(check_degree), "lo": classify(lo, int(check_degree)),
                 "hi": classify(hi, int(check_degree))}
        flag = not (check["lo"] == "VB" and check["hi"] == "TB")
    tails = [r["shape_tail"] for r in results.values() if r.get("shape_tail") is not None]
    return {"delta": delta, "ca": ca, "degree": int(degree), "lambda": lam,
            "error_estimate": None if lam is None else 0.5 * (hi - lo), "bracket": [lo, hi],
            "evaluations": evals, "reason": why, "check": check, "degree_flag": flag,
            "shape_tail": max(tails) if tails else None, "lam_tol": float(lam_tol),
            "t_max": float(t_max), "seconds": time.perf_counter() - t0}


def reduced_vbtb_border(delta, ca, area_f4=False, lam_lo=8.0, lam_hi=12.0, lam_tol=0.01,
                        max_widen=8) -> dict:
    """The reduced model's VB/TB border at (Δ, Ca), by the same bisection on
    :func:`reduced_motion_point` (a blow-up stops it, as an undetermined kind does)."""
    delta, ca, _ = check_point(delta, ca, 0.0)
    lam, (lo, hi), evals, why = _bisect(
        lambda lm: reduced_motion_point(delta, ca, lm, area_f4=area_f4)["kind"],
        lam_lo, lam_hi, lam_tol, max_widen)
    return {"delta": delta, "ca": ca, "area_f4": bool(area_f4), "lambda": lam,
            "error_estimate": None if lam is None else 0.5 * (hi - lo), "bracket": [lo, hi],
            "evaluations": evals, "reason": why}


def phase_diagram_study(delta, sweeper=None, settings=None, tt_border=True) -> dict:
    """The full Fig. 1 at ``delta``: TT border (``critical_lambda`` per Ca, as
    :func:`validation.studies.fig1.border_study`), VB/TB border per Ca
    (:func:`vbtb_border_point`), the reduced model's borders with both constraints.

    Returns
    -------
    dict
        ``tt_border`` and ``vb_tb_border``: lists of ``{"ca", "lambda", "kind",
        "error_estimate", ...}``; ``reduced``: the same keys for the paper's constraint;
        ``reduced_constraints``: both, under ``"paper"`` and ``"area_f4"``; ``vb_tb_points``
        (the bisections in full), ``settings``, ``seconds``.
    """
    from validation.studies.fig1 import FIG1_STUDY, border_study
    from validation.studies.reduced_points import phase_border

    st = dict(PHASE_STUDY if settings is None else settings)
    delta = float(delta)
    t0 = time.perf_counter()
    cas = [float(c) for c in st["cas"]]

    def run(fn, inputs, desc):
        if sweeper is None:
            return [fn(**kw) for kw in inputs]
        return sweeper.map(fn, inputs, desc=desc)

    tt = []
    if tt_border:
        b = border_study(sweeper, dict(FIG1_STUDY, delta=delta, cas=tuple(cas),
                                       reduced_cas=tuple(cas), degree=int(st["degree"]),
                                       check_degree=int(st["check_degree"]),
                                       block_check_cas=()))
        for row in b["rows"]:
            f = row["full"]
            tt.append({"ca": row["ca"], "lambda": f.get("lambda_c"), "kind": f.get("kind"),
                       "error_estimate": row["degree_error"], "shape_tail": f.get("tail")})
    vb = run(vbtb_border_point,
             [{"delta": delta, "ca": ca, "degree": int(st["degree"]),
               "lam_lo": float(st["lam_lo"]), "lam_hi": float(st["lam_hi"]),
               "lam_tol": float(st["lam_tol"]), "t_max": float(st["t_max"]),
               "check_degree": int(st["check_degree"]), "max_widen": int(st["max_widen"])}
              for ca in cas], f"VB/TB border delta={delta:g}")
    vb_rows = [{"ca": r["ca"], "lambda": r["lambda"], "kind": "VB/TB",
                "error_estimate": r["error_estimate"], "degree_flag": r["degree_flag"],
                "shape_tail": r["shape_tail"], "reason": r["reason"]} for r in vb]
    reduced = {}
    for name, a4 in (("paper", False), ("area_f4", True)):
        # the area_f4 input only where set: the paper's model keeps its task keys
        tt_red = run(phase_border, [{"delta": delta, "ca": c, **({"area_f4": True} if a4 else
                                                                {})} for c in cas],
                     f"reduced TT border ({name})")
        vb_red = [reduced_vbtb_border(delta, c, area_f4=a4, lam_lo=float(st["lam_lo"]),
                                      lam_hi=float(st["lam_hi"])) for c in cas]
        reduced[name] = {
            "tt_border": [{"ca": r["ca"], "lambda": r.get("lambda_c"), "kind": r.get("kind"),
                           "error_estimate": None} for r in tt_red],
            "vb_tb_border": [{"ca": r["ca"], "lambda": r["lambda"], "kind": "VB/TB",
                              "error_estimate": r["error_estimate"], "reason": r["reason"]}
                             for r in vb_red]}
    return {"delta": delta, "tt_border": tt, "vb_tb_border": vb_rows,
            "reduced": reduced["paper"], "reduced_constraints": reduced,
            "vb_tb_points": vb, "settings": {k: (list(v) if isinstance(v, tuple) else v)
                                             for k, v in st.items()},
            "seconds": time.perf_counter() - t0}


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

    curve(result["tt_border"], color="C0", marker="o", label="full: TT border")
    curve(result["vb_tb_border"], color="C3", marker="s", label="full: VB/TB border")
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
