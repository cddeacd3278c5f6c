"""Where the radial graph of degree p ≤ 32 resolves the TT shape to TAIL_TOL (issue 9 b).

At each Δ and each limit (Ca → 0 as κ̄ = 100, Ca → ∞ as κ̄ = 0.004, and Ca = 10), the TT
state of the full equations is solved at λ = 0.9 × the reduced model's λ_c (the part of the
branch that λ_c depends on) at increasing degrees p (the first by following the branch, each
next one by Newton from the state of the degree below), and its top-degree tail
(:func:`validation.studies.full.shape_tail`: fraction of the deformation's L2 norm in the two top
degrees) is recorded against :data:`validation.studies.full.TAIL_TOL`. The ladder stops at the first
resolved degree, or at ``--max-degree``. Writes ``data/full_resolution.json``.

    python scripts/full_resolution.py [--deltas ...] [--degrees 6 8 10 12 16 24 32]
    python scripts/full_resolution.py --deltas 0.2 --cases ca0 --merge   # redo some rows
"""

import argparse
import json
import math
import os
import sys
import time
import warnings

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

CASES = {"ca0": 100.0, "cainf": 0.004, "ca10": None}


def _write(args, rows, tail_tol, seconds, argv, old=None):
    from validation.engine.output import command_history

    command = "python scripts/full_resolution.py " + " ".join(argv or sys.argv[1:])
    if old is not None:  # --merge: the stored rows of the (case, Δ) not in this run stay
        done = {(c, float(d)) for c in args.cases for d in args.deltas}  # the run's grid
        rows = [r for r in old["rows"] if (r["case"], float(r["delta"])) not in done] + rows
        seconds += old.get("seconds", 0.0)
        command = command_history(old["command"], command)
    out = {"tail_tol": tail_tol, "rows": rows, "seconds": seconds, "command": command,
           "script": "scripts/full_resolution.py", "machine": f"{os.cpu_count()} cores"}
    with open(args.data, "w") as fh:
        json.dump(out, fh, indent=1)


def main(argv=None):
    import bim
    from validation.studies.full import TAIL_TOL, shape_tail
    from validation.tasks import lambda_c_point

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--deltas", type=float, nargs="+",
                    default=[0.01, 0.05, 0.1, 0.2, 0.3, 0.43, 0.6])
    ap.add_argument("--degrees", type=int, nargs="+", default=[6, 8, 10, 12, 16, 20, 24, 32])
    ap.add_argument("--cases", nargs="+", default=list(CASES))
    ap.add_argument("--data", default=os.path.join(ROOT, "data", "full_resolution.json"))
    ap.add_argument("--merge", action="store_true",
                    help="keep the rows of --data for the (case, Δ) not computed in this run")
    args = ap.parse_args(argv)
    old = None
    if args.merge and os.path.exists(args.data):
        with open(args.data) as fh:
            old = json.load(fh)
    rows = []
    t_all = time.perf_counter()
    for case in args.cases:
        for delta in args.deltas:
            eps = math.sqrt(delta)
            kb = CASES[case] if CASES[case] is not None else eps / 10.0
            ca = 0.0 if case == "ca0" else (math.inf if case == "cainf" else 10.0)
            lc_red, kind = lambda_c_point(delta, ca)
            lam = 0.9 * lc_red
            row = {"case": case, "delta": delta, "kappa_bar": kb, "lam": lam,
                   "reduced_lambda_c": lc_red, "ladder": [], "resolved_degree": None}
            prev = None  # each degree starts from the state of the one below (one branch)
            for p in args.degrees:
                t0 = time.perf_counter()
                try:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        tt = bim.tank_treading(delta, lam, kb / eps, p, guess=prev)
                    prev = tt.surface
                    tail = shape_tail(tt.surface)
                    item = {"degree": p, "tail": tail, "residual": float(tt.residual),
                            "inclination": float(tt.inclination)}
                except Exception as exc:  # a failure is a result of the map
                    item = {"degree": p, "tail": None, "failure": f"{type(exc).__name__}: {exc}"}
                item["seconds"] = time.perf_counter() - t0
                row["ladder"].append(item)
                print(f"{case} delta={delta:g} lam={lam:.3g} p={p}: tail={item['tail']} "
                      f"({item['seconds']:.1f} s)", file=sys.stderr, flush=True)
                if item["tail"] is not None and item["tail"] <= TAIL_TOL:
                    row["resolved_degree"] = p
                    break
                if item["tail"] is None:  # no state: a higher degree will not find one
                    break
            rows.append(row)
            _write(args, rows, TAIL_TOL, time.perf_counter() - t_all, argv, old)  # partial
            if row["resolved_degree"] is None and all(it["tail"] is None
                                                      for it in row["ladder"][:1]):
                print(f"  {case} delta={delta:g}: {row['ladder'][0].get('failure')}",
                      file=sys.stderr, flush=True)
    print(f"wrote {args.data}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
