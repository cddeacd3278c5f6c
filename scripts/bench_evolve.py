"""Remake data/bench_evolve.json: the cost of bim.evolve, one strain unit of simple shear at
p = 12 and 16 (validation.benchmarks.evolve.evolve_timings, the ``rows``), and its
work-precision, ROS34PW2 (the default) beside ROS2 (validation.benchmarks.evolve_precision,
the ``precision`` entry); also writes out/evolve_precision.png (error against seconds).

``python scripts/bench_evolve.py [--degrees 12 16] [--precision-only | --timings-only]``
(OpenBLAS limited to one thread unless OPENBLAS_NUM_THREADS is set); each part keeps the
other's stored entry when run alone. The file's own ``seconds`` fields give the cost.
"""

import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # must precede the numpy import

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from validation.benchmarks.evolve import evolve_timings  # noqa: E402
from validation.benchmarks.evolve_precision import plot_precision, precision_study  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "data" / "bench_evolve.json"


def _stored(path):
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return {}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--degrees", type=int, nargs="+", default=[12, 16])
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--precision-degree", type=int, default=12)
    ap.add_argument("--kappas", type=float, nargs="+", default=[0.1, 1.0])
    part = ap.add_mutually_exclusive_group()
    part.add_argument("--precision-only", action="store_true")
    part.add_argument("--timings-only", action="store_true")
    ap.add_argument("--data", default=str(OUT))
    ap.add_argument("--plot", default=str(ROOT / "out" / "evolve_precision.png"))
    args = ap.parse_args(argv)

    def log(msg):
        print(msg, flush=True)

    old = _stored(args.data)
    result = old if args.precision_only else evolve_timings(args.degrees, args.t_end, log=log)
    if args.timings_only:
        if "precision" in old:
            result["precision"] = old["precision"]
    else:
        t0 = time.perf_counter()
        prec = precision_study(args.precision_degree, tuple(args.kappas), log=log)
        prec["seconds"] = time.perf_counter() - t0
        result["precision"] = prec
        print("wrote", plot_precision(prec, args.plot))
    Path(args.data).write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {args.data}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
