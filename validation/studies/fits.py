"""Limits in κ̄ and small-Δ fits of λ_c: the formulas every study of λ_c uses.

- :func:`limit_kappa_bars`, :func:`extrapolate_limit`: a limit Ca → 0 or Ca → ∞ from λ_c at
  several κ̄ (docs/conventions.md §11);
- :func:`fit_inverse_eps` (``λ_c = s/ε + o + c·ε``, ε = √Δ, with standard errors) and
  :func:`fit_fixed_slope` (the same with s fixed to the closed form,
  :func:`closed_form_slopes`);
- :func:`scan_crossing`, :func:`lambda_cinf_from_scans`: λ_c∞ from branch scans
  (:func:`validation.studies.full_points.full_branch_scan`) at several κ̄ and degrees;
- :func:`combine_errors`: independent error parts in quadrature.
"""

from __future__ import annotations

import math

import numpy as np

from reduced.units import eps_from_delta

__all__ = ["KAPPA_BAR_CA0", "limit_kappa_bars", "extrapolate_limit", "closed_form_slopes",
           "fit_inverse_eps", "fit_fixed_slope", "fit_fixed_slope_residual", "scan_crossing",
           "lambda_cinf_from_scans", "combine_errors"]


#: κ̄ of the full equations' limit Ca → 0 (λ_c − λ_c0 ∝ 1/κ̄²). Not bim's (1e2, 1e3, 1e4):
#: at Δ = 0.05, p = 6 the TT state found at κ̄ = 1e4 is unstable already at λ = 1 (a real
#: eigenvalue +2.0 in the z-odd block), so ``bim.critical_lambda_limit(..., "ca0")`` stops
#: there; the reduced model's λ_c(κ̄) is within 1e-3 of its limit at κ̄ = 1e2 (1e-5 at 1e3)
KAPPA_BAR_CA0 = (25.0, 50.0, 100.0)


def limit_kappa_bars(ca):
    """The κ̄ sequence of a capillary number: one κ̄ = ε/Ca is not a limit (returns None);
    ``0`` gives :data:`KAPPA_BAR_CA0`, ``inf`` :data:`bim.stability.KAPPA_BAR_CAINF`."""
    from bim.stability import KAPPA_BAR_CAINF

    ca = float(ca)
    if ca == 0.0:
        return list(KAPPA_BAR_CA0)
    if math.isinf(ca):
        return list(KAPPA_BAR_CAINF)
    return None


def extrapolate_limit(limit, kappa_bars, lambda_cs):
    """The limit of λ_c(κ̄) as :func:`bim.stability.critical_lambda_limit` takes it.

    ``"ca0"``: λ_∞ + A/κ̄² through the two largest κ̄, error = change when the smallest replaces
    the largest. ``"cainf"``: the quadratic through the three smallest κ̄ at κ̄ = 0, error from
    the quadratic through the three largest. Returns ``(value, extrapolation_error)``.
    """
    kb = np.asarray(kappa_bars, dtype=float)
    lc = np.asarray(lambda_cs, dtype=float)
    if kb.size < 3:
        raise ValueError("the extrapolation needs at least three kappa_bars (one for its error)")
    order = np.argsort(kb)
    if limit == "ca0":
        def ex(i, j):
            k1, k2, l1, l2 = kb[i], kb[j], lc[i], lc[j]
            return (l2 * k2**2 - l1 * k1**2) / (k2**2 - k1**2)

        best, other = ex(order[-2], order[-1]), ex(order[-3], order[-2])
    elif limit == "cainf":
        best = float(np.polyval(np.polyfit(kb[order[:3]], lc[order[:3]], 2), 0.0))
        other = float(np.polyval(np.polyfit(kb[order[-3:]], lc[order[-3:]], 2), 0.0))
    else:
        raise ValueError(f"limit must be 'ca0' or 'cainf', got {limit!r}")
    return float(best), float(abs(best - other))


def closed_form_slopes() -> dict:
    """Lebedev et al.'s small-Δ slopes of λ_c·ε (docs/conventions.md §11): Ca → 0 and Ca → ∞."""
    from reduced.lot import LEBEDEV_SLOPE_C0, LEBEDEV_SLOPE_CINF

    return {"lambda_c0": LEBEDEV_SLOPE_C0, "lambda_cinf": LEBEDEV_SLOPE_CINF}


