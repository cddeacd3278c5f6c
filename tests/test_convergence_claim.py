"""The verdict on the paper's convergence claim (validation.studies.convergence_claim), and the
reduced model's borders drawn with both constraints.

1. **Stored files → verdict.** The verdict is recomputed from data/full_summary.json and
   data/reduced_area_constraint.json with the library's function and must equal, number for
   number and word for word, the one the stored summary carries (which the errata report
   quotes); docs/FINDINGS.md must state its numbers and, for each limit, the verdict the
   numbers give. The meta-tests show that a perturbed stored value changes the verdict or fails
   the check.
2. **The rule** (order of the shift in ε, the three outcomes) on planted inputs.
3. **The plots**: every plot of a reduced-model border labels both constraints, and a border of
   the f4 constraint computed by a plot is the stored two-constraint study's point.

Measured on the shared 2-core machine (load 3-6): about 10 s in all, most of it the one
reduced-model border point of the last test.
"""

import copy
import inspect
import json
import math

import _stored
import numpy as np
import pytest
from _stored import load, stated

from validation.studies import convergence_claim as cc
from validation.studies.summary import OFFSET_SUPPORT_SIGMA, SUMMARY_COMMAND

#: the same formulas on the same stored floats: only the evaluation order may differ
RECOMPUTE_RTOL = 1e-12


def _recomputed():
    return cc.convergence_claim(load("full_summary.json"), load("reduced_area_constraint.json"),
                                support_sigma=OFFSET_SUPPORT_SIGMA)


def _leaves(obj, where=""):
    """``{path: value}`` of every number, string and bool of a JSON value."""
    if isinstance(obj, dict):
        return {k: v for key, val in obj.items() for k, v in _leaves(val, f"{where}/{key}").items()}
    if isinstance(obj, (list, tuple)):
        return {k: v for i, val in enumerate(obj) for k, v in _leaves(val, f"{where}[{i}]").items()}
    return {where: obj}


def check_stored_verdict():
    """The verdict recomputed from the stored files is the stored summary's."""
    stored = _leaves(load("full_summary.json")["convergence_claim"])
    new = _leaves(json.loads(json.dumps(_recomputed())))
    assert set(new) == set(stored), set(new) ^ set(stored)
    for k, v in new.items():
        s = stored[k]
        if isinstance(v, float) and not isinstance(v, bool):
            assert abs(v - s) <= RECOMPUTE_RTOL * max(abs(v), abs(s)), \
                f"{k}: {v!r} against stored {s!r}"
        else:
            assert v == s, f"{k}: {v!r} against stored {s!r}"


def _doc(*variants):
    assert any(stated(v) for v in variants), \
        f"the documents (README.md, docs/*.md) state none of {variants!r}"


# ================================================================== 1. stored files → verdict


def test_verdict_recomputed_from_the_stored_files_is_the_stored_one():
    check_stored_verdict()


def test_package_copy_carries_the_verdict():
    from validation.studies.summary import load_stored_summary

    assert load_stored_summary()["convergence_claim"] == load("full_summary.json")[
        "convergence_claim"]


