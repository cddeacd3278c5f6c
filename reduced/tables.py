"""Tables 1 and 2 of the paper (λ_c0, λ_c∞ fits) and the entry points of the validation CLI.

``tables()`` and ``lambda_c()`` return plain JSON-serialisable dicts (keys per docs/interface.md).
Fits: ``λ_c = slope/ε + offset`` by least squares over the Δ range reported with it (``"linear"``),
and the asymptotic form ``λ_c = slope/ε + offset + c·ε`` over all computed Δ (``"asymptotic"``):
λ_c(Δ) is curved, so the straight-line values depend on the range.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .lot import LOT_OFFSET, LOT_SLOPE, lot_lambda_c
from .model import model_options
from .stability import KAPPA_BAR_CA0, KAPPA_BAR_CAINF, lambda_c_ca
from .units import eps_from_delta

__all__ = ["TABLE_DELTAS", "LINEAR_DELTA_MAX", "FIT_WINDOWS", "tables", "lambda_c",
           "tables_markdown", "paper_tables", "fit_lambda_c", "fit_small_delta", "SMALL_DELTAS"]

#: excess areas at which λ_c is computed for the tables.
TABLE_DELTAS = (0.01, 0.02, 0.03, 0.05, 0.07, 0.1, 0.15, 0.2, 0.3, 0.43, 0.5)
#: small excess areas for the asymptotic coefficients λ_c^(−1), λ_c^(0) (1/ε from 11 to 63).
SMALL_DELTAS = (2.5e-4, 5e-4, 1e-3, 2e-3, 4e-3, 8e-3)
#: Δ windows of the straight-line fits reported to show how they depend on the range.
FIT_WINDOWS = ((0.01, 0.1), (0.05, 0.5), (0.1, 0.5), (0.2, 0.5))
#: the straight-line fit uses Δ <= LINEAR_DELTA_MAX ("almost indistinguishable from straight lines
#: for Δ < 0.5" in the paper); the asymptotic fit uses all TABLE_DELTAS.
LINEAR_DELTA_MAX = 0.5
_PAPER_FILE = Path(__file__).resolve().parent / "data" / "paper_tables.json"


def paper_tables() -> dict:
    """The printed Tables 1 and 2 (reduced/data/paper_tables.json, package data)."""
    with open(_PAPER_FILE) as fh:
        return json.load(fh)


def fit_lambda_c(deltas, lam_c, delta_max=None, windows=FIT_WINDOWS) -> dict:
    """Linear (slope/ε + offset) and asymptotic (+ c·ε) least-squares fits of λ_c(Δ).

    The linear fit uses Δ <= ``delta_max``; ``"windows"`` repeats it on each Δ window (with at
    least 3 points); the asymptotic fit uses every point.
    """
    d = np.asarray(deltas, dtype=float)
    y = np.asarray(lam_c, dtype=float)
    sel = np.ones_like(d, dtype=bool) if delta_max is None else d <= delta_max
    inv = 1.0 / eps_from_delta(d)
    lin = np.polyfit(inv[sel], y[sel], 1)
    win = []
    for a, b in windows:
        w = (d >= a - 1e-12) & (d <= b + 1e-12)
        if w.sum() >= 3:
            p = np.polyfit(inv[w], y[w], 1)
            win.append({"delta_range": [a, b], "slope": float(p[0]), "offset": float(p[1]),
                        "n_points": int(w.sum())})
    A = np.stack([inv, np.ones_like(inv), 1.0 / inv], axis=1)
    asym, *_ = np.linalg.lstsq(A, y, rcond=None)
    resid = float(np.abs(A @ asym - y).max())
    return {
        "slope": float(lin[0]),
        "offset": float(lin[1]),
        "fit": "linear in 1/sqrt(delta)",
        "delta_range": [float(d[sel].min()), float(d[sel].max())],
        "max_residual": float(np.abs(np.polyval(lin, inv[sel]) - y[sel]).max()),
        "windows": win,
        "asymptotic": {
            "slope": float(asym[0]),
            "offset": float(asym[1]),
            "eps_coeff": float(asym[2]),
            "fit": "slope/eps + offset + eps_coeff*eps",
            "delta_range": [float(d.min()), float(d.max())],
            "max_residual": resid,
        },
    }


def fit_small_delta(deltas, lam_c) -> dict:
    """Asymptotic coefficients from small Δ: λ_c = s/ε + o + c1 ε + c2 ε² (and the 3-term fit)."""
    d = np.asarray(deltas, dtype=float)
    y = np.asarray(lam_c, dtype=float)
    e = eps_from_delta(d)
    A4 = np.stack([1 / e, np.ones_like(e), e, e * e], axis=1)
    p4, *_ = np.linalg.lstsq(A4, y, rcond=None)
    p3, *_ = np.linalg.lstsq(A4[:, :3], y, rcond=None)
    return {
        "slope": float(p4[0]), "offset": float(p4[1]), "eps_coeff": float(p4[2]),
        "eps2_coeff": float(p4[3]), "fit": "slope/eps + offset + c1*eps + c2*eps^2",
        "delta_range": [float(d.min()), float(d.max())],
        "three_term": {"slope": float(p3[0]), "offset": float(p3[1]), "eps_coeff": float(p3[2]),
                       "fit": "slope/eps + offset + c1*eps"},
        "points": [{"delta": float(a), "lambda_c": float(b)} for a, b in zip(d, y, strict=True)],
    }


def lambda_c(delta, ca, coeffs=None, omega_in_f4=True, area_f4=False) -> dict:
    """The reduced model's critical viscosity contrast at (Δ, Ca); Ca may be 0 or inf.

    Returns
    -------
    dict
        ``lambda_c``, ``kind`` ("fold", "hopf" or "pitchfork"), ``delta``, ``ca``,
        ``kappa_bar`` (the κ̄ used; for Ca = inf the extrapolation points), ``lot``, ``z0``,
        ``frequency`` (``|Im σ|`` of the critical eigenvalue), ``omega_in_f4``, ``mode_z_odd``
        (fraction of the critical eigenvector odd under z -> −z: 0 = in the shear plane),
        ``tilt`` (the same for the TT state: 0 = branch in the shear plane) and ``area_f4``
        (the f4 part of the excess area in the constraint: :func:`reduced.model.model_options`).
    """
    ca = float(ca)
    r = lambda_c_ca(delta, ca, coeffs=coeffs,
                    omega_in_f4=model_options(omega_in_f4, area_f4=area_f4))
    if ca == 0.0:
        kb = list(KAPPA_BAR_CA0)
    elif math.isinf(ca):
        kb = list(KAPPA_BAR_CAINF)
    else:
        kb = r.kappa_bar
    return {
        "lambda_c": float(r.lambda_c),
        "kind": r.kind,
        "delta": float(delta),
        "ca": "inf" if math.isinf(ca) else ca,
        "kappa_bar": kb,
        "lot": lot_lambda_c(delta),
        "z0": float(r.z0),
        "frequency": float(r.frequency),
        "omega_in_f4": bool(omega_in_f4),
        "mode_z_odd": float(r.mode_z_odd),
        "tilt": float(r.tilt),
        "area_f4": bool(area_f4),
    }


def _limit_rows(ca, coeffs, omega_in_f4, deltas, bar, label, computed=None, area_f4=False):
    rows = []
    for d in deltas:
        if computed is not None:  # every point computed beforehand (tables' lambda_c_map)
            lc, kind = computed[(float(d), float(ca), bool(omega_in_f4))]
            rows.append((d, lc, kind))
            continue
        r = lambda_c_ca(d, ca, coeffs=coeffs,
                        omega_in_f4=model_options(omega_in_f4, area_f4=area_f4))
        rows.append((d, r.lambda_c, r.kind))
        if bar is not None:
            bar.set_postfix_str(f"{label} delta={d}")
            bar.update()
    return rows


def tables(coeffs=None, progress=True, omega_in_f4=True, deltas=TABLE_DELTAS,
           omega_variants=True, small_deltas=SMALL_DELTAS, lambda_c_map=None,
           area_f4=False) -> dict:
    """The reduced model's Tables 1 and 2 next to LOT and the printed values.

    Parameters
    ----------
    coeffs : callable lam -> CoefficientSet, optional
        Coefficient sets (the appendix's by default).
    progress : bool
        tqdm progress bar on stderr.
    omega_in_f4 : bool
        The rotation rate in the f4 equation for ``"present"``: the paper's ω (True) or Ω.
    deltas : sequence of float
        Excess areas computed.
    omega_variants : bool
        Also report the fits with the other choice in the f4 equation
        (``"present_omega_f4_plain"`` or ``"present_omega_f4_paper"``).
    small_deltas : sequence of float
        Excess areas of the small-Δ asymptotic fit (``"small_delta_asymptotic"``; empty: skip).
    lambda_c_map : callable, optional
        ``lambda_c_map(points) -> [(lambda_c, kind), ...]`` for a list of
        ``(delta, ca, omega_in_f4)`` computed with ``coeffs``: every point at once, e.g. in
        parallel (:mod:`validation.engine.sweep`); by default they are computed here one by one.
    area_f4 : bool
        The reduced model with the f4 part of the excess area in its constraint (every fit;
        default off: the paper's model). ``lambda_c_map`` must then compute its points so.
    """
    from tqdm import tqdm

    o4 = bool(omega_in_f4)
    other = "present_omega_f4_plain" if o4 else "present_omega_f4_paper"
    variants = [(o4, "present")] + ([(not o4, other)] if omega_variants else [])
    computed = None
    if lambda_c_map is not None:
        points = [(float(d), ca, bool(v)) for ca in (0.0, math.inf) for v, _ in variants
                  for d in tuple(deltas) + tuple(small_deltas)]
        computed = dict(zip(points, lambda_c_map(points), strict=True))
        progress = False
    bar = tqdm(total=2 * len(variants) * (len(deltas) + len(small_deltas)), disable=not progress,
               desc="lambda_c")
    paper = paper_tables()
    out = {}
    for key, ca in (("lambda_c0", 0.0), ("lambda_cinf", math.inf)):
        entry = {"lot": {"slope": LOT_SLOPE, "offset": LOT_OFFSET, "fit": "closed form"},
                 "paper": paper[key]}
        for o4, name in variants:
            rows = _limit_rows(ca, coeffs, o4, deltas, bar, key, computed, area_f4)
            fit = fit_lambda_c([r[0] for r in rows], [r[1] for r in rows], LINEAR_DELTA_MAX)
            fit["kind"] = sorted({r[2] for r in rows})
            fit["points"] = [{"delta": r[0], "lambda_c": r[1], "kind": r[2]} for r in rows]
            fit["omega_in_f4"] = o4
            fit["area_f4"] = bool(area_f4)
            if small_deltas:
                small = _limit_rows(ca, coeffs, o4, small_deltas, bar, key, computed, area_f4)
                fit["small_delta_asymptotic"] = fit_small_delta([r[0] for r in small],
                                                                [r[1] for r in small])
            fit["limit"] = ("kappa_bar -> inf (extrapolated in 1/kappa_bar^2 from "
                            f"{list(KAPPA_BAR_CA0)})" if ca == 0.0 else
                            "kappa_bar -> 0+ (quadratic extrapolation from "
                            f"{list(KAPPA_BAR_CAINF)})")
            entry[name] = fit
        out[key] = entry
    bar.close()
    return out


def tables_markdown(result: dict) -> str:
    """Human-readable Markdown of :func:`tables`'s result."""
    lines = []
    for key, title in (("lambda_c0", "Table 1: lambda_c0 (Ca -> 0)"),
                       ("lambda_cinf", "Table 2: lambda_cinf (Ca -> inf)")):
        e = result[key]
        lines += [f"### {title}", "", "| theory | slope | offset | fit | Delta range |",
                  "|---|---|---|---|---|"]
        lines.append(f"| LOT (closed form) | {e['lot']['slope']:.4f} | {e['lot']['offset']:.4f} "
                     "| exact | - |")
        for name in ("present", "present_omega_f4_plain", "present_omega_f4_paper", "corrected"):
            if name not in e:
                continue
            f = e[name]
            if f.get("area_f4"):
                name = f"{name}, f4 area in the constraint"
            rng = f"{f['delta_range'][0]:g}-{f['delta_range'][1]:g}"
            lines.append(f"| {name} ({'/'.join(f['kind'])}) | {f['slope']:.4f} | "
                         f"{f['offset']:.4f} | linear | {rng} |")
            for w in f.get("windows", []):
                rng = f"{w['delta_range'][0]:g}-{w['delta_range'][1]:g}"
                lines.append(f"| {name}, window | {w['slope']:.4f} | {w['offset']:.4f} | "
                             f"linear | {rng} |")
            a = f["asymptotic"]
            rng = f"{a['delta_range'][0]:g}-{a['delta_range'][1]:g}"
            lines.append(f"| {name}, asymptotic | {a['slope']:.4f} | {a['offset']:.4f} | "
                         f"+({a['eps_coeff']:.3f}) eps | {rng} |")
            if "small_delta_asymptotic" in f:
                a = f["small_delta_asymptotic"]
                rng = f"{a['delta_range'][0]:g}-{a['delta_range'][1]:g}"
                lines.append(f"| {name}, small-Delta asymptotic | {a['slope']:.4f} | "
                             f"{a['offset']:.4f} | +c1 eps+c2 eps^2 | {rng} |")
                t = a["three_term"]
                lines.append(f"| {name}, small-Delta 3-term | {t['slope']:.4f} | "
                             f"{t['offset']:.4f} | +c1 eps | {rng} |")
        for row, v in e["paper"].items():
            if isinstance(v, dict) and "slope" in v:
                lines.append(f"| paper: {row} | {v['slope']} | {v['offset']} | printed | - |")
        lines.append("")
    return "\n".join(lines)