def fit_inverse_eps(deltas, values, errors=None) -> dict:
    """Least-squares fit ``λ_c = s/ε + o + c·ε`` (ε = √Δ) with standard errors.

    Parameters
    ----------
    deltas, values : the points (at least 3)
    errors : per-point standard errors (optional): they weight the fit and propagate into
        ``*_error_points``

    Returns
    -------
    dict
        ``slope``, ``offset``, ``eps_coeff``; ``*_error_points`` (the point errors propagated,
        (AᵀWA)⁻¹), ``*_error_residual`` (the residual-scaled covariance, None without degrees
        of freedom), ``*_error_window`` (the change when the largest Δ is dropped, None with
        fewer than 4 points), ``*_error_order`` (slope and offset: the change when the fit
        drops its last term, s/ε + o through the two smallest Δ; the fit's truncation, the
        only estimate of it with three points; None for ``eps_coeff``), ``max_residual``,
        ``n_points``.
    """
    d = np.asarray(deltas, dtype=float)
    y = np.asarray(values, dtype=float)
    if d.size < 3:
        raise ValueError("the fit s/eps + o + c*eps needs at least three excess areas")
    e = eps_from_delta(d)
    A = np.stack([1.0 / e, np.ones_like(e), e], axis=1)
    s = np.ones_like(y) if errors is None else np.maximum(np.asarray(errors, float), 1e-300)
    Aw, yw = A / s[:, None], y / s
    par, *_ = np.linalg.lstsq(Aw, yw, rcond=None)
    cov = np.linalg.inv(Aw.T @ Aw)
    resid = y - A @ par
    dof = d.size - 3
    names = ("slope", "offset", "eps_coeff")
    out = {n: float(v) for n, v in zip(names, par, strict=True)}
    out.update(n_points=int(d.size), max_residual=float(np.abs(resid).max()),
               delta_range=[float(d.min()), float(d.max())],
               fit="slope/eps + offset + eps_coeff*eps")
    for i, n in enumerate(names):
        out[f"{n}_error_points"] = (float(np.sqrt(cov[i, i])) if errors is not None else None)
        out[f"{n}_error_residual"] = (float(np.sqrt(cov[i, i] * np.sum((resid / s) ** 2) / dof))
                                      if dof > 0 else None)
    two = np.argsort(d)[:2]  # s/ε + o through the two smallest Δ: one order less
    s2, o2 = np.linalg.solve(A[two, :2], y[two])
    out.update(slope_error_order=abs(float(s2) - out["slope"]),
               offset_error_order=abs(float(o2) - out["offset"]), eps_coeff_error_order=None)
    if d.size >= 4:
        keep = d < d.max()
        sub = fit_inverse_eps(d[keep], y[keep], None if errors is None else s[keep])
        for n in names:
            out[f"{n}_error_window"] = abs(sub[n] - out[n])
    else:
        for n in names:
            out[f"{n}_error_window"] = None
    return out


def _fixed_slope_design(deltas, values, slope):
    """ε, the data ``λ_c − s/ε`` and the design matrix ``[1, ε]`` of the fixed-slope fit."""
    e = eps_from_delta(np.asarray(deltas, float))
    y = np.asarray(values, float) - slope / e
    if e.size < 2:
        raise ValueError("the fit o + c*eps needs at least two excess areas")
    return e, y, np.stack([np.ones_like(e), e], axis=1)


def fit_fixed_slope_residual(deltas, values, slope):
    """The fit of :func:`fit_fixed_slope` by least squares, its error from the scatter.

    Returns
    -------
    o, c : float
    error : float or None
        The standard error of o estimated from the residual; None without degrees of freedom
        (two points).
    """
    _, y, A = _fixed_slope_design(deltas, values, slope)
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    dof = len(y) - 2
    err = None
    if dof > 0:
        sigma2 = float(np.sum((y - A @ coef) ** 2)) / dof
        err = float(np.sqrt(sigma2 * np.linalg.inv(A.T @ A)[0, 0]))
    return float(coef[0]), float(coef[1]), err


def fit_fixed_slope(deltas, values, slope, errors=None):
    """Least-squares fit ``λ_c − s/ε = o + c·ε`` (ε = √Δ) with the slope s fixed (the closed
    form), unweighted.

    Returns ``(o, c, error of o, model error of o)``: the error combines in quadrature the
    point errors propagated through the estimator (``errors``; none: 0) with the model
    error, the change of o when a c2·ε² term is added (the truncation of the fit itself;
    needs three points, else 0).
    """
    e, y, A = _fixed_slope_design(deltas, values, slope)
    P = np.linalg.pinv(A)
    o, c = P @ y
    err = np.zeros_like(e) if errors is None else np.asarray(errors, float)
    point = float(np.sqrt(np.sum((P[0] * err) ** 2)))
    model = 0.0
    if e.size >= 3:
        o3 = (np.linalg.pinv(np.stack([np.ones_like(e), e, e * e], axis=1)) @ y)[0]
        model = float(abs(o3 - o))
    return float(o), float(c), float(np.hypot(point, model)), model


