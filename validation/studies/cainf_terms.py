"""Where the Ca → ∞ gap in λ_c comes from, part by part: the run and its report.

On the reduced model's shape space (degrees 0, 2, 4) the full equations and the reduced model
are each split into six pieces (flow, mean tension and bending parts of the degree-2 and
degree-4 equations) and the constraint that fixes the mean tension
(:mod:`validation.studies.termwise`). Each hybrid swaps one part; its λ_c∞ (zero of Re σ/κ̄
along the TT branch at κ̄) against the reduced model's and the full equations' attributes the
gap to parts. :func:`terms_study` runs one task per (Δ, swap) through a sweeper,
:func:`terms_markdown` and the plots report it. The script is ``scripts/full_cainf_terms.py``
(data/full_cainf_terms.json).
"""

from __future__ import annotations

import os

__all__ = ["MAJOR_SHARE", "GROWTH_CURVES", "terms_tasks", "terms_study", "terms_markdown",
           "terms_sentences", "plot_terms", "plot_terms_growth", "write_terms_outputs"]

#: a part "carries" the gap when its single swap moves λ_c∞ by more than this share of it
MAJOR_SHARE = 0.5


def terms_markdown(result):
    """The Markdown report of a :func:`terms_study` result: λ_c∞ of the reduced model and the
    full equations, the gap, each part's shift and share, the truncation check and
    :func:`terms_sentences`."""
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
    lines += terms_sentences(result)
    return "\n".join(lines) + "\n"


def terms_sentences(result):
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


def plot_terms(path, result):
    """Bars: the share of the gap carried by each part, swapped into the reduced model and out
    of the full equations, per Δ."""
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


def plot_terms_growth(path, result):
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


def terms_tasks(deltas, kappa_bar, hydro_degree=4, check_degree=8):
    """The hybrid tasks and their labels: the swaps of
    :func:`validation.studies.termwise.swap_tasks`, then (``check_degree`` > 0) the all-full
    λ_c∞ at that hydrodynamic degree at each Δ (direction ``check``).

    Returns
    -------
    tasks : list of dict
        Inputs of :func:`validation.studies.termwise.hybrid_lambda_c`.
    labels : list of dict
        ``name`` and ``direction`` of each task.
    """
    from validation.studies.termwise import PIECES, swap_tasks

    tasks, labels = swap_tasks(deltas, kappa_bar, hydro_degree)
    if check_degree:
        for d in deltas:
            tasks.append({"delta": float(d), "kappa_bar": float(kappa_bar),
                          "full": list(PIECES), "constraint": "full",
                          "hydro_degree": int(check_degree)})
            labels.append({"name": f"full, degree {check_degree}", "direction": "check"})
    return tasks, labels


def terms_study(sweeper, deltas, kappa_bar, hydro_degree=4, check_degree=8) -> dict:
    """Run :func:`terms_tasks` through ``sweeper``.

    Returns
    -------
    dict
        ``kappa_bar``, ``hydro_degree``, ``rows`` (label, inputs and result of each task),
        ``summary`` (:func:`validation.studies.termwise.swap_summary`, keyed by str(Δ)) and
        ``seconds`` (the tasks' own seconds).
    """
    from validation.studies.termwise import hybrid_lambda_c, swap_summary

    tasks, labels = terms_tasks(deltas, kappa_bar, hydro_degree, check_degree)
    found = sweeper.map(hybrid_lambda_c, tasks, desc="Ca -> inf hybrids")
    rows = [{**lab, **task, **res} for lab, task, res in zip(labels, tasks, found, strict=True)]
    return {"kappa_bar": kappa_bar, "hydro_degree": hydro_degree, "rows": rows,
            "summary": {str(k): v for k, v in swap_summary(rows).items()},
            "seconds": sum(r["seconds"] for r in rows)}


def write_terms_outputs(result, out, plot):
    """Write ``OUT/full_cainf_terms.md``, the plot ``plot`` and its ``*_growth.png`` twin."""
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "full_cainf_terms.md"), "w") as fh:
        fh.write(terms_markdown(result))
    plot_terms(plot, result)
    plot_terms_growth(plot.replace(".png", "_growth.png"), result)
