"""The paper's convergence claim judged from the stored studies (issue 20; no new computation).

The claim (section "Basic reasons for necessity of higher order expansion" of Farutin, Biben &
Misbah, Phys. Rev. E 81, 061904 (2010)): with λ_c = λ_c^(−1)/ε + λ_c^(0) + O(ε), an expansion
to the next order "would be negligibly small, i.e. the shift would vanish in the small excess
area limit"; and (section "Discussion of the tank-treading phase borders") expanding the excess
area to O(ε⁴) is "patching" that goes "beyond the precision of the differential equations".
The paper's own yardstick is absolute: the lower-order theories have the right λ_c^(−1) and a
wrong λ_c^(0), a discrepancy that "persists for any excess area". So a next-order shift that
vanishes goes to 0 with ε (it changes only the O(ε) terms); one that tends to a constant
changes λ_c^(0) and does not vanish (relative to λ_c ∼ λ_c^(−1)/ε both are small).

:func:`convergence_claim` reads the two stored studies that decide it:

- ``reduced_area_constraint.json`` (:mod:`validation.studies.area_constraint`): the reduced
  model's λ_c0 and λ_c∞ with the paper's constraint and with the f4 part of the excess area,
  ε²(9∫f4² − 2∫f2² f4), the O(ε⁴) area term (``ReducedModel(area_f4=True)``). The shift of the
  border is their difference per Δ; its order in ε (:func:`shift_order`, over
  :data:`reduced.tables.SMALL_DELTAS`) says whether it vanishes as Δ → 0
  (:data:`ORDER_VANISH`); its ε → 0 limit is the change of the offset λ_c^(0);
- the summary (``full_summary.json``, :mod:`validation.studies.summary`): the full equations'
  offsets (slope fixed at the closed form), which contain every order: the full offset minus
  the paper's model's is the whole higher-order shift of λ_c^(0), judged in the full
  equations' standard errors (``support_sigma``).

:func:`validation.studies.summary.build_summary` stores the result in ``full_summary.json``
(key ``convergence_claim``); the errata report quotes it from there, labelled as stored.
"""

from __future__ import annotations

import numpy as np

from reduced.units import eps_from_delta

__all__ = ["ORDER_VANISH", "LIMITS", "shift_order", "limit_verdict", "convergence_claim",
           "claim_sentences"]

#: the order n of a shift ∝ ε^n above which it vanishes as Δ → 0: halfway between a shift
#: that tends to a constant (n = 0, a changed offset λ_c^(0)) and one that goes as ε (n = 1)
ORDER_VANISH = 0.5
#: the two limits: (key of the two-constraint study, key of the summary, name)
LIMITS = (("ca0", "lambda_c0", "λ_c0 (Ca → 0)"), ("cainf", "lambda_cinf", "λ_c∞ (Ca → ∞)"))


def shift_order(deltas, shifts):
    """The order n of ``shift ∝ ε^n`` (ε = √Δ): the least-squares slope of log|shift| against
    log ε; None when the shift changes sign or vanishes somewhere (no single power law).

    Raises
    ------
    ValueError
        Fewer than two points, or ``deltas`` and ``shifts`` of different lengths.
    """
    d = np.asarray(deltas, dtype=float)
    s = np.asarray(shifts, dtype=float)
    if d.shape != s.shape or d.ndim != 1 or d.size < 2:
        raise ValueError(f"shift_order needs two or more (delta, shift) pairs of equal length, "
                         f"got deltas of shape {d.shape} and shifts of shape {s.shape}")
    if np.any(s == 0.0) or not (np.all(s > 0) or np.all(s < 0)):
        return None
    return float(np.polyfit(np.log(eps_from_delta(d)), np.log(np.abs(s)), 1)[0])


def limit_verdict(f4_vanishes, full_within) -> str:
    """The claim at one limit: ``"holds"`` when the f4 area's shift vanishes as Δ → 0 and the
    full equations' offset is the paper's model's within the threshold; ``"refuted"`` when
    neither; ``"undetermined"`` when the two disagree or the order is unknown (None)."""
    if f4_vanishes is None:
        return "undetermined"
    if f4_vanishes and full_within:
        return "holds"
    if not f4_vanishes and not full_within:
        return "refuted"
    return "undetermined"


