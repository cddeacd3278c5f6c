"""The paper's Fig. 3 from the full equations: the TT inclination at Ca = 100 against Λ for
Δ = 0.15, 0.24, 0.42, beside the reduced model's (both constraints) and the leading-order
theory's.

One task per Δ (:func:`validation.studies.full_points.full_branch_scan`): the full TT branch
followed in λ from λ = 0 over a grid that reaches past both reduced TT borders (the paper's
constraint and the one with the f4 part of the excess area), each state with its shape tail
and the leading eigenvalues of its in-plane block (symmetry class 0, where the TT border of
simple shear lies: docs/conventions.md). A point is *resolved* when its tail is at most
:data:`validation.studies.shape.TAIL_TOL`, and *stable* when the leading in-plane eigenvalue
has a negative real part; a point that is neither is kept and flagged, never dropped. The
reduced curves are continuations of the reduced model's TT fixed point over the same grid
(:func:`validation.studies.reduced_points.reduced_branch_scan`), which end where the fixed
point does.

The paper's use of the figure (section "Comparison with experiments"): its TT angles at
Ca = 100 against Λ for three Δ, beside the experiments', in the TT regime.
"""

from __future__ import annotations

import math
import os
import time

import numpy as np

from reduced.lot import big_lambda, lot_tt_angle
from reduced.units import eps_from_delta, kappa_bar_from_ca
from validation.studies.shape import TAIL_TOL, check_delta

__all__ = ["FIG3_STUDY", "QUICK_FIG3", "LAM_REACH", "fig3_grid", "fig3_study",
           "fig3_markdown", "plot_fig3", "run_fig3"]

#: the grid reaches this factor times the larger of the two reduced TT borders
LAM_REACH = 1.1

#: the study of ``python -m validation full-fig3`` (data/full_fig3.json): Ca = 100, the
#: paper's three Δ, ``n`` λ from 0 to LAM_REACH times the larger reduced border, p = 12 (the
#: degree the stored angle curves of data/full_angles.json were resolved at up to Δ = 0.24)
FIG3_STUDY = {"deltas": (0.15, 0.24, 0.42), "ca": 100.0, "n": 12, "degree": 12}
#: a short version (one Δ, four λ, p = 6): a smoke run
QUICK_FIG3 = {"deltas": (0.15,), "ca": 100.0, "n": 4, "degree": 6}


def _reduced_borders(delta, ca) -> dict:
    """The reduced model's TT borders at (Δ, Ca): ``{"paper": λ_c, "area_f4": λ_c}``."""
    from validation.studies.reduced_points import lambda_c_point

    return {name: lambda_c_point(delta, ca, area_f4=a4)[0]
            for name, a4 in (("paper", False), ("area_f4", True))}


def fig3_grid(delta, ca, n, borders=None) -> list:
    """The λ grid of one curve: ``n`` values from 0 to :data:`LAM_REACH` times the larger of
    the reduced model's TT borders at (Δ, Ca) (paper's constraint, f4 area; ``borders``:
    those of :func:`_reduced_borders`, computed when not given)."""
    n = int(n)
    if n < 2:
        raise ValueError(f"a curve needs at least 2 points, got n = {n}")
    top = max((_reduced_borders(delta, ca) if borders is None else borders).values())
    return [float(x) for x in np.linspace(0.0, LAM_REACH * top, n)]


def _curve(delta, ca, lams, scan, reduced_scans, borders) -> dict:
    """One Δ's rows from the full scan and the reduced scans (by λ)."""
    full = {r["lam"]: r for r in scan["rows"]}
    red = {name: {r["lam"]: r for r in sc["rows"]} for name, sc in reduced_scans.items()}
    rows = []
    for lam in lams:
        f = full.get(lam)
        lot = lot_tt_angle(lam, delta)
        row = {"lam": lam, "Lambda": big_lambda(lam, delta),
               "lot": None if math.isnan(lot) else float(lot)}
        for name, by_lam in red.items():
            r = by_lam.get(lam)
            row[f"reduced_{name}"] = None if r is None else r["inclination"]
            row[f"reduced_{name}_stable"] = (None if r is None
                                             else r["eigenvalues"][0][0] < 0.0)
        if f is None:
            row.update(full=None, full_f2=None, tail=None, resolved=None, stable=None,
                       leading_eigenvalue=None)
        else:
            lead = f["eigenvalues"][0]
            row.update(full=f["inclination"], full_f2=f["f2_inclination"], tail=f["tail"],
                       resolved=f["tail"] <= TAIL_TOL, stable=lead[0] < 0.0,
                       leading_eigenvalue=lead)
        rows.append(row)

    def gap(rs, name):
        rs = [r for r in rs if r[f"reduced_{name}"] is not None]
        return max((abs(r["full"] - r[f"reduced_{name}"]) for r in rs), default=None)

    stable = [r for r in rows if r["full"] is not None and r["stable"]]
    ok = [r for r in stable if r["resolved"] and r["reduced_paper"] is not None]
    return {"delta": float(delta), "ca": float(ca), "degree": int(scan["degree"]),
            "lambda_c_reduced": dict(borders),
            "points": rows, "ended": scan.get("ended"),
            "n_resolved": sum(bool(r["resolved"]) for r in rows),
            "n_stable": sum(bool(r["stable"]) for r in rows),
            "max_gap_paper": gap(ok, "paper"), "max_gap_area_f4": gap(ok, "area_f4"),
            "n_compared": len(ok),
            "max_gap_paper_flagged": gap(stable, "paper"),
            "max_gap_area_f4_flagged": gap(stable, "area_f4"), "n_stable_compared": len(stable),
            "task_seconds": scan.get("seconds")}


