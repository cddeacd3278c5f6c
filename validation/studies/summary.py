"""The headline verdict: Tables 1 and 2 from the stored full-equation studies (no new full solves).

:func:`build_summary` reads, from a data folder (the repository's ``data/``):
``full_lambda_c0.json`` (``scripts/full_lambda_c0.py``), ``full_cainf.json`` and
``full_cainf_critical.json`` (``scripts/full_cainf.py``), ``full_angles.json``
(``scripts/full_study.py --part angles``), ``full_resolution.json``
(``scripts/full_resolution.py``) and, when present, ``full_fig1.json``, ``full_cainf_degree4.json``,
``full_cainf_terms.json`` and ``reduced_area_constraint.json``
(:mod:`validation.studies.area_constraint`). It computes the reduced model's λ_c at the same Δ
and its small-Δ asymptotic fit (:func:`reduced.tables.fit_small_delta` on
:data:`reduced.tables.SMALL_DELTAS`, a few minutes), fits ``s/ε + o + c·ε`` to the full λ_c0
and λ_c∞ (free, and with the slope fixed at the closed form), and states each offset's verdict:
supported when within :data:`OFFSET_SUPPORT_SIGMA` standard errors of the full equations'.
With the two-constraint study it also judges the paper's convergence claim
(:func:`validation.studies.convergence_claim.convergence_claim`, key ``convergence_claim``).

:func:`write_summary` writes the result to ``full_summary.json`` in the data folder and, byte
for byte, to the package data :data:`STORED_SUMMARY` (which the errata report quotes after
``pip install``), with the plot ``docs/img/full_lambda_c.png``; :data:`SUMMARY_COMMAND` remakes
both. :func:`load_stored_summary` reads the package copy.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from reduced.units import eps_from_delta

__all__ = ["FIT_MAX_DELTA", "OFFSET_SUPPORT_SIGMA", "SUMMARY_COMMAND", "SUMMARY_SCRIPT",
           "STORED_SUMMARY", "SUMMARY_NAME", "build_summary", "write_summary", "plot_summary",
           "load_stored_summary"]

#: largest Δ in the fits ``s/ε + o + c·ε`` (the issue's "small Δ"): larger Δ (the range
#: where the full λ_c is still resolved) are tabulated and plotted, not fitted
FIT_MAX_DELTA = 0.1
#: standard errors of the full equations' offset within which an offset counts as supported
OFFSET_SUPPORT_SIGMA = 2.0
#: the script that remakes the summary, and its command (both recorded in the file)
SUMMARY_SCRIPT = "scripts/full_summary.py"
SUMMARY_COMMAND = "python scripts/full_summary.py"
#: the summary's file name, in the data folder and in the package data
SUMMARY_NAME = "full_summary.json"
#: the package copy of the stored summary (package data: ships with the wheel)
STORED_SUMMARY = Path(__file__).resolve().parent.parent / "data" / SUMMARY_NAME
#: the stored studies the summary reads (file names in the data folder)
STUDY_FILES = ("full_lambda_c0.json", "full_cainf.json", "full_cainf_critical.json",
               "full_angles.json", "full_resolution.json", "full_fig1.json",
               "reduced_area_constraint.json", "full_cainf_degree4.json",
               "full_cainf_terms.json")


def _load(data_dir, name):
    path = os.path.join(data_dir, name)
    if not os.path.exists(path):
        return None
    with open(path) as fh:
        return json.load(fh)


def _fmt(v, spec=".3f"):
    return "—" if v is None else format(v, spec)


def _slope(x, y, mask):
    """Least-squares slope of log y against log x over ``mask`` (None below two points)."""
    if mask.sum() < 2:
        return None
    return float(np.polyfit(np.log(x[mask]), np.log(y[mask]), 1)[0])


def load_stored_summary(path=STORED_SUMMARY) -> dict | None:
    """The stored summary (package data, made by :data:`SUMMARY_COMMAND`), or None if absent."""
    if not os.path.exists(path):
        return None
    with open(path) as fh:
        return json.load(fh)


def _per_delta(out, c0, ci, cic):
    """λ_c0 and λ_c∞ per Δ (the best-resolved degree) beside the reduced model's, and the
    reduced model's small-Δ asymptotic fit."""
    from reduced.tables import SMALL_DELTAS, fit_small_delta
    from validation.studies.fits import lambda_cinf_from_scans
    from validation.studies.reduced_points import lambda_c_point

    parts = {}
    if c0 is not None:
        out["sources"]["lambda_c0"] = c0["command"]
        if "best" not in c0:
            raise ValueError("data/full_lambda_c0.json has no 'best' rows: remake it with "
                             "python scripts/full_lambda_c0.py (--merge keeps its rows)")
        parts["lambda_c0"] = [{"delta": b["delta"], "lambda_c": b["lambda_c0"],
                               "error": math.hypot(b["error"], b.get("degree_error") or 0.0),
                               "degree": b["degree"], "tail": b["tail"], "kind": "fold",
                               "degree_error": b.get("degree_error")}
                              for b in c0.get("best", [])]
    if ci is not None or cic is not None:
        out["sources"]["lambda_cinf"] = [x["command"] for x in (ci, cic) if x is not None]
        rows = lambda_cinf_from_scans([] if ci is None else ci["scans"],
                                      [] if cic is None else cic["points"])
        parts["lambda_cinf"] = [{"delta": r["delta"], "lambda_c": r["lambda_c"],
                                 "error": r["error"], "degree": r["degree"],
                                 "tail": r["tail"], "kind": r["kind"],
                                 "kappa_error": r["kappa_error"],
                                 "degree_error": r["degree_error"],
                                 "interpolation_error": r["interpolation_error"],
                                 "crossings": r["crossings"]}
                                for r in rows if r["lambda_c"] is not None]
    red_asym = {}
    for key, ca in (("lambda_c0", 0.0), ("lambda_cinf", math.inf)):
        pts = parts.get(key, [])
        for p in pts:
            p["reduced"] = lambda_c_point(p["delta"], ca)[0]
            p["gap"] = p["lambda_c"] - p["reduced"]
        small = [lambda_c_point(d, ca)[0] for d in SMALL_DELTAS]
        red_asym[key] = fit_small_delta(SMALL_DELTAS, small)["three_term"]
    out["per_delta"] = parts
    out["reduced_small_delta_fit"] = red_asym
    return parts, red_asym