def _limit(summary, rac, lim, key, support_sigma):
    """The numbers of one limit (see :func:`convergence_claim`)."""
    from reduced.tables import SMALL_DELTAS, fit_small_delta

    rows = [r for r in rac["rows"][lim]
            if r.get("reduced") is not None and r.get("reduced+f4") is not None]
    small = [r for r in rows if r["delta"] in SMALL_DELTAS]
    if len(small) < 3:
        raise ValueError(f"reduced_area_constraint.json has {len(small)} {lim} rows of both "
                         f"constraints at the small Δ {SMALL_DELTAS}: at least 3 are needed")
    fits = summary.get("fits", {}).get(key)
    if fits is None:
        raise ValueError(f"full_summary.json has no {key} fit: remake it from the stored "
                         "studies (python scripts/full_summary.py)")
    d = [r["delta"] for r in small]
    sh = [r["reduced+f4"] - r["reduced"] for r in small]
    order = shift_order(d, sh)
    fit = fit_small_delta(d, sh)
    o = rac["offsets"][lim]
    o_red, o_f4 = o["reduced"]["small_delta"], o["reduced+f4"]["small_delta"]
    fx = fits["fixed_slope"]
    full, err = fx["offset"], fx["offset_error"]
    higher = full - o_red
    f4_vanishes = None if order is None else bool(order > ORDER_VANISH)
    full_within = bool(abs(higher) <= support_sigma * err)
    gaps = [p for p in summary.get("per_delta", {}).get(key, [])
            if p["delta"] in fits.get("deltas", [])]
    return {
        "deltas": d, "shifts": sh, "shift_order": order,
        "shift_fit": {"slope_change": fit["three_term"]["slope"],
                      "offset_change": fit["three_term"]["offset"],
                      "eps_coeff": fit["three_term"]["eps_coeff"],
                      "offset_change_four_term": fit["offset"]},
        "shift_first": {"delta": rows[0]["delta"], "shift": rows[0]["reduced+f4"]
                        - rows[0]["reduced"]},
        "shift_last": {"delta": rows[-1]["delta"], "shift": rows[-1]["reduced+f4"]
                       - rows[-1]["reduced"]},
        "offset_paper_constraint": o_red, "offset_area_f4": o_f4, "offset_shift": o_f4 - o_red,
        "full_offset": full, "full_offset_error": err,
        "full_minus_paper_constraint": higher, "full_minus_paper_constraint_sigma":
            abs(higher) / err,
        "full_minus_area_f4": full - o_f4, "full_minus_area_f4_sigma": abs(full - o_f4) / err,
        "area_f4_share": (o_f4 - o_red) / higher if higher != 0.0 else None,
        "full_gaps": [{"delta": p["delta"], "gap": p["gap"]} for p in gaps],
        "full_gap_order": (shift_order([p["delta"] for p in gaps], [p["gap"] for p in gaps])
                           if len(gaps) >= 2 else None),
        "f4_shift_vanishes": f4_vanishes, "full_within_threshold": full_within,
        "claim": limit_verdict(f4_vanishes, full_within)}


def _order(n):
    return "of no single order" if n is None else f"as ε^{n:.2f}"