def fig3_study(sweeper=None, settings=None) -> dict:
    """Fig. 3 from the full equations (module docstring): per Δ one full branch scan at Ca
    (a sweep task when ``sweeper`` is given) and the reduced curves with both constraints.

    Returns
    -------
    dict
        ``curves``: per Δ ``delta``, ``ca``, ``degree``, ``lambda_c_reduced`` (both
        constraints), ``points`` (per λ: ``lam``, ``Lambda``, ``full`` (the volume's long
        axis, radians), ``full_f2`` (the f2 part's), ``tail``, ``resolved``, ``stable``
        (in-plane), ``leading_eigenvalue``, ``reduced_paper``, ``reduced_area_f4`` and their
        ``_stable``, ``lot``), ``max_gap_paper`` / ``max_gap_area_f4`` (the largest
        absolute difference full − reduced over the resolved stable points, radians),
        ``n_compared``, and the same over every stable point, unresolved ones included
        (``max_gap_paper_flagged``, ``max_gap_area_f4_flagged``, ``n_stable_compared``);
        ``settings``, ``seconds``.
    """
    from validation.studies.full_points import full_branch_scan
    from validation.studies.reduced_points import reduced_branch_scan

    st = dict(FIG3_STUDY if settings is None else settings)
    ca = float(st["ca"])
    if not (math.isfinite(ca) and ca > 0):
        raise ValueError(f"Fig. 3 needs a finite capillary number > 0, got {st['ca']!r}")
    deltas = [check_delta(d) for d in st["deltas"]]
    degree = int(st["degree"])
    t0 = time.perf_counter()
    borders = [_reduced_borders(d, ca) for d in deltas]
    grids = [fig3_grid(d, ca, st["n"], b) for d, b in zip(deltas, borders, strict=True)]
    inputs = [{"delta": d, "kappa_bar": kappa_bar_from_ca(ca, eps_from_delta(d)),
               "degree": degree, "lams": g, "classes": [0], "n_eigs": 2}
              for d, g in zip(deltas, grids, strict=True)]
    scans = ([full_branch_scan(**kw) for kw in inputs] if sweeper is None else
             sweeper.map(full_branch_scan, inputs, desc=f"Fig. 3 full TT curves Ca={ca:g}"))
    curves = []
    for kw, g, scan, b in zip(inputs, grids, scans, borders, strict=True):
        red = {name: reduced_branch_scan(kw["delta"], kw["kappa_bar"], g, area_f4=a4)
               for name, a4 in (("paper", False), ("area_f4", True))}
        curves.append(_curve(kw["delta"], ca, g, dict(scan, degree=degree), red, b))
    return {"curves": curves, "settings": {k: (list(v) if isinstance(v, tuple) else v)
                                           for k, v in st.items()},
            "lam_reach": LAM_REACH, "tail_tol": TAIL_TOL,
            "seconds": time.perf_counter() - t0}


def _deg(x):
    return "—" if x is None else f"{math.degrees(x):.2f}"


