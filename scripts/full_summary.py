"""Remake ``data/full_summary.json`` (and its package copy ``validation/data/full_summary.json``,
which the errata report quotes) and ``docs/img/full_lambda_c.png``: the headline verdict of
Tables 1 and 2 assembled from the stored full-equation studies in ``data/``, no new full solves
(:mod:`validation.studies.summary`; a few minutes for the reduced model's points). Prints the
tables and verdicts.

    python scripts/full_summary.py
"""

import argparse
import sys
from pathlib import Path

from validation.studies.summary import STORED_SUMMARY, write_summary

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", default=str(ROOT / "data"),
                    help="folder of the stored studies, written to (default data/; only the "
                         "default also writes the package copy)")
    ap.add_argument("--plot", default=str(ROOT / "docs" / "img" / "full_lambda_c.png"))
    args = ap.parse_args(argv)
    default = Path(args.data).resolve() == ROOT / "data"
    _, md = write_summary(args.data, args.plot, STORED_SUMMARY if default else None)
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
