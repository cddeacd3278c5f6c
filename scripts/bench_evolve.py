"""Remake data/bench_evolve.json: the cost of bim.evolve, one strain unit of simple shear at
p = 12 and 16 (validation.benchmarks.evolve.evolve_timings).

``OPENBLAS_NUM_THREADS=1 python scripts/bench_evolve.py [--degrees 12 16]``; the file's own
``seconds``: 26 s (p = 12) and 31 s (p = 16).
"""

import argparse
import json
import sys
from pathlib import Path

from validation.benchmarks.evolve import evolve_timings

OUT = Path(__file__).resolve().parents[1] / "data" / "bench_evolve.json"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--degrees", type=int, nargs="+", default=[12, 16])
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--data", default=str(OUT))
    args = ap.parse_args(argv)
    result = evolve_timings(args.degrees, args.t_end, log=lambda m: print(m, flush=True))
    Path(args.data).write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {args.data}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