def test_findings_state_the_verdict_and_its_numbers():
    """docs/FINDINGS.md states each limit's verdict as the numbers decide it, and the numbers
    as the generated verdict prints them."""
    res = _recomputed()
    for lim, name in (("ca0", "Ca → 0"), ("cainf", "Ca → ∞")):
        v = res["limits"][lim]
        a, b = v["shift_first"], v["shift_last"]
        _doc(f"**{name}: the shift {'vanishes' if v['f4_shift_vanishes'] else 'does not vanish'}")
        _doc(f"{a['shift']:+.4f} at Δ = {a['delta']:g}")
        _doc(f"{b['shift']:+.4f} at Δ = {b['delta']:g}")
        _doc(f"as ε^{v['shift_order']:.2f}")
        _doc(f"{v['offset_paper_constraint']:.3f} → {v['offset_area_f4']:.3f}",
             f"from {v['offset_paper_constraint']:.3f} to {v['offset_area_f4']:.3f}")
        _doc(f"{v['full_offset']:.3f} ± {v['full_offset_error']:.2g}")
        _doc(f"{v['full_minus_paper_constraint']:+.3f} ")
        _doc(f"{v['full_minus_paper_constraint_sigma']:.1f} standard errors")
        _doc(f"as ε^{v['full_gap_order']:.2f}")
        g0, g1 = v["full_gaps"][0], v["full_gaps"][-1]
        _doc(f"{g0['gap']:+.3f} at Δ = {g0['delta']:g} … {g1['gap']:+.3f} at Δ = {g1['delta']:g}")
    ci = res["limits"]["cainf"]
    _doc(f"tends to {ci['offset_shift']:+.4f}")
    _doc(f"{ci['shift_fit']['slope_change']:+.1e}")
    _doc(f"{ci['full_minus_area_f4']:+.3f} from the model with the f4 area")
    _doc(f"{ci['full_minus_area_f4_sigma']:.1f} standard errors")
    _doc(f"{100 * ci['area_f4_share']:.0f}% of the higher-order shift")
    _doc(f"moves the offset by {ci['offset_shift']:+.2f}")
    _doc(f"ORDER_VANISH = {cc.ORDER_VANISH:g}")
    _doc(f"{res['support_sigma']:g} standard errors (`OFFSET_SUPPORT_SIGMA`)")


def _minimal_summary_args():
    comps = {1.0: {"coefficients": {"a1": {"verdict": "confirmed", "rel_diff": 1e-12}}}}
    return comps, {"degree": 8, "flag_tol": 1e-8}, None, [], None


def test_report_summary_quotes_the_stored_verdict_labelled_as_stored():
    from validation.report import errata_summary
    from validation.studies.summary import load_stored_summary

    stored = load_stored_summary()
    claim = stored["convergence_claim"]
    lines = errata_summary(*_minimal_summary_args(), stored_summary=stored)
    i = next(i for i, x in enumerate(lines) if "**The convergence claim**" in x)
    head = lines[i]
    assert "(stored, not recomputed here" in head and stored["command"] in head
    assert claim["source"] in head and head.endswith(claim["verdict"])
    assert lines[i + 1:i + 1 + len(claim["sentences"])] == [
        f"  - stored: {s.removeprefix('- ')}" for s in claim["sentences"]]


def test_report_summary_says_when_the_verdict_is_absent():
    from validation.report import errata_summary

    args = _minimal_summary_args()
    for summary, words in ((None, "no stored summary in this installation"),
                           ({"command": SUMMARY_COMMAND, "verdict": {}},
                            "the stored summary has no verdict on it")):
        text = "\n".join(errata_summary(*args, stored_summary=summary))
        line = next(x for x in text.splitlines() if "**The convergence claim**" in x)
        assert words in line and SUMMARY_COMMAND in line and "stored:" not in line


# ================================================================== meta-tests


def _copy_with(monkeypatch, tmp_path, name, edit):
    """Put an edited copy of the stored file ``name`` in front of the loader's folders."""
    data = copy.deepcopy(load(name))
    edit(data)
    (tmp_path / name).write_text(json.dumps(data), encoding="utf-8")
    monkeypatch.setattr(_stored, "DATA_DIRS", [tmp_path] + list(_stored.DATA_DIRS))


def _vanishing_cainf_shift(rac):
    """The Ca → ∞ f4 shift replaced by 0.1 ε (what Ca → 0 has), the offsets refitted."""
    from reduced.tables import SMALL_DELTAS, fit_small_delta

    rows = rac["rows"]["cainf"]
    for r in rows:
        r["reduced+f4"] = r["reduced"] + 0.1 * math.sqrt(r["delta"])
    small = [r for r in rows if r["delta"] in SMALL_DELTAS]
    rac["offsets"]["cainf"]["reduced+f4"]["small_delta"] = fit_small_delta(
        [r["delta"] for r in small], [r["reduced+f4"] for r in small])["three_term"]["offset"]


