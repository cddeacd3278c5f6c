"""Make validation/data/coefficients_reference.json: every coefficient from the full solver.

Runs the Cauchy-integral extraction (validation.bridge.extraction) at several viscosity contrasts,
then recovers the integer numerators over the printed denominators (validation.bridge.rational).
Usage: ``python scripts/make_reference_coefficients.py [--degree 10]`` (about 1 minute, 2 cores).
"""

import argparse
import json
import os
import platform
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from validation.bridge.extraction import bim_sampler, extract  # noqa: E402
from validation.bridge.rational import INTEGER_TOL, recover_numerators  # noqa: E402

LAMS = [0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 4.0]


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--degree", type=int, default=10)
    ap.add_argument("--out", default=os.path.join(ROOT, "validation", "data",
                                                 "coefficients_reference.json"))
    args = ap.parse_args()
    t0 = time.perf_counter()
    per_lam = []
    for lam in LAMS:
        t = time.perf_counter()
        res = extract(bim_sampler(lam, args.degree), n_states=2, n_flows=2, seed=5)
        per_lam.append({"lam": lam, "values": res.values, "taylor_error": res.taylor_error,
                        "max_fit_residual": max(res.residual.values())})
        print(f"lam={lam}: {time.perf_counter() - t:.1f} s", file=sys.stderr, flush=True)
    rec = recover_numerators(LAMS, [e["values"] for e in per_lam])
    data = {"script": "scripts/make_reference_coefficients.py",
            "settings": {"degree": args.degree, "n_states": 2, "n_flows": 2, "seed": 5,
                         "cauchy_radius": 0.1, "cauchy_points": 16},
            "machine": f"{platform.machine()}, {os.cpu_count()} cores",
            "seconds": time.perf_counter() - t0,
            "extractions": per_lam, "numerators": rec}
    with open(args.out, "w") as fh:
        json.dump(data, fh, indent=1)
    ok = sum(v["matches_printed"] for v in rec.values())
    worst = max(v["max_dev_from_integer"] for v in rec.values())
    print(f"wrote {args.out}: {ok}/{len(rec)} numerators within INTEGER_TOL = {INTEGER_TOL} of "
          f"integers and equal to the printed ones (worst distance {worst:.1e})",
          file=sys.stderr)


if __name__ == "__main__":
    main()
