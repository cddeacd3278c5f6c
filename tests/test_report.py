"""The errata report states only what its inputs show, with the deciding threshold beside it.

The report is fed planted inputs (a fit that does not close, a numerator that differs from the
printed one, a convergence study of the wrong order) and must say so; the tests it cites exist;
the stored reference still matches a fresh extraction; the corrected tables are not recomputed
when they equal the present ones by construction.
"""

import ast
import copy
import os
import re

import numpy as np
import pytest

from reduced.coefficients import CoefficientSet
from validation import report
from validation.bridge import reference
from validation.bridge.extraction import (
    FIT_RESIDUAL_TOL,
    bim_sampler,
    compare,
    extract,
    reduced_sampler,
)
from validation.bridge.rational import INTEGER_TOL, recover_numerators

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LAMS = report.HEADLINE_LAMS
# the stored reference (p = 10) and a fresh p = 8 extraction agree to rounding: measured 6e-12
STORED_MATCH_TOL = 1e-10


def _comparisons(sampler_of_lam, lams=LAMS):
    out, values = {}, {}
    for lam in lams:
        res = extract(sampler_of_lam(lam), n_states=2, n_flows=2, seed=0)
        values[lam] = res.values
        out[lam] = {"coefficients": compare(res, CoefficientSet.paper(lam), report.FLAG_REL_TOL),
                    "taylor_error": res.taylor_error,
                    "condition": {f"{p}/{e}/order{o}": c for (p, e, o), c in
                                  res.condition.items()},
                    "residual": {f"{p}/{e}/order{o}": r for (p, e, o), r in
                                 res.residual.items()}}
    return out, values


@pytest.fixture(scope="module")
def exact():
    """Comparisons and numerators of the reduced model's own data (every answer known)."""
    comps, values = _comparisons(lambda lam: reduced_sampler(CoefficientSet.paper(lam)))
    return comps, recover_numerators(list(LAMS), [values[lam] for lam in LAMS])


SETTINGS = {"degree": 8, "radius": 0.1, "n_points": 16, "n_states": 2,
            "flag_tol": report.FLAG_REL_TOL}
CHECKS = {"pv_error": 8.5e-9, "pv_degrees": [12, 24], "worst_rel_diff_lam_ne1": 3e-12,
          "omega_residual": {"corrected": 6e-14, "printed": 0.58}, "omega_check_lam": 0.5,
          "d5_worst_rel_diff": 9e-13}


def _conv(order, trunc=2.0):
    return [{"lam": 1.0, "degree": 12, "eps": list(np.geomspace(1e-3, 0.3, 12)),
             "fit_max_eps": 0.1, "order_F2": order, "order_F4": order,
             "order_F2_truncated": trunc, "order_F4_truncated": trunc}]


def test_report_states_what_the_numbers_show(exact):
    comps, nums = exact
    md = report.errata_markdown(comps, SETTINGS, nums, _conv(3.0), None, CHECKS)
    assert f"{len(LAMS) * 18} confirmed, 0 refuted, 0 undetermined" in md
    assert "accounts for all of F2 and F4" in md and f"{FIT_RESIDUAL_TOL:g}" in md
    assert "26 of 26 numerators" in md and f"INTEGER_TOL = {INTEGER_TOL:g}" in md
    assert "26 of 26 equal the printed integers" in md
    assert "the reduced model is cubic-order accurate" in md
    assert "restates the coefficient agreement" in md


def test_report_says_when_a_fit_does_not_close(exact):
    comps, nums = exact
    bad = copy.deepcopy(comps)
    bad[1.0]["residual"]["flow/F2/order2"] = 0.3
    bad[1.0]["coefficients"]["b4"]["verdict"] = "undetermined"
    md = report.errata_markdown(bad, SETTINGS, nums, _conv(3.0), None, CHECKS)
    assert "accounts for all of F2 and F4" not in md
    assert "Fits above FIT_RESIDUAL_TOL" in md and "flow/F2/order2 (lambda = 1): 3.0e-01" in md
    assert "1 undetermined" in md


def test_report_says_when_a_numerator_differs(exact):
    comps, nums = exact
    bad = copy.deepcopy(nums)
    bad["b4"]["matches_printed"] = False
    bad["b4"]["max_dev_from_integer"] = 0.3
    bad["b4"]["recovered"] = False
    md = report.errata_markdown(comps, SETTINGS, bad, _conv(3.0), None, CHECKS)
    assert "25 of 26 numerators" in md and "25 of 26 equal the printed" in md
    assert "worst distance 3.0e-01, b4" in md


def test_report_says_when_the_order_is_wrong(exact):
    comps, nums = exact
    md = report.errata_markdown(comps, SETTINGS, nums, _conv(2.4, trunc=1.4), None, CHECKS)
    assert "cubic order NOT confirmed" in md and "cubic-order accurate" not in md
    assert "may not see a missing order" in md
    assert "eps <= 0.1" in md and "1e-03 to 0.3" in md  # the fitted and computed ranges


def test_misprint_evidence_follows_the_checks(exact):
    comps, nums = exact
    bad = dict(CHECKS, omega_residual={"corrected": 0.4, "printed": 0.5}, pv_error=1e-3)
    md = report.errata_markdown(comps, SETTINGS, nums, [], None, bad)
    assert "residual 4.0e-01 with x × Ω = W x (does not fit)" in md
    assert "= 1.0e-03 on a non-spherical shape" in md and ">= PV_CHECK_TOL" in md


#: lines the opening summary may take: one screen
SUMMARY_MAX_LINES = 30
STORED = {"command": "python scripts/full_summary.py",
          "verdict": {"lambda_c0": "lambda_c0: planted verdict one.",
                      "lambda_cinf": "lambda_cinf: planted verdict two."}}


