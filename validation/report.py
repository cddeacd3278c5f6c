"""The headline job: the full solver judges the paper, coefficient by coefficient.

:func:`run_headline` extracts every coefficient of the appendix from the full solver at a handful
of viscosity contrasts, recovers the integer numerators over the printed denominators from those
extractions, measures the ε-convergence of F2/F4, computes the reduced model's Tables 1 and 2, and
writes the errata report (``errata.md``, ``errata.json``) with its plots under the output folder.

Every sentence of the report that states a result is built from this run's numbers, next to the
threshold that decides it (:data:`FLAG_REL_TOL`,
:data:`validation.bridge.extraction.FIT_RESIDUAL_TOL`,
:data:`validation.bridge.rational.INTEGER_TOL`, :data:`CONVERGENCE_ORDER_MIN`, ...). The one
stored input, the higher-resolution extraction ``validation/data/coefficients_reference.json``, is
labelled as stored, with the command that remakes it, and compared with this run.
"""

from __future__ import annotations

import json
import os
import time

import numpy as np

from reduced.coefficients import ALL_NAMES, CoefficientSet
from validation.bridge.rational import DENOMINATORS, INTEGER_TOL, recover_numerators
from validation.bridge.reference import (
    REFERENCE_FILE,
    add_corrected_tables,
    coefficient_rows,
    load_reference,
    stored_comparison,
    stored_label,
)
from validation.engine.output import progress_bar, to_jsonable

__all__ = ["HEADLINE_LAMS", "FLAG_REL_TOL", "CONVERGENCE_ORDER_MIN", "TRUNCATED_ORDER_RANGE",
           "TABLE_AGREE_REL", "errata_summary", "errata_markdown", "run_headline",
           "misprint_checks", "printed_omega_sampler"]

#: viscosity contrasts of the headline extraction: 8 values, enough to fit every numerator
#: (quartics need 6) with 3 degrees of freedom left as a check.
HEADLINE_LAMS = (0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 4.0)
#: relative difference from the appendix above which a coefficient is refuted. The extraction
#: reaches 2e-12..4e-12 at p = 8 (measured, every λ of HEADLINE_LAMS), so 1e-8 leaves 3 orders
#: of magnitude for noise and still refutes any misprint of a digit.
FLAG_REL_TOL = 1e-8
#: the theory claims F_num − P[F] = O(ε³): a fitted exponent at or above this confirms it
#: (measured 2.995..3.003).
CONVERGENCE_ORDER_MIN = 2.9
#: the theory truncated at O(ε) must give exponent 2 (measured 1.995..2.016): inside this range
#: the study demonstrably sees a missing order.
TRUNCATED_ORDER_RANGE = (1.9, 2.1)
#: relative difference below which a computed table entry counts as the printed one (the
#: printed slopes and offsets have 3 significant digits).
TABLE_AGREE_REL = 0.01
#: (p, q) of the PV-identity check PV∫K·N dA' = −½I run by the report on a non-spherical shape
#: (the check of tests/test_bim_quadrature.py::test_pv_identity_nonspherical).
PV_CHECK_DEGREES = (12, 24)
#: |PV∫K·N + ½I| below which the identity counts as met at PV_CHECK_DEGREES (the test's
#: tolerance there; measured 8.5e-9).
PV_CHECK_TOL = 2e-8


def _pv_identity_error(p, q):
    """max |PV∫K·N dA' + ½I| on the non-spherical shape of the quadrature test."""
    import bim

    g = bim.SHGrid(p)
    x = g.points
    f = (0.3 * (x[:, 0] ** 2 - x[:, 2] ** 2) + 0.09 * x[:, 0] * x[:, 1] * x[:, 2]
         + 0.06 * x[:, 1] ** 4 + 0.03 * x[:, 1])
    ops = bim.assemble_layers(g.analysis(f), p, q=q)
    return float(np.abs(ops.local).max())


def printed_omega_sampler(base):
    """A sampler like ``base`` whose F2_num, F4_num use the printed sign of Ω (+½ curl):
    ``base`` holds ε P2[(∇f2 × x)·Ω] with the corrected Ω, so the rotation term is flipped."""
    from reduced.flows import decompose
    from reduced.projections import rotation_generators

    def flipped(state, eps, part, flow):
        F2, F4 = base(state, eps, part, flow)
        if part == "flow":
            R2, R4 = rotation_generators(decompose(flow)[1])
            F2 = F2 - 2 * eps * (R2 @ state.c2)
            F4 = F4 - 2 * eps**2 * (R4 @ state.c4)
        return F2, F4

    return flipped