def fig3_markdown(result) -> str:
    """Per Δ a table of the curve (degrees) and one line with the largest gaps."""
    lines = [f"# Fig. 3 from the full equations: TT inclination at Ca = "
             f"{result['curves'][0]['ca']:g} against Λ" if result["curves"] else "# Fig. 3",
             "", "Angles in degrees; `full` is the volume's long axis, `f2` the degree-2 "
             "part's. A point is resolved when its shape tail is ≤ "
             f"{result['tail_tol']:.0e}, stable when its leading in-plane eigenvalue has a "
             "negative real part (flags: `u` unresolved, `x` unstable)."]
    for cur in result["curves"]:
        lc = cur["lambda_c_reduced"]
        lines += ["", f"## Δ = {cur['delta']:g} (p = {cur['degree']}; reduced TT border "
                      f"λ_c = {lc['paper']:.3f}, with the f4 area {lc['area_f4']:.3f})", "",
                  "| λ | Λ | full | f2 | tail | flags | reduced | reduced (f4 area) | LOT |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for r in cur["points"]:
            flags = ("" if r["resolved"] in (True, None) else "u") + \
                    ("" if r["stable"] in (True, None) else "x")
            tail = "—" if r["tail"] is None else f"{r['tail']:.1e}"
            lines.append(f"| {r['lam']:.3f} | {r['Lambda']:.3f} | {_deg(r['full'])} | "
                         f"{_deg(r['full_f2'])} | {tail} | {flags} | "
                         f"{_deg(r['reduced_paper'])} | {_deg(r['reduced_area_f4'])} | "
                         f"{_deg(r['lot'])} |")
        if cur["n_compared"]:
            f4 = ("—" if cur["max_gap_area_f4"] is None
                  else f"{math.degrees(cur['max_gap_area_f4']):.2f}°")
            lines += ["", f"Largest |full − reduced| over the {cur['n_compared']} resolved "
                          f"stable points: {math.degrees(cur['max_gap_paper']):.2f}° (paper's "
                          f"constraint), {f4} (f4 area)."]
        else:
            lines += ["", "No resolved stable point to compare at this degree."]
        if cur["n_stable_compared"] > cur["n_compared"]:
            f4 = ("—" if cur["max_gap_area_f4_flagged"] is None
                  else f"{math.degrees(cur['max_gap_area_f4_flagged']):.2f}°")
            lines += [f"Over all {cur['n_stable_compared']} stable points, unresolved ones "
                      f"included: {math.degrees(cur['max_gap_paper_flagged']):.2f}° (paper's "
                      f"constraint), {f4} (f4 area)."]
        if cur.get("ended"):
            lines += [f"The full branch ended: {cur['ended']}."]
    return "\n".join(lines) + "\n"


def plot_fig3(path, result):
    """Fig. 3: full TT inclinations (filled: resolved and stable; open: flagged) beside the
    reduced curves with both constraints and LOT, against Λ."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    for i, cur in enumerate(result["curves"]):
        col = f"C{i}"
        pts = cur["points"]
        good = [r for r in pts if r["full"] is not None and r["resolved"] and r["stable"]]
        bad = [r for r in pts if r["full"] is not None and not (r["resolved"] and r["stable"])]
        ax.plot([r["Lambda"] for r in good], [math.degrees(r["full"]) for r in good], "o",
                color=col, label=f"full, $\\Delta$ = {cur['delta']:g}")
        if bad:
            ax.plot([r["Lambda"] for r in bad], [math.degrees(r["full"]) for r in bad], "o",
                    mfc="none", color=col)
        for name, ls in (("paper", "--"), ("area_f4", ":")):
            rs = [r for r in pts if r[f"reduced_{name}"] is not None]
            ax.plot([r["Lambda"] for r in rs], [math.degrees(r[f"reduced_{name}"]) for r in rs],
                    ls, color=col, lw=1.0)
    Ls = np.linspace(0.0, 1.0, 200)
    ax.plot(Ls, np.degrees(0.5 * np.arccos(Ls)), "k-", lw=0.8, label="leading order")
    ax.plot([], [], "k--", lw=1.0, label="reduced (paper's constraint)")
    ax.plot([], [], "k:", lw=1.0, label="reduced (f4 area)")
    ax.plot([], [], "ko", mfc="none", label="full, unresolved or unstable")
    ax.set_xlabel(r"$\Lambda = \frac{4}{\sqrt{30\pi}}(1+\frac{23}{32}\lambda)\sqrt{\Delta}$")
    ax.set_ylabel("TT inclination (degrees)")
    ca = result["curves"][0]["ca"] if result["curves"] else float("nan")
    ax.set_title(f"Fig. 3 from the full equations, Ca = {ca:g}")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def run_fig3(sweeper, settings, out, command) -> dict:
    """:func:`fig3_study`, its table and plot under ``out`` (``full_fig3.md``, ``.png``) and
    the ``command`` that made it in the result."""
    result = fig3_study(sweeper=sweeper, settings=settings)
    result["command"] = command
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "full_fig3.md"), "w") as fh:
        fh.write(fig3_markdown(result))
    plot_fig3(os.path.join(out, "full_fig3.png"), result)
    return result
