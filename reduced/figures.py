"""Figures of the paper from the reduced model (PNG, matplotlib Agg backend).

Each function computes its data, writes the PNG at ``path`` and returns the data as a plain dict.
"""

from __future__ import annotations

import math

import numpy as np

from ._checks import check_delta
from .dynamics import classify
from .lot import big_lambda, lot_lambda_c, lot_tt_angle
from .model import ReducedModel
from .stability import lambda_c_at_kappa, tt_angle, tt_state
from .units import eps_from_delta, kappa_bar_from_ca

__all__ = ["phase_diagram", "plot_phase_diagram", "plot_lambda_c", "tt_angle_curves",
           "plot_tt_angle"]

_KINDS = ("TT", "VB", "TB", "blowup", "budget", "failed")


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path):
    """Write ``fig`` as PNG at ``path`` (120 dpi, tight layout) and free it."""
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    _pyplot().close(fig)


def phase_diagram(delta=0.43, ca_values=None, lam_values=None, coeffs=None, progress=True,
                  t_transient=300.0, t_window=150.0, n_ca=40, n_lam=40, ca_range=(0.1, 100.0),
                  lam_range=(0.5, 20.0)) -> dict:
    """Motion (TT/VB/TB) on a (Ca, λ) grid at fixed Δ.

    The grid is ``ca_values`` x ``lam_values`` if given, else ``n_ca`` log-spaced capillary
    numbers in ``ca_range`` and ``n_lam`` equispaced λ in ``lam_range``.

    For each Ca the TT border λ_c is located by continuation (:func:`lambda_c_at_kappa`); points
    below it are TT (the stable fixed point), points above are integrated and classified with
    :func:`reduced.dynamics.classify` from a state elongated along the extensional axis.
    """
    from tqdm import tqdm

    from .coefficients import CoefficientSet

    delta = check_delta(delta)
    eps = eps_from_delta(delta)
    if ca_values is None:
        ca_values = np.geomspace(ca_range[0], ca_range[1], int(n_ca))
    if lam_values is None:
        lam_values = np.linspace(lam_range[0], lam_range[1], int(n_lam))
    ca_values, lam_values = np.asarray(ca_values, dtype=float), np.asarray(lam_values, dtype=float)
    if ca_values.size < 1 or lam_values.size < 1 or np.any(ca_values <= 0):
        raise ValueError("need at least one Ca > 0 and one lambda")
    make = CoefficientSet.paper if coeffs is None else coeffs
    kinds = np.empty((len(lam_values), len(ca_values)), dtype=object)
    borders = []
    bar = tqdm(total=kinds.size, disable=not progress, desc=f"phase diagram delta={delta}")
    for j, ca in enumerate(ca_values):
        try:
            lc = lambda_c_at_kappa(delta, kappa_bar_from_ca(ca, eps), coeffs=coeffs)
            border, kind = lc.lambda_c, lc.kind
        except RuntimeError as exc:  # no TT branch to continue: classify every point
            border, kind = -math.inf, f"none ({exc})"
        borders.append({"ca": float(ca), "lambda_c": border if math.isfinite(border) else None,
                        "kind": kind})
        for i, lam in enumerate(lam_values):
            if lam < border:
                kinds[i, j] = "TT"
            else:
                m = ReducedModel(delta, coeffs=make(float(lam)), ca=float(ca))
                kinds[i, j] = classify(m, t_transient=t_transient, t_window=t_window)["kind"]
            bar.update()
    bar.close()
    return {"delta": delta, "ca": [float(c) for c in ca_values],
            "lam": [float(v) for v in lam_values], "kind": kinds.tolist(), "tt_border": borders}


def plot_phase_diagram(path, delta=0.43, data=None, **kw) -> dict:
    """Fig. 1: phase diagram at Δ in the (Ca, λ) plane; returns the data."""
    data = phase_diagram(delta, **kw) if data is None else data
    plt = _pyplot()
    code = {k: i for i, k in enumerate(_KINDS)}
    grid = np.array([[code[k] for k in row] for row in data["kind"]], dtype=float)
    ca, lam = np.array(data["ca"]), np.array(data["lam"])
    fig, ax = plt.subplots(figsize=(6, 4.5))
    cmap = plt.get_cmap("tab10", len(_KINDS))
    ax.pcolormesh(ca, lam, grid, cmap=cmap, vmin=-0.5, vmax=len(_KINDS) - 0.5, shading="nearest")
    ok = [b for b in data["tt_border"] if b["lambda_c"] is not None]
    ax.plot([b["ca"] for b in ok], [b["lambda_c"] for b in ok], "k-", lw=1.5,
            label="TT border (stability)")
    ax.axhline(lot_lambda_c(data["delta"]), color="k", ls=":", label="LOT")
    for k in _KINDS:
        if any(k in row for row in data["kind"]):
            ax.plot([], [], "s", color=cmap(code[k]), label=k)
    ax.set_xscale("log")
    ax.set_xlabel("Ca")
    ax.set_ylabel(r"$\lambda$")
    ax.set_title(f"reduced model, $\\Delta$ = {data['delta']}")
    ax.legend(fontsize=7, loc="upper left")
    _save(fig, path)
    return data