def _omega_sign_check(lam, degree, seed=3):
    """Order-1 flow-F2 fit residuals with the corrected Ω (x × Ω = W x) and the printed sign."""

    from validation.bridge.extraction import bim_sampler, extract

    base = bim_sampler(lam, degree)
    flipped = printed_omega_sampler(base)
    out = {}
    for label, sampler in (("corrected", base), ("printed", flipped)):
        r = extract(sampler, n_states=1, n_flows=2, max_order=1, seed=seed)
        out[label] = r.residual[("flow", "F2", 1)]
    return out


def misprint_checks(comparisons: dict, degree: int, omega_check_lam=0.5) -> dict:
    """The numbers behind each confirmed misprint, computed in this run.

    Returns
    -------
    dict
        ``pv_error`` (``|PV∫K·N + ½I|`` at :data:`PV_CHECK_DEGREES`),
        ``worst_rel_diff_lam_ne1`` (largest coefficient difference from the appendix at
        λ ≠ 1), ``omega_residual`` ({"corrected", "printed"}: order-1 flow-F2 fit residuals),
        ``d5_worst_rel_diff``.
    """
    non1 = [v["rel_diff"] for lam, c in comparisons.items() if lam != 1.0
            for v in c["coefficients"].values()]
    d5 = [c["coefficients"]["d5"]["rel_diff"] for c in comparisons.values()
          if "d5" in c["coefficients"]]
    return {"pv_error": _pv_identity_error(*PV_CHECK_DEGREES),
            "pv_degrees": list(PV_CHECK_DEGREES),
            "worst_rel_diff_lam_ne1": max(non1) if non1 else None,
            "omega_residual": _omega_sign_check(omega_check_lam, degree),
            "omega_check_lam": omega_check_lam,
            "d5_worst_rel_diff": max(d5) if d5 else None}


def _misprint_rows(checks, flag_tol, residual_tol):
    pv, pq = checks["pv_error"], checks["pv_degrees"]
    pv_ok = pv < PV_CHECK_TOL
    w1 = checks["worst_rel_diff_lam_ne1"]
    om = checks["omega_residual"]
    d5 = checks["d5_worst_rel_diff"]
    rows = []
    ev = (f"|PV∫K·N dA' + ½I| = {pv:.1e} on a non-spherical shape at (p, q) = ({pq[0]}, {pq[1]}) "
          f"({'<' if pv_ok else '>='} PV_CHECK_TOL = {PV_CHECK_TOL:.0e}; the check of "
          "tests/test_bim_quadrature.py::test_pv_identity_nonspherical, run here). With it a "
          "rigid translation (F = 0, v = U) solves (1+λ)U = 2U + 2(1−λ)(−½)U for every λ, while "
          "the printed (1−λ) would leave (1−λ)U/2 ≠ 0 for λ ≠ 1")
    if w1 is not None:
        ev += (f"; the solver built with 2(1−λ) gives every coefficient at λ ≠ 1 within "
               f"{w1:.1e} of the appendix (threshold {flag_tol:.0e})")
    rows.append(("Eq. (ie), double-layer prefactor", "(1-lambda) should be 2(1-lambda)",
                 ev + ". Rigid rotations: tests/test_bim_solver.py::"
                      "test_rigid_rotation_of_deformed_vesicle."))
    ok_c, ok_p = om["corrected"] <= residual_tol, om["printed"] <= residual_tol
    rows.append(("Definition of Omega (before eq. (dotf2))",
                 "Omega is MINUS half the curl: x cross Omega = W x",
                 f"order-1 F2 flow fit (b2 E2 f2) at lambda = {checks['omega_check_lam']:g}: "
                 f"residual {om['corrected']:.1e} with x × Ω = W x "
                 f"({'fits' if ok_c else 'does not fit'}), {om['printed']:.1e} with the printed "
                 f"sign ({'fits' if ok_p else 'does not fit'}; threshold FIT_RESIDUAL_TOL = "
                 f"{residual_tol:.0e}); also tests/test_validation_full.py::"
                 "test_opposite_rotation_sign_is_refuted_by_full_solver"))
    if d5 is not None:
        rows.append(("Appendix 'd4'", "is the d5 of F4",
                     f"the full solver's coefficient of P4[f2 ∂E2·∂f2] in F4 matches the printed "
                     f"'d4' formula within {d5:.1e} at every lambda of this run "
                     f"({'<=' if d5 <= flag_tol else '>'} {flag_tol:.0e}; the d5 rows above)"))
    rows.append(("Identities after eq. (ke)",
                 "Y_{2,6,l}.x printed twice; the second is Y_{3,6,l}.x = 6 Y_{6,l}",
                 "derivation, not computed: Y_{3,k,l}.x = x.grad Y_{k,l} = k Y_{k,l} for a "
                 "homogeneous harmonic of degree k (Euler), and Y_{2,k,l}.x = (2k+1)Y − kY = "
                 "(k+1) Y = 7 Y_{6,l}"))
    return rows