def _fits(parts, red_asym, slopes, paper):
    """The fits s/ε + o + c·ε (free, and slope fixed) of the full λ_c at Δ ≤ FIT_MAX_DELTA."""
    from validation.studies.fits import fit_fixed_slope, fit_inverse_eps

    fits = {}
    for key in ("lambda_c0", "lambda_cinf"):
        pts = [p for p in parts.get(key, []) if p["delta"] <= FIT_MAX_DELTA]
        if len(pts) < 3:
            fits[key] = None
            continue
        d = [p["delta"] for p in pts]
        v = [p["lambda_c"] for p in pts]
        err = [max(p["error"] or 0.0, 1e-6) for p in pts]
        free = fit_inverse_eps(d, v, err)
        o, c, oe, om = fit_fixed_slope(d, v, slopes[key], err)
        red_same = fit_inverse_eps(d, [p["reduced"] for p in pts])
        ro = fit_fixed_slope(d, [p["reduced"] for p in pts], slopes[key])[0]
        fits[key] = {"free": {k: free[k] for k in ("slope", "offset", "eps_coeff",
                                                   "slope_error_points", "offset_error_points",
                                                   "slope_error_residual",
                                                   "offset_error_residual")},
                     "fixed_slope": {"slope": slopes[key], "offset": o, "eps_coeff": c,
                                     "offset_error": oe, "offset_model_error": om},
                     "reduced_same_delta": {"free_slope": red_same["slope"],
                                            "free_offset": red_same["offset"],
                                            "fixed_slope_offset": ro},
                     "deltas": d}
        f = fits[key]
        fp = paper[key]["Present"]
        ra = red_asym[key]
        f["offset_distance_sigma"] = {
            "printed": abs(fp["offset"] - o) / oe,
            "reduced_small_delta": abs(ra["offset"] - o) / oe}
        f["slope_within_error"] = bool(abs(free["slope"] - slopes[key]) <=
                                       2.0 * free["slope_error_points"])
    return fits