def _summary_part(md):
    head, _, rest = md.partition("## Settings")
    assert rest, "no detail after the summary"
    return head


def test_report_opens_with_a_one_screen_summary_of_its_verdicts(exact):
    comps, nums = exact
    md = report.errata_markdown(comps, SETTINGS, nums, _conv(3.0), None, CHECKS,
                                stored_summary=STORED)
    head = _summary_part(md)
    assert md.index("## Summary") < md.index("## Every coefficient")
    assert len(head.splitlines()) <= SUMMARY_MAX_LINES
    n = len(LAMS) * 18
    assert f"{n} of {n} values confirmed, 0 refuted, 0 undetermined" in head
    assert "26 of 26 recovered, 26 of 26 equal to the printed ones" in head
    assert "cubic order confirmed" in head
    assert head.count("(confirmed)") == 3 and "by derivation" in head
    assert "(stored, not recomputed here" in head and STORED["command"] in head
    assert all(f"stored: {v}" in head for v in STORED["verdict"].values())


def test_summary_with_the_stored_summary_fits_one_screen_and_states_the_convergence_claim(exact):
    """With the installation's stored summary the opening still fits one screen, and it states
    the stored verdict on the convergence claim, labelled as stored."""
    from validation.studies.summary import load_stored_summary

    comps, nums = exact
    stored = load_stored_summary()
    head = _summary_part(report.errata_markdown(comps, SETTINGS, nums, _conv(3.0), None, CHECKS,
                                                stored_summary=stored))
    assert len(head.splitlines()) <= SUMMARY_MAX_LINES
    line = next(x for x in head.splitlines() if "**The convergence claim**" in x)
    assert "(stored, not recomputed here" in line
    assert line.endswith(stored["convergence_claim"]["verdict"])


def test_summary_follows_refutations_checks_and_a_missing_stored_summary(exact):
    from validation.studies.summary import SUMMARY_COMMAND

    comps, nums = exact
    bad = copy.deepcopy(comps)
    bad[1.0]["coefficients"]["b4"]["verdict"] = "REFUTED"
    checks = dict(CHECKS, omega_residual={"corrected": 0.4, "printed": 0.5})
    head = _summary_part(report.errata_markdown(bad, SETTINGS, nums, _conv(2.4), None, checks))
    assert "1 refuted (b4)" in head and "cubic order NOT confirmed" in head
    assert "Omega: minus half the curl (x cross Omega = W x) (NOT confirmed)" in head
    assert "no stored summary in this installation" in head and SUMMARY_COMMAND in head
    assert "stored:" not in head


def test_cited_tests_exist_and_check_what_is_claimed(exact):
    """Every ``tests/...::name`` the report cites is a test function in that file."""
    comps, nums = exact
    md = report.errata_markdown(comps, SETTINGS, nums, _conv(3.0), None, CHECKS)
    cited = set(re.findall(r"(tests/[\w/]+\.py)::(\w+)", md))
    assert len(cited) >= 3
    for path, name in cited:
        tree = ast.parse(open(os.path.join(ROOT, path)).read())
        names = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
        assert name in names, (path, name)
    assert "translation" not in " ".join(n for _, n in cited)  # no test of that name exists
    assert ("tests/test_bim_quadrature.py", "test_pv_identity_nonspherical") in cited
    assert not re.search(r"rigid translations? .{0,40}\(tests/test_bim_solver", md)


def test_corrected_tables_equal_present_without_recomputation(exact, monkeypatch):
    _, nums = exact
    import reduced.tables

    def forbidden(*a, **k):
        raise AssertionError("the corrected tables were recomputed")

    monkeypatch.setattr(reduced.tables, "tables", forbidden)
    result = {k: {"present": {"slope": 3.9, "offset": 1.35}} for k in ("lambda_c0",
                                                                        "lambda_cinf")}
    reference.add_corrected_tables(result, nums, source="test")
    for k in ("lambda_c0", "lambda_cinf"):
        c = result[k]["corrected"]
        assert c["identical_to_present"] and c["slope"] == 3.9 and c["offset"] == 1.35
        assert c["numerators_equal_printed"] == "26/26"


def test_stored_tables_are_labelled_as_stored():
    result = {k: {"present": {"slope": 3.9, "offset": 1.35}} for k in ("lambda_c0",
                                                                        "lambda_cinf")}
    reference.add_corrected_tables(result)
    src = result["lambda_c0"]["corrected"]["source"]
    assert "stored" in src and reference.REFERENCE_COMMAND in src


def test_stored_reference_matches_a_fresh_extraction():
    """The stored file still equals what the solver gives now, at one lambda."""
    ref = reference.load_reference()
    lam = 1.5
    stored = next(e["values"] for e in ref["extractions"] if e["lam"] == lam)
    res = extract(bim_sampler(lam, 8), n_states=1, n_flows=2, seed=1)
    paper = CoefficientSet.paper(lam).to_dict()["coefficients"]
    for name, v in res.values.items():
        a = np.atleast_1d(np.asarray(v, dtype=float))
        b = np.atleast_1d(np.asarray(stored[name], dtype=float))
        p = paper[name]
        scale = max(abs(p["z0_part"]), abs(p["kappa_part"])) if isinstance(p, dict) else abs(p)
        assert np.abs(a - b).max() <= STORED_MATCH_TOL * scale, name
    worst = max(v["max_dev_from_integer"] for v in ref["numerators"].values())
    assert worst < INTEGER_TOL
    assert all(v["matches_printed"] for v in ref["numerators"].values())
