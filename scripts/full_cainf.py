"""The Ca → ∞ question (issue 9 b): the full equations' TT branch at small κ̄ near the
reduced model's λ_c∞, with the leading eigenvalues along it.

At small κ̄ the leading complex pair of the TT state lies within ~1e-4 of the imaginary axis
(docs/dynamics.md), so λ_c∞ is a sign change of a small Re σ. This scan records Re σ(λ) and
Re σ/κ̄ at several κ̄, degrees and Δ (one :func:`validation.studies.full.full_branch_scan` task per
(Δ, κ̄, p), through the sweep layer): whether Re σ/κ̄ has a limit as κ̄ → 0 and as p grows
decides whether the full equations' λ_c∞ is well posed, and the crossings give it.
Writes ``data/full_cainf.json`` and ``out/full_cainf.png``.

    python scripts/full_cainf.py [--deltas 0.01 0.02 0.05] [--kappa-bars 2e-3 5e-4]
                                 [--degrees 6 8] [--n 17] [--serial | --workers N]
    python scripts/full_cainf.py --critical --deltas 0.2 --degrees 8 10 --merge  # add Δ
"""

import argparse
import json
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)


def plot(path, result):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scans = result["scans"]
    deltas = sorted({s["delta"] for s in scans})
    fig, axes = plt.subplots(1, len(deltas), figsize=(4.2 * len(deltas), 3.6), squeeze=False)
    for ax, d in zip(axes[0], deltas, strict=True):
        for s in (s for s in scans if s["delta"] == d):
            lam = [r["lam"] for r in s["rows"]]
            y = [r["re_over_kappa_bar"] for r in s["rows"]]
            ax.plot(lam, y, marker=".", label=f"full κ̄={s['kappa_bar']:g}, p={s['degree']}")
        for s in (s for s in result.get("reduced_scans", []) if s["delta"] == d):
            ax.plot([r["lam"] for r in s["rows"]], [r["re_over_kappa_bar"] for r in s["rows"]],
                    "k--", lw=0.8, label=f"reduced κ̄={s['kappa_bar']:g}")
        red = result["reduced"][str(d)]
        ax.axvline(red, color="k", ls="--", lw=0.8, label=f"reduced λ_c∞ = {red:.2f}")
        ax.axhline(0.0, color="gray", lw=0.5)
        ax.set_xlabel("λ")
        ax.set_ylabel("leading Re σ / κ̄")
        ax.set_ylim(-0.05, 0.03)
        ax.set_title(f"Δ = {d:g}")
        ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _grid(args):
    """(Δ, p, κ̄) of the tasks: every Δ and degree at the first κ̄; the other κ̄ only at the
    lowest degree and the Δ of ``--kappa-error-deltas``."""
    for d in args.deltas:
        for p in args.degrees:
            for i, kb in enumerate(args.kappa_bars):
                if i == 0 or (p == min(args.degrees) and d in args.kappa_error_deltas):
                    yield {"delta": d, "kappa_bar": kb, "degree": p}


def _classes(args):
    """The symmetry classes of ``--classes`` (None for 'all')."""
    return None if args.classes == ["all"] else [int(c) for c in args.classes]


def _run(args, argv, fn, inputs, key, reduced, t0, desc, old=None):
    """Run the tasks through the sweep layer and write ``args.data``; ``old`` (a stored result,
    ``--merge``): its entries of the (Δ, κ̄, p) not computed now are kept."""
    from validation.engine.output import command_history, history, merge_rows, to_jsonable
    from validation.engine.sweep import sweeper_from_args

    with sweeper_from_args(args) as sw:
        found = sw.map(fn, inputs, desc=desc)
        stats = dict(sw.stats)
    result = {key: found, "reduced": reduced, "settings": vars(args),
              "wall_seconds": time.perf_counter() - t0, "sweep": stats,
              "command": "python scripts/full_cainf.py " + " ".join(argv or sys.argv[1:]),
              "script": "scripts/full_cainf.py", "machine": f"{os.cpu_count()} cores"}
    if old is not None:
        result.update({key: merge_rows(old[key], found, lambda r: (
                           float(r["delta"]), float(r["kappa_bar"]), int(r["degree"]))),
                       "reduced": dict(old["reduced"], **reduced),
                       "wall_seconds": old.get("wall_seconds", 0.0) + result["wall_seconds"],
                       "command": command_history(old["command"], result["command"]),
                       "settings": history(old["settings"], result["settings"])})
    os.makedirs(os.path.dirname(args.data), exist_ok=True)
    with open(args.data, "w") as fh:
        json.dump(to_jsonable(result), fh, indent=1)
    return found, result