def claim_sentences(res) -> list:
    """The reading of each limit as a Markdown item, generated from the numbers of
    :func:`convergence_claim` (the verdict itself is its ``verdict``)."""
    out = []
    for lim, _, name in LIMITS:
        v = res["limits"][lim]
        sf, a, b = v["shift_fit"], v["shift_first"], v["shift_last"]
        fate = ("vanishes as Δ → 0" if v["f4_shift_vanishes"] else
                "does not vanish as Δ → 0: an O(1) shift of the border"
                if v["f4_shift_vanishes"] is not None else "has no single order in ε")
        gaps = v["full_gaps"]
        gap_txt = (f" (full − paper's model {gaps[0]['gap']:+.3f} at Δ = {gaps[0]['delta']:g} "
                   f"… {gaps[-1]['gap']:+.3f} at Δ = {gaps[-1]['delta']:g}, "
                   f"{_order(v['full_gap_order'])})" if gaps else "")
        share = ("" if v["area_f4_share"] is None or v["full_within_threshold"] else
                 f"; the f4 area term makes {100 * v['area_f4_share']:.0f}% of that shift")
        out.append(
            f"- {name}: the f4 area term moves the reduced model's border by {a['shift']:+.4f} "
            f"at Δ = {a['delta']:g} … {b['shift']:+.4f} at Δ = {b['delta']:g}; over "
            f"Δ = {v['deltas'][0]:g}–{v['deltas'][-1]:g} the shift goes "
            f"{_order(v['shift_order'])} and tends to {v['offset_shift']:+.4f} (offset "
            f"{v['offset_paper_constraint']:.3f} → {v['offset_area_f4']:.3f}, slope change "
            f"{sf['slope_change']:+.1e}): it {fate}. Full equations: offset "
            f"{v['full_offset']:.3f} ± {v['full_offset_error']:.2g}, "
            f"{v['full_minus_paper_constraint']:+.3f} from the paper's model "
            f"({v['full_minus_paper_constraint_sigma']:.1f} standard errors){gap_txt}, "
            f"{v['full_minus_area_f4']:+.3f} from the model with the f4 area "
            f"({v['full_minus_area_f4_sigma']:.1f} standard errors){share}. The claim "
            + {"holds": "holds here.", "refuted": "does not hold here.",
               "undetermined": "is undetermined here."}[v["claim"]])
    return out


def convergence_claim(summary, rac, *, support_sigma) -> dict:
    """The convergence claim at Ca → 0 and Ca → ∞ from the stored studies (see the module
    docstring).

    Parameters
    ----------
    summary : dict
        The summary (``full_summary.json``, or :func:`validation.studies.summary.build_summary`'s
        first result): its ``fits`` (the full offsets) and ``per_delta`` (the full − reduced gaps).
    rac : dict
        The two-constraint study (``reduced_area_constraint.json``).
    support_sigma : float
        Standard errors of the full equations' offset within which a higher-order shift is
        not seen (:data:`validation.studies.summary.OFFSET_SUPPORT_SIGMA`).

    Returns
    -------
    dict with ``limits`` (per ``"ca0"``/``"cainf"``: the shifts and their order, the offsets,
    the full equations' distances, ``claim``: holds / refuted / undetermined), ``verdict``
    (one sentence, with its thresholds), ``sentences`` (:func:`claim_sentences`: one per
    limit), ``support_sigma``,
    ``order_vanish``, ``source`` (the two-constraint study's command).

    Raises
    ------
    ValueError
        ``support_sigma`` not positive, or a stored study without the rows or fits needed.
    """
    support_sigma = float(support_sigma)
    if not support_sigma > 0:
        raise ValueError(f"support_sigma must be positive, got {support_sigma}")
    limits = {lim: _limit(summary, rac, lim, key, support_sigma) for lim, key, _ in LIMITS}
    c0, ci = limits["ca0"], limits["cainf"]
    words = {"holds": "holds", "refuted": "does not hold", "undetermined": "is undetermined"}
    verdict = (f"the claim that the next order's shift of the borders vanishes as Δ → 0 "
               f"{words[c0['claim']]} at Ca → 0 and {words[ci['claim']]} at Ca → ∞")
    if ci["claim"] == "refuted":
        verdict += (f", where the O(ε⁴) area term that the paper calls patching moves "
                    f"λ_c∞^(0) by {ci['offset_shift']:+.2f} and brings the reduced model to the "
                    f"full equations ({ci['full_minus_area_f4_sigma']:.1f} instead of "
                    f"{ci['full_minus_paper_constraint_sigma']:.1f} standard errors)")
    verdict += (f" (thresholds: {support_sigma:g} standard errors of the full equations' "
                f"offset; a shift vanishes when its order in ε exceeds {ORDER_VANISH:g})")
    res = {"limits": limits, "verdict": verdict + ".", "support_sigma": support_sigma,
           "order_vanish": ORDER_VANISH, "source": rac.get("command")}
    res["sentences"] = claim_sentences(res)
    return res
