"""Fig. 3 from the full equations: the TT inclination at Ca = 100 against Λ for Δ = 0.15, 0.24,
0.42, beside the reduced model's with both constraints (validation.studies.fig3).

Writes data/full_fig3.json (the study FIG3_STUDY: 12 λ per Δ at p = 12), out/full_fig3.md and
.png. Runs through the sweep layer with a resumable store (default out/full_fig3_store), one
task per Δ.

    python scripts/full_fig3.py --workers 2
"""

import argparse
import sys
from pathlib import Path

from validation.engine.output import to_jsonable
from validation.engine.sweep import add_sweep_arguments, sweeper_from_args
from validation.studies.fig3 import FIG3_STUDY, run_fig3
from validation.studies.records import write_json

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(ROOT / "out"))
    ap.add_argument("--data", default=str(ROOT / "data" / "full_fig3.json"))
    add_sweep_arguments(ap).set_defaults(store=str(ROOT / "out" / "full_fig3_store"))
    args = ap.parse_args(argv)
    command = ("python scripts/full_fig3.py"
               + (f" --workers {args.workers}" if args.workers else ""))
    with sweeper_from_args(args) as sw:
        result = run_fig3(sw, FIG3_STUDY, args.out, command)
    write_json(args.data, to_jsonable(result))
    print(f"wrote {args.data} in {result['seconds']:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
