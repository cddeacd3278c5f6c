"""Pinned results: every headline number the documents state from stored data, tested twice.

1. **Stored points → headline.** The headline is recomputed from the stored raw points with the
   library's own functions (the κ̄ limits and the fits of :mod:`validation.studies.fits`, the
   comparison and the numerator recovery of :mod:`validation.bridge`) and compared with the
   stored headline to :data:`RECOMPUTE_RTOL`, and, formatted with the printed digits, looked up
   in the README and ``docs/*.md`` (:func:`_stored.stated`).
2. **Solver → stored point.** One cheap instance per study (the lowest stored degree, one
   point) is recomputed and compared with the stored value within the error stored beside it,
   or, where the rerun repeats the stored computation, within the solver's own tolerance.

A changed stored file, a changed solver result or a changed document fails a test; the
meta-tests at the end show that each kind of check rejects a perturbed copy. The last test
keeps machine paths out of the stored files.

Measured on the shared 2-core machine (load 3-5, OPENBLAS_NUM_THREADS=1): the four
full-equation λ_c reruns (marked slow) 23-45 s each, about 2 minutes together; the rest about
20 s (the p = 10 coefficient rerun 6 s).
"""

import copy
import inspect
import json

import _stored
import numpy as np
import pytest
from _stored import load, sci, stated

#: the same formula on the same stored floats: only the evaluation order may differ
RECOMPUTE_RTOL = 1e-12
#: the excess area of the one-point reruns (the cheapest Δ that every λ_c study stores)
RERUN_DELTA = 0.05


def _close(a, b, what, rtol=RECOMPUTE_RTOL):
    """``a`` equals ``b`` to ``rtol`` relative (exactly, when both vanish)."""
    assert abs(a - b) <= rtol * max(abs(a), abs(b)), f"{what}: {a!r} against stored {b!r}"


def _doc(*variants):
    """The documents state one of ``variants``."""
    assert any(stated(v) for v in variants), \
        f"the documents (README.md, docs/*.md) state none of {variants!r}"


def _doc_sigma(x):
    """A distance in standard errors, as the documents print it."""
    _doc(*(f"{x:.1f}{unit}" for unit in (" standard errors", " σ", " away")))


def _by_delta(rows):
    return {float(r["delta"]): r for r in rows}


# ================================================================== 1. stored points → headline


def check_table1_offset():
    """Table 1 (Ca → 0): κ̄ points → λ_c0 per (Δ, p) → best per Δ → the fits."""
    from reduced.tables import paper_tables
    from validation.studies.fits import (
        closed_form_slopes,
        combine_errors,
        extrapolate_limit,
        fit_fixed_slope,
        fit_inverse_eps,
    )

    c0, summary = load("full_lambda_c0.json"), load("full_summary.json")
    rows = {(r["delta"], r["degree"]): r for r in c0["rows"]}
    for (d, p), r in rows.items():
        kbs, lcs = zip(*r["points"], strict=True)
        value, extra = extrapolate_limit("ca0", kbs, lcs)
        _close(value, r["lambda_c0"], f"λ_c0(Δ = {d}, p = {p}) from its κ̄ points")
        _close(extra, r["extrapolation_error"], f"extrapolation error (Δ = {d}, p = {p})")
    for b in c0["best"]:
        d, p = b["delta"], b["degree"]
        _close(b["lambda_c0"], rows[(d, p)]["lambda_c0"], f"best λ_c0 (Δ = {d})")
        assert p == max(q for (e, q) in rows if e == d), f"best row of Δ = {d} is not its top p"
        lower = max(q for (e, q) in rows if e == d and q < p)
        _close(b["degree_error"], abs(b["lambda_c0"] - rows[(d, lower)]["lambda_c0"]),
               f"degree error (Δ = {d})")
    per_delta = _by_delta(summary["per_delta"]["lambda_c0"])
    assert set(per_delta) == {b["delta"] for b in c0["best"]}
    for b in c0["best"]:
        s = per_delta[b["delta"]]
        _close(s["lambda_c"], b["lambda_c0"], f"summary λ_c0 (Δ = {b['delta']})")
        _close(s["error"], combine_errors(b["error"], b["degree_error"]),
               f"summary error (Δ = {b['delta']})")
    _check_fits("lambda_c0", summary, per_delta, closed_form_slopes()["lambda_c0"],
                paper_tables()["lambda_c0"]["Present"], fit_fixed_slope, fit_inverse_eps)