def _headline(out, parts, fits, red_asym, slopes, paper, rac):
    """The Tables 1-2 Markdown, the per-Δ table and the verdict of each offset."""
    lines = []
    corrected = {} if rac is None else {
        {"ca0": "lambda_c0", "cainf": "lambda_cinf"}[k]: v["reduced+f4"]["small_delta"]
        for k, v in rac["offsets"].items()}
    if rac is not None:
        out["sources"]["reduced_area_constraint"] = rac["command"]
    lines += ["| quantity | full equations (this project) | reduced model (paper's "
              "coefficients) | reduced model, f4 area in its constraint | printed "
              "(Tables 1, 2) |", "|---|---|---|---|---|"]
    for key, name in (("lambda_c0", "λ_c0 (Ca → 0)"), ("lambda_cinf", "λ_c∞ (Ca → ∞)")):
        f, ra, fp = fits.get(key), red_asym[key], paper[key]["Present"]
        if f is None:
            lines.append(f"| {name} | fewer than 3 Δ ≤ {FIT_MAX_DELTA:g} stored | | |")
            continue
        fr = f["free"]
        lines.append(f"| {name} slope (free fit) | {fr['slope']:.3f} ± "
                     f"{fr['slope_error_points']:.2g} (closed form {slopes[key]:.4f}) | "
                     f"{ra['slope']:.4f} | | {fp['slope']} |")
        fx = f["fixed_slope"]
        co = corrected.get(key)
        lines.append(f"| {name} offset, slope fixed at the closed form | "
                     f"**{fx['offset']:.3f} ± {fx['offset_error']:.2g}**"
                     f" | {ra['offset']:.3f} | {_fmt(co)} | {fp['offset']} |")
    lines += ["", "Per Δ (full: the best-resolved degree; error = extrapolation in κ̄ + "
              f"location + degree, in quadrature; the fits use Δ ≤ {FIT_MAX_DELTA:g}):", "",
              "| limit | Δ | full λ_c | ± | of which p | p | tail | reduced | full − reduced "
              "| kind |", "|---|---|---|---|---|---|---|---|---|---|"]
    for key, name in (("lambda_c0", "Ca → 0"), ("lambda_cinf", "Ca → ∞")):
        for p in parts.get(key, []):
            pe = p.get("degree_error")  # None: one degree only, no p error in ±
            lines.append(f"| {name} | {p['delta']:g} | {p['lambda_c']:.3f} | "
                         f"{_fmt(p['error'], '.2g')} | "
                         f"{'not measured' if pe is None else format(pe, '.2g')} | "
                         f"{p['degree']} | {p['tail']:.1e} | "
                         f"{p['reduced']:.3f} | {p['gap']:+.3f} | {p['kind']} |")
    for key in ("lambda_c0", "lambda_cinf"):
        f = fits.get(key)
        if f is None:
            continue
        ds = f["offset_distance_sigma"]
        fx = f["fixed_slope"]
        ra = red_asym[key]
        fp = paper[key]["Present"]
        threshold = OFFSET_SUPPORT_SIGMA
        verdict, supported = [], []
        cands = [("printed", fp["offset"], ds["printed"]),
                 ("reduced model's", ra["offset"], ds["reduced_small_delta"])]
        for nm, val, sig in cands:
            ok = sig <= threshold
            verdict.append(f"the {nm} offset {val:.3f} is {sig:.1f} standard errors away "
                           f"({'supported' if ok else 'not supported'})")
            if ok:
                supported.append(nm)
        out.setdefault("verdict", {})[key] = (
            f"{key}: full-equation offset {fx['offset']:.3f} ± {fx['offset_error']:.2g} "
            f"(slope fixed at {fx['slope']:.4f}); " + "; ".join(verdict)
            + f" (threshold {threshold:g} standard errors): the full equations support "
            + (" and ".join(f"the {n} offset" for n in supported) if supported else
               "neither offset") + ".")
        if corrected.get(key) is not None:
            sig_c = abs(corrected[key] - fx["offset"]) / fx["offset_error"]
            ds["reduced_f4_constraint"] = sig_c
            out["verdict"][key] += (
                f" The reduced model with the f4 part of the excess area in its constraint "
                f"(data/reduced_area_constraint.json) has the offset {corrected[key]:.3f}, "
                f"{sig_c:.1f} standard errors away ("
                + ("within" if sig_c <= threshold else "beyond") + " the threshold).")
        lines += ["", out["verdict"][key]]
    return lines


