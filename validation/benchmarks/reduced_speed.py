"""Benchmark of the reduced model: the right-hand side's cost, Tables 1-2, the Δ = 0.43 phase
diagram (``scripts/bench_reduced.py``; writes under ``out/``, nothing in data/)."""

from __future__ import annotations

import json
import os
import platform
import time

import numpy as np

__all__ = ["rhs_microseconds", "reduced_timings", "timings_table"]


def rhs_microseconds(n_calls: int = 20000) -> float:
    """Best of 3 mean times (µs) of one warm right-hand side of the reduced model at
    Δ = 0.43, λ = 5, Ca = 10."""
    from reduced import ReducedModel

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


def reduced_timings(out, phase=True, n=40) -> list:
    """Time the right-hand side, the tables (both ω variants, then the paper's model only) and
    (``phase``) the n × n phase diagram at Δ = 0.43.

    Writes ``OUT/reduced_tables.json`` and, with ``phase``,
    ``OUT/reduced_phase_diagram_0.43.png`` and ``.json``.

    Returns
    -------
    list of (str, str)
        (quantity, value) rows.
    """
    from reduced.figures import plot_phase_diagram
    from reduced.tables import tables

    os.makedirs(out, exist_ok=True)
    rows = [("machine", f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores")]
    rows.append(("RHS evaluation (warm numba)", f"{rhs_microseconds():.2f} us"))
    t0 = time.perf_counter()
    tab = tables(progress=True)
    rows.append(("Tables 1 and 2 (both omega variants)", f"{time.perf_counter() - t0:.1f} s"))
    t0 = time.perf_counter()
    tables(progress=True, omega_variants=False)
    rows.append(("Tables 1 and 2 (paper's model only)", f"{time.perf_counter() - t0:.1f} s"))
    with open(os.path.join(out, "reduced_tables.json"), "w") as fh:
        json.dump(tab, fh, indent=1)
    if phase:
        t0 = time.perf_counter()
        data = plot_phase_diagram(os.path.join(out, "reduced_phase_diagram_0.43.png"),
                                  delta=0.43, ca_values=np.geomspace(0.1, 100.0, n),
                                  lam_values=np.linspace(0.5, 20.0, n))
        rows.append((f"phase diagram Delta=0.43, {n}x{n}", f"{time.perf_counter() - t0:.1f} s"))
        with open(os.path.join(out, "reduced_phase_diagram_0.43.json"), "w") as fh:
            json.dump(data, fh)
    return rows


def timings_table(rows) -> str:
    """``quantity | value`` rows as a text table."""
    w = max(len(r[0]) for r in rows)
    lines = [f"{'quantity'.ljust(w)} | value", f"{'-' * w}-|------"]
    lines += [f"{k.ljust(w)} | {v}" for k, v in rows]
    return "\n".join(lines)