def _check_fits(key, summary, per_delta, slope, printed, fit_fixed_slope, fit_inverse_eps):
    """The free and slope-fixed fits through the stored Δ of the summary's fits, against the
    stored fits and the documents (offset ± error, slope ± error, distances in σ)."""
    fits = summary["fits"][key]
    d = list(fits["deltas"])
    v = [per_delta[x]["lambda_c"] for x in d]
    err = [per_delta[x]["error"] for x in d]
    o, c, oe, om = fit_fixed_slope(d, v, slope, err)
    fx = fits["fixed_slope"]
    for name, got in (("offset", o), ("eps_coeff", c), ("offset_error", oe),
                      ("offset_model_error", om), ("slope", slope)):
        _close(got, fx[name], f"{key} fixed-slope {name}")
    free = fit_inverse_eps(d, v, err)
    for name in ("slope", "offset", "slope_error_points", "offset_error_points"):
        _close(free[name], fits["free"][name], f"{key} free-fit {name}")
    reduced = summary["reduced_small_delta_fit"][key]["offset"]
    _doc(f"{o:.3f} ± {oe:.2g}")
    _doc(f"{free['slope']:.3f} ± {free['slope_error_points']:.2g}")
    _doc(f"{slope:.4f}")
    _doc(f"{reduced:.3f}")
    _doc(f"{printed['offset']:g}")
    for against in (printed["offset"], reduced):
        _doc_sigma(abs(against - o) / oe)


def test_table1_offset_from_stored_points():
    """Table 1: full 1.354 ± 0.041, slope 3.897 ± 0.0033, printed 1.54 (4.6 σ), reduced 1.346
    (0.2 σ), from data/full_lambda_c0.json's κ̄ points."""
    check_table1_offset()


def check_table2_offset():
    """Table 2 (Ca → ∞): branch-scan crossings and critical_lambda points → λ_c∞ per Δ → fits."""
    from reduced.tables import paper_tables
    from validation.studies.fits import (
        closed_form_slopes,
        fit_fixed_slope,
        fit_inverse_eps,
        lambda_cinf_from_scans,
    )

    ci, cic = load("full_cainf.json"), load("full_cainf_critical.json")
    summary = load("full_summary.json")
    rows = _by_delta(r for r in lambda_cinf_from_scans(ci["scans"], cic["points"])
                     if r["lambda_c"] is not None)
    per_delta = _by_delta(summary["per_delta"]["lambda_cinf"])
    assert set(per_delta) == set(rows)
    for d, r in rows.items():
        for name in ("lambda_c", "error", "kappa_error", "degree_error"):
            if per_delta[d][name] is None or r[name] is None:
                assert per_delta[d][name] is r[name] is None, f"λ_c∞ {name} (Δ = {d})"
            else:
                _close(r[name], per_delta[d][name], f"λ_c∞ {name} (Δ = {d})")
        assert r["degree"] == per_delta[d]["degree"]
    _check_fits("lambda_cinf", summary, per_delta, closed_form_slopes()["lambda_cinf"],
                paper_tables()["lambda_cinf"]["Present"], fit_fixed_slope, fit_inverse_eps)
    _doc(f"{rows[RERUN_DELTA]['lambda_c']:.3f}")  # 24.238, FINDINGS §3.1


def test_table2_offset_from_stored_points():
    """Table 2: full 2.602 ± 0.13, slope 4.795 ± 0.022, printed 1.13 (11.6 σ), reduced −0.638
    (25.6 σ); λ_c∞(Δ = 0.05) = 24.238, from data/full_cainf.json and full_cainf_critical.json."""
    check_table2_offset()


