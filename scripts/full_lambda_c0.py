"""λ_c0 (Ca → 0) of the full equations at small Δ and two degrees: the offset of Table 1.

Usage::

    python scripts/full_lambda_c0.py [--store DIR] [--degrees 6 8] [--serial]
    python scripts/full_lambda_c0.py --deltas 0.1 0.2 --degrees 8 10 --merge  # add Δ

``--merge`` keeps the rows already in data/full_lambda_c0.json for the (Δ, p) not computed
now, so that larger Δ can be added at the higher degrees they need (data/full_resolution.json);
each fit then uses, at each Δ, the row of the highest degree, and the p error of a Δ is the
change from the next lower degree there.

For Δ = 0.01, 0.02, 0.05 and each degree, λ_c at κ̄ = 25, 50, 100
(validation.studies.full.KAPPA_BAR_CA0; TT block monitored, tasks of validation.studies.full, run through
the sweep layer with a resumable store), extrapolated in 1/κ̄² to Ca → 0. Then fits
λ_c0 = s/ε + o + c·ε with the slope free and with the slope fixed at its closed form
16/23·√(10π), at each degree; the change between the two degrees is the p error. Writes
data/full_lambda_c0.json (with this command) and prints a Markdown table. About 20 minutes
on the 2-core machine with the p = 6 tasks already in the store of scripts/full_study.py.
"""

import argparse
import json
import math
import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

import numpy as np  # noqa: E402

DELTAS = (0.01, 0.02, 0.05)


def fixed_slope_fit(deltas, values, slope):
    """Least squares of ``λ − s/ε = o + c·ε`` with s fixed: (o, c, standard error of o from
    the residual, or None without degrees of freedom)."""
    e = np.sqrt(np.asarray(deltas, float))
    y = np.asarray(values, float) - slope / e
    A = np.stack([np.ones_like(e), e], axis=1)
    coef, res, *_ = np.linalg.lstsq(A, y, rcond=None)
    dof = len(y) - 2
    err = None
    if dof > 0:
        sigma2 = float(np.sum((y - A @ coef) ** 2)) / dof
        err = float(np.sqrt(sigma2 * np.linalg.inv(A.T @ A)[0, 0]))
    return float(coef[0]), float(coef[1]), err