def _numerator_section(numerators, lams, degree, stored_cmp):
    L = ["## Integer numerators over the printed denominators", ""]
    if numerators is None:
        need = max(d for _, _, d in DENOMINATORS.values()) + 2
        return L + [f"Not computed: this run extracted at {len(lams)} values of lambda and the "
                    f"quartic numerators need at least {need}.", ""]
    nums = numerators
    n = len(nums)
    rec = sum(v["recovered"] for v in nums.values())
    eq = sum(v["matches_printed"] for v in nums.values())
    worst_k = max(nums, key=lambda k: nums[k]["max_dev_from_integer"])
    worst = nums[worst_k]["max_dev_from_integer"]
    L += [f"Fitted from this run's extractions at lambda = {list(lams)} (p = {degree}): **{rec} "
          f"of {n} numerators have every fitted coefficient within INTEGER_TOL = "
          f"{INTEGER_TOL:g} of an integer (worst distance {worst:.1e}, {worst_k}), and {eq} of "
          f"{n} equal the printed integers.**", "",
          "What this shows, and what it does not: the denominators, prefactors and numerator "
          "degrees are the paper's (transcribed in `validation/bridge/rational.py`), and the "
          "'printed' integers are re-derived from the printed formulas by the same fit. The "
          "recovery therefore restates the coefficient agreement of the table above on the scale "
          "of those denominators (a relative error e of a coefficient becomes a distance of about"
          " e times the numerator's size, up to 1e10 for the quartics); it is not an independent "
          "derivation of the denominators.", "",
          "| numerator | printed | distance of fit to nearest integer | fit residual | "
          "recovered = printed |", "|---|---|---|---|---|"]
    for k, v in nums.items():
        L.append(f"| {k} | {v['printed']} | {v['max_dev_from_integer']:.1e} | "
                 f"{v['fit_residual']:.1e} | {'yes' if v['matches_printed'] else 'NO'} |")
    L.append("")
    if stored_cmp is not None:
        L += [f"The stored higher-resolution extraction ({stored_label()}; p = "
              f"{stored_cmp['degree']}, lambda = {stored_cmp['stored_lams']}) agrees with this "
              f"run at the common lambda {stored_cmp['common_lams']} to "
              f"{stored_cmp['max_rel_diff']:.1e} relative (largest over the coefficients; "
              f"threshold {FLAG_REL_TOL:.0e}: "
              f"{'consistent' if stored_cmp['max_rel_diff'] <= FLAG_REL_TOL else 'INCONSISTENT'}"
              f"); its worst numerator distance is {stored_cmp['worst_dev']:.1e}.", ""]
    return L


def _convergence_section(convergence):
    if not convergence:
        return []
    L = ["## eps-convergence of the reduced model to the full equations", "",
         "| lambda | p | order F2 | order F4 | truncated F2 | truncated F4 | eps fitted | points |",
         "|---|---|---|---|---|---|---|---|"]
    for c in convergence:
        eps = np.asarray(c["eps"])
        sel = eps <= c["fit_max_eps"]
        L.append(f"| {c['lam']:g} | {c['degree']} | {c['order_F2']:.3f} | {c['order_F4']:.3f} "
                 f"| {c['order_F2_truncated']:.3f} | {c['order_F4_truncated']:.3f} | "
                 f"{eps[sel].min():.0e}..{eps[sel].max():.2g} | {int(sel.sum())} |")
    orders = [c[k] for c in convergence for k in ("order_F2", "order_F4")]
    trunc = [c[k] for c in convergence for k in ("order_F2_truncated", "order_F4_truncated")]
    lo, hi = TRUNCATED_ORDER_RANGE
    e_all = np.concatenate([np.asarray(c["eps"]) for c in convergence])
    fmax = max(c["fit_max_eps"] for c in convergence)
    ok = min(orders) >= CONVERGENCE_ORDER_MIN
    tok = lo <= min(trunc) and max(trunc) <= hi
    L += ["", f"Differences computed for eps from {e_all.min():.0e} to {e_all.max():.2g}; the "
          f"exponents are fitted on eps <= {fmax:g} (points above the noise floor only). "
          f"Smallest fitted exponent {min(orders):.3f} "
          f"({'>=' if ok else '<'} CONVERGENCE_ORDER_MIN = {CONVERGENCE_ORDER_MIN}): "
          f"{'the reduced model is cubic-order accurate' if ok else 'cubic order NOT confirmed'}."
          f" Truncated theory: {min(trunc):.3f}..{max(trunc):.3f} "
          f"({'inside' if tok else 'OUTSIDE'} {list(TRUNCATED_ORDER_RANGE)}: "
          f"{'the study sees a missing order' if tok else 'the study may not see a missing order'}"
          ").", ""]
    return L