def _degree4(out, parts, deg4):
    """λ_c∞ with the shape truncated at degree 4, beside the best-resolved and the reduced."""
    lines = []
    if deg4 is not None and parts.get("lambda_cinf"):
        out["sources"]["lambda_cinf_degree4"] = deg4["command"]
        best = {p["delta"]: p for p in parts["lambda_cinf"]}
        rows4 = []
        for pt in deg4["points"]:
            b = best.get(float(pt["delta"]))
            if pt.get("lambda_c") is None or b is None:
                continue
            rows4.append({"delta": float(pt["delta"]), "kappa_bar": pt["kappa_bar"],
                          "degree4": pt["lambda_c"], "full": b["lambda_c"],
                          "full_degree": b["degree"], "reduced": b["reduced"],
                          "degree4_minus_full": pt["lambda_c"] - b["lambda_c"],
                          "degree4_minus_reduced": pt["lambda_c"] - b["reduced"]})
        out["lambda_cinf_degree4"] = rows4
        if rows4:
            lines += ["", "Ca → ∞ with the shape truncated at degree 4 (the reduced model's "
                          "harmonics, exact geometry; velocity and tension cut at degree 4 "
                          "too: `bim.critical_lambda` at p = 4, "
                          f"κ̄ = {rows4[0]['kappa_bar']:g}):", "",
                      "| Δ | p = 4 | full (best p) | reduced | p = 4 − full | p = 4 − reduced |",
                      "|---|---|---|---|---|---|"]
            for r in rows4:
                lines.append(f"| {r['delta']:g} | {r['degree4']:.3f} | {r['full']:.3f} "
                             f"(p = {r['full_degree']}) | {r['reduced']:.3f} | "
                             f"{r['degree4_minus_full']:+.3f} | "
                             f"{r['degree4_minus_reduced']:+.3f} |")
            d_full = max(abs(r["degree4_minus_full"]) for r in rows4)
            d_red = min(abs(r["degree4_minus_reduced"]) for r in rows4)
            where = ("in the degree-2 and degree-4 dynamics, not in the higher harmonics the "
                     "reduced model leaves out" if d_full < d_red else
                     "not settled by the degree-4 truncation")
            out["verdict"]["lambda_cinf_degree4"] = (
                f"Truncated at degree 4 the full equations move λ_c∞ by at most {d_full:.3f} "
                f"from the best-resolved value, and stay at least {d_red:.3f} from the reduced "
                f"model: the gap lies {where}.")
            lines += ["", out["verdict"]["lambda_cinf_degree4"]]
    return lines


def _terms(out, terms):
    """The Ca → ∞ gap part by part (validation.studies.termwise)."""
    lines = []
    if terms is not None:
        out["sources"]["lambda_cinf_terms"] = terms["command"]
        summ = {float(k): v for k, v in terms["summary"].items()}

        def share(v, direction, name):
            x = v["shifts"].get(direction, {}).get(name)
            return "—" if x is None else f"{x[0]:+.2f} ({100 * x[1]:.0f}%)"

        lines += ["", "Ca → ∞, the gap part by part (`validation.studies.termwise`, shape "
                      "degrees ≤ 4, "
                      f"hydrodynamic degree {terms['hydro_degree']}, κ̄ = "
                      f"{terms['kappa_bar']:g}; shift of λ_c∞ and share of the gap):", "",
                  "| Δ | reduced | full | gap | constraint into reduced | constraint out of "
                  "full | its f4 part, out of full | six pieces into reduced |",
                  "|---|---|---|---|---|---|---|---|"]
        for d, v in sorted(summ.items()):
            lines.append(f"| {d:g} | {v['reduced']:.3f} | {v['full']:.3f} | {v['gap']:+.3f} | "
                         f"{share(v, 'into reduced', 'constraint')} | "
                         f"{share(v, 'out of full', 'constraint')} | "
                         f"{share(v, 'out of full', 'constraint (f4 part)')} | "
                         f"{share(v, 'into reduced', 'all six pieces')} |")
        out["lambda_cinf_terms"] = {str(d): v for d, v in summ.items()}
    return lines


