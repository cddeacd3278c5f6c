"""The Ca → ∞ question: the full equations' TT branch at small κ̄ near the reduced λ_c∞.

At small κ̄ the leading complex pair of the TT state lies within ~1e-4 of the imaginary axis
(docs/dynamics.md), so λ_c∞ is a sign change of a small Re σ. :func:`cainf_study` records
Re σ(λ) and Re σ/κ̄ at several κ̄, degrees p and Δ, one
:func:`validation.studies.full_points.full_branch_scan` task per (Δ, κ̄, p): whether Re σ/κ̄ has a
limit as κ̄ → 0 and as p grows decides whether the full equations' λ_c∞ is well posed, and the
crossings give it. With ``critical=True`` it runs :func:`bim.critical_lambda` at each
(Δ, κ̄, p) instead (:func:`validation.studies.full_points.full_lambda_c_kappa`). The script is
``scripts/full_cainf.py`` (data/full_cainf*.json).
"""

from __future__ import annotations

import numpy as np

__all__ = ["cainf_grid", "reduced_lambda_cinf", "cainf_study", "cainf_record",
           "add_reduced_scans", "plot_cainf", "CRITICAL_RTOL"]

#: relative tolerance of the λ_c location in the ``critical`` runs
CRITICAL_RTOL = 1e-5


def cainf_grid(deltas, degrees, kappa_bars, kappa_error_deltas):
    """(Δ, κ̄, p) of the tasks: every Δ and degree at the first κ̄; the κ̄ after the first
    only at the lowest degree and the Δ of ``kappa_error_deltas`` (the κ̄ error).

    Returns
    -------
    list of dict
        ``{"delta", "kappa_bar", "degree"}`` per task, Δ outermost, then p, then κ̄.
    """
    out = []
    for d in deltas:
        for p in degrees:
            for i, kb in enumerate(kappa_bars):
                if i == 0 or (p == min(degrees) and d in kappa_error_deltas):
                    out.append({"delta": d, "kappa_bar": kb, "degree": p})
    return out


def reduced_lambda_cinf(deltas) -> dict:
    """``{str(Δ): the reduced model's λ_c∞}``
    (:func:`validation.studies.reduced_points.lambda_c_point`)."""
    from validation.studies.reduced_points import lambda_c_point

    return {str(d): lambda_c_point(d, float("inf"))[0] for d in deltas}


def cainf_study(sweeper, deltas, kappa_bars, degrees, kappa_error_deltas, classes=(0,),
                n=17, lo=0.6, hi=1.4, critical=False):
    """The Ca → ∞ tasks through ``sweeper``.

    Parameters
    ----------
    sweeper : validation.engine.sweep.Sweeper
    deltas, kappa_bars, degrees, kappa_error_deltas : sequence
        The grid (:func:`cainf_grid`).
    classes : sequence of int or None
        The symmetry classes monitored (``None``: the four; with ``critical`` the first block
        to cross wins).
    n : int
        λ points per scan, from ``lo`` to ``hi`` times the reduced λ_c∞.
    lo, hi : float
    critical : bool
        Locate λ_c (:func:`~validation.studies.full_points.full_lambda_c_kappa`, entered at
        max(1, λ_c∞/2) of the reduced model) instead of scanning.

    Returns
    -------
    key : str
        ``"points"`` (critical) or ``"scans"``.
    found : list of dict
        The tasks' results, in the order of :func:`cainf_grid`.
    reduced : dict
        :func:`reduced_lambda_cinf` of ``deltas``.
    """
    from validation.studies.full_points import full_branch_scan, full_lambda_c_kappa

    classes = None if classes is None else [int(c) for c in classes]
    reduced = reduced_lambda_cinf(deltas)
    grid = cainf_grid(deltas, degrees, kappa_bars, kappa_error_deltas)
    if critical:
        inputs = [dict(kw, lam_start=max(1.0, 0.5 * reduced[str(kw["delta"])]),
                       classes=classes, rtol=CRITICAL_RTOL, record_failure=True, check=False)
                  for kw in grid]
        return "points", sweeper.map(full_lambda_c_kappa, inputs,
                                     desc="Ca -> inf critical_lambda"), reduced
    inputs = [dict(kw, lams=[float(x) for x in np.linspace(lo, hi, n)
                             * reduced[str(kw["delta"])]], classes=classes)
              for kw in grid]
    return "scans", sweeper.map(full_branch_scan, inputs, desc="Ca -> inf branch scans"), reduced


