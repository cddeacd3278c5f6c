"""The reduced model with the f4 part of the excess area in its constraint (issue 9 b).

The reduced model fixes Z0 by d/dt N = 0 with ``N = 2∫f2² − (2ε/3)∫f2³``, the excess area
Δ/ε² to relative O(ε). The exact area has, at the next order, the f4 terms
``ε²(9∫f4² − 2∫f2² f4)`` (validation.studies.termwise, tested against the exact area). This script
computes λ_c0 and λ_c∞ of the reduced model with and without them (constraints "reduced" and
"reduced+f4" of :class:`validation.studies.termwise.Hybrid`; no full solve), with the reduced model's
own limits in κ̄ (reduced.stability.KAPPA_BAR_CA0 / KAPPA_BAR_CAINF), fits the offsets
(small-Δ asymptotics on reduced.tables.SMALL_DELTAS; slope fixed to the closed form through
Δ ≤ 0.1, as for the full equations) and sets them beside the full equations' stored offsets
(data/full_summary.json). Writes ``data/reduced_area_constraint.json`` and
``out/reduced_area_constraint.md``.

    python scripts/reduced_area_constraint.py [--serial | --workers N]
"""

import argparse
import json
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

CONSTRAINTS = ("reduced", "reduced+f4")
FIT_DELTAS = (0.01, 0.02, 0.05, 0.1)
EXTRA_DELTAS = (0.2, 0.43)


def _limit(limit, kbs, values):
    """The reduced model's κ̄ limits (reduced.stability.lambda_c_ca)."""
    if any(v is None for v in values):
        return None
    if limit == "ca0":
        (k1, k2), (l1, l2) = kbs, values
        return (l2 * k2**2 - l1 * k1**2) / (k2**2 - k1**2)
    return float(np.polyfit(np.array(kbs), np.array(values), len(kbs) - 1)[-1])


def markdown(res):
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


def sentences(res):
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


def main(argv=None):
    from reduced.stability import KAPPA_BAR_CA0, KAPPA_BAR_CAINF
    from reduced.tables import SMALL_DELTAS, fit_small_delta, paper_tables
    from validation.studies.fits import closed_form_slopes, fit_fixed_slope
    from validation.engine.sweep import add_sweep_arguments, sweeper_from_args
    from validation.studies.termwise import constraint_lambda_c

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", default=os.path.join(ROOT, "data", "reduced_area_constraint.json"))
    ap.add_argument("--summary", default=os.path.join(ROOT, "data", "full_summary.json"),
                    help="the full equations' stored offsets")
    ap.add_argument("--out", default=os.path.join(ROOT, "out"))
    add_sweep_arguments(ap).set_defaults(
        store=os.path.join(ROOT, "out", "reduced_area_constraint_store"))
    args = ap.parse_args(argv)
    kbs = {"ca0": KAPPA_BAR_CA0, "cainf": KAPPA_BAR_CAINF}
    deltas = tuple(SMALL_DELTAS) + FIT_DELTAS + EXTRA_DELTAS
    tasks = [{"delta": float(d), "kappa_bar": float(k), "limit": lim, "constraint": con}
             for lim in ("ca0", "cainf") for d in deltas for k in kbs[lim] for con in CONSTRAINTS]
    t0 = time.perf_counter()
    with sweeper_from_args(args) as sw:
        found = sw.map(constraint_lambda_c, tasks, desc="reduced, two constraints")
    with open(args.summary) as fh:
        summary = json.load(fh)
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
                row[con] = _limit(lim, kbs[lim], vals)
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
    command = "python scripts/reduced_area_constraint.py " + " ".join(
        argv if argv is not None else sys.argv[1:])
    res = {"rows": rows, "offsets": offsets, "failures": failures,
           "kappa_bars": {k: list(v) for k, v in kbs.items()},
           "seconds": sum(r.get("seconds", 0.0) for r in found),
           "wall_seconds": time.perf_counter() - t0, "command": command,
           "full_source": "data/full_summary.json (stored)",
           "script": "scripts/reduced_area_constraint.py", "machine": f"{os.cpu_count()} cores"}
    res["sentences"] = sentences(res)
    with open(args.data, "w") as fh:
        json.dump(res, fh, indent=1)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "reduced_area_constraint.md"), "w") as fh:
        fh.write(markdown(res))
    print(markdown(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
