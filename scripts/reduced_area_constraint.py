"""Remake ``data/reduced_area_constraint.json`` and ``out/reduced_area_constraint.md``: λ_c0 and
λ_c∞ of the reduced model with and without the f4 part of the excess area in its constraint,
their offsets beside the full equations' stored ones (``data/full_summary.json``)
(:mod:`validation.studies.area_constraint`; no full solve).

    python scripts/reduced_area_constraint.py [--serial | --workers N]
"""

import argparse
import json
import os
import sys
from pathlib import Path

from validation.engine.sweep import add_sweep_arguments, sweeper_from_args
from validation.studies.area_constraint import area_constraint_study, markdown

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", default=str(ROOT / "data" / "reduced_area_constraint.json"))
    ap.add_argument("--summary", default=str(ROOT / "data" / "full_summary.json"),
                    help="the full equations' stored offsets")
    ap.add_argument("--out", default=str(ROOT / "out"))
    add_sweep_arguments(ap).set_defaults(store=str(ROOT / "out" / "reduced_area_constraint_store"))
    args = ap.parse_args(argv)
    with open(args.summary) as fh:
        summary = json.load(fh)
    command = "python scripts/reduced_area_constraint.py " + " ".join(
        argv if argv is not None else sys.argv[1:])
    with sweeper_from_args(args) as sw:
        res = area_constraint_study(sw, summary, command, f"{os.cpu_count()} cores")
    with open(args.data, "w") as fh:
        json.dump(res, fh, indent=1)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "reduced_area_constraint.md"), "w") as fh:
        fh.write(markdown(res))
    print(markdown(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