def _resolution_and_angles(out, res, angles):
    """The resolution ladder and the TT-angle exponents."""
    lines = []
    if res is not None:
        out["sources"]["resolution"] = res["command"]
        lines += ["", f"Resolution (two top degrees ≤ {res['tail_tol']:.0e} of the "
                      "deformation's L2 norm; the state at 0.9 × the reduced λ_c):", "",
                  "| case | Δ | κ̄ | λ | tails by degree | resolved at |",
                  "|---|---|---|---|---|---|"]
        for r in res["rows"]:
            tails = ", ".join(f"p={it['degree']}: {_fmt(it['tail'], '.1e')}"
                              for it in r["ladder"])
            lines.append(f"| {r['case']} | {r['delta']:g} | {r['kappa_bar']:.3g} | "
                         f"{r['lam']:.3g} | {tails} | {r['resolved_degree'] or '—'} |")
    if angles is not None:
        out["sources"]["angles"] = angles["command"]
        an = angles["angles"]
        lines += ["", f"TT angle: full − reduced against Δ (p = {an['degree']}); exponents "
                      "fitted over all Δ, over Δ ≤ 0.05, and between the two smallest Δ "
                      "(theory 1.5); largest tail at Δ ≤ 0.05:", "",
                  "| λ | Ca | Δ range | f2 axes, all | f2, Δ ≤ 0.05 | f2, two smallest Δ | "
                  "volume axis, Δ ≤ 0.05 | tail |", "|---|---|---|---|---|---|---|---|"]
        out["angle_exponents"] = []
        for c in an["convergence"]:
            ok = [r for r in c["rows"] if r["diff_f2"] is not None]
            d = np.array([r["delta"] for r in ok])
            f2 = np.abs([r["diff_f2"] for r in ok])
            vol = np.abs([r["diff_volume"] for r in ok])
            s = d <= 0.05
            two = np.argsort(d)[:2]
            local = float(np.log(f2[two[1]] / f2[two[0]]) / np.log(d[two[1]] / d[two[0]]))
            row = {"lam": c["lam"], "ca": c["ca"], "exponent_f2": c["exponent_f2"],
                   "exponent_f2_small": _slope(d, f2, s), "exponent_volume_small":
                   _slope(d, vol, s),
                   "exponent_f2_local": local,
                   "tail_small": max(r["tail"] for r in ok if r["delta"] <= 0.05)}
            out["angle_exponents"].append(row)
            lines.append(f"| {c['lam']:g} | {c['ca']:g} | {d.min():g}–{d.max():g} | "
                         f"{_fmt(c['exponent_f2'])} | {_fmt(row['exponent_f2_small'])} | "
                         f"{local:.3f} | {_fmt(row['exponent_volume_small'])} | "
                         f"{row['tail_small']:.1e} |")
    return lines


def _cost(out, c0, ci, cic, angles, res, fig1, terms, rac):
    """Each stored study's own wall (or task) seconds."""
    lines = []
    cost = []
    for name, src, key in (("λ_c0", c0, "wall_seconds"), ("λ_c∞ scans", ci, "wall_seconds"),
                           ("λ_c∞ critical_lambda", cic, "wall_seconds"),
                           ("TT angles", angles, "wall_seconds"),
                           ("resolution", res, "seconds"), ("Fig. 1", fig1, "wall_seconds"),
                           ("Ca → ∞ part by part (task seconds)", terms, "seconds"),
                           ("reduced model, two constraints (task seconds)", rac, "seconds")):
        if src is not None and src.get(key) is not None:
            cost.append({"part": name, "wall_seconds": float(src[key])})
    out["cost"] = cost
    if cost:
        lines += ["", "Cost (wall seconds on this 2-core machine, as stored by each study):", "",
                  "| part | wall s |", "|---|---|"]
        lines += [f"| {c['part']} | {c['wall_seconds']:.0f} |" for c in cost]
        lines.append(f"| total | {sum(c['wall_seconds'] for c in cost):.0f} |")
    return lines


def _convergence_claim(out, rac):
    """The paper's convergence claim from the two-constraint study and the full fits
    (:mod:`validation.studies.convergence_claim`); nothing without the study."""
    if rac is None:
        return []
    from validation.studies.convergence_claim import convergence_claim

    out["convergence_claim"] = convergence_claim(out, rac, support_sigma=OFFSET_SUPPORT_SIGMA)
    return (["", "The convergence claim (\"the shift would vanish in the small excess area "
             "limit\"; the O(ε⁴) excess area \"beyond the precision\"), from "
             "data/reduced_area_constraint.json and the fits above:", ""]
            + out["convergence_claim"]["sentences"]
            + [f"- Verdict: {out['convergence_claim']['verdict']}"])


