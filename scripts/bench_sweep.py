"""Speed-up of the sweep layer on this machine, its overheads, and a projection to 64 cores
(validation.benchmarks.sweep_speed.sweep_benchmark). Stores nothing in data/ (no stored
timing; the output has each study's serial and parallel seconds).

    python scripts/bench_sweep.py [--quick] [--json PATH]
"""

import argparse
import json
import sys

from validation.benchmarks.sweep_speed import sweep_benchmark


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="smaller studies (a smoke test)")
    p.add_argument("--json", default=None, help="write the results here")
    args = p.parse_args(argv)
    text = json.dumps(sweep_benchmark(args.quick), indent=1, default=float)
    if args.json:
        with open(args.json, "w") as fh:
            fh.write(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