def test_full_minus_reduced_from_stored_points():
    """The gaps: Ca → ∞ a constant +3.1 (+3.16 … +3.03), Ca → 0 vanishing like Δ (−0.014 …
    −0.840), full λ_c from the stored studies minus the reduced λ_c stored beside them."""
    from validation.studies.fits import lambda_cinf_from_scans

    summary = load("full_summary.json")
    c0 = load("full_lambda_c0.json")
    gap0 = [b["lambda_c0"] - b["reduced"] for b in sorted(c0["best"], key=lambda b: b["delta"])]
    ci, cic = load("full_cainf.json"), load("full_cainf_critical.json")
    reduced = {float(k): v for src in (ci, cic) for k, v in src["reduced"].items()}
    rows = sorted((r for r in lambda_cinf_from_scans(ci["scans"], cic["points"])
                   if r["lambda_c"] is not None), key=lambda r: r["delta"])
    gapi = [r["lambda_c"] - reduced[r["delta"]] for r in rows]
    for key, gaps in (("lambda_c0", gap0), ("lambda_cinf", gapi)):
        stored = sorted(summary["per_delta"][key], key=lambda p: p["delta"])
        assert len(stored) == len(gaps)
        for g, s in zip(gaps, stored, strict=True):
            _close(g, s["gap"], f"{key} full − reduced (Δ = {s['delta']})")
    _doc(", ".join(f"{g:+.3f}" for g in gap0))
    _doc(", ".join(f"{g:+.2f}" for g in gapi[:-1]))
    _doc(f"{gapi[-1]:+.2f}")
    _doc(f"{np.mean(gapi):.1f} above")


def test_reduced_offsets_from_stored_points():
    """The reduced model's offsets: 1.346 and −0.638 (its own constraint), 1.345 and 2.530
    (with the f4 area terms), 0.6 σ from the full 2.602, from data/reduced_area_constraint.json's
    λ_c points."""
    from reduced.tables import SMALL_DELTAS, fit_small_delta
    from validation.studies.fits import extrapolate_limit

    rac = load("reduced_area_constraint.json")
    summary = load("full_summary.json")
    kbs = rac["kappa_bars"]["cainf"]
    for lim in ("ca0", "cainf"):
        for con in ("reduced", "reduced+f4"):
            if lim == "cainf":
                for r in rac["rows"][lim]:
                    _close(extrapolate_limit("cainf", kbs, r[con + "_points"])[0], r[con],
                           f"{con} λ_c∞(Δ = {r['delta']}) from its κ̄ points", rtol=1e-10)
            small = [r for r in rac["rows"][lim] if r["delta"] in SMALL_DELTAS]
            assert len(small) == len(SMALL_DELTAS)
            fit = fit_small_delta([r["delta"] for r in small], [r[con] for r in small])
            o = fit["three_term"]["offset"]
            _close(o, rac["offsets"][lim][con]["small_delta"], f"{lim} {con} small-Δ offset")
            _doc(f"{o:.3f}")
    full = summary["fits"]["lambda_cinf"]["fixed_slope"]
    f4 = rac["offsets"]["cainf"]["reduced+f4"]["small_delta"]
    _doc_sigma(abs(f4 - full["offset"]) / full["offset_error"])


def test_lambda_c_points_table():
    """The first full-equation λ_c at Δ = 0.05 (docs/dynamics.md): 22.5477 (p = 6), 22.5550
    (p = 10), 18.9025, 24.205, 24.225 (p = 9); reduced 22.429, 18.965, 21.176
    (data/bim_lambda_c_points.json), stated to 3 or 4 decimals."""
    for p in load("bim_lambda_c_points.json")["points"]:
        for v in (p["lambda_c"], p["reduced"]):
            _doc(f"{v:.3f}", f"{v:.4f}")


