"""Figures of the paper from the reduced model (PNG, matplotlib Agg backend).

Each function computes its data, writes the PNG at ``path`` and returns the data as a plain dict.
Every TT border is drawn with both constraints of the reduced model: the paper's, and with the
f4 part of the excess area (``ReducedModel(area_f4=True)``, :data:`CONSTRAINT_LABELS`); the
second is computed when the data do not carry it (a few seconds: :func:`tt_border`,
:func:`limit_points`).
"""

from __future__ import annotations

import math

import numpy as np

from ._checks import check_delta
from .dynamics import classify
from .lot import big_lambda, lot_lambda_c, lot_tt_angle
from .model import ReducedModel, model_options
from .stability import lambda_c_at_kappa, tt_angle, tt_state
from .units import eps_from_delta, kappa_bar_from_ca

__all__ = ["CONSTRAINT_LABELS", "SECOND_BORDER_MAX_CA", "SECOND_LIMITS_MAX_DELTAS", "tt_border",
           "limit_points", "phase_diagram", "plot_phase_diagram", "plot_lambda_c",
           "tt_angle_curves", "plot_tt_angle"]

_KINDS = ("TT", "VB", "TB", "blowup", "budget", "failed")
#: the reduced model's two constraints, by ``area_f4``, as the plots label them
CONSTRAINT_LABELS = {False: "paper's constraint", True: "f4 area in the constraint (area_f4)"}
#: at most this many log-spaced Ca of a phase diagram get the border of the constraint that the
#: data do not carry (the border is smooth in log Ca; about 0.5 s per Ca at Δ = 0.43)
SECOND_BORDER_MAX_CA = 12
#: at most this many Δ of Fig. 2's table get λ_c0 and λ_c∞ with the constraint the table was
#: not computed with (about 6 s per Δ for both limits, as much as the table's own points)
SECOND_LIMITS_MAX_DELTAS = 4


def tt_border(delta, ca_values, coeffs=None, area_f4=False) -> list:
    """The TT border λ_c(Ca) at each Ca (continuation at κ̄ = ε/Ca,
    :func:`~reduced.stability.lambda_c_at_kappa`) with the paper's constraint or the f4 area:
    ``[{"ca", "lambda_c", "kind"}]``, ``lambda_c`` None where no TT branch can be continued."""
    delta = check_delta(delta)
    eps = eps_from_delta(delta)
    out = []
    for ca in ca_values:
        if not float(ca) > 0:
            raise ValueError(f"ca_values must be > 0, got {ca}")
        try:
            lc = lambda_c_at_kappa(delta, kappa_bar_from_ca(float(ca), eps), coeffs=coeffs,
                                   omega_in_f4=model_options(area_f4=area_f4))
            border, kind = lc.lambda_c, lc.kind
        except RuntimeError as exc:  # no TT branch to continue
            border, kind = -math.inf, f"none ({exc})"
        out.append({"ca": float(ca), "lambda_c": border if math.isfinite(border) else None,
                    "kind": kind})
    return out


def limit_points(deltas, coeffs=None, area_f4=True, limits=("lambda_c0", "lambda_cinf")) -> dict:
    """λ_c0 and λ_c∞ (:func:`~reduced.stability.lambda_c_ca`) at each Δ with one constraint:
    ``{"lambda_c0": [{"delta", "lambda_c"}], "lambda_cinf": [...], "area_f4"}``, the keys of
    ``limits`` only."""
    from .stability import lambda_c_ca

    deltas = [check_delta(d) for d in deltas]
    bad = set(limits) - {"lambda_c0", "lambda_cinf"}
    if bad:
        raise ValueError(f"limits must name 'lambda_c0' or 'lambda_cinf', got {sorted(bad)}")
    out = {"area_f4": bool(area_f4)}
    for key, ca in (("lambda_c0", 0.0), ("lambda_cinf", math.inf)):
        if key not in limits:
            continue
        out[key] = [{"delta": float(d), "lambda_c": float(
            lambda_c_ca(d, ca, coeffs=coeffs, omega_in_f4=model_options(area_f4=area_f4)).lambda_c)}
            for d in deltas]
    return out


