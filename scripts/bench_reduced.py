"""Benchmark of the reduced model: RHS cost, Tables 1-2, the Δ = 0.43 phase diagram
(validation.benchmarks.reduced_speed). Writes under ``--out`` only (nothing in data/, so
no stored timing; the run prints its own).

Usage: python scripts/bench_reduced.py [--skip-phase] [--n 40] [--out out/]
Prints a small table (stdout); progress bars go to stderr.
"""

import argparse
import sys

from validation.benchmarks.reduced_speed import reduced_timings, timings_table


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--skip-phase", action="store_true", help="skip the phase diagram")
    ap.add_argument("--n", type=int, default=40, help="phase-diagram grid size n x n")
    ap.add_argument("--out", default="out", help="folder for the PNG / JSON outputs")
    args = ap.parse_args(argv)
    print(timings_table(reduced_timings(args.out, not args.skip_phase, args.n)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
