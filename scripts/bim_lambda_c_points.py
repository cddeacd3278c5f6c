"""Remake data/bim_lambda_c_points.json: critical viscosity contrasts of the full equations at
Δ = 0.05 and the TT branch at κ̄ = 0.004 (validation.benchmarks.lambda_c_points).

``python scripts/bim_lambda_c_points.py``; the file's own ``seconds`` of the five critical
points sum to 1397 s (the branch is not timed): about 30 minutes on 2 cores.
"""

import argparse
import sys
from pathlib import Path

from validation.benchmarks.lambda_c_points import lambda_c_points
from validation.studies.records import write_json

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", default=str(ROOT / "data" / "bim_lambda_c_points.json"))
    args = ap.parse_args(argv)
    write_json(args.data, lambda_c_points(log=lambda row: print(row, flush=True)),
               default=float)
    return 0


if __name__ == "__main__":
    sys.exit(main())