def test_tt_angle_exponents_from_stored_points():
    """TT angle: full − reduced of the f2 axes scales as Δ^1.46–1.49 between the two smallest Δ
    (p = 8), from data/full_angles.json's angles."""
    angles = load("full_angles.json")["angles"]
    stored = load("full_summary.json")["angle_exponents"]
    local = []
    for c, s in zip(angles["convergence"], stored, strict=True):
        assert (c["lam"], c["ca"]) == (s["lam"], s["ca"])
        ok = [r for r in c["rows"] if r["diff_f2"] is not None]
        for r in ok:
            _close(r["full_f2"] - r["reduced"], r["diff_f2"], f"diff_f2 at {r['delta']}")
        d = np.array([r["delta"] for r in ok])
        y = np.abs([r["diff_f2"] for r in ok])
        # the slope of log|full − reduced| against log Δ, as the study fits it
        _close(float(np.polyfit(np.log(d), np.log(y), 1)[0]), c["exponent_f2"],
               f"exponent over every Δ (λ = {c['lam']}, Ca = {c['ca']})", rtol=1e-10)
        two = np.argsort(d)[:2]
        e = float(np.polyfit(np.log(d[two]), np.log(y[two]), 1)[0])
        _close(e, s["exponent_f2_local"], f"two-Δ exponent (λ = {c['lam']}, Ca = {c['ca']})",
               rtol=1e-10)
        local.append(e)
    _doc(f"{min(local):.2f}–{max(local):.2f}", f"{min(local):.2f} to {max(local):.2f}")


def test_fig1_border_from_stored_points():
    """Fig. 1 at Δ = 0.43: the full TT border lies up to 0.83 below and 2.85 above the reduced
    one, from data/full_fig1.json's border points."""
    rows = load("full_fig1.json")["border"]["rows"]
    gaps = []
    for r in rows:
        gap = r["full"]["lambda_c"] - r["reduced"]["lambda_c"]
        _close(gap, r["full_minus_reduced"], f"full − reduced (Ca = {r['ca']:g})")
        _close(abs(r["full"]["lambda_c"] - r["check"]["lambda_c"]), r["degree_error"],
               f"degree error (Ca = {r['ca']:g})")
        gaps.append(gap)
    _doc(f"{-min(gaps):.2f} below", f"{min(gaps):+.2f}")
    _doc(f"{max(gaps):.2f} above", f"{max(gaps):+.2f}")


def _stored_extraction_result(values):
    from validation.bridge.extraction import ExtractionResult

    return ExtractionResult(values={k: tuple(v) if isinstance(v, list) else v
                                    for k, v in values.items()})


def test_coefficients_from_stored_reference():
    """All 18 coefficients confirmed, all 26 numerators the printed ones (worst distance
    6.7e-3), from validation/data/coefficients_reference.json."""
    from reduced.coefficients import ALL_NAMES, CoefficientSet
    from validation.bridge.extraction import FIT_RESIDUAL_TOL, compare
    from validation.bridge.rational import recover_numerators
    from validation.report import FLAG_REL_TOL

    ref = load("coefficients_reference.json")
    for e in ref["extractions"]:
        cmp = compare(_stored_extraction_result(e["values"]), CoefficientSet.paper(e["lam"]),
                      FLAG_REL_TOL)
        assert set(cmp) == set(ALL_NAMES), f"λ = {e['lam']}: {sorted(cmp)}"
        bad = {n: v["rel_diff"] for n, v in cmp.items() if v["verdict"] != "confirmed"}
        assert not bad, f"λ = {e['lam']}: not confirmed at {FLAG_REL_TOL:g}: {bad}"
        assert e["max_fit_residual"] <= FIT_RESIDUAL_TOL
    rec = recover_numerators([e["lam"] for e in ref["extractions"]],
                             [e["values"] for e in ref["extractions"]])
    assert set(rec) == set(ref["numerators"])
    for k, v in rec.items():
        s = ref["numerators"][k]
        assert len(v["fitted"]) == len(s["fitted"])
        # on the scale of the numerator (coefficients up to 1e10): the refit of the stored
        # values moves the fit by 1.6e-13 of it (measured), so the distance from the nearest
        # integer, 6.7e-3 stored, is itself noise at that level (6.9e-3 in the refit)
        scale = max(abs(x) for x in s["fitted"])
        for a, b in zip(v["fitted"], s["fitted"], strict=True):
            assert abs(a - b) <= RECOMPUTE_RTOL * scale, (k, a, b)
        assert abs(v["max_dev_from_integer"] - s["max_dev_from_integer"]) <= \
            RECOMPUTE_RTOL * scale, k
        assert (v["recovered"], v["matches_printed"]) == (s["recovered"], s["matches_printed"])
    assert all(v["matches_printed"] for v in rec.values())
    _doc(f"all {len(rec)}")
    _doc(f"all {len(ALL_NAMES)} coefficients", f"all {len(ALL_NAMES)} appendix coefficients")
    _doc(sci(max(v["max_dev_from_integer"] for v in ref["numerators"].values())))


