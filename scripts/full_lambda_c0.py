"""λ_c0 (Ca → 0) of the full equations at small Δ and two degrees: the offset of Table 1
(validation.studies.degree_study.lambda_c0_study and lambda_c0_record).

Remakes data/full_lambda_c0.json by four runs (from the git history of the file: it recorded
only its last command, ``command``; a --merge run now lists them all)::

    python scripts/full_lambda_c0.py --degrees 6 8
    python scripts/full_lambda_c0.py --deltas 0.1 --degrees 8 10 --merge
    python scripts/full_lambda_c0.py --deltas 0.2 --degrees 8 10 --coarse-degree 8 --merge
    python scripts/full_lambda_c0.py --deltas 0.43 --degrees 10 12 --coarse-degree 8 --merge

(the coarse degree of the Δ = 0.2, p = 8 row is not recorded). Cost, the file's own fields:
wall_seconds 5809 s for all runs together on 2 cores; the rows' task seconds 587-1398 s per
(Δ, p) for Δ ≥ 0.1.

``--merge`` keeps the rows already in --data for the (Δ, p) not computed now; each fit then
uses, at each Δ, the row of the highest degree, and the p error of a Δ is the change from the
next lower degree there. Prints a Markdown table.

    python scripts/full_lambda_c0.py [--store DIR] [--degrees 6 8] [--serial]
    python scripts/full_lambda_c0.py --deltas 0.1 0.2 --degrees 8 10 --merge  # add Δ
"""

import argparse
import json
import os
import sys
import time
from pathlib import Path

from validation.engine.sweep import add_sweep_arguments, sweeper_from_args
from validation.studies.degree_study import lambda_c0_markdown, lambda_c0_record, lambda_c0_study
from validation.studies.records import command_line, write_json

ROOT = Path(__file__).resolve().parents[1]
DELTAS = (0.01, 0.02, 0.05)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--degrees", type=int, nargs="+", default=[6, 8])
    ap.add_argument("--deltas", type=float, nargs="+", default=list(DELTAS))
    ap.add_argument("--merge", action="store_true",
                    help="keep the stored rows of the (Δ, p) not computed in this run")
    ap.add_argument("--data", default=str(ROOT / "data" / "full_lambda_c0.json"))
    ap.add_argument("--coarse-degree", type=int, default=None,
                    help="degree of critical_lambda's bracketing march (default 6; 8 at Δ = 0.2, "
                         "where 6 is too far off for the final degree's bracket)")
    add_sweep_arguments(ap).set_defaults(store=str(ROOT / "out" / "full_study_store"))
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    with sweeper_from_args(args) as sw:
        rows, red = lambda_c0_study(sw, args.deltas, args.degrees, args.coarse_degree,
                                    log=lambda m: print(m, file=sys.stderr))
    old = None
    if args.merge and os.path.exists(args.data):
        with open(args.data) as fh:
            old = json.load(fh)
    out = lambda_c0_record(rows, red, time.perf_counter() - t0,
                           command_line("scripts/full_lambda_c0.py", argv, ROOT),
                           f"{os.cpu_count()} cores", old)
    write_json(args.data, out, default=float)
    print(lambda_c0_markdown(out), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