def test_meta_a_vanishing_stored_shift_changes_the_verdict(monkeypatch, tmp_path):
    """Had the stored Ca → ∞ shift vanished like ε, the f4 verdict there would flip and the
    stored verdict would fail the check; with the full offset at the model's too, the claim
    would hold at Ca → ∞."""
    before = _recomputed()["limits"]["cainf"]
    check_stored_verdict()
    _copy_with(monkeypatch, tmp_path, "reduced_area_constraint.json", _vanishing_cainf_shift)
    after = _recomputed()["limits"]["cainf"]
    assert after["f4_shift_vanishes"] != before["f4_shift_vanishes"]
    assert after["shift_order"] == pytest.approx(1.0, abs=1e-9)
    assert after["claim"] != before["claim"]
    with pytest.raises(AssertionError):
        check_stored_verdict()

    def full_at_model(s):
        s["fits"]["lambda_cinf"]["fixed_slope"]["offset"] = after["offset_paper_constraint"]

    _copy_with(monkeypatch, tmp_path, "full_summary.json", full_at_model)
    assert _recomputed()["limits"]["cainf"]["claim"] == "holds"


def test_meta_a_moved_stored_point_fails_the_check(monkeypatch, tmp_path):
    """One stored λ_c moved by 1e-9 relative is seen."""
    def bump(rac):
        rac["rows"]["cainf"][0]["reduced+f4"] *= 1.0 + 1e-9

    _copy_with(monkeypatch, tmp_path, "reduced_area_constraint.json", bump)
    with pytest.raises(AssertionError):
        check_stored_verdict()


# ================================================================== 2. the rule


def test_shift_order_reads_a_power_law_and_refuses_what_is_not_one():
    d = np.array([1e-3, 4e-3, 1.6e-2])
    assert cc.shift_order(d, 3.0 * d**0.75) == pytest.approx(1.5, abs=1e-12)
    assert cc.shift_order(d, -2.0 * np.ones(3)) == pytest.approx(0.0, abs=1e-12)
    assert cc.shift_order(d, [1.0, -1.0, 2.0]) is None
    assert cc.shift_order(d, [1.0, 0.0, 2.0]) is None
    with pytest.raises(ValueError, match="deltas"):
        cc.shift_order(d, [1.0, 2.0])
    with pytest.raises(ValueError, match="two or more"):
        cc.shift_order([1e-3], [1.0])


def test_limit_verdict_needs_both_measures_to_agree():
    assert cc.limit_verdict(True, True) == "holds"
    assert cc.limit_verdict(False, False) == "refuted"
    assert cc.limit_verdict(True, False) == "undetermined"
    assert cc.limit_verdict(False, True) == "undetermined"
    assert cc.limit_verdict(None, True) == "undetermined"


def test_convergence_claim_refuses_bad_inputs():
    summary, rac = load("full_summary.json"), load("reduced_area_constraint.json")
    with pytest.raises(ValueError, match="support_sigma"):
        cc.convergence_claim(summary, rac, support_sigma=0.0)
    short = copy.deepcopy(rac)
    short["rows"]["ca0"] = short["rows"]["ca0"][-3:]
    with pytest.raises(ValueError, match="ca0 rows"):
        cc.convergence_claim(summary, short, support_sigma=2.0)
    with pytest.raises(ValueError, match="lambda_cinf fit"):
        cc.convergence_claim({"fits": {"lambda_c0": summary["fits"]["lambda_c0"]}}, rac,
                             support_sigma=2.0)


# ================================================================== 3. the plots


