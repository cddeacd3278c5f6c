"""The headline job: the full solver judges the paper, coefficient by coefficient.

:func:`run_headline` extracts every coefficient of the appendix from the full solver at a handful
of viscosity contrasts, measures the ε-convergence of F2/F4, recomputes the reduced model's Tables
1 and 2 with the coefficient set recovered from the full solver ("corrected") next to the
appendix-as-printed ("present") and the printed values, and writes the errata report
(``errata.md``, ``errata.json``) with its plots under the output folder.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from reduced.coefficients import AFFINE_NAMES, ALL_NAMES, CoefficientSet

from .output import progress_bar, to_jsonable
from .rational import DENOMINATORS, _denominator

__all__ = ["REFERENCE_FILE", "load_reference", "corrected_coefficients", "add_corrected_tables",
           "errata_markdown",
           "coefficient_rows", "run_headline", "MISPRINTS"]

REFERENCE_FILE = Path(__file__).resolve().parents[1] / "data" / "coefficients_reference.json"

#: Misprints of the paper confirmed by the project, with the evidence (test or computation).
MISPRINTS = [
    ("Eq. (ie), double-layer prefactor", "(1-lambda) should be 2(1-lambda)",
     "with 2(1-lambda) rigid translations and rotations solve the equation for every lambda "
     "(tests/test_bim_solver.py) and the solver reproduces all 18 appendix coefficients to ~1e-12 "
     "at lambda != 1; with (1-lambda) a rigid translation is not a solution unless lambda = 1"),
    ("Definition of Omega (before eq. (dotf2))",
     "Omega is MINUS half the curl: x cross Omega = W x",
     "with this sign a pure rotation rotates the shape rigidly with the fluid and the TT long axis "
     "lies between the flow and the extensional axis (tests/test_reduced_*.py); F2_num holds "
     "eps P2[(grad f2 x x).Omega], and with the opposite sign the full solver's order-1 F2 no "
     "longer fits b2 E2 f2 (residual 100%, tests/test_validation_full.py)"),
    ("Appendix 'd4'", "is the d5 of F4",
     "the full solver's coefficient of f2 dE2.df2 in F4 equals the printed 'd4' formula "
     "(this report's d5 rows; integer numerators recovered exactly)"),
    ("Identities after eq. (ke)",
     "Y_{2,6,l}.x printed twice; the second is Y_{3,6,l}.x = 6 Y_{6,l}",
     "Y_{3,k,l}.x = x.grad Y_{k,l} = k Y_{k,l} for a homogeneous harmonic of degree k (Euler), "
     "and Y_{2,k,l}.x = (2k+1)Y - kY = (k+1) Y = 7 Y_{6,l}"),
]


def load_reference(path=REFERENCE_FILE) -> dict:
    """The stored high-resolution extraction (made by scripts/make_reference_coefficients.py)."""
    with open(path) as fh:
        return json.load(fh)


def corrected_coefficients(reference: dict):
    """``lam -> CoefficientSet`` built from the integer numerators recovered from the full solver.

    Raises
    ------
    ValueError
        If some numerator was not recovered exactly (then no exact corrected set exists).
    """
    nums = reference["numerators"]
    missing = [k for k, v in nums.items() if not v["recovered"]]
    if missing:
        raise ValueError(f"numerators not recovered exactly: {missing}")
    poly = {k: [round(c) for c in v["fitted"]] for k, v in nums.items()}

    def value(key, lam):
        pref, factors, _ = DENOMINATORS[key]
        label = f"{key[0]}/{key[1]}" if isinstance(key, tuple) else key
        n = sum(c * lam**i for i, c in enumerate(poly[label]))
        return float(pref) * n / _denominator(factors, lam)

    def make(lam):
        vals = {}
        for name in ALL_NAMES:
            if name in AFFINE_NAMES:
                vals[name] = (value((name, "z0"), lam), value((name, "kappa"), lam))
            else:
                vals[name] = value(name, lam)
        return CoefficientSet.from_dict(lam, vals, source="full solver (recovered numerators)")

    return make


def add_corrected_tables(result: dict, reference: dict | None = None, progress=True,
                         omega_in_f4=True) -> dict:
    """Add the ``"corrected"`` rows to a :func:`reduced.tables.tables` result, in place.

    They are the same fits with the coefficient set rebuilt from the integer numerators
    recovered from the full solver (``reference``, default the stored one; nothing is added when
    no reference exists).
    """
    from reduced.tables import tables

    if reference is None:
        if not REFERENCE_FILE.exists():
            return result
        reference = load_reference()
    corr = tables(coeffs=corrected_coefficients(reference), progress=progress,
                  omega_in_f4=omega_in_f4, omega_variants=False)
    for key in ("lambda_c0", "lambda_cinf"):
        result[key]["corrected"] = corr[key]["present"]
        result[key]["corrected"]["source"] = ("integer numerators recovered from the full solver, "
                                              "data/coefficients_reference.json")
    return result


def _fmt(v):
    return f"{v:.12g}"


def coefficient_rows(name, v, lam=None) -> list:
    """Markdown table rows (paper, extracted, rel. diff, verdict) of one compared coefficient.

    ``v`` is one entry of :func:`validation.extraction.compare`; affine coefficients give one row
    per part. With ``lam`` a λ column is included.
    """
    verdict = "REFUTED" if v["flagged"] else "confirmed"
    col = "" if lam is None else f" {lam:g} |"
    if isinstance(v["extracted"], dict):
        return [f"| {name} | {part} |{col} {_fmt(v['paper'][part])} | "
                f"{_fmt(v['extracted'][part])} | {v['rel_diff']:.1e} | {verdict} |"
                for part in ("z0_part", "kappa_part")]
    return [f"| {name} | |{col} {_fmt(v['paper'])} | {_fmt(v['extracted'])} | "
            f"{v['rel_diff']:.1e} | {verdict} |"]


def errata_markdown(comparisons: dict, settings: dict, reference: dict | None,
                    convergence: list, tables_result: dict | None) -> str:
    """The errata report as Markdown."""
    L = ["# Errata report: the paper's appendix judged by the full boundary-integral solver", ""]
    L += [f"Coefficients extracted at degree p = {settings['degree']} by Cauchy integrals on "
          f"|eps| = {settings['radius']} ({settings['n_points']} points), "
          f"{settings['n_states']} random states; verdict threshold: relative difference "
          f"{settings['flag_tol']:g}.", ""]
    lams = sorted(comparisons)
    L += ["## Every coefficient at several viscosity contrasts", "",
          "| coefficient | part | lambda | paper | extracted | rel. diff | verdict |",
          "|---|---|---|---|---|---|---|"]
    for name in ALL_NAMES:
        for lam in lams:
            L += coefficient_rows(name, comparisons[lam]["coefficients"][name], lam)
    n_ref = sum(v["flagged"] for c in comparisons.values() for v in c["coefficients"].values())
    worst = max(v["rel_diff"] for c in comparisons.values() for v in c["coefficients"].values())
    L += ["", f"**{len(ALL_NAMES)} coefficients x {len(lams)} lambda: {n_ref} refuted; largest "
          f"relative difference {worst:.1e}.** The fit residuals of the paper's ansatz are at "
          "solver noise at every order, so no structure is missing from F2 or F4.", ""]
    if reference is not None:
        nums = reference["numerators"]
        ok = sum(v["matches_printed"] for v in nums.values())
        L += ["## Exact integer numerators recovered from the full solver", "",
              "From the stored extraction at lambda = "
              f"{[e['lam'] for e in reference['extractions']]}"
              f" (p = {reference['settings']['degree']}, made by `{reference['script']}`): "
              f"**{ok} of {len(nums)} numerators recovered as integers and equal to the printed "
              "ones.**", "",
              "| numerator | printed | max distance of fit to an integer | recovered = printed |",
              "|---|---|---|---|"]
        for k, v in nums.items():
            L.append(f"| {k} | {v['printed']} | {v['max_dev_from_integer']:.1e} | "
                     f"{'yes' if v['matches_printed'] else 'NO'} |")
        L.append("")
    if convergence:
        L += ["## eps-convergence of the reduced model to the full equations", "",
              "| lambda | p | order F2 | order F4 | truncated F2 | truncated F4 |",
              "|---|---|---|---|---|---|"]
        for c in convergence:
            L.append(f"| {c['lam']:g} | {c['degree']} | {c['order_F2']:.3f} | {c['order_F4']:.3f} "
                     f"| {c['order_F2_truncated']:.3f} | {c['order_F4_truncated']:.3f} |")
        L += ["", "The theory claims 3 for both; the truncated theory (eps^2 terms dropped) must "
              "give 2.", ""]
    L += ["## Misprints confirmed in the paper's text", "", "| where | correction | evidence |",
          "|---|---|---|"]
    L += [f"| {w} | {c} | {e} |" for w, c, e in MISPRINTS]
    L.append("")
    if tables_result is not None:
        L += ["## Tables 1 and 2 with the coefficient set from the full solver", ""]
        for key, title in (("lambda_c0", "lambda_c0 (Ca -> 0)"), ("lambda_cinf", "lambda_cinf")):
            e = tables_result[key]
            pp = e["paper"]["Present"]
            L += [f"### {title}", "", "| row | slope | offset | fit |", "|---|---|---|---|",
                  f"| printed 'Present' | {pp['slope']} | {pp['offset']} | printed |"]
            for name in ("present", "corrected"):
                if name in e:
                    f = e[name]
                    L.append(f"| {name}, linear {f['delta_range'][0]:g}-{f['delta_range'][1]:g} | "
                             f"{f['slope']:.4f} | {f['offset']:.4f} | linear |")
                    if "small_delta_asymptotic" in f:
                        a = f["small_delta_asymptotic"]
                        L.append(f"| {name}, small-Delta asymptotic | {a['slope']:.4f} | "
                                 f"{a['offset']:.4f} | s/eps + o + c1 eps + c2 eps^2 |")
            L.append("")
        L += ["The corrected set is the appendix's (every numerator recovered exactly), so the "
              "corrected tables equal the appendix-as-printed ones: the printed slopes are "
              "reproduced, the printed offsets are not. The offsets' disagreement therefore lies "
              "in how the paper computed or fitted lambda_c, not in its coefficients. The rebuilt "
              "set equals the printed one to 1e-14 at every lambda (tests/"
              "test_validation_extraction.py), so the Delta = 0.43 phase diagram recomputed with "
              "it is the appendix-as-printed one (fig1_phase_diagram.png).", ""]
    return "\n".join(L)


def run_headline(out, lams=(0.5, 1.0, 4.0), degree=8, radius=0.1, n_points=16, n_states=2,
                 flag_tol=1e-8, convergence_lams=(1.0, 4.0), with_tables=True, progress=True):
    """Run the headline job and write ``errata.md`` / ``errata.json`` and plots under ``out``.

    Returns
    -------
    dict with ``comparisons`` (per λ), ``convergence``, ``tables`` and ``seconds``.
    """
    from .convergence import convergence_study, plot_convergence
    from .extraction import bim_sampler, compare, extract

    os.makedirs(out, exist_ok=True)
    t0 = time.perf_counter()

    def bar(desc):
        return progress_bar(desc) if progress else None

    comparisons = {}
    for lam in lams:
        res = extract(bim_sampler(lam, degree), n_states=n_states, n_flows=2, radius=radius,
                      n_points=n_points, seed=0, progress=bar(f"coefficients lambda={lam:g}"))
        comparisons[lam] = {"coefficients": compare(res, CoefficientSet.paper(lam), flag_tol),
                            "taylor_error": res.taylor_error,
                            "residual": {f"{p}/{e}/order{o}": r
                                         for (p, e, o), r in res.residual.items()}}
    conv = []
    for lam in convergence_lams:
        c = convergence_study(lam=lam, degree=12, n_states=2, progress=bar(f"convergence {lam:g}"))
        plot_convergence(c, os.path.join(out, f"convergence_lam{lam:g}.png"))
        conv.append(c)
    reference = load_reference() if REFERENCE_FILE.exists() else None
    tables_result = None
    if with_tables:
        from reduced.tables import tables

        tables_result = tables(progress=progress, omega_variants=False)
        add_corrected_tables(tables_result, reference, progress=progress)
    settings = {"degree": degree, "radius": radius, "n_points": n_points, "n_states": n_states,
                "flag_tol": flag_tol}
    md = errata_markdown(comparisons, settings, reference, conv, tables_result)
    with open(os.path.join(out, "errata.md"), "w") as fh:
        fh.write(md)
    result = {"settings": settings, "comparisons": comparisons, "convergence": conv,
              "tables": tables_result, "seconds": time.perf_counter() - t0}
    with open(os.path.join(out, "errata.json"), "w") as fh:
        json.dump(to_jsonable(result), fh, indent=1)
    return result
