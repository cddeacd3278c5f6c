"""Remake data/bim_accuracy_tt_shape.json: the full solver's accuracy at p = 16, 24, 32 on
the reduced model's TT shape at Δ = 0.04, λ = 5, Ca = 10, against p = 40
(validation.benchmarks.accuracy.tt_shape_accuracy).

``python scripts/bim_accuracy_tt_shape.py``; the file's own ``seconds`` per degree: 0.18 s,
0.74 s and 2.6 s (p = 16, 24, 32; the p = 40 reference is not timed): under a minute.
"""

import argparse
import sys
from pathlib import Path

from validation.benchmarks.accuracy import tt_shape_accuracy
from validation.studies.records import write_json

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", default=str(ROOT / "data" / "bim_accuracy_tt_shape.json"))
    args = ap.parse_args(argv)
    write_json(args.data, tt_shape_accuracy(log=print))
    return 0


if __name__ == "__main__":
    sys.exit(main())
