"""The full-equation study of issue 9: λ_c0, λ_c∞ against Δ and the TT inclination, from the
full equations, the reduced model and LOT, with the paper's Tables 1 and 2.

Runs :func:`validation.studies.full.run_study` through the sweep layer (a dask LocalCluster by
default, ``--serial``, or ``--scheduler ADDRESS``), with a resumable result store (default
``out/full_study_store``): an interrupted run resumes where it stopped. Writes
``data/full_study.json`` (with the command that remakes it and the machine) and, under
``out/``, ``full_study.md`` and the plots.

    python scripts/full_study.py            # the full study (FULL_STUDY)
    python scripts/full_study.py --quick    # the short version (QUICK_STUDY)
    python scripts/full_study.py --part angles   # (a) only: data/full_angles.json

The λ_c part of the full study at the degrees the larger Δ need is
``scripts/full_lambda_c0.py`` (Ca → 0) and ``scripts/full_cainf.py`` (Ca → ∞).
"""

import argparse
import json
import os
import platform
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)


def main(argv=None):
    from validation.studies.full import FULL_STUDY, QUICK_STUDY, run_study
    from validation.engine.output import to_jsonable
    from validation.engine.sweep import add_sweep_arguments, sweeper_from_args

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="the short version (as make run)")
    ap.add_argument("--out", default=os.path.join(ROOT, "out"))
    ap.add_argument("--data", default=None,
                    help="JSON result (default data/full_study.json, "
                         "data/full_study_quick.json with --quick)")
    ap.add_argument("--part", choices=("all", "angles", "lambda_c"), default="all",
                    help="run only the TT-angle part (a) or only the lambda_c part (b)")
    add_sweep_arguments(ap).set_defaults(store=os.path.join(ROOT, "out", "full_study_store"))
    args = ap.parse_args(argv)
    name = {"all": "full_study", "angles": "full_angles", "lambda_c": "full_lambda_c"}[args.part]
    data = args.data or os.path.join(ROOT, "data", f"{name}_quick.json" if args.quick
                                     else f"{name}.json")
    settings = dict(QUICK_STUDY if args.quick else FULL_STUDY)
    if args.part == "angles":
        settings["lc_deltas"] = ()
    elif args.part == "lambda_c":
        settings.update(angle_deltas=(), curve_deltas=())
    t0 = time.perf_counter()
    with sweeper_from_args(args) as sw:
        result = run_study(args.out, sw, settings,
                           progress_log=lambda m: print(m, file=sys.stderr, flush=True))
        stats = dict(sw.stats)
    result["wall_seconds"] = time.perf_counter() - t0
    result["sweep"] = {"engine": sw.engine, "store": args.store, **stats}
    result["command"] = "python scripts/full_study.py " + " ".join(argv or sys.argv[1:])
    result["machine"] = {"cores": os.cpu_count(), "processor": platform.machine(),
                         "python": platform.python_version(),
                         "openblas_threads": os.environ.get("OPENBLAS_NUM_THREADS")}
    os.makedirs(os.path.dirname(data), exist_ok=True)
    with open(data, "w") as fh:
        json.dump(to_jsonable(result), fh, indent=1)
    print(f"wrote {data} and {args.out}/full_study.md in {result['wall_seconds']:.0f} s "
          f"(tasks' own time {stats['seconds_tasks']:.0f} s; {stats['computed']} computed, "
          f"{stats['cached']} from the store)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