def _spread(values, most):
    """``values`` sorted, or ``most`` of them spread over the sorted list (first and last kept):
    where the second constraint is computed when the data do not carry it."""
    v = sorted(float(c) for c in values)
    if len(v) <= most:
        return v
    idx = np.unique(np.round(np.linspace(0, len(v) - 1, most)).astype(int))
    return [v[i] for i in idx]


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
                  lam_range=(0.5, 20.0), area_f4=False) -> dict:
    """Motion (TT/VB/TB) on a (Ca, λ) grid at fixed Δ.

    The grid is ``ca_values`` x ``lam_values`` if given, else ``n_ca`` log-spaced capillary
    numbers in ``ca_range`` and ``n_lam`` equispaced λ in ``lam_range``.

    For each Ca the TT border λ_c is located by continuation (:func:`lambda_c_at_kappa`); points
    below it are TT (the stable fixed point), points above are integrated and classified with
    :func:`reduced.dynamics.classify` from a state elongated along the extensional axis. The
    model is the paper's, or with ``area_f4`` the one with the f4 part of the excess area in
    its constraint; ``tt_border`` is its border, ``tt_border_other`` the other constraint's
    (:func:`tt_border`, at every Ca).
    """
    from tqdm import tqdm

    from .coefficients import CoefficientSet

    delta = check_delta(delta)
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
        b = tt_border(delta, [ca], coeffs=coeffs, area_f4=area_f4)[0]
        borders.append(b)
        border = -math.inf if b["lambda_c"] is None else b["lambda_c"]  # None: classify all
        for i, lam in enumerate(lam_values):
            if lam < border:
                kinds[i, j] = "TT"
            else:
                m = ReducedModel(delta, coeffs=make(float(lam)), ca=float(ca),
                                 area_f4=bool(area_f4))
                kinds[i, j] = classify(m, t_transient=t_transient, t_window=t_window)["kind"]
            bar.update()
    bar.close()
    return {"delta": delta, "ca": [float(c) for c in ca_values],
            "lam": [float(v) for v in lam_values], "kind": kinds.tolist(), "tt_border": borders,
            "area_f4": bool(area_f4),
            "tt_border_other": tt_border(delta, ca_values, coeffs=coeffs, area_f4=not area_f4)}


def plot_phase_diagram(path, delta=0.43, data=None, **kw) -> dict:
    """Fig. 1: phase diagram at Δ in the (Ca, λ) plane, with the TT border of both constraints;
    returns the data.

    ``data`` (:func:`phase_diagram`'s, or the same keys from a sweep) says its constraint in
    ``area_f4`` (absent: the paper's); without ``tt_border_other`` the other constraint's border
    is computed at up to :data:`SECOND_BORDER_MAX_CA` of its Ca and added to the data returned.
    """
    data = phase_diagram(delta, **kw) if data is None else dict(data)
    own = bool(data.get("area_f4", False))
    if data.get("tt_border_other") is None:
        data["tt_border_other"] = tt_border(data["delta"],
                                            _spread(data["ca"], SECOND_BORDER_MAX_CA),
                                            area_f4=not own)
    plt = _pyplot()
    code = {k: i for i, k in enumerate(_KINDS)}
    grid = np.array([[code[k] for k in row] for row in data["kind"]], dtype=float)
    ca, lam = np.array(data["ca"]), np.array(data["lam"])
    fig, ax = plt.subplots(figsize=(6, 4.5))
    cmap = plt.get_cmap("tab10", len(_KINDS))
    ax.pcolormesh(ca, lam, grid, cmap=cmap, vmin=-0.5, vmax=len(_KINDS) - 0.5, shading="nearest")
    for key, area_f4 in (("tt_border", own), ("tt_border_other", not own)):
        # the paper's constraint solid, the f4 area dashed
        ok = [b for b in data[key] if b["lambda_c"] is not None]
        ax.plot([b["ca"] for b in ok], [b["lambda_c"] for b in ok],
                "k-" if not area_f4 else "k--", lw=1.5,
                label=f"TT border, {CONSTRAINT_LABELS[area_f4]}")
    ax.axhline(lot_lambda_c(data["delta"]), color="k", ls=":", label="LOT")
    for k in _KINDS:
        if any(k in row for row in data["kind"]):
            ax.plot([], [], "s", color=cmap(code[k]), label=k)
    ax.set_xscale("log")
    ax.set_xlabel("Ca")
    ax.set_ylabel(r"$\lambda$")
    ax.set_title(f"reduced model ({CONSTRAINT_LABELS[own]}), $\\Delta$ = {data['delta']}")
    ax.legend(fontsize=7, loc="upper left")
    _save(fig, path)
    return data


