"""Reference answers of the full solver, to check speed work against
(validation.benchmarks.speed_reference). Stores nothing in data/.

    python scripts/bim_speed_reference.py --save [path]   # default out/bim_speed_reference.npz
    python scripts/bim_speed_reference.py [path]          # compare the current code with it

The comparison prints the largest relative difference (max |Δ| / max |ref|) per case and
field, and fails above SPEED_TOL. No stored timing (the run prints each solve's seconds).
"""

import argparse
import os
import sys
from pathlib import Path

import numpy as np

from validation.benchmarks.speed_reference import (
    SPEED_TOL,
    largest_differences,
    reference_answers,
)

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("path", nargs="?", default=str(ROOT / "out" / "bim_speed_reference.npz"))
    ap.add_argument("--save", action="store_true", help="write the answers instead")
    args = ap.parse_args(argv)
    res = reference_answers(log=lambda m: print(m, flush=True))
    if args.save:
        os.makedirs(os.path.dirname(os.path.abspath(args.path)), exist_ok=True)
        np.savez(args.path, **res)
        print(f"wrote {args.path}")
        return 0
    diffs = largest_differences(res, np.load(args.path))
    for key, d in diffs.items():
        print(f"{key:28s} {d:.2e}")
    worst = max(diffs.values(), default=0.0)
    print(f"largest relative difference: {worst:.2e}")
    return 0 if worst <= SPEED_TOL else 1


if __name__ == "__main__":
    sys.exit(main())
