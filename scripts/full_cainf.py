"""The Ca → ∞ scans and λ_c points of the full equations (validation.studies.cainf).

Remakes, each by the command stored in its own ``command`` field (cost: its ``wall_seconds``
field, 2 cores):

- data/full_cainf.json: ``python scripts/full_cainf.py --deltas 0.01 0.02`` then
  ``python scripts/full_cainf.py --replot`` (the reduced model's scans; seconds); 3823 s;
- data/full_cainf_critical.json: ``--critical``, then ``--merge`` runs (its command list);
  5274 s in all;
- data/full_cainf_043.json (497 s), data/full_cainf_043_p16.json (431 s),
  data/full_cainf_blocks.json (574 s), data/full_cainf_degree4.json (258 s),
  data/full_cainf_zodd.json (302 s): one command each.

Also writes out/full_cainf.png (scans).

    python scripts/full_cainf.py [--deltas 0.01 0.02 0.05] [--kappa-bars 2e-3 5e-4]
                                 [--degrees 6 8] [--n 17] [--serial | --workers N]
    python scripts/full_cainf.py --critical --deltas 0.2 --degrees 8 10 --merge  # add Δ
"""

import argparse
import json
import os
import sys
import time
from pathlib import Path

from validation.engine.output import to_jsonable
from validation.engine.sweep import add_sweep_arguments, sweeper_from_args
from validation.studies.cainf import add_reduced_scans, cainf_record, cainf_study, plot_cainf
from validation.studies.records import command_line, portable_settings, write_json

ROOT = Path(__file__).resolve().parents[1]


def parser():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--deltas", type=float, nargs="+", default=[0.01, 0.02, 0.05])
    ap.add_argument("--kappa-bars", type=float, nargs="+", default=[2e-3, 5e-4])
    ap.add_argument("--degrees", type=int, nargs="+", default=[6, 8])
    ap.add_argument("--kappa-error-deltas", type=float, nargs="*", default=[0.01],
                    help="the κ̄ after the first are scanned only at these Δ and at the lowest "
                         "degree (Re σ/κ̄ does not depend on κ̄ there: the κ̄ error)")
    ap.add_argument("--n", type=int, default=17, help="λ points per scan")
    ap.add_argument("--lo", type=float, default=0.6, help="first λ / reduced λ_c∞")
    ap.add_argument("--hi", type=float, default=1.4, help="last λ / reduced λ_c∞")
    ap.add_argument("--data", default=None,
                    help="default data/full_cainf.json (data/full_cainf_critical.json with "
                         "--critical)")
    ap.add_argument("--out", default=str(ROOT / "out"))
    add_sweep_arguments(ap).set_defaults(store=str(ROOT / "out" / "full_cainf_store"))
    ap.add_argument("--critical", action="store_true",
                    help="instead of scans, bim.critical_lambda at each (Δ, κ̄, p) "
                         "(validation.studies.full_points.full_lambda_c_kappa, the TT block), as "
                         "'points'; default --data data/full_cainf_critical.json")
    ap.add_argument("--classes", nargs="+", default=["0"],
                    help="the symmetry classes monitored (default the TT block 0; 'all': "
                         "the four, with --critical the first block to cross wins)")
    ap.add_argument("--merge", action="store_true",
                    help="with --critical: keep the points of --data for the (Δ, κ̄, p) not "
                         "computed in this run (wall_seconds summed, commands listed)")
    ap.add_argument("--replot", action="store_true",
                    help="no full solves: read --data, add the reduced model's Re σ/κ̄ along "
                         "the same λ (validation.studies.reduced_points.reduced_branch_scan) "
                         "and replot")
    return ap


def main(argv=None):
    args = parser().parse_args(argv)
    args.data = args.data or str(ROOT / "data" / ("full_cainf_critical.json" if args.critical
                                                  else "full_cainf.json"))
    os.makedirs(args.out, exist_ok=True)
    if args.replot and not args.critical:
        with open(args.data) as fh:
            result = add_reduced_scans(json.load(fh))
        write_json(args.data, result)
        plot_cainf(os.path.join(args.out, "full_cainf.png"), result)
        print(f"wrote {args.data} and {args.out}/full_cainf.png", file=sys.stderr)
        return 0
    old = None
    if args.critical and args.merge and os.path.exists(args.data):
        with open(args.data) as fh:
            old = json.load(fh)
    t0 = time.perf_counter()
    with sweeper_from_args(args) as sw:
        key, found, reduced = cainf_study(
            sw, args.deltas, args.kappa_bars, args.degrees, args.kappa_error_deltas,
            classes=None if args.classes == ["all"] else args.classes, n=args.n, lo=args.lo,
            hi=args.hi, critical=args.critical)
        stats = dict(sw.stats)
    result = cainf_record(key, found, reduced, portable_settings(vars(args), ROOT),
                          time.perf_counter() - t0, stats,
                          command_line("scripts/full_cainf.py", argv, ROOT),
                          f"{os.cpu_count()} cores", old)
    write_json(args.data, to_jsonable(result))
    if key == "scans":
        plot_cainf(os.path.join(args.out, "full_cainf.png"), result)
    for r in found:
        print(f"Δ={r['delta']:g} κ̄={r['kappa_bar']:g} p={r['degree']}: "
              + (f"{r['lambda_c']} {r.get('kind')}" if key == "points" else
                 f"crossings {[round(c, 3) for c in r['crossings']]} (reduced "
                 f"{reduced[str(r['delta'])]:.3f})") + f" {r['seconds']:.0f} s", file=sys.stderr)
    print(f"wrote {args.data}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