def plot_lambda_c(path, result=None, coeffs=None, progress=True, other=None) -> dict:
    """Fig. 2: λ_c0 and λ_c∞ against Δ^(−1/2) with the LOT line and the fits, and the points
    of the other constraint.

    ``result``: the dict of :func:`reduced.tables.tables` (computed if None; its constraint in
    ``result["lambda_c0"]["present"]["area_f4"]``, absent: the paper's). ``other``:
    :func:`limit_points` of the other constraint, computed if None at up to
    :data:`SECOND_LIMITS_MAX_DELTAS` of the table's Δ; returned in the table as ``"other"``.
    """
    from .tables import tables

    table = tables(coeffs=coeffs, progress=progress) if result is None else dict(result)
    own = bool(table["lambda_c0"]["present"].get("area_f4", False))
    if other is None:
        ds = {p["delta"] for p in table["lambda_c0"]["present"]["points"]}
        other = limit_points(_spread(ds, SECOND_LIMITS_MAX_DELTAS), coeffs=coeffs,
                             area_f4=not own)
    table["other"] = other
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for key, color, label in (("lambda_c0", "C0", r"$\lambda_{c0}$"),
                              ("lambda_cinf", "C3", r"$\lambda_{c\infty}$")):
        pts = table[key]["present"]["points"]
        x = np.array([1 / math.sqrt(p["delta"]) for p in pts])
        y = np.array([p["lambda_c"] for p in pts])
        f = table[key]["present"]
        ax.plot(x, y, "o", color=color, label=f"{label} reduced model, {CONSTRAINT_LABELS[own]}")
        op = sorted(other[key], key=lambda p: p["delta"])
        ax.plot([1 / math.sqrt(p["delta"]) for p in op], [p["lambda_c"] for p in op], "^--",
                color=color, mfc="none", lw=0.8,
                label=f"{label} reduced model, {CONSTRAINT_LABELS[not own]}")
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
                    progress=False, area_f4=False) -> dict:
    """TT inclination along the stable branch against Λ, for each Δ, at capillary number ``ca``
    (``area_f4``: the f4 part of the excess area in the constraint)."""
    from tqdm import tqdm

    opts = model_options(area_f4=area_f4)
    out = {"ca": float(ca), "curves": [], "area_f4": bool(area_f4)}
    for delta in tqdm(deltas, disable=not progress, desc="TT angle"):
        eps = math.sqrt(check_delta(delta))
        lc = lambda_c_at_kappa(delta, kappa_bar_from_ca(ca, eps), coeffs=coeffs,
                               omega_in_f4=opts).lambda_c
        lams = np.linspace(0.0, lc, n + 1)[:-1]
        guess = None
        rows = []
        for lam in lams:
            fp = tt_state(delta, float(lam), kappa_bar_from_ca(ca, eps), coeffs=coeffs,
                          guess=guess, omega_in_f4=opts)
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
