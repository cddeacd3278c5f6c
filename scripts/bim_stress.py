"""Remake data/bim_stress.json: numerical stress tests of the full solver, what breaks first
and how loudly (validation.benchmarks.stress.stress_study).

``python scripts/bim_stress.py [--big] [--sections a,b,...]`` (sections deformation,
viscosity, small, degree; the others stored in the file are kept). The file's own
``<section>_seconds``: 6 s, 26 s, 2 s and 134 s (2.8 minutes in all, without ``--big``).
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # must precede the numpy import

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

from validation.benchmarks.stress import SECTIONS, stress_study  # noqa: E402
from validation.studies.records import write_json  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--big", action="store_true", help="also solve at p = 48 and 64")
    ap.add_argument("--sections", default=",".join(SECTIONS))
    ap.add_argument("--data", default=str(ROOT / "data" / "bim_stress.json"))
    args = ap.parse_args(argv)
    previous = None
    if os.path.exists(args.data):
        with open(args.data) as fh:
            previous = json.load(fh)
    stress_study(args.sections.split(","), args.big, previous,
                 on_section=lambda res: write_json(args.data, res, default=str),
                 log=lambda m: print(m, flush=True))
    print(f"wrote {args.data}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
