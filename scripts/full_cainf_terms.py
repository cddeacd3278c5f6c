"""Where the Ca → ∞ gap in λ_c comes from, part by part (issue 9 b; validation.studies.termwise).

On the reduced model's shape space (degrees 0, 2, 4) the full equations and the reduced model
are each split into six pieces (flow, mean tension and bending parts of the degree-2 and
degree-4 equations) and the constraint that fixes the mean tension. Each hybrid swaps one
part; its λ_c∞ (zero of Re σ/κ̄ along the TT branch at κ̄ = ``--kappa-bar``) against the
reduced model's and the full equations' attributes the gap to parts. One task per (Δ, swap)
through the sweep layer. Writes ``data/full_cainf_terms.json``, ``out/full_cainf_terms.md``,
``docs/img/full_cainf_terms.png`` and ``docs/img/full_cainf_terms_growth.png``.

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

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

#: a part "carries" the gap when its single swap moves λ_c∞ by more than this share of it
MAJOR_SHARE = 0.5


def _fmt(x, spec="+.3f"):
    return format(x, spec)


def markdown(result):
    from validation.studies.termwise import SWAP_DIRECTIONS

    summ = {float(k): v for k, v in result["summary"].items()}
    deltas = sorted(summ)
    lines = ["# Ca → ∞: the gap in λ_c∞, part by part", "",
             f"Stored results of `{result['command']}` (κ̄ = {result['kappa_bar']:g}, "
             f"hydrodynamic degree {result['hydro_degree']}; {result['seconds']:.0f} s of "
             f"task time, {result['machine']}). Shift: change of λ_c∞ the part makes "
             "(into reduced: hybrid − reduced; out of full: full − hybrid); share: shift / gap.",
             "", "| | " + " | ".join(f"Δ = {d:g}" for d in deltas) + " |",
             "|---|" + "---|" * len(deltas)]
    lines.append("| reduced model | " + " | ".join(f"{summ[d]['reduced']:.3f}" for d in deltas)
                 + " |")
    lines.append("| full equations (shape degrees ≤ 4) | "
                 + " | ".join(f"{summ[d]['full']:.3f}" for d in deltas) + " |")
    lines.append("| gap | " + " | ".join(f"{summ[d]['gap']:+.3f}" for d in deltas) + " |")
    for direction in SWAP_DIRECTIONS[1:]:
        names = []
        for d in deltas:
            for n in summ[d]["shifts"].get(direction, {}):
                if n not in names:
                    names.append(n)
        for n in names:
            cells = []
            for d in deltas:
                v = summ[d]["shifts"].get(direction, {}).get(n)
                cells.append("–" if v is None else f"{v[0]:+.3f} ({100 * v[1]:.0f}%)")
            lines.append(f"| {direction}: {n} | " + " | ".join(cells) + " |")
    checks = [r for r in result["rows"] if r["direction"] == "check"]
    if checks:
        lines += ["", "Check of the hydrodynamic truncation (all parts full, velocity and "
                  "tension at a higher degree):", ""]
        for r in checks:
            base = summ.get(float(r["delta"]))
            diff = "" if base is None else f" ({r['lambda_c'] - base['full']:+.4f} from " \
                f"degree {result['hydro_degree']})"
            lines.append(f"- Δ = {r['delta']:g}, degree {r['hydro_degree']}: "
                         f"λ_c∞ = {r['lambda_c']:.4f}{diff}")
    lines += ["", "## Reading (generated from the numbers above)", ""]
    lines += sentences(result)
    return "\n".join(lines) + "\n"


def sentences(result):
    """Statements computed from this run's numbers, with their threshold named."""
    summ = {float(k): v for k, v in result["summary"].items()}
    out = []
    for direction in ("into reduced", "out of full"):
        major = {}
        for d, s in summ.items():
            for n, (shift, share) in s["shifts"].get(direction, {}).items():
                if share > MAJOR_SHARE:
                    major.setdefault(n, []).append((d, shift, share))
        if not major:
            out.append(f"- {direction}: no single part moves λ_c∞ by more than "
                       f"{MAJOR_SHARE:.0%} of the gap (MAJOR_SHARE) at any Δ.")
        for n, items in major.items():
            ds = ", ".join(f"{d:g} ({100 * sh:.0f}%)" for d, _, sh in sorted(items))
            out.append(f"- {direction}: the {n} moves λ_c∞ by more than {MAJOR_SHARE:.0%} of "
                       f"the gap (MAJOR_SHARE) at Δ = {ds}, of the {len(summ)} Δ computed.")
    gaps = [s["gap"] for _, s in sorted(summ.items())]
    if gaps:
        out.append(f"- The gap ranges over {min(gaps):+.3f} … {max(gaps):+.3f} for Δ = "
                   + ", ".join(f"{d:g}" for d in sorted(summ)) + ".")
    return out


