"""The full-equation study: λ_c0, λ_c∞ against Δ and the TT inclination, from the full
equations, the reduced model and LOT, with the paper's Tables 1 and 2
(validation.studies.study_runs.run_full_study).

Remakes data/full_study_quick.json by its stored command ``python scripts/full_study.py
--quick`` (its own fields: wall_seconds 1600 s, 35 tasks of 3126 s on 2 workers). The angle
part ``--part angles`` makes data/full_angles.json (hours; see
scripts/full_angles_from_store.py for the file as stored). Runs through the sweep layer (a
dask LocalCluster by default, ``--serial``, or ``--scheduler ADDRESS``) with a resumable
result store; writes full_study.md and the plots under ``--out``.

    python scripts/full_study.py            # the full study (FULL_STUDY)
    python scripts/full_study.py --quick    # the short version (QUICK_STUDY)
    python scripts/full_study.py --part angles   # (a) only: data/full_angles.json

The λ_c part of the full study at the degrees the larger Δ need is
``scripts/full_lambda_c0.py`` (Ca → 0) and ``scripts/full_cainf.py`` (Ca → ∞).
"""

import argparse
import sys
from pathlib import Path

from validation.engine.output import to_jsonable
from validation.engine.sweep import add_sweep_arguments, sweeper_from_args
from validation.studies.records import command_line, portable_path, write_json
from validation.studies.study_runs import (
    STUDY_PARTS,
    run_full_study,
    study_data_name,
    study_settings,
)

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="the short version (as make run)")
    ap.add_argument("--out", default=str(ROOT / "out"))
    ap.add_argument("--data", default=None,
                    help="JSON result (default data/full_study.json, "
                         "data/full_study_quick.json with --quick)")
    ap.add_argument("--part", choices=STUDY_PARTS, default="all",
                    help="run only the TT-angle part (a) or only the lambda_c part (b)")
    add_sweep_arguments(ap).set_defaults(store=str(ROOT / "out" / "full_study_store"))
    args = ap.parse_args(argv)
    data = args.data or str(ROOT / "data" / study_data_name(args.part, args.quick))
    with sweeper_from_args(args) as sw:
        result = run_full_study(sw, args.out, study_settings(args.part, args.quick),
                                command_line("scripts/full_study.py", argv, ROOT),
                                store=portable_path(args.store, ROOT),
                                log=lambda m: print(m, file=sys.stderr, flush=True))
    write_json(data, to_jsonable(result))
    st = result["sweep"]
    print(f"wrote {data} and {args.out}/full_study.md in {result['wall_seconds']:.0f} s "
          f"(tasks' own time {st['seconds_tasks']:.0f} s; {st['computed']} computed, "
          f"{st['cached']} from the store)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