# ================================================================== 2. solver → stored point


def check_table1_rerun(solve):
    """The lowest-degree κ̄ = 100 point of Table 1 at Δ = 0.05 (one bim.critical_lambda fold)."""
    from validation.studies.degree_study import LAMBDA_C0_RTOL
    from validation.tasks import lambda_c_point

    c0 = load("full_lambda_c0.json")
    low = min(r["degree"] for r in c0["rows"] if r["delta"] == RERUN_DELTA)
    row = next(r for r in c0["rows"] if r["delta"] == RERUN_DELTA and r["degree"] == low)
    kb, stored = max(row["points"])
    # located as validation.studies.degree_study.lambda_c0_study locates it (the file does not
    # record its inputs): entered at half the reduced model's λ_c0, to LAMBDA_C0_RTOL in λ
    start = max(1.0, 0.5 * lambda_c_point(RERUN_DELTA, 0.0)[0])
    r = solve(delta=RERUN_DELTA, kappa_bar=kb, degree=low, lam_start=start, classes=[0],
              rtol=LAMBDA_C0_RTOL, check=False)
    tol = row["location_error"] + r["error_estimate"]
    assert abs(r["lambda_c"] - stored) <= tol, (r["lambda_c"], stored, tol)


@pytest.mark.slow
def test_table1_point_rerun():
    """One λ_c0 task at p = 6 (about 30 s) against data/full_lambda_c0.json, within the stored
    location error plus the rerun's."""
    from validation.studies.full_points import full_lambda_c_kappa

    check_table1_rerun(full_lambda_c_kappa)


def check_table2_rerun(solve):
    """The lowest-degree κ̄ = 2e-3 critical_lambda point at Δ = 0.05 (a Hopf), located with the
    inputs stored beside it, to the study's CRITICAL_RTOL in λ."""
    from validation.studies.cainf import CRITICAL_RTOL

    cic, summary = load("full_cainf_critical.json"), load("full_summary.json")
    here = [p for p in cic["points"] if p["delta"] == RERUN_DELTA
            and p["kappa_bar"] == max(q["kappa_bar"] for q in cic["points"]
                                      if q["delta"] == RERUN_DELTA)]
    pt = min(here, key=lambda p: p["degree"])
    r = solve(delta=pt["delta"], kappa_bar=pt["kappa_bar"], degree=pt["degree"],
              lam_start=pt["lam_start"], classes=pt["classes"], rtol=CRITICAL_RTOL, check=False)
    tol = pt["error_estimate"] + r["error_estimate"]
    assert abs(r["lambda_c"] - pt["lambda_c"]) <= tol, (r["lambda_c"], pt["lambda_c"], tol)
    # and the headline λ_c∞ (best degree) holds it within the error stored beside it, which
    # includes the change from this degree
    best = _by_delta(summary["per_delta"]["lambda_cinf"])[RERUN_DELTA]
    assert abs(r["lambda_c"] - best["lambda_c"]) <= best["error"]


@pytest.mark.slow
def test_table2_point_rerun():
    """One λ_c∞ task at p = 6 (about 25 s) against data/full_cainf_critical.json, within the
    stored location error plus the rerun's; the stored best λ_c∞ (24.238 ± 0.020 at p = 8)
    holds it within its error."""
    from validation.studies.full_points import full_lambda_c_kappa

    check_table2_rerun(full_lambda_c_kappa)