def plot(path, result):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    summ = {float(k): v for k, v in result["summary"].items()}
    deltas = sorted(summ)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for ax, direction in zip(axes, ("into reduced", "out of full"), strict=True):
        names = []
        for d in deltas:
            for n in summ[d]["shifts"].get(direction, {}):
                if n not in names:
                    names.append(n)
        x = np.arange(len(names))
        w = 0.8 / max(1, len(deltas))
        for i, d in enumerate(deltas):
            sh = summ[d]["shifts"].get(direction, {})
            y = [sh[n][1] if n in sh else np.nan for n in names]
            ax.bar(x + (i - (len(deltas) - 1) / 2) * w, y, w, label=f"Δ = {d:g}")
        ax.axhline(1.0, color="k", ls="--", lw=0.7)
        ax.axhline(0.0, color="gray", lw=0.5)
        ax.set_xticks(x)
        ax.set_xticklabels(names, rotation=35, ha="right", fontsize=7)
        ax.set_title(f"one part swapped, {direction}")
        ax.set_ylabel("shift of λ_c∞ / gap")
        ax.legend(fontsize=7)
    fig.suptitle("Ca → ∞: share of the full − reduced gap in λ_c∞ carried by each part")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


#: the hybrids whose growth rate is drawn against λ (name, direction)
GROWTH_CURVES = (("reduced", "base"), ("full", "base"), ("constraint", "into reduced"),
                 ("constraint (analytic ε⁴ f4 terms)", "into reduced"),
                 ("all six pieces", "into reduced"))


def plot_growth(path, result):
    """Re σ/κ̄ against λ at each Δ for :data:`GROWTH_CURVES` (the states each secant solved)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    deltas = sorted({float(r["delta"]) for r in result["rows"]})
    fig, axes = plt.subplots(1, len(deltas), figsize=(3.6 * len(deltas), 3.4), squeeze=False)
    for ax, d in zip(axes[0], deltas, strict=True):
        for name, direction in GROWTH_CURVES:
            r = next((r for r in result["rows"] if float(r["delta"]) == d
                      and r["name"] == name and r["direction"] == direction), None)
            if r is None or not r.get("points"):
                continue
            pts = sorted(r["points"])
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker=".",
                    label=f"{name if direction == 'base' else direction + ': ' + name}")
        ax.axhline(0.0, color="gray", lw=0.5)
        ax.set_xlabel("λ")
        ax.set_title(f"Δ = {d:g}")
        ax.set_ylim(-0.02, 0.02)
    axes[0][0].set_ylabel("leading Re σ / κ̄")
    if axes[0][-1].get_legend_handles_labels()[0]:
        axes[0][-1].legend(fontsize=6)
    fig.suptitle(f"Ca → ∞: growth rate of the TT pair, κ̄ = {result['kappa_bar']:g}")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_outputs(args, result):
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "full_cainf_terms.md"), "w") as fh:
        fh.write(markdown(result))
    plot(args.plot, result)
    plot_growth(args.plot.replace(".png", "_growth.png"), result)


def main(argv=None):
    from validation.engine.sweep import add_sweep_arguments, sweeper_from_args
    from validation.studies.termwise import PIECES, hybrid_lambda_c, swap_summary, swap_tasks

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--deltas", type=float, nargs="+", default=[0.01, 0.02, 0.05, 0.1])
    ap.add_argument("--kappa-bar", type=float, default=2e-3)
    ap.add_argument("--hydro-degree", type=int, default=4)
    ap.add_argument("--check-degree", type=int, default=8,
                    help="also the all-full λ_c∞ at this hydrodynamic degree (0: none)")
    ap.add_argument("--data", default=os.path.join(ROOT, "data", "full_cainf_terms.json"))
    ap.add_argument("--out", default=os.path.join(ROOT, "out"))
    ap.add_argument("--plot", default=os.path.join(ROOT, "docs", "img", "full_cainf_terms.png"))
    ap.add_argument("--replot", action="store_true", help="no solves: tables and plot from --data")
    add_sweep_arguments(ap).set_defaults(store=os.path.join(ROOT, "out", "full_cainf_terms_store"))
    args = ap.parse_args(argv)
    if args.replot:
        with open(args.data) as fh:
            write_outputs(args, json.load(fh))
        return 0
    tasks, labels = swap_tasks(args.deltas, args.kappa_bar, args.hydro_degree)
    if args.check_degree:
        for d in args.deltas:
            tasks.append({"delta": float(d), "kappa_bar": float(args.kappa_bar),
                          "full": list(PIECES), "constraint": "full",
                          "hydro_degree": int(args.check_degree)})
            labels.append({"name": f"full, degree {args.check_degree}", "direction": "check"})
    t0 = time.perf_counter()
    with sweeper_from_args(args) as sw:
        found = sw.map(hybrid_lambda_c, tasks, desc="Ca -> inf hybrids")
    rows = [{**lab, **task, **res} for lab, task, res in zip(labels, tasks, found, strict=True)]
    command = "python scripts/full_cainf_terms.py " + " ".join(
        argv if argv is not None else sys.argv[1:])
    result = {"kappa_bar": args.kappa_bar, "hydro_degree": args.hydro_degree,
              "rows": rows, "summary": {str(k): v for k, v in swap_summary(rows).items()},
              "seconds": sum(r["seconds"] for r in rows),
              "wall_seconds": time.perf_counter() - t0, "command": command,
              "script": "scripts/full_cainf_terms.py", "machine": f"{os.cpu_count()} cores"}
    with open(args.data, "w") as fh:
        json.dump(result, fh, indent=1)
    write_outputs(args, result)
    print(markdown(result))
    print(f"wrote {args.data}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
