"""Where the radial graph of degree p ≤ 32 resolves the TT shape to TAIL_TOL
(validation.studies.degree_study.resolution_study).

Remakes data/full_resolution.json by the commands listed in its ``command`` field, the first
``python scripts/full_resolution.py --cases ca0 ca10 --deltas 0.2 0.43 0.01 0.05 0.1`` and
then ``--merge`` runs that redo some (case, Δ) at other degrees; cost, its own ``seconds``
field: 2166 s on 2 cores, all runs together.

    python scripts/full_resolution.py [--deltas ...] [--degrees 6 8 10 12 16 24 32]
    python scripts/full_resolution.py --deltas 0.2 --cases ca0 --merge   # redo some rows
"""

import argparse
import json
import os
import sys
from pathlib import Path

from validation.studies.degree_study import CASES, resolution_record, resolution_study
from validation.studies.records import command_line, write_json

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--deltas", type=float, nargs="+",
                    default=[0.01, 0.05, 0.1, 0.2, 0.3, 0.43, 0.6])
    ap.add_argument("--degrees", type=int, nargs="+", default=[6, 8, 10, 12, 16, 20, 24, 32])
    ap.add_argument("--cases", nargs="+", default=list(CASES))
    ap.add_argument("--data", default=str(ROOT / "data" / "full_resolution.json"))
    ap.add_argument("--merge", action="store_true",
                    help="keep the rows of --data for the (case, Δ) not computed in this run")
    args = ap.parse_args(argv)
    old = None
    if args.merge and os.path.exists(args.data):
        with open(args.data) as fh:
            old = json.load(fh)
    command = command_line("scripts/full_resolution.py", argv, ROOT)
    done = [(c, float(d)) for c in args.cases for d in args.deltas]

    def write(rows, seconds):  # after each ladder: a partial file
        write_json(args.data, resolution_record(rows, seconds, command,
                                                f"{os.cpu_count()} cores", old, done))

    resolution_study(args.cases, args.deltas, args.degrees, on_row=write,
                     log=lambda m: print(m, file=sys.stderr, flush=True))
    print(f"wrote {args.data}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