@pytest.fixture()
def legends(monkeypatch):
    """The legend texts of every figure saved while the fixture is active (one list per
    figure), the file still written."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    seen, save = [], Figure.savefig

    def record(fig, *a, **k):
        seen.append([t.get_text() for ax in fig.axes if ax.get_legend() is not None
                     for t in ax.get_legend().get_texts()])
        return save(fig, *a, **k)

    monkeypatch.setattr(Figure, "savefig", record)
    return seen


def _both_labelled(texts):
    from reduced.figures import CONSTRAINT_LABELS

    return all(any(lab in t for t in texts) for lab in CONSTRAINT_LABELS.values())


def test_every_reduced_border_plot_labels_both_constraints(tmp_path, legends):
    """Each plot of a reduced-model border, fed data that carry both constraints (nothing is
    computed), labels the paper's constraint and the f4 area."""
    from reduced.figures import plot_lambda_c, plot_phase_diagram
    from validation.studies.cainf import plot_cainf
    from validation.studies.fig1 import plot_fig1
    from validation.studies.full import plot_lambda_c_full
    from validation.studies.summary import plot_summary

    def border(v):
        return [{"ca": c, "lambda_c": v + c / 100, "kind": "hopf"} for c in (1.0, 10.0)]

    plot_phase_diagram(tmp_path / "pd.png", data={
        "delta": 0.43, "ca": [1.0, 10.0], "lam": [5.0, 9.0],
        "kind": [["TT", "TT"], ["TB", "VB"]], "tt_border": border(8.0),
        "tt_border_other": border(8.5)})
    pts = [{"delta": d, "lambda_c": 4.0 / math.sqrt(d)} for d in (0.1, 0.43)]
    entry = {"present": {"points": pts, "slope": 4.0, "offset": 0.0},
             "paper": {"Present": {"slope": 3.89, "offset": 1.54}},
             "lot": {"slope": 3.38, "offset": -1.39}}
    plot_lambda_c(tmp_path / "fig2.png", result={"lambda_c0": entry, "lambda_cinf": entry},
                  other={"area_f4": True, "lambda_c0": pts, "lambda_cinf": pts})
    t = np.linspace(0.0, 10.0, 11).tolist()
    plot_fig1(tmp_path / "fig1.png", {
        "border": {"delta": 0.43, "degrees": [10], "rows": [], "reduced_curve": border(8.0),
                   "reduced_curve_area_f4": border(8.5)},
        "evolution": {"points": [{"ca": 1.0, "lam": 12.0,
                                  "full": {"kind": "TB", "times": t, "psi": t},
                                  "reduced": {"kind": "TB",
                                              "follow": {"times": t, "psi": t}}}]}})
    scan = {"delta": 0.01, "kappa_bar": 2e-3, "degree": 6,
            "rows": [{"lam": 40.0, "re_over_kappa_bar": -0.01},
                     {"lam": 50.0, "re_over_kappa_bar": 0.01}]}
    plot_cainf(tmp_path / "cainf.png", {"scans": [scan], "reduced": {"0.01": 47.3},
                                        "reduced_area_f4": {"0.01": 50.1}})
    gaps = [{"delta": 0.1, "full": 14.0, "reduced": 13.97, "reduced_area_f4": 14.0,
             "gap_error": 0.01}]
    plot_lambda_c_full(tmp_path / "full.png", {
        k: {"gaps": gaps, "full": None, "paper": {"Present": {"slope": 3.89, "offset": 1.54}}}
        for k in ("lambda_c0", "lambda_cinf")})
    summary = load("full_summary.json")
    plot_summary(tmp_path / "summary.png", summary["per_delta"], summary["fits"],
                 summary["reduced_small_delta_fit"], load("paper_tables.json"),
                 load("reduced_area_constraint.json"))
    assert len(legends) == 6
    assert all(_both_labelled(texts) for texts in legends), legends
    # the summary's f4 points are the stored study's, not recomputed
    assert any("f4 area" in x for x in legends[-1])


def test_a_border_the_plot_computes_is_the_stored_two_constraint_point(tmp_path, legends):
    """Without the f4 border in its data the phase diagram computes it: at Δ = 0.43,
    κ̄ = 2e-3 it is the stored two-constraint study's point (an independent constraint code,
    validation.studies.termwise, located to its xtol), and differs from the paper's."""
    from reduced.figures import plot_phase_diagram
    from validation.studies.termwise import hybrid_lambda_c

    xtol = inspect.signature(hybrid_lambda_c).parameters["xtol"].default
    rac = load("reduced_area_constraint.json")
    row = next(r for r in rac["rows"]["cainf"] if r["delta"] == 0.43)
    kb = rac["kappa_bars"]["cainf"][0]
    ca = math.sqrt(0.43) / kb
    data = plot_phase_diagram(tmp_path / "pd.png", data={
        "delta": 0.43, "ca": [ca], "lam": [5.0], "kind": [["TT"]],
        "tt_border": [{"ca": ca, "lambda_c": row["reduced_points"][0], "kind": "hopf"}]})
    got = data["tt_border_other"][0]["lambda_c"]
    assert abs(got - row["reduced+f4_points"][0]) <= xtol, (got, row["reduced+f4_points"][0])
    assert abs(got - row["reduced_points"][0]) > 100 * xtol
    assert _both_labelled(legends[0])