@pytest.mark.slow
def test_lambda_c_points_rerun():
    """The κ̄ = 0.004 (Ca → ∞ side) point of data/bim_lambda_c_points.json, p = 6, as
    scripts/bim_lambda_c_points.py computes it (about 23 s): within the stored error estimate
    plus the rerun's."""
    import bim

    data = load("bim_lambda_c_points.json")
    pt = min((p for p in data["points"] if p["kind"] == "hopf"),
             key=lambda p: (p["kappa_bar"], p["degree"]))
    cr = bim.critical_lambda(data["delta"], pt["kappa"], pt["degree"], classes=[0])
    tol = pt["error_estimate"] + cr.error_estimate
    assert abs(cr.lambda_c - pt["lambda_c"]) <= tol, (cr.lambda_c, pt["lambda_c"], tol)
    assert cr.kind == pt["kind"]


@pytest.mark.slow
def test_fig1_border_point_rerun():
    """The Ca = 1 border point of Fig. 1 at its check degree p = 8 (about 30 s), with the
    inputs and the location rtol stored beside it: within the stored location error plus the
    rerun's; the best border point (p = 10) holds it within the stored degree error."""
    from validation.studies.full_points import full_lambda_c_kappa

    fig1 = load("full_fig1.json")
    row = next(r for r in fig1["border"]["rows"] if r["ca"] == 1.0)
    pt = row["check"]
    r = full_lambda_c_kappa(delta=pt["delta"], kappa_bar=pt["kappa_bar"], degree=pt["degree"],
                            lam_start=pt["lam_start"], classes=pt["classes"],
                            rtol=fig1["settings"]["rtol"], check=False)
    tol = pt["error_estimate"] + r["error_estimate"]
    assert abs(r["lambda_c"] - pt["lambda_c"]) <= tol, (r["lambda_c"], pt["lambda_c"], tol)
    assert abs(r["lambda_c"] - row["full"]["lambda_c"]) <= row["degree_error"] + tol
    assert r["kind"] == pt["kind"]


def test_lambda_c_points_reduced_rerun():
    """The reduced model's λ_c beside data/bim_lambda_c_points.json's points, to the
    reduced model's λ tolerance (reduced.stability.LAMBDA_TOL); about 1.5 s."""
    from reduced.stability import LAMBDA_TOL, lambda_c_ca

    data = load("bim_lambda_c_points.json")
    for kappa in sorted({p["kappa"] for p in data["points"]}):
        p = next(q for q in data["points"] if q["kappa"] == kappa)
        r = lambda_c_ca(data["delta"], 1.0 / kappa)
        assert abs(r.lambda_c - p["reduced"]) <= LAMBDA_TOL, (kappa, r.lambda_c, p["reduced"])
        assert r.kind == p["reduced_kind"]


def check_reduced_constraint_rerun(solve):
    """The κ̄ = 2e-3 λ_c∞ of both constraints at Δ = 0.05 (data/reduced_area_constraint.json)
    to the secant's tolerance in λ (hybrid_lambda_c's ``xtol``)."""
    from validation.studies.termwise import hybrid_lambda_c

    xtol = inspect.signature(hybrid_lambda_c).parameters["xtol"].default
    rac = load("reduced_area_constraint.json")
    kb = rac["kappa_bars"]["cainf"][0]
    row = _by_delta(rac["rows"]["cainf"])[RERUN_DELTA]
    for con in ("reduced", "reduced+f4"):
        got = solve(RERUN_DELTA, kb, "cainf", con)["lambda_c"]
        stored = row[con + "_points"][0]
        assert abs(got - stored) <= xtol, (con, got, stored, xtol)


def test_reduced_constraint_rerun():
    """The reduced model with and without the f4 area terms, one λ_c∞ point each (about 3 s)."""
    from validation.studies.termwise import constraint_lambda_c

    check_reduced_constraint_rerun(constraint_lambda_c)