def build_summary(data_dir) -> tuple:
    """The summary of the stored studies in ``data_dir`` (see the module docstring).

    Returns
    -------
    tuple
        ``(summary, markdown, plot_data)``: the dict written as ``full_summary.json``, its
        tables and verdicts as Markdown, and the arguments of :func:`plot_summary` after the
        path (``parts, fits, red_asym, paper, rac``; ``rac``: the two-constraint study or
        None).

    Raises
    ------
    ValueError
        A stored λ_c0 study without its ``best`` rows.
    """
    from reduced.tables import paper_tables
    from validation.studies.fits import closed_form_slopes

    c0, ci = _load(data_dir, "full_lambda_c0.json"), _load(data_dir, "full_cainf.json")
    cic = _load(data_dir, "full_cainf_critical.json")
    angles, res, fig1 = (_load(data_dir, "full_angles.json"),
                         _load(data_dir, "full_resolution.json"),
                         _load(data_dir, "full_fig1.json"))
    slopes, paper = closed_form_slopes(), paper_tables()
    out = {"sources": {}, "script": SUMMARY_SCRIPT, "command": SUMMARY_COMMAND}
    parts, red_asym = _per_delta(out, c0, ci, cic)
    fits = _fits(parts, red_asym, slopes, paper)
    out["fits"] = fits
    rac = _load(data_dir, "reduced_area_constraint.json")
    lines = _headline(out, parts, fits, red_asym, slopes, paper, rac)
    lines += _degree4(out, parts, _load(data_dir, "full_cainf_degree4.json"))
    terms = _load(data_dir, "full_cainf_terms.json")
    lines += _terms(out, terms)
    lines += _resolution_and_angles(out, res, angles)
    lines += _cost(out, c0, ci, cic, angles, res, fig1, terms, rac)
    lines += _convergence_claim(out, rac)
    return out, "\n".join(lines), (parts, fits, red_asym, paper, rac)


def write_summary(data_dir, plot_path=None, package_copy=STORED_SUMMARY) -> tuple:
    """:func:`build_summary`, written to ``data_dir/full_summary.json`` and, the same bytes, to
    ``package_copy`` (None: not written); the plot to ``plot_path`` (None: no plot).
    Returns ``(summary, markdown)``."""
    out, md, plot_data = build_summary(data_dir)
    text = json.dumps(out, indent=1, default=float)
    for path in (os.path.join(data_dir, SUMMARY_NAME), package_copy):
        if path is not None:
            with open(path, "w") as fh:
                fh.write(text)
    if plot_path is not None:
        plot_summary(plot_path, *plot_data)
    return out, md


def _area_f4_rows(rac, key):
    """The two-constraint study's rows of one limit with both constraints: ``(Δ, λ_c with the
    f4 area)`` sorted by Δ, and its small-Δ offset (None without the study)."""
    lim = {"lambda_c0": "ca0", "lambda_cinf": "cainf"}[key]
    if rac is None:
        return [], None
    rows = sorted((r["delta"], r["reduced+f4"]) for r in rac["rows"][lim]
                  if r.get("reduced+f4") is not None)
    return rows, rac["offsets"][lim]["reduced+f4"]["small_delta"]