def _tables_use_area_f4(tables_result) -> bool:
    """Whether the reduced tables were made with the f4 area in the constraint."""
    return bool(tables_result["lambda_c0"]["present"].get("area_f4"))


def _tables_section(tables_result, lams):
    if tables_result is None:
        return []
    f4 = _tables_use_area_f4(tables_result)
    L = [f"## Tables 1 and 2 (reduced model{', the f4 area in its constraint' if f4 else ''}) "
         "against the printed values", ""]
    same = all(tables_result[k].get("corrected", {}).get("identical_to_present", False)
               for k in ("lambda_c0", "lambda_cinf"))
    for key, title in (("lambda_c0", "lambda_c0 (Ca -> 0)"), ("lambda_cinf", "lambda_cinf")):
        e = tables_result[key]
        pp = e["paper"]["Present"]
        L += [f"### {title}", "", "| row | slope | offset | rel. diff slope | rel. diff offset |",
              "|---|---|---|---|---|", f"| printed 'Present' | {pp['slope']} | {pp['offset']} | "
              "- | - |"]
        names = ["present"] + (["corrected"] if "corrected" in e and not same else [])
        for name in names:
            f = e[name]
            fits = [(f"{name}, linear {f['delta_range'][0]:g}-{f['delta_range'][1]:g}", f)]
            if "small_delta_asymptotic" in f:
                fits.append((f"{name}, small-Delta asymptotic", f["small_delta_asymptotic"]))
            for label, g in fits:
                ds = abs(g["slope"] - pp["slope"]) / abs(pp["slope"])
                do = abs(g["offset"] - pp["offset"]) / abs(pp["offset"])
                L.append(f"| {label} | {g['slope']:.4f} | {g['offset']:.4f} | {ds:.1e} | "
                         f"{do:.1e} |")
        if "small_delta_asymptotic" in e["present"]:
            a = e["present"]["small_delta_asymptotic"]
            ds = abs(a["slope"] - pp["slope"]) / abs(pp["slope"])
            do = abs(a["offset"] - pp["offset"]) / abs(pp["offset"])
            L += ["", f"Small-Delta fit against the printed row (threshold TABLE_AGREE_REL = "
                  f"{TABLE_AGREE_REL:g}): slope {ds:.1e} "
                  f"({'agrees' if ds <= TABLE_AGREE_REL else 'differs'}), offset {do:.1e} "
                  f"({'agrees' if do <= TABLE_AGREE_REL else 'differs'})."]
        L.append("")
    if "corrected" in tables_result["lambda_c0"]:
        c = tables_result["lambda_c0"]["corrected"]
        if same:
            L += [f"Corrected tables: the coefficient set rebuilt from the recovered numerators "
                  f"({c['source']}) has {c['numerators_equal_printed']} numerators equal to the "
                  "printed ones, so it is the appendix's set and its tables are the 'present' "
                  "rows above by construction (not recomputed).", ""]
        else:
            L += [f"Corrected rows: {c['source']} ({c['numerators_equal_printed']} numerators "
                  "equal to the printed ones).", ""]
    else:
        L += ["No corrected tables: the numerators were not all recovered.", ""]
    return L


def _misprint_verdicts(checks, flag_tol, residual_tol) -> list:
    """``(where, correction, verdict)`` of each misprint, from the checks of this run."""
    pv_ok = checks["pv_error"] < PV_CHECK_TOL
    w1, om, d5 = (checks["worst_rel_diff_lam_ne1"], checks["omega_residual"],
                  checks["d5_worst_rel_diff"])
    ie = pv_ok and (w1 is None or w1 <= flag_tol)
    omega = om["corrected"] <= residual_tol < om["printed"]
    out = [("Eq. (ie)", "double-layer prefactor 2(1-lambda), not (1-lambda)",
            "confirmed" if ie else "NOT confirmed"),
           ("Omega", "minus half the curl (x cross Omega = W x)",
            "confirmed" if omega else "NOT confirmed")]
    if d5 is not None:
        out.append(("Appendix 'd4'", "is the d5 of F4",
                    "confirmed" if d5 <= flag_tol else "NOT confirmed"))
    out.append(("Identities after eq. (ke)", "the second Y_{2,6,l}.x is Y_{3,6,l}.x = 6 Y_{6,l}",
                "by derivation"))
    return out