def test_tt_angle_rerun():
    """The smallest-Δ TT angle of data/full_angles.json (p = 8, λ = 0, Ca = 10; about 1 s once
    compiled): the same Newton solve, so its angles agree to the Newton tolerance
    (bim.steady.NEWTON_TOL; the reduced model's reduced.stability.NEWTON_TOL), far below the
    stored full − reduced (1.8e-6) whose exponent the documents state."""
    from bim.steady import NEWTON_TOL as FULL_NEWTON_TOL
    from reduced.stability import NEWTON_TOL as REDUCED_NEWTON_TOL
    from validation.studies.full_points import full_tt_angle
    from validation.studies.reduced_points import reduced_tt_angle

    angles = load("full_angles.json")["angles"]
    row = min(angles["convergence"][0]["rows"], key=lambda r: r["delta"])
    f = full_tt_angle(row["delta"], row["lam"], row["ca"], degree=int(angles["degree"]),
                      check=False)
    r = reduced_tt_angle(row["delta"], row["lam"], row["ca"])
    assert abs(f["inclination"] - row["full"]) <= FULL_NEWTON_TOL
    assert abs(f["f2_inclination"] - row["full_f2"]) <= FULL_NEWTON_TOL
    assert abs(r["reduced"] - row["reduced"]) <= REDUCED_NEWTON_TOL
    assert abs(r["lot"] - row["lot"]) <= RECOMPUTE_RTOL * abs(row["lot"])
    assert abs((f["f2_inclination"] - r["reduced"]) - row["diff_f2"]) <= \
        FULL_NEWTON_TOL + REDUCED_NEWTON_TOL


def test_coefficients_rerun():
    """One λ of the stored p = 10 extraction, with its stored settings (about 6 s): every
    coefficient within the stored Cauchy error estimate (``taylor_error``) of the stored one."""
    from validation.bridge.extraction import bim_sampler, extract

    ref = load("coefficients_reference.json")
    s = ref["settings"]
    e = ref["extractions"][0]
    res = extract(bim_sampler(e["lam"], s["degree"]), n_states=s["n_states"],
                  n_flows=s["n_flows"], radius=s["cauchy_radius"], n_points=s["cauchy_points"],
                  seed=s["seed"])
    for name, stored in e["values"].items():
        diff = np.max(np.abs(np.atleast_1d(res.values[name]) - np.atleast_1d(stored)))
        assert diff <= e["taylor_error"], (name, diff, e["taylor_error"])


#: the documents' range of the p = 8 headline agreement with the appendix (README, FINDINGS §1,
#: validation.report.FLAG_REL_TOL's comment), over the 8 λ of the headline job
P8_AGREEMENT_STATED = ("2e-12", "4e-12")


def test_coefficients_p8_agreement_rerun():
    """The headline extraction (validation.report.run_headline's settings, p = 8) at λ = 2
    (about 2 s): its largest relative difference from the appendix, to one digit, lies in the
    range the documents state."""
    from reduced.coefficients import CoefficientSet
    from validation.bridge.extraction import bim_sampler, compare, extract
    from validation.report import FLAG_REL_TOL

    lo, hi = P8_AGREEMENT_STATED
    _doc(f"{lo}..{hi}")
    res = extract(bim_sampler(2.0, 8), n_states=2, n_flows=2, radius=0.1, n_points=16, seed=0)
    worst = max(v["rel_diff"] for v in compare(res, CoefficientSet.paper(2.0),
                                               FLAG_REL_TOL).values())
    assert float(lo) <= float(f"{worst:.0e}") <= float(hi), worst


# ================================================================== 3. no machine paths


def test_stored_files_carry_no_machine_paths():
    """No stored JSON file (data/, validation/data/, reduced/data/) names an absolute path."""
    files = _stored.data_files()
    assert len(files) > 10
    found = {}
    for path in files:
        with open(path, encoding="utf-8") as fh:
            hits = _stored.absolute_paths(json.load(fh))
        if hits:
            found[path.name] = hits[:3]
    assert not found, f"machine paths in stored files: {found}"


# ================================================================== meta-tests