def plot_summary(path, parts, fits, red_asym, paper, rac=None):
    """Tables 1-2 against Δ^(−1/2) (top) and the offsets λ_c − s/ε against ε (bottom): full,
    reduced (the paper's constraint, and with the f4 area from the stored two-constraint study
    ``rac`` when given), printed, and the fits."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from reduced.figures import CONSTRAINT_LABELS
    from validation.studies.fits import closed_form_slopes

    slopes = closed_form_slopes()
    fig, grid = plt.subplots(2, 2, figsize=(11, 8.5))
    for ax, key, title in ((grid[1, 0], "lambda_c0", "Ca → 0: λ_c − s/ε (the offset)"),
                           (grid[1, 1], "lambda_cinf", "Ca → ∞: λ_c − s/ε (the offset)")):
        # what the tables judge: λ_c minus the closed-form slope term, against ε
        s0, pts = slopes[key], parts.get(key, [])
        es = np.linspace(0.0, 0.7, 50)
        if pts:
            e = eps_from_delta([p["delta"] for p in pts])
            ax.errorbar(e, [p["lambda_c"] - s0 / x for p, x in zip(pts, e, strict=True)],
                        yerr=[p["error"] or 0 for p in pts], fmt="o", label="full equations")
            ax.plot(e, [p["reduced"] - s0 / x for p, x in zip(pts, e, strict=True)], "s",
                    mfc="none", label=f"reduced model, {CONSTRAINT_LABELS[False]}")
        f4, o4 = _area_f4_rows(rac, key)
        if f4:
            e4 = eps_from_delta([d for d, _ in f4])
            ax.plot(e4, [v - s0 / x for (_, v), x in zip(f4, e4, strict=True)], "C2^-",
                    mfc="none", lw=0.8, label=f"reduced model, {CONSTRAINT_LABELS[True]}")
            ax.axhline(o4, color="C2", ls=":", lw=0.8,
                       label=f"reduced small-Δ offset {o4:.2f}, {CONSTRAINT_LABELS[True]}")
        f = fits.get(key)
        if f is not None:
            fx = f["fixed_slope"]
            ax.plot(es, fx["offset"] + fx["eps_coeff"] * es, "C0-", lw=0.8,
                    label=f"full fit o + cε, o = {fx['offset']:.2f} (Δ ≤ {FIT_MAX_DELTA:g})")
        ax.axhline(paper[key]["Present"]["offset"], color="k", ls="--", lw=0.8,
                   label=f"printed offset {paper[key]['Present']['offset']}")
        ax.axhline(red_asym[key]["offset"], color="C1", ls=":", lw=0.8,
                   label=f"reduced small-Δ offset {red_asym[key]['offset']:.2f}, "
                         f"{CONSTRAINT_LABELS[False]}")
        ax.set_xlabel("ε = √Δ")
        ax.set_ylabel(f"λ_c − {s0:.4f}/ε")
        ax.set_title(title)
        ax.legend(fontsize=7)
    axes = grid[0]
    for ax, key, title in ((axes[0], "lambda_c0", "Ca → 0 (Table 1)"),
                           (axes[1], "lambda_cinf", "Ca → ∞ (Table 2)")):
        pts = parts.get(key, [])
        if pts:
            x = np.array([p["delta"] for p in pts]) ** -0.5
            ax.errorbar(x, [p["lambda_c"] for p in pts], yerr=[p["error"] or 0 for p in pts],
                        fmt="o", label="full equations")
            ax.plot(x, [p["reduced"] for p in pts], "s", mfc="none",
                    label=f"reduced model, {CONSTRAINT_LABELS[False]}")
            xmax = 1.1 * x.max()
        else:
            xmax = 12.0
        f4, _ = _area_f4_rows(rac, key)
        f4 = [(d, v) for d, v in f4 if d ** -0.5 <= xmax]
        if f4:
            ax.plot([d ** -0.5 for d, _ in f4], [v for _, v in f4], "C2^-", mfc="none", lw=0.8,
                    label=f"reduced model, {CONSTRAINT_LABELS[True]}")
        xs = np.linspace(1.0, xmax, 100)
        pp = paper[key]["Present"]
        ax.plot(xs, pp["slope"] * xs + pp["offset"], "k--", lw=0.8,
                label=f"printed {pp['slope']}/ε + {pp['offset']}")
        ra = red_asym[key]
        ax.plot(xs, ra["slope"] * xs + ra["offset"], "C1:", lw=0.8,
                label=f"reduced small-Δ fit {ra['slope']:.3f}/ε {ra['offset']:+.2f}, "
                      f"{CONSTRAINT_LABELS[False]}")
        f = fits.get(key)
        if f is not None:
            fx = f["fixed_slope"]
            ax.plot(xs, fx["slope"] * xs + fx["offset"], "C0-", lw=0.8,
                    label=f"full {fx['slope']:.3f}/ε {fx['offset']:+.2f} (slope fixed, "
                          f"fit Δ ≤ {FIT_MAX_DELTA:g})")
        ax.set_xlabel(r"$\Delta^{-1/2}$")
        ax.set_ylabel(r"$\lambda_c$")
        ax.set_title(title)
        ax.legend(fontsize=7)
    fig.tight_layout()
    os.makedirs(os.path.dirname(path), exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
