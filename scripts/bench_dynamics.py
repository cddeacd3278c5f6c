"""Time the full-equation dynamics: a TT state by Newton/Broyden, one λ_c point, and the λ_c
task of the dynamics speed work (validation.benchmarks.dynamics).

Remakes data/bench_dynamics.json by ``python scripts/bench_dynamics.py --lambda-c 12`` (its
own fields: the TT state 2.6 s, the λ_c point 75 s) and
``python scripts/bench_dynamics.py --task --against DIR`` (the ``lambda_c_task`` entry: best
CPU 33 s against 97 s, two repeats each, about 5 minutes); each keeps the other's entry.

    python scripts/bench_dynamics.py [p1 p2 ...]     # default 8 10 12
    python scripts/bench_dynamics.py --lambda-c 12   # also one λ_c point at these degrees
    python scripts/bench_dynamics.py --task [--against DIR] [--repeats N]
"""

import argparse
import json
import os
import sys
from pathlib import Path

from validation.benchmarks.dynamics import (
    DYNAMICS_DEGREES,
    dynamics_timings,
    lambda_c_task_timings,
)
from validation.studies.records import write_json

OUT = Path(__file__).resolve().parents[1] / "data" / "bench_dynamics.json"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("degrees", type=int, nargs="*")
    ap.add_argument("--lambda-c", action="store_true", help="also one λ_c point per degree")
    ap.add_argument("--task", action="store_true", help="the λ_c task in fresh processes")
    ap.add_argument("--against", default=None, metavar="DIR", help="with --task: another tree")
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args(argv)
    old = {}
    if OUT.exists():
        with open(OUT) as fh:
            old = json.load(fh)
    if args.task:
        res = lambda_c_task_timings(args.against, args.repeats, log=print)
        out = dict(old, lambda_c_task=dict(res, script="scripts/bench_dynamics.py --task"))
        print(json.dumps({k: v for k, v in res.items() if k != "runs"}, indent=1))
    else:
        out = dynamics_timings(args.degrees or DYNAMICS_DEGREES, args.lambda_c, log=print)
        if old.get("lambda_c_task") is not None:  # keep the --task entry
            out["lambda_c_task"] = old["lambda_c_task"]
        out = dict(out, script="scripts/bench_dynamics.py")
    write_json(OUT, out, default=float)
    print(f"wrote {os.path.relpath(OUT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