def cainf_record(key, found, reduced, settings, wall_seconds, sweep, command, machine,
                 old=None) -> dict:
    """The stored record of a :func:`cainf_study` run (the content of data/full_cainf*.json).

    Parameters
    ----------
    key, found, reduced
        From :func:`cainf_study`.
    settings : dict
        The run's settings (paths portable: :func:`validation.studies.records.portable_settings`).
    wall_seconds : float
    sweep : dict
        The sweeper's statistics.
    command : str
        The command that made the run.
    machine : str
    old : dict, optional
        A stored record to merge with (``--merge``): its entries of the (Δ, κ̄, p) not
        computed now are kept, the seconds summed, the commands and settings listed.
    """
    from validation.engine.output import command_history, history, merge_rows

    result = {key: found, "reduced": reduced, "settings": settings,
              "wall_seconds": wall_seconds, "sweep": sweep, "command": command,
              "script": "scripts/full_cainf.py", "machine": machine}
    if old is not None:
        result.update({key: merge_rows(old[key], found, lambda r: (
                           float(r["delta"]), float(r["kappa_bar"]), int(r["degree"]))),
                       "reduced": dict(old["reduced"], **reduced),
                       "wall_seconds": old.get("wall_seconds", 0.0) + wall_seconds,
                       "command": command_history(old["command"], command),
                       "settings": history(old["settings"], settings)})
    return result


def add_reduced_scans(result) -> dict:
    """``result`` with ``reduced_scans``: the reduced model's Re σ/κ̄ along the λ of each Δ's
    scan at the smallest κ̄ (:func:`validation.studies.reduced_points.reduced_branch_scan`; no full
    solves), and the ``replot_command``."""
    from validation.studies.reduced_points import reduced_branch_scan

    result = dict(result, reduced_scans=[])
    for d in sorted({s["delta"] for s in result["scans"]}):
        sc = min((s for s in result["scans"] if s["delta"] == d), key=lambda s: s["kappa_bar"])
        result["reduced_scans"].append(reduced_branch_scan(d, sc["kappa_bar"], sc["lams"]))
    result["replot_command"] = "python scripts/full_cainf.py --replot"
    return result


def _reduced_area_f4(result, deltas):
    """``{str(Δ): the reduced λ_c∞ with the f4 area}``: the recorded ones, the rest computed
    (:func:`reduced.figures.limit_points`)."""
    from reduced.figures import limit_points

    out = dict(result.get("reduced_area_f4") or {})
    need = [d for d in deltas if str(d) not in out]
    if need:
        for p in limit_points(need, area_f4=True, limits=("lambda_cinf",))["lambda_cinf"]:
            out[str(p["delta"])] = p["lambda_c"]
    return out


def plot_cainf(path, result):
    """Re σ/κ̄ against λ per Δ: each full scan, the reduced model's (when recorded) and the
    reduced λ_c∞ with the paper's constraint and with the f4 area (``result["reduced_area_f4"]``
    when recorded, else :func:`reduced.figures.limit_points`: a few seconds per Δ)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from reduced.figures import CONSTRAINT_LABELS

    scans = result["scans"]
    deltas = sorted({s["delta"] for s in scans})
    red4 = _reduced_area_f4(result, deltas)
    fig, axes = plt.subplots(1, len(deltas), figsize=(4.2 * len(deltas), 3.6), squeeze=False)
    for ax, d in zip(axes[0], deltas, strict=True):
        for s in (s for s in scans if s["delta"] == d):
            lam = [r["lam"] for r in s["rows"]]
            y = [r["re_over_kappa_bar"] for r in s["rows"]]
            ax.plot(lam, y, marker=".", label=f"full κ̄={s['kappa_bar']:g}, p={s['degree']}")
        for s in (s for s in result.get("reduced_scans", []) if s["delta"] == d):
            ax.plot([r["lam"] for r in s["rows"]], [r["re_over_kappa_bar"] for r in s["rows"]],
                    "k--", lw=0.8,
                    label=f"reduced κ̄={s['kappa_bar']:g}, {CONSTRAINT_LABELS[False]}")
        red = result["reduced"][str(d)]
        ax.axvline(red, color="k", ls="--", lw=0.8,
                   label=f"reduced λ_c∞ = {red:.2f}, {CONSTRAINT_LABELS[False]}")
        ax.axvline(red4[str(d)], color="C2", ls=":", lw=1.0,
                   label=f"reduced λ_c∞ = {red4[str(d)]:.2f}, {CONSTRAINT_LABELS[True]}")
        ax.axhline(0.0, color="gray", lw=0.5)
        ax.set_xlabel("λ")
        ax.set_ylabel("leading Re σ / κ̄")
        ax.set_ylim(-0.05, 0.03)
        ax.set_title(f"Δ = {d:g}")
        ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