def _convergence_claim_lines(stored_summary: dict | None) -> list:
    """The summary's lines on the paper's convergence claim: the stored verdict
    (:mod:`validation.studies.convergence_claim`, in the stored summary), labelled as stored
    with the commands that remake it, or what is missing and how to make it."""
    from validation.studies.summary import SUMMARY_COMMAND

    head = ("- **The convergence claim** (\"the shift in the borders ... would vanish in the "
            "small excess area limit\"; the O(eps^4) excess area \"beyond the precision\")")
    cc = None if stored_summary is None else stored_summary.get("convergence_claim")
    if cc is None:
        where = ("no stored summary in this installation" if stored_summary is None else
                 "the stored summary has no verdict on it")
        return [f"{head}: {where} (`{SUMMARY_COMMAND}` makes it from "
                "data/reduced_area_constraint.json and the full studies in data/)."]
    source = cc.get("source") or "python scripts/reduced_area_constraint.py"
    return [f"{head} (stored, not recomputed here: validation/data/full_summary.json, remade by "
            f"`{stored_summary['command']}` from data/reduced_area_constraint.json, made by "
            f"`{source}`, and the full studies in data/): {cc['verdict']}"] + \
        [f"  - stored: {s.removeprefix('- ')}" for s in cc["sentences"]]


def errata_summary(comparisons: dict, settings: dict, numerators: dict | None,
                   convergence: list, tables_result: dict | None, checks: dict | None = None,
                   stored_summary: dict | None = None) -> list:
    """The one-screen summary that opens the errata report (Markdown lines): the coefficient
    verdicts, the numerators, the ε-order, the misprints, the reduced model's Tables 1-2 and the
    full equations' Tables 1-2 verdicts from the stored summary (labelled as stored, with the
    command that remakes it; its absence is said)."""
    from validation.bridge.extraction import FIT_RESIDUAL_TOL
    from validation.studies.summary import SUMMARY_COMMAND

    flag_tol = settings["flag_tol"]
    rtol = settings.get("residual_tol", FIT_RESIDUAL_TOL)
    allv = {(lam, n): v for lam, c in comparisons.items() for n, v in c["coefficients"].items()}
    count = {k: sum(v["verdict"] == k for v in allv.values())
             for k in ("confirmed", "REFUTED", "undetermined")}
    refuted = sorted({n for (_, n), v in allv.items() if v["verdict"] == "REFUTED"})
    lams = sorted(comparisons)
    L = ["## Summary", "",
         f"- **Coefficients** (full solver, p = {settings['degree']}, lambda = "
         f"{', '.join(f'{x:g}' for x in lams)}): {count['confirmed']} of {len(allv)} values "
         f"confirmed, {count['REFUTED']} refuted"
         + (f" ({', '.join(refuted)})" if refuted else "")
         + f", {count['undetermined']} undetermined (threshold {flag_tol:g}; largest relative "
           f"difference {max(v['rel_diff'] for v in allv.values()):.1e})."]
    if numerators is not None:
        n = len(numerators)
        rec = sum(v["recovered"] for v in numerators.values())
        eq = sum(v["matches_printed"] for v in numerators.values())
        L.append(f"- **Integer numerators**: {rec} of {n} recovered, {eq} of {n} equal to the "
                 "printed ones.")
    if convergence:
        lo = min(c[k] for c in convergence for k in ("order_F2", "order_F4"))
        L.append(f"- **eps-convergence** of the reduced model to the full equations: smallest "
                 f"order {lo:.3f} ("
                 + ("cubic order confirmed" if lo >= CONVERGENCE_ORDER_MIN else
                    "cubic order NOT confirmed") + f", threshold {CONVERGENCE_ORDER_MIN}).")
    if checks is not None:
        L.append("- **Misprints**: " + "; ".join(f"{w}: {c} ({v})" for w, c, v in
                                                  _misprint_verdicts(checks, flag_tol, rtol))
                 + ".")
    if tables_result is not None:
        cells = []
        f4 = (" by the reduced model with the f4 area in its constraint"
              if _tables_use_area_f4(tables_result) else "")
        for key, name in (("lambda_c0", f"Table 1 (lambda_c0){f4}"),
                          ("lambda_cinf", f"Table 2 (lambda_cinf){f4}")):
            e = tables_result[key]
            g = e["present"].get("small_delta_asymptotic", e["present"])
            fit = ("small-Delta asymptotic fit" if "small_delta_asymptotic" in e["present"] else
                   "linear fit over Delta = {:g}-{:g}".format(*e["present"]["delta_range"]))
            pp = e["paper"]["Present"]
            ok = [abs(g[k] - pp[k]) <= TABLE_AGREE_REL * abs(pp[k]) for k in ("slope", "offset")]
            cells.append(f"{name}, {fit}: slope {g['slope']:.4f} vs printed {pp['slope']}, offset "
                         f"{g['offset']:.4f} vs {pp['offset']} ("
                         + ("both agree" if all(ok) else "slope " + ("agrees" if ok[0] else
                            "differs") + ", offset " + ("agrees" if ok[1] else "differs"))
                         + ")")
        L.append(f"- **Reduced model, this run** (agreement within {TABLE_AGREE_REL:g} "
                 "relative): " + "; ".join(cells) + ".")
    if stored_summary is None:
        L.append("- **Full equations, Tables 1-2**: no stored summary in this installation "
                 f"(validation/data/full_summary.json is absent; `{SUMMARY_COMMAND}` makes it "
                 "from the stored studies in data/).")
    else:
        L.append(f"- **Full equations, Tables 1-2** (stored, not recomputed here: "
                 f"validation/data/full_summary.json, remade by `{stored_summary['command']}` "
                 "from the stored studies in data/):")
        for key in ("lambda_c0", "lambda_cinf", "lambda_cinf_degree4"):
            v = stored_summary.get("verdict", {}).get(key)
            if v:
                L.append(f"  - stored: {v}")
    L += _convergence_claim_lines(stored_summary)
    L += ["", "The detail follows: every value, fit and check behind these lines.", ""]
    return L