def critical(args, argv):
    from validation.studies.full import full_lambda_c_kappa
    from validation.tasks import lambda_c_point

    t0 = time.perf_counter()
    old = None
    if args.merge and os.path.exists(args.data):
        with open(args.data) as fh:
            old = json.load(fh)
    reduced = {str(d): lambda_c_point(d, float("inf"))[0] for d in args.deltas}
    inputs = [dict(kw, lam_start=max(1.0, 0.5 * reduced[str(kw["delta"])]),
                   classes=_classes(args),
                   rtol=1e-5, record_failure=True, check=False) for kw in _grid(args)]
    points, _ = _run(args, argv, full_lambda_c_kappa, inputs, "points", reduced, t0,
                     "Ca -> inf critical_lambda", old)
    for pt in points:
        print(f"Δ={pt['delta']:g} κ̄={pt['kappa_bar']:g} p={pt['degree']}: "
              f"{pt['lambda_c']} {pt.get('kind')} {pt['seconds']:.0f} s", file=sys.stderr)
    print(f"wrote {args.data}", file=sys.stderr)
    return 0


def replot(args):
    from validation.studies.full import reduced_branch_scan

    with open(args.data) as fh:
        result = json.load(fh)
    result["reduced_scans"] = []
    for d in sorted({s["delta"] for s in result["scans"]}):
        sc = min((s for s in result["scans"] if s["delta"] == d), key=lambda s: s["kappa_bar"])
        result["reduced_scans"].append(reduced_branch_scan(d, sc["kappa_bar"], sc["lams"]))
    result["replot_command"] = "python scripts/full_cainf.py --replot"
    with open(args.data, "w") as fh:
        json.dump(result, fh, indent=1)
    plot(os.path.join(args.out, "full_cainf.png"), result)
    print(f"wrote {args.data} and {args.out}/full_cainf.png", file=sys.stderr)
    return 0


def main(argv=None):
    from validation.studies.full import full_branch_scan
    from validation.engine.sweep import add_sweep_arguments
    from validation.tasks import lambda_c_point

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--deltas", type=float, nargs="+", default=[0.01, 0.02, 0.05])
    ap.add_argument("--kappa-bars", type=float, nargs="+", default=[2e-3, 5e-4])
    ap.add_argument("--degrees", type=int, nargs="+", default=[6, 8])
    ap.add_argument("--kappa-error-deltas", type=float, nargs="*", default=[0.01],
                    help="the κ̄ after the first are scanned only at these Δ and at the lowest "
                         "degree (Re σ/κ̄ does not depend on κ̄ there: the κ̄ error)")
    ap.add_argument("--n", type=int, default=17, help="λ points per scan")
    ap.add_argument("--lo", type=float, default=0.6, help="first λ / reduced λ_c∞")
    ap.add_argument("--hi", type=float, default=1.4, help="last λ / reduced λ_c∞")
    ap.add_argument("--data", default=None,
                    help="default data/full_cainf.json (data/full_cainf_critical.json with "
                         "--critical)")
    ap.add_argument("--out", default=os.path.join(ROOT, "out"))
    add_sweep_arguments(ap).set_defaults(store=os.path.join(ROOT, "out", "full_cainf_store"))
    ap.add_argument("--critical", action="store_true",
                    help="instead of scans, bim.critical_lambda at each (Δ, κ̄, p) "
                         "(validation.studies.full.full_lambda_c_kappa, the TT block), as 'points'; "
                         "default --data data/full_cainf_critical.json")
    ap.add_argument("--classes", nargs="+", default=["0"],
                    help="the symmetry classes monitored (default the TT block 0; 'all': "
                         "the four, with --critical the first block to cross wins)")
    ap.add_argument("--merge", action="store_true",
                    help="with --critical: keep the points of --data for the (Δ, κ̄, p) not "
                         "computed in this run (wall_seconds summed, commands listed)")
    ap.add_argument("--replot", action="store_true",
                    help="no full solves: read --data, add the reduced model's Re σ/κ̄ along "
                         "the same λ (validation.studies.full.reduced_branch_scan) and replot")
    args = ap.parse_args(argv)
    args.data = args.data or os.path.join(ROOT, "data", "full_cainf_critical.json"
                                          if args.critical else "full_cainf.json")
    if args.critical:
        return critical(args, argv)
    if args.replot:
        return replot(args)
    t0 = time.perf_counter()
    reduced = {str(d): lambda_c_point(d, float("inf"))[0] for d in args.deltas}
    inputs = [dict(kw, lams=[float(x) for x in np.linspace(args.lo, args.hi, args.n)
                             * reduced[str(kw["delta"])]], classes=_classes(args))
              for kw in _grid(args)]
    scans, result = _run(args, argv, full_branch_scan, inputs, "scans", reduced, t0,
                         "Ca -> inf branch scans")
    os.makedirs(args.out, exist_ok=True)
    plot(os.path.join(args.out, "full_cainf.png"), result)
    for s in scans:
        print(f"Δ={s['delta']:g} κ̄={s['kappa_bar']:g} p={s['degree']}: crossings "
              f"{[round(c, 3) for c in s['crossings']]} (reduced {reduced[str(s['delta'])]:.3f})"
              f" ended={None if s['ended'] is None else s['ended']['lam']} "
              f"{s['seconds']:.0f} s", file=sys.stderr)
    print(f"wrote {args.data}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
