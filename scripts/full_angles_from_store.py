"""Remake data/full_angles.json from the result store of an unfinished angle study.

The study itself is ``python scripts/full_study.py --part angles`` (hours). When it stops for
time, this assembles its result from the tasks the store holds (each entry's checksum verified;
:func:`validation.studies.angles_store.assemble_angles`) and lists the curves not computed;
``--complete`` then computes those curves and keeps the rest
(:func:`validation.studies.angles_store.complete_angles`). data/full_angles.json was made by
these two commands, in order::

    python scripts/full_angles_from_store.py STORE [--data data/full_angles.json]
    python scripts/full_angles_from_store.py --complete [--workers N]

Cost, from data/full_angles.json's own fields: wall_seconds 5119 s (the stored tasks' own
seconds, the completed curves included), of which the ``--complete`` run took 1242 s of wall
clock (its record ``completed.wall_seconds``). Also writes out/full_angles.md and
out/full_tt_angle.png.
"""

import argparse
import sys
from pathlib import Path

from validation.engine.sweep import add_sweep_arguments, sweeper_from_args
from validation.studies.angles_store import assemble_angles, complete_angles, write_angles

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("source", nargs="?", default=None, metavar="STORE",
                    help="the store of an unfinished angle study to assemble from")
    ap.add_argument("--data", default=str(ROOT / "data" / "full_angles.json"))
    ap.add_argument("--out", default=str(ROOT / "out"))
    ap.add_argument("--complete", action="store_true",
                    help="compute the curves --data lists as not computed (no STORE read)")
    add_sweep_arguments(ap).set_defaults(store=str(ROOT / "out" / "full_angles_store"))
    args = ap.parse_args(argv)
    if args.complete == (args.source is not None):
        ap.error("give either STORE or --complete")
    if args.complete:
        import json

        with open(args.data) as fh:
            old = json.load(fh)
        with sweeper_from_args(args) as sw:
            result = complete_angles(old, sw)
        what = f"{len(result['completed']['curves'])} curve(s) computed"
    else:
        result = assemble_angles(args.source)
        what = f"{len(result['not_computed'])} curve(s) not computed"
    write_angles(result, args.data, args.out)
    print(f"wrote {args.data}: {what}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
