"""The reduced model with the f4 part of the excess area in its constraint (issue 9 b).

The reduced model fixes Z0 by d/dt N = 0 with ``N = 2∫f2² − (2ε/3)∫f2³``, the excess area
Δ/ε² to relative O(ε). The exact area has, at the next order, the f4 terms
``ε²(9∫f4² − 2∫f2² f4)`` (:mod:`validation.studies.termwise`, tested against the exact area).
:func:`area_constraint_study` computes λ_c0 and λ_c∞ of the reduced model with and without them
(constraints :data:`CONSTRAINTS` of :class:`validation.studies.termwise.Hybrid`, one
:func:`validation.studies.termwise.constraint_lambda_c` task per point; no full solve), with the
reduced model's own limits in κ̄ (:data:`reduced.stability.KAPPA_BAR_CA0` /
:data:`~reduced.stability.KAPPA_BAR_CAINF`, :func:`reduced_limit`), fits the offsets (small-Δ
asymptotics on :data:`reduced.tables.SMALL_DELTAS`; slope fixed to the closed form through
:data:`FIT_DELTAS`, as for the full equations) and sets them beside the full equations' stored
offsets (the summary, :mod:`validation.studies.summary`). ``scripts/reduced_area_constraint.py``
runs it and writes ``data/reduced_area_constraint.json``.
"""

from __future__ import annotations

import time

import numpy as np

__all__ = ["CONSTRAINTS", "FIT_DELTAS", "EXTRA_DELTAS", "reduced_limit", "area_constraint_study",
           "markdown", "sentences"]

#: the two constraints compared (validation.studies.termwise.Hybrid): the paper's, and the one
#: with the f4 part of the excess area
CONSTRAINTS = ("reduced", "reduced+f4")
#: the excess areas of the slope-fixed fit (as the full equations': Δ ≤ 0.1)
FIT_DELTAS = (0.01, 0.02, 0.05, 0.1)
#: excess areas tabulated beside the full equations, not fitted
EXTRA_DELTAS = (0.2, 0.43)


def reduced_limit(limit, kbs, values):
    """The reduced model's κ̄ limit of λ_c, as :func:`reduced.stability.lambda_c_ca` takes it:
    ``"ca0"``: λ∞ + A/κ̄² through the two κ̄; ``"cainf"``: the polynomial through every κ̄ at
    κ̄ = 0. None when a point is missing."""
    if any(v is None for v in values):
        return None
    if limit == "ca0":
        (k1, k2), (l1, l2) = kbs, values
        return (l2 * k2**2 - l1 * k1**2) / (k2**2 - k1**2)
    return float(np.polyfit(np.array(kbs), np.array(values), len(kbs) - 1)[-1])


def markdown(res) -> str:
    """The study (:func:`area_constraint_study`) as Markdown, with its generated reading."""
    lines = ["# The reduced model with the f4 part of the excess area in its constraint", "",
             f"Stored results of `{res['command']}` ({res['seconds']:.0f} s of task time, "
             f"{res['machine']}). λ_c in the reduced model's κ̄ limits; full equations: "
             "stored values of data/full_summary.json.", "",
             "| limit | Δ | reduced | reduced + f4 area | shift | full (stored) |",
             "|---|---|---|---|---|---|"]
    for limit in ("ca0", "cainf"):
        for r in res["rows"][limit]:
            f = r.get("full")
            sh = (None if r["reduced+f4"] is None or r["reduced"] is None
                  else r["reduced+f4"] - r["reduced"])
            cells = [("—" if v is None else f"{v:.4f}") for v in (r["reduced"], r["reduced+f4"])]
            lines.append(f"| {limit} | {r['delta']:g} | {cells[0]} | {cells[1]} | "
                         f"{'—' if sh is None else f'{sh:+.4f}'} | "
                         f"{'—' if f is None else f'{f:.3f}'} |")
    lines += ["", "| limit | offset: reduced | reduced + f4 area | full (stored) | printed |",
              "|---|---|---|---|---|"]
    for limit, o in res["offsets"].items():
        lines.append(f"| {limit} | {o['reduced']['small_delta']:.3f} (small Δ), "
                     f"{o['reduced']['fixed_slope']:.3f} (Δ ≤ 0.1) | "
                     f"{o['reduced+f4']['small_delta']:.3f} (small Δ), "
                     f"{o['reduced+f4']['fixed_slope']:.3f} (Δ ≤ 0.1) | "
                     f"{o['full']:.3f} ± {o['full_error']:.3f} | {o['printed']:.2f} |")
    lines += ["", "## Reading (generated from the numbers above)", ""] + res["sentences"]
    return "\n".join(lines) + "\n"