def errata_markdown(comparisons: dict, settings: dict, numerators: dict | None,
                    convergence: list, tables_result: dict | None, checks: dict | None = None,
                    stored_cmp: dict | None = None, stored_summary: dict | None = None) -> str:
    """The errata report as Markdown: :func:`errata_summary` (one screen), then the detail;
    every stated result comes from the arguments (``stored_summary``: the stored full-study
    summary, :func:`validation.studies.summary.load_stored_summary`, quoted as stored)."""
    from validation.bridge.extraction import FIT_CONDITION_MAX, FIT_RESIDUAL_TOL

    flag_tol = settings["flag_tol"]
    rtol = settings.get("residual_tol", FIT_RESIDUAL_TOL)
    L = ["# Errata report: the paper's appendix judged by the full boundary-integral solver", ""]
    L += errata_summary(comparisons, settings, numerators, convergence, tables_result, checks,
                        stored_summary)
    L += ["## Settings", ""]
    L += [f"Coefficients extracted at degree p = {settings['degree']} by Cauchy integrals on "
          f"|eps| = {settings['radius']} ({settings['n_points']} points), "
          f"{settings['n_states']} random states; verdicts: 'REFUTED' when the relative "
          f"difference exceeds {flag_tol:g}, 'undetermined' when a fit residual exceeds "
          f"FIT_RESIDUAL_TOL = {rtol:g} (the data do not follow the ansatz).", ""]
    lams = sorted(comparisons)
    L += ["## Every coefficient at several viscosity contrasts", "",
          "| coefficient | part | lambda | paper | extracted | rel. diff | fit residual "
          "| verdict |",
          "|---|---|---|---|---|---|---|---|"]
    for name in ALL_NAMES:
        for lam in lams:
            if name in comparisons[lam]["coefficients"]:
                L += coefficient_rows(name, comparisons[lam]["coefficients"][name], lam)
    allv = [v for c in comparisons.values() for v in c["coefficients"].values()]
    count = {k: sum(v["verdict"] == k for v in allv) for k in ("confirmed", "REFUTED",
                                                                "undetermined")}
    worst = max(v["rel_diff"] for v in allv)
    resid = {(lam, k): r for lam, c in comparisons.items() for k, r in c["residual"].items()}
    fit_res = {k: r for k, r in resid.items() if "/order" in k[1] and not k[1].startswith(
        ("kappa/F4/order0", "z0/F4/order0", "flow/F4/order0"))}
    f4_0 = {k: r for k, r in resid.items() if k not in fit_res}
    wr = max(fit_res, key=fit_res.get)
    cond = max(r for c in comparisons.values() for r in c.get("condition", {}).values()) \
        if any(c.get("condition") for c in comparisons.values()) else None
    over = sorted(f"{k[1]} (lambda = {k[0]:g}): {r:.1e}" for k, r in fit_res.items() if r > rtol)
    L += ["", f"**{len(allv)} coefficient values ({len(ALL_NAMES)} names x {len(lams)} lambda, "
          f"as far as extracted): {count['confirmed']} confirmed, {count['REFUTED']} refuted, "
          f"{count['undetermined']} undetermined; largest relative difference {worst:.1e} "
          f"(threshold {flag_tol:g}).**", ""]
    if over:
        L += [f"Fits above FIT_RESIDUAL_TOL = {rtol:g}, where the paper's ansatz does not "
              f"account for the data (the solver degree p = {settings['degree']} is too low, or "
              f"a term is missing): " + "; ".join(over) + ".", ""]
    else:
        L += [f"Largest fit residual {fit_res[wr]:.1e} ({wr[1]}, lambda = {wr[0]:g}) <= "
              f"FIT_RESIDUAL_TOL = {rtol:g}: within this threshold the paper's ansatz accounts "
              "for all of F2 and F4 at the orders fitted.", ""]
    if f4_0:
        m = max(f4_0.values())
        L += [f"F4 has no order-0 term: its order-0 Taylor coefficient is {m:.1e} of the data "
              f"scale ({'<=' if m <= rtol else '>'} {rtol:g}).", ""]
    if cond is not None:
        L += [f"Largest condition number of a fit matrix: {cond:.1e} (limit FIT_CONDITION_MAX "
              f"= {FIT_CONDITION_MAX:.0e}); largest Cauchy error estimate "
              f"{max(c['taylor_error'] for c in comparisons.values()):.1e}.", ""]
    L += _numerator_section(numerators, lams, settings["degree"], stored_cmp)
    L += _convergence_section(convergence)
    if checks is not None:
        L += ["## Misprints in the paper's text, with this run's evidence", "",
              "| where | correction | evidence |", "|---|---|---|"]
        L += [f"| {w} | {c} | {e} |" for w, c, e in _misprint_rows(checks, flag_tol, rtol)]
        L.append("")
    L += _tables_section(tables_result, lams)
    return "\n".join(L)


