"""The paper's phase diagrams across Delta from the full equations: the TT border in (S, Lambda)
(simple shear) and in (S~, Lambda~) (planar flow, lambda = 1), beside the reduced model's with
both constraints (validation.studies.diagrams).

Writes data/full_diagrams.json (the study DIAGRAM_STUDY: Delta = 0.15, 0.24, 0.43, six S from
15 to 900, p = 8 with the degree error from p = 6), out/full_diagrams.md and .png. Runs through
the sweep layer with a resumable store (default out/full_diagrams_store): the full tasks (λ_c at
p = 8 and p = 6, the critical ω0/s0 with its check) per (Delta, S), so a stopped run resumes
where it stopped.

    python scripts/full_diagrams.py --workers 2          # the study (hours on 2 cores)
    python scripts/full_diagrams.py --quick --serial     # QUICK_DIAGRAMS: a smoke run
"""

import argparse
import sys
from pathlib import Path

from validation._cli_support import documented_errors
from validation.engine.output import to_jsonable
from validation.engine.sweep import add_sweep_arguments, sweeper_from_args
from validation.studies.diagrams import DIAGRAM_STUDY, QUICK_DIAGRAMS, run_diagrams
from validation.studies.records import portable_path, write_json

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(ROOT / "out"))
    ap.add_argument("--data", default=None,
                    help="JSON result (default data/full_diagrams.json; with --quick "
                         "out/full_diagrams_quick.json)")
    ap.add_argument("--quick", action="store_true",
                    help="QUICK_DIAGRAMS (one Delta, two S, p = 6) instead of DIAGRAM_STUDY")
    add_sweep_arguments(ap).set_defaults(store=str(ROOT / "out" / "full_diagrams_store"))
    args = ap.parse_args(argv)
    name = "full_diagrams_quick" if args.quick else "full_diagrams"
    data = args.data or str(ROOT / ("out/full_diagrams_quick.json" if args.quick
                                    else "data/full_diagrams.json"))
    command = ("python scripts/full_diagrams.py"
               + (" --quick" if args.quick else "")
               + (f" --workers {args.workers}" if args.workers else ""))
    usage, no_answer = documented_errors()
    expected = [f"{c.__module__}.{c.__qualname__}" for c in usage + no_answer]
    with sweeper_from_args(args, expected_errors=expected) as sw:
        result = run_diagrams(sw, QUICK_DIAGRAMS if args.quick else DIAGRAM_STUDY, args.out,
                              command, name=name)
    result["store"] = portable_path(args.store, ROOT)
    write_json(data, to_jsonable(result))
    failed = sum(r["full"]["lambda"] is None for r in result["shear"]) + \
        sum(r["full"]["omega_ratio"] is None for r in result["rotation"])
    print(f"wrote {data} ({len(result['shear'])} points per diagram, {failed} full borders "
          f"without a value) in {result['wall_seconds']:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
