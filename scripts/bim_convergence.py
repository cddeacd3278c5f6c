"""Remake data/bim_convergence.json and out/bim_convergence.png: the full solver's spectral
self-convergence in the degree p (validation.benchmarks.convergence.convergence_study).

``python scripts/bim_convergence.py [--pmax P] [--pref PREF] [--step S]``; the file's own
``wall_seconds``: 98 s (2 cores).
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # must precede the numpy import

import argparse  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

from validation.benchmarks.convergence import convergence_study, plot_convergence  # noqa: E402
from validation.studies.records import write_json  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pmax", type=int, default=32)
    ap.add_argument("--pref", type=int, default=40)
    ap.add_argument("--step", type=int, default=2)
    ap.add_argument("--data", default=str(ROOT / "data" / "bim_convergence.json"))
    ap.add_argument("--plot", default=str(ROOT / "out" / "bim_convergence.png"))
    args = ap.parse_args(argv)
    out = convergence_study(args.pmax, args.pref, args.step,
                            log=lambda m: print(m, file=sys.stderr, flush=True))
    write_json(args.data, out)
    os.makedirs(os.path.dirname(args.plot), exist_ok=True)
    plot_convergence(args.plot, out)
    print(f"wrote {args.data} and {args.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