def plot_lambda_c(path, result=None, coeffs=None, progress=True) -> dict:
    """Fig. 2: λ_c0 and λ_c∞ against Δ^(−1/2) with the LOT line and the fits.

    ``result``: the dict of :func:`reduced.tables.tables` (computed if None).
    """
    from .tables import tables

    table = tables(coeffs=coeffs, progress=progress) if result is None else result
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for key, color, label in (("lambda_c0", "C0", r"$\lambda_{c0}$"),
                              ("lambda_cinf", "C3", r"$\lambda_{c\infty}$")):
        pts = table[key]["present"]["points"]
        x = np.array([1 / math.sqrt(p["delta"]) for p in pts])
        y = np.array([p["lambda_c"] for p in pts])
        f = table[key]["present"]
        ax.plot(x, y, "o", color=color, label=label + " reduced model")
        xs = np.linspace(0, x.max() * 1.05, 100)
        ax.plot(xs, f["slope"] * xs + f["offset"], "-", color=color, lw=0.8,
                label=f"linear fit {f['slope']:.2f}/eps + {f['offset']:.2f}")
        pap = table[key]["paper"]["Present"]
        ax.plot(xs, pap["slope"] * xs + pap["offset"], "--", color=color, lw=0.8,
                label=f"paper {pap['slope']}/eps + {pap['offset']}")
    xs = np.linspace(0, 11, 100)
    lot = table["lambda_c0"]["lot"]
    ax.plot(xs, lot["slope"] * xs + lot["offset"], "k:", label="LOT")
    ax.set_xlabel(r"$\Delta^{-1/2}$")
    ax.set_ylabel(r"$\lambda_c$")
    ax.legend(fontsize=7)
    _save(fig, path)
    return table


def tt_angle_curves(deltas=(0.15, 0.24, 0.42), ca=100.0, n=30, coeffs=None,
                    progress=False) -> dict:
    """TT inclination along the stable branch against Λ, for each Δ, at capillary number ``ca``."""
    from tqdm import tqdm

    out = {"ca": float(ca), "curves": []}
    for delta in tqdm(deltas, disable=not progress, desc="TT angle"):
        eps = math.sqrt(check_delta(delta))
        lc = lambda_c_at_kappa(delta, kappa_bar_from_ca(ca, eps), coeffs=coeffs).lambda_c
        lams = np.linspace(0.0, lc, n + 1)[:-1]
        guess = None
        rows = []
        for lam in lams:
            fp = tt_state(delta, float(lam), kappa_bar_from_ca(ca, eps), coeffs=coeffs,
                          guess=guess)
            if not fp.converged:
                break
            guess = fp.c
            rows.append({"lam": float(lam), "Lambda": big_lambda(lam, delta),
                         "angle_deg": math.degrees(tt_angle(fp.c)),
                         "lot_deg": math.degrees(lot_tt_angle(lam, delta))})
        out["curves"].append({"delta": float(delta), "lambda_c": lc, "points": rows})
    return out


def plot_tt_angle(path, deltas=(0.15, 0.24, 0.42), ca=100.0, data=None, **kw) -> dict:
    """Fig. 3: TT inclination angle against Λ at Ca = 100 for several Δ, with LOT."""
    data = tt_angle_curves(deltas, ca, **kw) if data is None else data
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for cur in data["curves"]:
        L = [p["Lambda"] for p in cur["points"]]
        ax.plot(L, [p["angle_deg"] for p in cur["points"]], "-",
                label=f"$\\Delta$ = {cur['delta']}")
    Ls = np.linspace(0, 1, 200)
    ax.plot(Ls, np.degrees(0.5 * np.arccos(Ls)), "k:", label="LOT (Lebedev et al. form)")
    ax.set_xlabel(r"$\Lambda = \frac{4}{\sqrt{30\pi}}(1+\frac{23}{32}\lambda)\sqrt{\Delta}$")
    ax.set_ylabel("TT inclination angle (degrees)")
    ax.set_title(f"Ca = {data['ca']:g}")
    ax.legend(fontsize=8)
    _save(fig, path)
    return data
