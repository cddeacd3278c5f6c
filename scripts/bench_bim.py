"""The full solver's run time and ∂t f error against the degree p
(validation.bench.run_bench, compare_solvers; validation.benchmarks.solver_speed).

Remakes, the cost from the files' own timing fields (2 cores):

- data/bim_bench.json: ``python scripts/bench_bim.py`` (rows p = 8-32: 3.2 s of solves and
  the p = 40 reference's 9.6 s), then ``python scripts/bench_bim.py --speed`` (its ``speed``
  entry; the p = 64 cases alone 12-37 s each, about 5 minutes in all); each keeps the other's
  entry;
- data/bim_solvers.json: ``python scripts/bench_bim.py --solvers`` (dense LU vs GMRES, 4
  right-hand sides; totals 0.08-3.0 s per (p, method)).

Also writes out/bench.png (work-precision plot). OpenBLAS is limited to one thread unless
OPENBLAS_NUM_THREADS is set (on the shared 2-core machine its threaded small matrix products
were 2-3x slower than single-threaded ones); ``--speed`` measures a plain process: nothing is
set, the library sets its own threads.

    python scripts/bench_bim.py [p1 p2 ...]        # default 8 12 16 24 32
    python scripts/bench_bim.py --solvers [p ...]  # default 8 10 12 14 16 20 24
    python scripts/bench_bim.py --speed [p ...]    # default 16 32 64
"""

import os
import sys

if "--speed" not in sys.argv:  # --speed measures a plain process: no environment set
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # must precede the numpy import

import argparse  # noqa: E402
import json  # noqa: E402
from pathlib import Path  # noqa: E402

from validation.bench import compare_solvers, plot_bench, run_bench  # noqa: E402
from validation.benchmarks.solver_speed import bench_table, solvers_table, speed_study  # noqa: E402
from validation.studies.records import write_json  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data"


def _stored(path):
    try:
        with open(path) as fh:
            return json.load(fh)
    except (OSError, ValueError):
        return {}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("degrees", type=int, nargs="*")
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--solvers", action="store_true", help="dense LU vs GMRES")
    mode.add_argument("--speed", action="store_true", help="the speed targets")
    args = ap.parse_args(argv)
    bench = DATA / "bim_bench.json"
    if args.speed:
        old = _stored(bench)
        old.pop("script", None)
        res = dict(old, speed=speed_study(tuple(args.degrees) or (16, 32, 64)))
    elif args.solvers:
        res = compare_solvers(degrees=tuple(args.degrees) or (8, 10, 12, 14, 16, 20, 24))
        print(solvers_table(res))
        bench = DATA / "bim_solvers.json"
    else:
        res = run_bench(degrees=tuple(args.degrees) or (8, 12, 16, 24, 32))
        print(bench_table(res))
        speed = _stored(bench).get("speed")  # keep the --speed entry of an earlier run
        res = res if speed is None else dict(res, speed=speed)
        print("wrote", plot_bench(res, str(ROOT / "out" / "bench.png")))
    write_json(bench, dict(res, script="scripts/bench_bim.py"), default=float)
    print(f"wrote {bench}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