def _copy_with(monkeypatch, tmp_path, name, edit):
    """Put an edited copy of the stored file ``name`` in front of the loader's folders."""
    data = copy.deepcopy(load(name))
    edit(data)
    (tmp_path / name).write_text(json.dumps(data), encoding="utf-8")
    monkeypatch.setattr(_stored, "DATA_DIRS", [tmp_path] + list(_stored.DATA_DIRS))


def _bump_best(data):
    b = _by_delta(data["best"])[RERUN_DELTA]
    b["lambda_c0"] *= 1.0 + 1e-9


def _bump_offset(data):
    data["fits"]["lambda_c0"]["fixed_slope"]["offset"] += 1e-3


@pytest.mark.parametrize("name,edit", [("full_lambda_c0.json", _bump_best),
                                       ("full_summary.json", _bump_offset)])
def test_meta_changed_stored_file_fails_link1(monkeypatch, tmp_path, name, edit):
    """A raw point moved by 1e-9 relative, or the stored headline by 1e-3, is rejected."""
    check_table1_offset()  # the check passes on the files as stored
    _copy_with(monkeypatch, tmp_path, name, edit)
    with pytest.raises(AssertionError):
        check_table1_offset()


def test_meta_changed_document_fails_link1():
    """A headline the documents do not state is rejected (the offset one digit off)."""
    assert stated("1.354 ± 0.041") and not stated("1.355 ± 0.041")


def _replay(data):
    """A solver that returns the stored points of ``data`` (a perfect rerun)."""
    rows = _by_delta(data["rows"]["cainf"])

    def solve(delta, kappa_bar, limit, constraint):
        kbs = data["kappa_bars"][limit]
        return {"lambda_c": rows[delta][constraint + "_points"][kbs.index(kappa_bar)]}

    return solve


def test_meta_changed_stored_point_or_solver_fails_link2(monkeypatch, tmp_path):
    """A perfect rerun passes; a stored point moved by twice the tolerance, or a solver whose
    answer moved by as much, is rejected."""
    from validation.studies.termwise import hybrid_lambda_c

    xtol = inspect.signature(hybrid_lambda_c).parameters["xtol"].default
    original = load("reduced_area_constraint.json")
    perfect = _replay(original)
    check_reduced_constraint_rerun(perfect)

    def shifted(*args):
        return {"lambda_c": perfect(*args)["lambda_c"] + 2.0 * xtol}

    with pytest.raises(AssertionError):
        check_reduced_constraint_rerun(shifted)

    def move(data):
        _by_delta(data["rows"]["cainf"])[RERUN_DELTA]["reduced+f4_points"][0] += 2.0 * xtol

    _copy_with(monkeypatch, tmp_path, "reduced_area_constraint.json", move)
    with pytest.raises(AssertionError):
        check_reduced_constraint_rerun(perfect)


def test_meta_full_rerun_check_rejects_a_moved_answer():
    """The full-equation rerun checks: the stored answer passes, one moved by twice the
    tolerance fails (the solver is replayed from the stored files, no solve)."""
    cic = load("full_cainf_critical.json")

    def replay(shift):
        def solve(delta, kappa_bar, degree, **kw):
            pt = next(p for p in cic["points"] if (p["delta"], p["kappa_bar"], p["degree"])
                      == (delta, kappa_bar, degree))
            assert kw["lam_start"] == pt["lam_start"] and kw["classes"] == pt["classes"]
            return {"lambda_c": pt["lambda_c"] + shift * pt["error_estimate"],
                    "error_estimate": pt["error_estimate"]}
        return solve

    check_table2_rerun(replay(0.0))
    with pytest.raises(AssertionError):
        check_table2_rerun(replay(2.5))


def test_meta_path_check_flags_machine_paths():
    """The path check sees absolute and home paths, and not the formulas of the stored files."""
    hits = _stored.absolute_paths({"settings": {"store": "/srv/lab/out/store",
                                                "note": "exported to /scratch/w/new",
                                                "home": "~/runs/a"},
                                   "fit": "slope/eps + offset", "label": "Re σ/κ̄, 1/Ca",
                                   "data": "data/full_cainf.json"})
    assert sorted(p for _, p in hits) == ["/scratch/w/new", "/srv/lab/out/store", "~/runs/a"]
