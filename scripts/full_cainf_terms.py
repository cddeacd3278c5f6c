"""Where the Ca → ∞ gap in λ_c comes from, part by part (validation.studies.cainf_terms).

Remakes data/full_cainf_terms.json by its stored command
``python scripts/full_cainf_terms.py --deltas 0.01 0.02 0.05 0.1 --workers 1`` (its own
timing fields: wall_seconds 1248 s, task seconds 1291 s, 2 cores), with out/full_cainf_terms.md,
docs/img/full_cainf_terms.png and docs/img/full_cainf_terms_growth.png.

    python scripts/full_cainf_terms.py [--deltas 0.01 0.02 0.05 0.1] [--kappa-bar 2e-3]
                                       [--hydro-degree 4] [--check-degree 8]
                                       [--serial | --workers N]
    python scripts/full_cainf_terms.py --replot     # tables and plot from --data
"""

import argparse
import json
import os
import sys
import time
from pathlib import Path

from validation.engine.sweep import add_sweep_arguments, sweeper_from_args
from validation.studies.cainf_terms import terms_markdown, terms_study, write_terms_outputs
from validation.studies.records import command_line, write_json

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--deltas", type=float, nargs="+", default=[0.01, 0.02, 0.05, 0.1])
    ap.add_argument("--kappa-bar", type=float, default=2e-3)
    ap.add_argument("--hydro-degree", type=int, default=4)
    ap.add_argument("--check-degree", type=int, default=8,
                    help="also the all-full λ_c∞ at this hydrodynamic degree (0: none)")
    ap.add_argument("--data", default=str(ROOT / "data" / "full_cainf_terms.json"))
    ap.add_argument("--out", default=str(ROOT / "out"))
    ap.add_argument("--plot", default=str(ROOT / "docs" / "img" / "full_cainf_terms.png"))
    ap.add_argument("--replot", action="store_true", help="no solves: tables and plot from --data")
    add_sweep_arguments(ap).set_defaults(store=str(ROOT / "out" / "full_cainf_terms_store"))
    args = ap.parse_args(argv)
    if args.replot:
        with open(args.data) as fh:
            write_terms_outputs(json.load(fh), args.out, args.plot)
        return 0
    t0 = time.perf_counter()
    with sweeper_from_args(args) as sw:
        result = terms_study(sw, args.deltas, args.kappa_bar, args.hydro_degree,
                             args.check_degree)
    result.update(wall_seconds=time.perf_counter() - t0,
                  command=command_line("scripts/full_cainf_terms.py", argv, ROOT),
                  script="scripts/full_cainf_terms.py", machine=f"{os.cpu_count()} cores")
    write_json(args.data, result)
    write_terms_outputs(result, args.out, args.plot)
    print(terms_markdown(result))
    print(f"wrote {args.data}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
