"""Speed of the full solver in plain processes, with and without OPENBLAS_NUM_THREADS=1
(validation.benchmarks.threads). Prints; nothing in data/ (no stored timing; numbers in
docs/bim.md, "Threads").

Usage: ``python scripts/bench_threads.py [--degrees 12 16 24] [--load] [--json]``.
"""

import argparse
import json
import sys

from validation.benchmarks.threads import thread_table, thread_timings


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--degrees", type=int, nargs="+", default=[12, 16, 24])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--load", action="store_true", help="a busy process on all cores but one")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    res = thread_timings(args.degrees, args.repeat, args.load)
    print(json.dumps(res, indent=1) if args.json else thread_table(res, args.degrees))
    return 0


if __name__ == "__main__":
    sys.exit(main())
