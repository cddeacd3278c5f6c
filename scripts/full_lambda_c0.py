"""λ_c0 (Ca → 0) of the full equations at small Δ and two degrees: the offset of Table 1.

Usage::

    python scripts/full_lambda_c0.py [--store DIR] [--degrees 6 8] [--serial]

For Δ = 0.01, 0.02, 0.05 and each degree, λ_c at κ̄ = 25, 50, 100
(validation.full.KAPPA_BAR_CA0; TT block monitored, tasks of validation.full, run through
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
    from validation.full import (
        KAPPA_BAR_CA0,
        closed_form_slopes,
        extrapolate_limit,
        fit_inverse_eps,
        full_lambda_c_kappa,
    )
    from validation.sweep import Sweeper
    from validation.tasks import lambda_c_point

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--store", default=os.path.join(ROOT, "out", "full_study_store"))
    ap.add_argument("--degrees", type=int, nargs="+", default=[6, 8])
    ap.add_argument("--serial", action="store_true")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    red = {d: lambda_c_point(d, 0.0)[0] for d in DELTAS}
    inputs, where = [], []
    for d in DELTAS:
        for p in args.degrees:
            for k in KAPPA_BAR_CA0:
                inputs.append({"delta": d, "kappa_bar": float(k), "degree": p,
                               "lam_start": max(1.0, 0.5 * red[d]), "classes": [0],
                               "rtol": 1e-5, "record_failure": True, "check": False})
                where.append((d, p))
    with Sweeper(store=args.store, serial=args.serial) as sw:
        found = sw.map(full_lambda_c_kappa, inputs, desc="full lambda_c0")
    groups = {}
    for w, r in zip(where, found, strict=True):
        groups.setdefault(w, []).append(r)
    slope = closed_form_slopes()["lambda_c0"]
    rows, fits = [], {}
    for p in args.degrees:
        vals, errs = [], []
        for d in DELTAS:
            g = groups[(d, p)]
            v, ex = extrapolate_limit("ca0", [r["kappa_bar"] for r in g],
                                      [r["lambda_c"] for r in g])
            loc = max(r["error_estimate"] for r in g)
            vals.append(v)
            errs.append(ex + loc)
            rows.append(dict(delta=d, degree=p, lambda_c0=v, error=ex + loc,
                             extrapolation_error=ex, location_error=loc,
                             tail=max(r["tail"] for r in g), reduced=red[d],
                             points=[(r["kappa_bar"], r["lambda_c"]) for r in g]))
        free = fit_inverse_eps(DELTAS, vals, errs)
        o, c, oerr = fixed_slope_fit(DELTAS, vals, slope)
        fits[p] = dict(free=free, fixed_slope=dict(slope=slope, offset=o, eps_coeff=c,
                                                   offset_error_residual=oerr))
    red_fit = fixed_slope_fit(DELTAS, [red[d] for d in DELTAS], slope)
    out = dict(deltas=DELTAS, degrees=args.degrees, kappa_bars=list(KAPPA_BAR_CA0),
               rows=rows, fits=fits, reduced_fixed_slope=dict(offset=red_fit[0],
                                                              eps_coeff=red_fit[1]),
               closed_form_slope=slope, printed=dict(slope=3.89, offset=1.54),
               wall_seconds=time.perf_counter() - t0,
               command="python scripts/full_lambda_c0.py " + " ".join(argv or sys.argv[1:]),
               machine=f"{os.cpu_count()} cores")
    with open(os.path.join(ROOT, "data", "full_lambda_c0.json"), "w") as fh:
        json.dump(out, fh, indent=1, default=float)
    print("| Δ | p | full λ_c0 | ± | reduced | full − reduced | tail |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['delta']:g} | {r['degree']} | {r['lambda_c0']:.4f} | {r['error']:.1e} | "
              f"{r['reduced']:.4f} | {r['lambda_c0'] - r['reduced']:+.4f} | {r['tail']:.1e} |")
    for p, f in fits.items():
        fr, fx = f["free"], f["fixed_slope"]
        print(f"p = {p}: free fit slope {fr['slope']:.4f} offset {fr['offset']:.3f}; "
              f"slope fixed at {slope:.4f}: offset {fx['offset']:.3f} "
              f"(± {fx['offset_error_residual'] or math.nan:.2g} from the residual)")
    print(f"reduced model, same Δ, slope fixed: offset {red_fit[0]:.3f}")


if __name__ == "__main__":
    main()
