"""Fig. 1 from the full equations at one excess area: the TT border and the VB/TB border per Ca,
beside the reduced model's with both constraints (validation.studies.phase_diagram).

Writes data/full_phase_diagram_043.json (Δ = 0.43, the study PHASE_STUDY: 8 Ca from 0.5 to 100,
p = 8 with the checks at p = 6), out/full_phase_diagram_delta0.43.md and .png. Runs through the
sweep layer with a resumable store (default out/full_phase_diagram_store): one task per Ca, so a
stopped run resumes where it stopped. ``--finished-only`` computes nothing of the full equations
and writes what the store holds (the Ca not finished are listed as missing).

    python scripts/full_phase_diagram.py --workers 2          # the study (hours on 2 cores)
    python scripts/full_phase_diagram.py --finished-only      # the points finished so far
"""

import argparse
import sys
from pathlib import Path

from validation.engine.output import to_jsonable
from validation.engine.sweep import add_sweep_arguments, sweeper_from_args
from validation.studies.phase_diagram import PHASE_STUDY, run_phase_diagram
from validation.studies.records import portable_path, write_json

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--delta", type=float, default=0.43)
    ap.add_argument("--out", default=str(ROOT / "out"))
    ap.add_argument("--data", default=None,
                    help="JSON result (default data/full_phase_diagram_043.json at Delta = "
                         "0.43, else out/full_phase_diagram_<delta>.json)")
    ap.add_argument("--finished-only", action="store_true",
                    help="write what the store holds; compute nothing of the full equations")
    add_sweep_arguments(ap).set_defaults(store=str(ROOT / "out" / "full_phase_diagram_store"))
    args = ap.parse_args(argv)
    data = args.data or str(ROOT / ("data/full_phase_diagram_043.json" if args.delta == 0.43
                                    else f"out/full_phase_diagram_{args.delta:g}.json"))
    command = ("python scripts/full_phase_diagram.py"
               + ("" if args.delta == 0.43 else f" --delta {args.delta:g}")
               + (f" --workers {args.workers}" if args.workers else "")
               + (" --finished-only" if args.finished_only else ""))
    with sweeper_from_args(args) as sw:
        result = run_phase_diagram(sw, args.delta, PHASE_STUDY, args.out, command,
                                   finished_only=args.finished_only,
                                   store=portable_path(args.store, ROOT))
    write_json(data, to_jsonable(result))
    print(f"wrote {data} ({len(result['vb_tb_points'])} Ca, {len(result['missing'])} missing) "
          f"in {result['wall_seconds']:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
