"""Remake validation/data/coefficients_reference.json: every coefficient from the full solver
(validation.studies.reference_coefficients.reference_coefficients).

``python scripts/make_reference_coefficients.py [--degree 10]``; the file's own ``seconds``
field: 32 s (2 cores).
"""

import argparse
import sys
from pathlib import Path

from validation.bridge.rational import INTEGER_TOL
from validation.studies.records import write_json
from validation.studies.reference_coefficients import reference_coefficients

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--degree", type=int, default=10)
    ap.add_argument("--out", default=str(ROOT / "validation" / "data"
                                         / "coefficients_reference.json"))
    args = ap.parse_args(argv)
    data = reference_coefficients(args.degree,
                                  log=lambda m: print(m, file=sys.stderr, flush=True))
    write_json(args.out, data)
    rec = data["numerators"]
    ok = sum(v["matches_printed"] for v in rec.values())
    worst = max(v["max_dev_from_integer"] for v in rec.values())
    print(f"wrote {args.out}: {ok}/{len(rec)} numerators within INTEGER_TOL = {INTEGER_TOL} of "
          f"integers and equal to the printed ones (worst distance {worst:.1e})",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