def scan_crossing(scan):
    """The first loss of stability along a :func:`full_branch_scan`: the λ where the leading
    Re σ first changes sign from negative to positive (linear interpolation), with an
    interpolation error (the change when the quadratic through the three nearest rows is used
    instead), the kind (``"hopf"`` when the leading eigenvalue there is complex) and the
    frequency. ``None`` when Re σ does not become positive on the scan."""
    rows = [r for r in scan["rows"] if r.get("eigenvalues")]
    for i in range(1, len(rows)):
        a, b = rows[i - 1], rows[i]
        ra, rb = a["eigenvalues"][0][0], b["eigenvalues"][0][0]
        if ra < 0 <= rb:
            lin = a["lam"] + (b["lam"] - a["lam"]) * ra / (ra - rb)
            j = min(max(i - 1, 1), len(rows) - 2) if len(rows) >= 3 else None
            err = None
            if j is not None:
                x = [rows[k]["lam"] for k in (j - 1, j, j + 1)]
                y = [rows[k]["eigenvalues"][0][0] for k in (j - 1, j, j + 1)]
                roots = np.roots(np.polyfit(x, y, 2))
                roots = roots[np.isreal(roots)].real
                near = roots[(roots >= a["lam"]) & (roots <= b["lam"])]
                err = float(abs(near[0] - lin)) if near.size else None
            im = 0.5 * (abs(a["eigenvalues"][0][1]) + abs(b["eigenvalues"][0][1]))
            return {"lambda_c": float(lin), "interpolation_error": err,
                    "kind": "hopf" if im > 0 else "fold", "frequency": float(im),
                    "bracket": [a["lam"], b["lam"]], "tail": max(a["tail"], b["tail"]),
                    "re_over_kappa_bar_slope": float((rb - ra) / (b["lam"] - a["lam"])
                                                     / scan["kappa_bar"])}
    return None


def lambda_cinf_from_scans(scans, points=()) -> list:
    """λ_c∞ per Δ from :func:`full_branch_scan` results at several κ̄ and degrees: the value
    at the highest degree (its smallest κ̄ there), with its errors: ``kappa_error`` (the larger
    of the change from the next larger κ̄ at the same degree and the largest change to a
    smaller κ̄ at the highest degree that has both; else between the two smallest κ̄ at the
    highest degree that has two; ``kappa_error_from`` says which), ``degree_error`` (change
    from the next lower degree, same κ̄), ``interpolation_error``; ``error`` combines them in
    quadrature.
    Each row also lists every (κ̄, p) crossing. ``points``: :func:`full_lambda_c_kappa`
    results (``bim.critical_lambda``) used like scan crossings, their location error as the
    interpolation error."""
    by_delta = {}
    for sc in scans:
        by_delta.setdefault(float(sc["delta"]), []).append(sc)
    for pt in points:
        by_delta.setdefault(float(pt["delta"]), []).append(pt)
    out = []
    for d in sorted(by_delta):
        pts = {}
        for sc in by_delta[d]:
            if "rows" in sc:
                c = scan_crossing(sc)
            elif sc.get("lambda_c") is None:
                c = None
            else:
                c = {"lambda_c": sc["lambda_c"], "interpolation_error": sc["error_estimate"],
                     "kind": sc["kind"], "frequency": abs(sc["eigenvalue"][1]),
                     "tail": sc["tail"]}
            pts[(float(sc["kappa_bar"]), int(sc["degree"]))] = c
        found = {k: v for k, v in pts.items() if v is not None}
        row = {"delta": d, "crossings": [[k[0], k[1], None if v is None else v["lambda_c"]]
                                         for k, v in sorted(pts.items())]}
        if not found:
            out.append(dict(row, lambda_c=None))
            continue
        ps = sorted({k[1] for k in found})
        p = ps[-1]
        kbs = sorted(k for k, q in found if q == p)
        kb = kbs[0]
        best = found[(kb, p)]
        k_err = next((abs(best["lambda_c"] - found[(k, p)]["lambda_c"]) for k in kbs[1:]
                      if (k, p) in found), None)
        k_from = "same degree" if k_err is not None else None
        # towards the limit: the largest change from κ̄ to any smaller κ̄ at a degree that has
        # both (Δ = 0.43: 11.02 at κ̄ = 2e-3, 7.09 at 2.5e-4, p = 12)
        for q in ps[::-1]:
            smaller = [k for k, qq in found if qq == q and k < kb]
            if (kb, q) in found and smaller:
                down = max(abs(found[(k, q)]["lambda_c"] - found[(kb, q)]["lambda_c"])
                           for k in smaller)
                if k_err is None or down > k_err:
                    k_err, k_from = down, f"smaller κ̄ at p = {q}"
                break
        if k_err is None:  # the κ̄ change at this Δ at another degree
            for q in ps[::-1]:
                ks = sorted(k for k, qq in found if qq == q)
                if len(ks) >= 2:
                    k_err = abs(found[(ks[0], q)]["lambda_c"] - found[(ks[1], q)]["lambda_c"])
                    k_from = f"p = {q}"
                    break
        p_err = next((abs(best["lambda_c"] - found[(kb, q)]["lambda_c"]) for q in ps[-2::-1]
                      if (kb, q) in found), None)
        out.append(dict(row, lambda_c=best["lambda_c"], kappa_bar=kb, degree=p,
                        kind=best["kind"], frequency=best["frequency"], tail=best["tail"],
                        kappa_error=k_err, kappa_error_from=k_from, degree_error=p_err,
                        interpolation_error=best["interpolation_error"],
                        error=combine_errors(k_err, p_err, best["interpolation_error"])))
    return out


def combine_errors(*parts):
    """The parts that are not None in quadrature (None when all are)."""
    vals = [p for p in parts if p is not None]
    return float(np.sqrt(np.sum(np.square(vals)))) if vals else None