def main(argv=None):
    from validation.studies.full import (
        KAPPA_BAR_CA0,
        closed_form_slopes,
        extrapolate_limit,
        fit_inverse_eps,
        full_lambda_c_kappa,
    )
    from validation.engine.output import merge_rows
    from validation.engine.sweep import add_sweep_arguments, sweeper_from_args
    from validation.tasks import lambda_c_point

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--degrees", type=int, nargs="+", default=[6, 8])
    ap.add_argument("--deltas", type=float, nargs="+", default=list(DELTAS))
    ap.add_argument("--merge", action="store_true",
                    help="keep the stored rows of the (Δ, p) not computed in this run")
    ap.add_argument("--data", default=os.path.join(ROOT, "data", "full_lambda_c0.json"))
    ap.add_argument("--coarse-degree", type=int, default=None,
                    help="degree of critical_lambda's bracketing march (default 6; 8 at Δ = 0.2, "
                         "where 6 is too far off for the final degree's bracket)")
    add_sweep_arguments(ap).set_defaults(store=os.path.join(ROOT, "out", "full_study_store"))
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    deltas = [float(d) for d in args.deltas]
    red = {d: lambda_c_point(d, 0.0)[0] for d in deltas}
    inputs, where = [], []
    for d in deltas:
        for p in args.degrees:
            for k in KAPPA_BAR_CA0:
                inputs.append({"delta": d, "kappa_bar": float(k), "degree": p,
                               "lam_start": max(1.0, 0.5 * red[d]), "classes": [0],
                               "rtol": 1e-5, "record_failure": True, "check": False,
                               **({} if args.coarse_degree is None
                                  else {"coarse_degree": args.coarse_degree})})
                where.append((d, p))
    with sweeper_from_args(args) as sw:
        found = sw.map(full_lambda_c_kappa, inputs, desc="full lambda_c0")
    groups = {}
    for w, r in zip(where, found, strict=True):
        groups.setdefault(w, []).append(r)
    slope = closed_form_slopes()["lambda_c0"]
    rows = []
    for p in args.degrees:
        for d in deltas:
            g = groups[(d, p)]
            bad = [r for r in g if r["lambda_c"] is None]
            if bad:
                print(f"Δ = {d:g}, p = {p}: no λ_c ({bad[0]['failure']})", file=sys.stderr)
                continue
            v, ex = extrapolate_limit("ca0", [r["kappa_bar"] for r in g],
                                      [r["lambda_c"] for r in g])
            loc = max(r["error_estimate"] for r in g)
            rows.append(dict(delta=d, degree=p, lambda_c0=v, error=ex + loc,
                             extrapolation_error=ex, location_error=loc,
                             tail=max(r["tail"] for r in g), reduced=red[d],
                             points=[(r["kappa_bar"], r["lambda_c"]) for r in g],
                             seconds=sum(r["seconds"] for r in g)))
    old_wall = 0.0
    if args.merge and os.path.exists(args.data):
        with open(args.data) as fh:
            old = json.load(fh)
        rows = merge_rows(old["rows"], rows, lambda r: (r["delta"], r["degree"]))
        old_wall = float(old.get("wall_seconds", 0.0))
    rows.sort(key=lambda r: (r["delta"], r["degree"]))
    all_deltas = sorted({r["delta"] for r in rows})
    top = {}
    for r in rows:  # the highest degree at each Δ, with the change from the next lower one
        top.setdefault(r["delta"], []).append(r)
    best = []
    for d in all_deltas:
        rs = sorted(top[d], key=lambda r: r["degree"])
        b = dict(rs[-1])
        b["degree_error"] = abs(rs[-1]["lambda_c0"] - rs[-2]["lambda_c0"]) if len(rs) > 1 \
            else None
        best.append(b)
    errs = [math.hypot(b["error"], b["degree_error"] or 0.0) for b in best]
    vals = [b["lambda_c0"] for b in best]
    fits = {}
    free = fit_inverse_eps(all_deltas, vals, errs)
    o, c, oerr = fixed_slope_fit(all_deltas, vals, slope)
    e = np.sqrt(np.asarray(all_deltas))
    A = np.stack([np.ones_like(e), e], axis=1) / np.asarray(errs)[:, None]
    oerr_points = float(np.sqrt(np.linalg.inv(A.T @ A)[0, 0]))
    fits["best"] = dict(free=free, fixed_slope=dict(
        slope=slope, offset=o, eps_coeff=c, offset_error_residual=oerr,
        offset_error_points=oerr_points), degrees=[b["degree"] for b in best],
        deltas=all_deltas)
    small = [i for i, d in enumerate(all_deltas) if d <= 0.05]
    if len(small) >= 3 and len(small) < len(all_deltas):
        fs = fit_inverse_eps([all_deltas[i] for i in small], [vals[i] for i in small],
                             [errs[i] for i in small])
        os_, cs, oerrs = fixed_slope_fit([all_deltas[i] for i in small],
                                         [vals[i] for i in small], slope)
        fits["small_delta"] = dict(free=fs, fixed_slope=dict(slope=slope, offset=os_,
                                                             eps_coeff=cs,
                                                             offset_error_residual=oerrs),
                                   deltas=[all_deltas[i] for i in small])
    red.update({r["delta"]: r["reduced"] for r in rows if r["delta"] not in red})  # stored rows
    red_fit = fixed_slope_fit(all_deltas, [red[d] for d in all_deltas], slope)
    out = dict(deltas=all_deltas, degrees=sorted({r["degree"] for r in rows}),
               kappa_bars=list(KAPPA_BAR_CA0), rows=rows, best=best, fits=fits,
               reduced_fixed_slope=dict(offset=red_fit[0], eps_coeff=red_fit[1]),
               closed_form_slope=slope, printed=dict(slope=3.89, offset=1.54),
               wall_seconds=old_wall + time.perf_counter() - t0,
               command="python scripts/full_lambda_c0.py " + " ".join(argv or sys.argv[1:]),
               machine=f"{os.cpu_count()} cores")
    with open(args.data, "w") as fh:
        json.dump(out, fh, indent=1, default=float)
    print("| Δ | p | full λ_c0 | ± | reduced | full − reduced | tail |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['delta']:g} | {r['degree']} | {r['lambda_c0']:.4f} | {r['error']:.1e} | "
              f"{r['reduced']:.4f} | {r['lambda_c0'] - r['reduced']:+.4f} | {r['tail']:.1e} |")
    for name, f in fits.items():
        fr, fx = f["free"], f["fixed_slope"]
        print(f"{name} (Δ = {f['deltas']}): free fit slope {fr['slope']:.4f} "
              f"± {fr['slope_error_points']:.2g}, offset {fr['offset']:.3f}; slope fixed at "
              f"{slope:.4f}: offset {fx['offset']:.3f} "
              f"(± {fx['offset_error_residual'] or math.nan:.2g} from the residual)")
    print(f"reduced model, same Δ, slope fixed: offset {red_fit[0]:.3f}")


if __name__ == "__main__":
    main()