def sentences(res) -> list:
    """The reading of the study, generated from its numbers (one Markdown item each)."""
    out = []
    for limit, o in res["offsets"].items():
        stored = o.get("reduced_stored")
        if stored is not None:
            out.append(f"- Check ({limit}): the 'reduced' constraint's small-Δ offset "
                       f"{o['reduced']['small_delta']:.4f} against the reduced model's stored "
                       f"fit {stored:.4f} (data/full_summary.json): difference "
                       f"{o['reduced']['small_delta'] - stored:+.1e}.")
    for limit, o in res["offsets"].items():
        name = "λ_c0 (Ca → 0)" if limit == "ca0" else "λ_c∞ (Ca → ∞)"
        d = {k: (o[k]["small_delta"] - o["full"]) / o["full_error"] for k in CONSTRAINTS}
        out.append(f"- {name}: the reduced model's small-Δ offset {o['reduced']['small_delta']:.3f}"
                   f" is {abs(d['reduced']):.1f} standard errors of the full equations' "
                   f"{o['full']:.3f} ± {o['full_error']:.3f} from it; with the f4 area terms "
                   f"it is {o['reduced+f4']['small_delta']:.3f}, {abs(d['reduced+f4']):.1f} "
                   "standard errors.")
        rows = [r for r in res["rows"][limit] if r["reduced"] is not None
                and r["reduced+f4"] is not None]
        if rows:
            sh = [r["reduced+f4"] - r["reduced"] for r in rows]
            out.append(f"  Shift of λ_c by the f4 area terms: {sh[0]:+.4f} at Δ = "
                       f"{rows[0]['delta']:g} … {sh[-1]:+.4f} at Δ = {rows[-1]['delta']:g}.")
    return out



def area_constraint_study(sweeper, summary, command, machine) -> dict:
    """Both constraints at both limits, their offsets, and the reading.

    Parameters
    ----------
    sweeper : validation.engine.sweep.Sweeper
        Runs the :func:`validation.studies.termwise.constraint_lambda_c` tasks.
    summary : dict
        The stored summary (``full_summary.json``): the full equations' λ_c per Δ and offsets.
    command, machine : str
        Recorded in the result (the command that made it, the cores it ran on).

    Returns
    -------
    dict with ``rows`` (per limit and Δ: each constraint's λ_c and its κ̄ points, the full
    λ_c), ``offsets``, ``failures``, ``kappa_bars``, ``seconds`` (task time),
    ``wall_seconds``, ``command``, ``sentences``.
    """
    from reduced.stability import KAPPA_BAR_CA0, KAPPA_BAR_CAINF
    from reduced.tables import SMALL_DELTAS, fit_small_delta, paper_tables
    from validation.studies.fits import closed_form_slopes, fit_fixed_slope
    from validation.studies.termwise import constraint_lambda_c

    kbs = {"ca0": KAPPA_BAR_CA0, "cainf": KAPPA_BAR_CAINF}
    deltas = tuple(SMALL_DELTAS) + FIT_DELTAS + EXTRA_DELTAS
    tasks = [{"delta": float(d), "kappa_bar": float(k), "limit": lim, "constraint": con}
             for lim in ("ca0", "cainf") for d in deltas for k in kbs[lim] for con in CONSTRAINTS]
    t0 = time.perf_counter()
    found = sweeper.map(constraint_lambda_c, tasks, desc="reduced, two constraints")
    full = {key: {p["delta"]: p["lambda_c"] for p in summary["per_delta"].get(key, [])}
            for key in ("lambda_c0", "lambda_cinf")}
    keymap = {"ca0": "lambda_c0", "cainf": "lambda_cinf"}
    got = {(t["limit"], t["delta"], t["kappa_bar"], t["constraint"]): r
           for t, r in zip(tasks, found, strict=True)}
    rows, failures = {"ca0": [], "cainf": []}, []
    for lim in ("ca0", "cainf"):
        for d in deltas:
            row = {"delta": d}
            for con in CONSTRAINTS:
                vals = []
                for k in kbs[lim]:
                    r = got[(lim, float(d), float(k), con)]
                    if "failure" in r:
                        failures.append({"limit": lim, "delta": d, "kappa_bar": k,
                                         "constraint": con, "failure": r["failure"]})
                    vals.append(r.get("lambda_c"))
                row[con] = reduced_limit(lim, kbs[lim], vals)
                row[con + "_points"] = vals
            row["full"] = full[keymap[lim]].get(d)
            rows[lim].append(row)
    slopes = closed_form_slopes()
    printed = paper_tables()
    offsets = {}
    for lim in ("ca0", "cainf"):
        key = keymap[lim]
        o = {}
        for con in CONSTRAINTS:
            small = [r for r in rows[lim] if r["delta"] in SMALL_DELTAS and r[con] is not None]
            fit = [r for r in rows[lim] if r["delta"] in FIT_DELTAS and r[con] is not None]
            o[con] = {"small_delta": fit_small_delta([r["delta"] for r in small],
                                                     [r[con] for r in small])["three_term"]
                      ["offset"],
                      "fixed_slope": fit_fixed_slope([r["delta"] for r in fit],
                                                     [r[con] for r in fit], slopes[key])[0]}
        fx = summary["fits"][key]["fixed_slope"]
        o.update(full=fx["offset"], full_error=fx["offset_error"],
                 reduced_stored=summary.get("reduced_small_delta_fit", {}).get(key, {})
                 .get("offset"),
                 printed=printed[key]["Present"]["offset"])
        offsets[lim] = o
    res = {"rows": rows, "offsets": offsets, "failures": failures,
           "kappa_bars": {k: list(v) for k, v in kbs.items()},
           "seconds": sum(r.get("seconds", 0.0) for r in found),
           "wall_seconds": time.perf_counter() - t0, "command": command,
           "full_source": "data/full_summary.json (stored)",
           "script": "scripts/reduced_area_constraint.py", "machine": machine}
    res["sentences"] = sentences(res)
    return res