def _values_of(coefficients: dict) -> dict:
    """Extracted values (as ``ExtractionResult.values``) from a :func:`compare` result."""
    return {n: ((v["extracted"]["z0_part"], v["extracted"]["kappa_part"])
                if isinstance(v["extracted"], dict) else v["extracted"])
            for n, v in coefficients.items()}


def run_headline(out, lams=HEADLINE_LAMS, degree=8, radius=0.1, n_points=16, n_states=2,
                 flag_tol=FLAG_REL_TOL, convergence_lams=(1.0, 4.0), convergence_degree=12,
                 with_tables=True, progress=True, quick=False, sweeper=None, with_full=False,
                 full=None, area_f4=False):
    """Run the headline job and write ``errata.md`` / ``errata.json`` and plots under ``out``.

    Parameters
    ----------
    out : str
        Output folder.
    lams : sequence of float
        Viscosity contrasts of the extraction (at least 6 for the numerators).
    quick : bool
        Smaller tables (3 excess areas, no small-Δ fit) and one convergence study on 6 ε: for
        tests; the extraction itself is unchanged.
    sweeper : validation.engine.sweep.Sweeper, optional
        Runs the extractions (one task per λ) and the table points as its tasks; by default
        they run here one after another.
    area_f4 : bool
        The reduced model's tables with the f4 part of the excess area in its constraint
        (:func:`reduced.model.model_options`; default the paper's model). The extraction does
        not depend on it.
    full : {None, "short", "quick"}
        Also a full-equation study beside the reduced model: ``"short"``
        (:func:`validation.studies.full.short_study`, sized for ``make run``; written to
        ``full_short.md``, returned as ``"full_short"``) or ``"quick"``
        (:func:`validation.studies.full.run_study` with ``QUICK_STUDY``, λ_c extrapolated to both
        limits at three Δ, about an hour; ``full_study.md``, ``"full_study"``).
    with_full : bool
        The same as ``full="quick"`` (kept for earlier scripts).

    Returns
    -------
    dict with ``comparisons`` (per λ), ``numerators``, ``checks``, ``convergence``, ``tables``
    and ``seconds``.
    """
    from validation.bridge.convergence import convergence_study, plot_convergence
    from validation.bridge.extraction import FIT_RESIDUAL_TOL, bim_sampler, compare, extract

    os.makedirs(out, exist_ok=True)
    t0 = time.perf_counter()

    def bar(desc):
        return progress_bar(desc) if progress else None

    comparisons, values = {}, {}
    if sweeper is not None:
        from validation.tasks import sweep_coefficients

        found = sweep_coefficients(sweeper, lams, degree=degree, n_states=n_states, n_flows=2,
                                   radius=radius, n_points=n_points, max_order=2, seed=0,
                                   flag_tol=flag_tol)
        for lam, r in zip(lams, found, strict=True):
            comparisons[lam] = {k: r[k] for k in ("coefficients", "taylor_error", "residual",
                                                  "condition") if k in r}
            values[lam] = _values_of(r["coefficients"])
    else:
        for lam in lams:
            res = extract(bim_sampler(lam, degree), n_states=n_states, n_flows=2, radius=radius,
                          n_points=n_points, seed=0, progress=bar(f"coefficients lambda={lam:g}"))
            values[lam] = res.values
            comparisons[lam] = {
                "coefficients": compare(res, CoefficientSet.paper(lam), flag_tol),
                "taylor_error": res.taylor_error,
                "condition": {f"{p}/{e}/order{o}": c for (p, e, o), c in res.condition.items()},
                "residual": {f"{p}/{e}/order{o}": r for (p, e, o), r in res.residual.items()}}
    need = max(d for _, _, d in DENOMINATORS.values()) + 2
    numerators = (recover_numerators(list(lams), [values[lam] for lam in lams])
                  if len(lams) >= need else None)
    checks = misprint_checks(comparisons, degree)
    conv = []
    conv_lams = convergence_lams[:1] if quick else convergence_lams
    for lam in conv_lams:
        kw = {"eps_values": np.geomspace(1e-3, 0.1, 6), "n_states": 1} if quick else {}
        c = convergence_study(lam=lam, degree=convergence_degree, **({"n_states": 2} | kw),
                              progress=bar(f"convergence {lam:g}"))
        plot_convergence(c, os.path.join(out, f"convergence_lam{lam:g}.png"))
        conv.append(c)
    reference = load_reference() if REFERENCE_FILE.exists() else None
    stored_cmp = stored_comparison(comparisons, reference) if reference is not None else None
    tables_result = None
    if with_tables:
        from reduced.tables import tables

        kw = {"deltas": (0.05, 0.1, 0.2), "small_deltas": ()} if quick else {}
        if sweeper is not None:
            from validation.tasks import sweep_tables

            tables_result = sweep_tables(sweeper, corrected=False, omega_variants=False,
                                         area_f4=area_f4, **kw)
        else:
            tables_result = tables(progress=progress, omega_variants=False, area_f4=area_f4,
                                   **kw)
        if numerators is not None:
            add_corrected_tables(tables_result, numerators, progress=progress,
                                 source=f"this run's numerators (lambda = {list(lams)}, "
                                        f"p = {degree})")
    full_study = full_short = None
    full = "quick" if with_full and full is None else full
    if full not in (None, "short", "quick"):
        raise ValueError(f"full must be None, 'short' or 'quick', got {full!r}")
    if full == "quick":
        from validation.studies.full import run_study

        full_study = run_study(out, sweeper)
    elif full == "short":
        from validation.studies.full import short_study, short_study_markdown
        from validation.studies.summary import load_stored_summary

        full_short = short_study(sweeper)
        with open(os.path.join(out, "full_short.md"), "w") as fh:
            fh.write(short_study_markdown(full_short, load_stored_summary()))
    settings = {"degree": degree, "radius": radius, "n_points": n_points, "n_states": n_states,
                "flag_tol": flag_tol, "residual_tol": FIT_RESIDUAL_TOL, "lams": list(lams),
                "area_f4": bool(area_f4)}
    from validation.studies.summary import load_stored_summary

    md = errata_markdown(comparisons, settings, numerators, conv, tables_result, checks,
                         stored_cmp, load_stored_summary())
    with open(os.path.join(out, "errata.md"), "w") as fh:
        fh.write(md)
    result = {"settings": settings, "comparisons": comparisons, "numerators": numerators,
              "checks": checks, "stored_reference": stored_cmp, "convergence": conv,
              "tables": tables_result, "full_study": full_study, "full_short": full_short,
              "seconds": time.perf_counter() - t0}
    with open(os.path.join(out, "errata.json"), "w") as fh:
        json.dump(to_jsonable(result), fh, indent=1)
    return result
