"""Benchmark of the reduced model: RHS cost, Tables 1-2, the Δ = 0.43 phase diagram.

Usage: python scripts/bench_reduced.py [--skip-phase] [--n 40] [--out out/]
Prints a small table (stdout); progress bars go to stderr.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from reduced import ReducedModel  # noqa: E402
from reduced.figures import plot_phase_diagram  # noqa: E402
from reduced.tables import tables  # noqa: E402


def bench_rhs(n_calls: int = 20000) -> float:
    m = ReducedModel(0.43, lam=5.0, ca=10.0)
    c = m.normalize(np.array([0.5, 0.1, -0.2, 0.05, 0.4] + [0.01] * 9))
    m.rhs(0.0, c)  # warm the JIT
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(n_calls):
            m.rhs(0.0, c)
        best = min(best, (time.perf_counter() - t0) / n_calls)
    return best * 1e6


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--skip-phase", action="store_true", help="skip the phase diagram")
    ap.add_argument("--n", type=int, default=40, help="phase-diagram grid size n x n")
    ap.add_argument("--out", default="out", help="folder for the PNG / JSON outputs")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    rows = [("machine", f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores")]
    rows.append(("RHS evaluation (warm numba)", f"{bench_rhs():.2f} us"))
    t0 = time.perf_counter()
    tab = tables(progress=True)
    rows.append(("Tables 1 and 2 (both omega variants)", f"{time.perf_counter() - t0:.1f} s"))
    t0 = time.perf_counter()
    tables(progress=True, omega_variants=False)
    rows.append(("Tables 1 and 2 (paper's model only)", f"{time.perf_counter() - t0:.1f} s"))
    with open(os.path.join(args.out, "reduced_tables.json"), "w") as fh:
        json.dump(tab, fh, indent=1)
    if not args.skip_phase:
        n = args.n
        t0 = time.perf_counter()
        data = plot_phase_diagram(os.path.join(args.out, "reduced_phase_diagram_0.43.png"),
                                  delta=0.43, ca_values=np.geomspace(0.1, 100.0, n),
                                  lam_values=np.linspace(0.5, 20.0, n))
        rows.append((f"phase diagram Delta=0.43, {n}x{n}", f"{time.perf_counter() - t0:.1f} s"))
        with open(os.path.join(args.out, "reduced_phase_diagram_0.43.json"), "w") as fh:
            json.dump(data, fh)
    w = max(len(r[0]) for r in rows)
    print(f"{'quantity'.ljust(w)} | value")
    print(f"{'-' * w}-|------")
    for k, v in rows:
        print(f"{k.ljust(w)} | {v}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
