"""Fig. 1 at Δ = 0.43 from the full equations beside the reduced model
(validation.studies.study_runs.run_fig1_study).

Remakes data/full_fig1.json by its stored command
``python scripts/full_fig1.py --serial --border-from-store`` (the border's λ_c tasks from the
store ``out/full_fig1_store`` of an earlier run), with out/full_fig1.md and out/full_fig1.png.
Cost, the file's own fields: wall_seconds 483 s with 19 of its 29 tasks from the store; the
tasks' own seconds (task_seconds) sum to 1924 s, i.e. about 32 minutes from an empty store,
2 cores. Runs through the sweep layer (a dask LocalCluster by default, ``--serial``,
``--workers N`` or ``--scheduler ADDRESS``) with a resumable result store.

    python scripts/full_fig1.py --serial        # the study (FIG1_STUDY)
    python scripts/full_fig1.py --quick --serial  # a smoke run (QUICK_FIG1), not stored in data/
    python scripts/full_fig1.py --from-data       # only the table and plot, from the JSON
"""

import argparse
import json
import os
import sys
from pathlib import Path

from validation.engine.output import to_jsonable
from validation.engine.sweep import add_sweep_arguments, sweeper_from_args
from validation.studies.fig1 import FIG1_STUDY, QUICK_FIG1, fig1_markdown, plot_fig1
from validation.studies.records import portable_path, write_json
from validation.studies.study_runs import run_fig1_study

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="a smoke run (QUICK_FIG1)")
    ap.add_argument("--out", default=str(ROOT / "out"))
    ap.add_argument("--data", default=None,
                    help="JSON result (default data/full_fig1.json; with --quick "
                         "out/full_fig1_quick.json)")
    add_sweep_arguments(ap).set_defaults(store=str(ROOT / "out" / "full_fig1_store"))
    ap.add_argument("--border-from-store", action="store_true",
                    help="take the full border's lambda_c results from the store whatever "
                         "code version keyed them (the newest of each; recorded in the JSON)")
    ap.add_argument("--from-data", action="store_true",
                    help="compute nothing: write the table and the plot from the stored JSON")
    args = ap.parse_args(argv)
    data = args.data or str(ROOT / ("out/full_fig1_quick.json" if args.quick
                                    else "data/full_fig1.json"))
    if args.from_data:
        with open(data) as fh:
            result = json.load(fh)
        os.makedirs(args.out, exist_ok=True)
        with open(os.path.join(args.out, "full_fig1.md"), "w") as fh:
            fh.write(fig1_markdown(result))
        plot_fig1(os.path.join(args.out, "full_fig1.png"), result)
        print(f"wrote {args.out}/full_fig1.md and {args.out}/full_fig1.png", file=sys.stderr)
        return 0
    command = ("python scripts/full_fig1.py" + (" --quick" if args.quick else "")
               + (" --serial" if args.serial else "")
               + (f" --workers {args.workers}" if args.workers else "")
               + (" --border-from-store" if args.border_from_store else ""))
    try:
        with sweeper_from_args(args) as sw:
            result = run_fig1_study(
                sw, QUICK_FIG1 if args.quick else FIG1_STUDY, args.out, command,
                store=portable_path(args.store, ROOT),
                border_store=args.store if args.border_from_store else None,
                log=lambda m: print(m, file=sys.stderr, flush=True))
    except LookupError as exc:
        ap.error(f"--border-from-store: {exc} ({args.store})")
    write_json(data, to_jsonable(result))
    st = result["sweep"]
    print(f"wrote {data} in {result['wall_seconds']:.0f} s (tasks' own time "
          f"{st['seconds_tasks']:.0f} s; {st['computed']} computed, {st['cached']} from the "
          "store)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
