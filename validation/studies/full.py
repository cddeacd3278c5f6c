"""The full equations, the reduced model and the paper side by side (issue 9).

Three quantities are computed from the full boundary-integral equations (:mod:`bim`), from the
paper's reduced model (:mod:`reduced`) and, where it has one, from the leading-order theory
(LOT, :mod:`reduced.lot`):

- the tank-treading (TT) inclination ψ at (Δ, λ, Ca);
- the critical viscosity contrast λ_c at (Δ, Ca), Ca a number or one of the limits Ca → 0 and
  Ca → ∞, taken as the reduced model takes them (extrapolation in κ̄ = εκ, docs/conventions.md §11);
- the small-Δ fit ``λ_c = s/ε + o + c·ε`` of λ_c0 and λ_c∞ with standard errors, beside the
  closed-form slopes (Lebedev et al.) and the printed Tables 1 and 2.

Tasks. Every independent solve is a module-level function of plain data returning plain data
(:func:`full_tt_angle`, :func:`reduced_tt_angle`, :func:`full_lambda_c_kappa`), with a
``sweep_deps`` attribute, so that :class:`validation.engine.sweep.Sweeper` runs them unchanged on a
local cluster, a remote one or serially, and stores them (docs/sweeps.md). A limit Ca → 0 or
Ca → ∞ is several tasks, one per κ̄, combined by :func:`extrapolate_limit`.

Conventions. κ = 1/Ca in :mod:`bim`; κ̄ = ε/Ca in the reduced model. The full inclination is
the long axis of the volume's second moments (:func:`bim.diagnostics.inclination`); the
reduced model's is the long axis of f2 (:func:`reduced.dynamics.tt_angle`). The full shape's
own f2 axis (:func:`f2_inclination`) is reported too: it is the quantity the reduced model's
angle approximates term by term.

Orders. The reduced model's F2 and F4 differ from the full equations' at O(ε³) (measured,
``convergence``). The TT state solves ``ε·(rotation of f2) = F2``: order ε^k of F2 sets order
ε^k of the angle's deviation from π/4, so the f2 angles differ at O(ε³) = O(Δ^(3/2)). The
volume's axis differs from the f2 axis by the degree-2 part of f2·f4 and f2³ (relative order
ε² of the second moments), i.e. by O(ε²) at most; :func:`angle_study` measures both.

Resolution. A radial graph of degree p resolves a TT shape when the fraction of the
deformation's L2 norm (degree 0 excluded) held by its two top degrees is at most
:data:`TAIL_TOL`; :func:`check_resolved` raises :class:`UnresolvedShapeError` (a ValueError)
otherwise, naming the tail and asking for a larger degree.
"""

from __future__ import annotations

import math
import time

import numpy as np

__all__ = ["TAIL_TOL", "UnresolvedShapeError", "shape_tail", "f2_inclination",
           "check_resolved", "preflight", "KAPPA_BAR_CA0", "full_tt_angle", "reduced_tt_angle",
           "full_lambda_c_kappa", "full_branch_scan", "reduced_branch_scan", "scan_crossing",
           "lambda_cinf_from_scans",
           "limit_kappa_bars", "extrapolate_limit", "full_lambda_c", "fit_inverse_eps",
           "fit_fixed_slope",
           "closed_form_slopes", "lambda_c_study", "angle_study", "SHORT_STUDY",
           "short_study", "short_study_markdown", "study_markdown",
           "plot_lambda_c_full", "plot_angles", "QUICK_STUDY", "FULL_STUDY"]

#: largest fraction of the deformation's L2 norm (degree 0 excluded) in the two top degrees of
#: a TT shape accepted as resolved by the radial graph of that degree
TAIL_TOL = 1e-4
#: smallest λ step (relative) of :func:`full_branch_scan` before the branch is declared ended
BRANCH_SCAN_MIN_STEP = 1e-3
#: relative λ step below which :func:`full_branch_scan` predicts by the last state alone
BRANCH_SCAN_SHORT_STEP = 1e-2
_FULL_DEPS = ("bim", "reduced", "validation.studies.full")
_REDUCED_DEPS = ("reduced", "validation.studies.full")


class UnresolvedShapeError(ValueError):
    """The TT shape is not resolved by the requested degree (or Δ is beyond the radial graph)."""


# --------------------------------------------------------------------------- diagnostics


def shape_tail(surface) -> float:
    """Fraction of the L2 norm of f's non-constant part held by its two top degrees."""
    from bim.diagnostics import degree_norms

    n = degree_norms(np.real(surface.coeffs))[1:]
    total = float(np.sqrt(np.sum(n**2)))
    return float(np.sqrt(np.sum(n[-2:] ** 2)) / total) if total > 0 else 0.0


def f2_inclination(surface) -> float:
    """Inclination (radians) of the long axis of the degree-2 part of f in the shear plane.

    With f2 = xᵀAx, ``A_ij = 15/(8π) ∫ f x_i x_j d²x`` (the degree-0 part of f only shifts the
    trace), and the angle is ``½ atan2(2A_xy, A_xx − A_yy)``.
    """
    g = surface.grid
    f = g.synthesis(np.real(surface.coeffs))
    x = g.points
    axy = np.sum(g.weights * f * x[:, 0] * x[:, 1])
    dxy = np.sum(g.weights * f * (x[:, 0] ** 2 - x[:, 1] ** 2))
    return 0.5 * float(np.arctan2(2.0 * axy, dxy))


def _kappa(ca):
    ca = float(ca)
    if not ca > 0 or math.isinf(ca):
        raise ValueError(f"a finite capillary number > 0 is needed here, got {ca!r}")
    return 1.0 / ca


def check_resolved(surface, degree, what="the TT shape") -> float:
    """The shape's :func:`shape_tail`; :class:`UnresolvedShapeError` above :data:`TAIL_TOL`."""
    tail = shape_tail(surface)
    if not tail <= TAIL_TOL:
        raise UnresolvedShapeError(
            f"{what} is not resolved by the radial graph at degree p = {degree}: its two top "
            f"degrees hold {tail:.1e} of the deformation's L2 norm (> {TAIL_TOL:.0e}); raise "
            f"the degree (--degree)")
    return tail


def _check_delta(delta):
    from bim.steady import MAX_EXCESS_AREA

    delta = float(delta)
    if not (math.isfinite(delta) and delta > 0):
        raise ValueError(f"excess area must be finite and > 0, got {delta!r}")
    if delta > MAX_EXCESS_AREA:
        raise UnresolvedShapeError(
            f"excess area {delta:g} > {MAX_EXCESS_AREA:g}: beyond what the full solver's radial "
            f"graph can represent (bim.steady.MAX_EXCESS_AREA)")
    return delta


def preflight(delta, ca, degree, lam=1.0) -> float:
    """The guard of ``full-lambda-c``: Δ within the radial graph's range and the TT shape at
    (Δ, ``lam``, Ca; κ = 1 for the limits) resolved at ``degree`` (:func:`check_resolved`).
    One TT solve. Returns the tail.

    Raises
    ------
    UnresolvedShapeError
        Δ above :data:`bim.steady.MAX_EXCESS_AREA`, or a tail above :data:`TAIL_TOL`.
    """
    import bim

    delta = _check_delta(delta)
    ca = float(ca)
    kappa = 1.0 if ca == 0 or math.isinf(ca) else 1.0 / ca
    try:
        tt = bim.tank_treading(delta, float(lam), kappa, int(degree))
    except bim.NoSteadyState as exc:
        raise UnresolvedShapeError(f"no TT state of the full equations at Δ = {delta:g}, "
                                   f"λ = {lam:g}, p = {degree}: {exc}") from None
    return check_resolved(tt.surface, degree, f"the TT shape at Δ = {delta:g}, λ = {lam:g}")


# --------------------------------------------------------------------------- tasks


def full_tt_angle(delta, lam, ca, degree=8, check=True) -> dict:
    """The full equations' TT state at (Δ, λ, Ca), degree p: its inclinations and diagnostics.

    Returns
    -------
    dict
        ``inclination`` (volume's long axis, radians), ``f2_inclination`` (long axis of f's
        degree-2 part), ``tension_mean``, ``residual``, ``tail`` (:func:`shape_tail`),
        ``degree``, ``seconds``.

    Raises
    ------
    UnresolvedShapeError
        With ``check``, when the shape's tail exceeds :data:`TAIL_TOL`.
    """
    import bim

    delta = _check_delta(delta)
    t0 = time.perf_counter()
    tt = bim.tank_treading(delta, float(lam), _kappa(ca), int(degree))
    tail = check_resolved(tt.surface, degree) if check else shape_tail(tt.surface)
    return {"delta": delta, "lam": float(lam), "ca": float(ca), "degree": int(degree),
            "inclination": float(tt.inclination), "f2_inclination": f2_inclination(tt.surface),
            "tension_mean": float(tt.tension_mean), "residual": float(tt.residual),
            "tail": tail, "seconds": time.perf_counter() - t0}


def reduced_tt_angle(delta, lam, ca) -> dict:
    """The reduced model's and LOT's TT inclination at (Δ, λ, Ca) (κ̄ = ε/Ca).

    Returns
    -------
    dict
        ``reduced`` (radians, or None where no TT state is found), ``lot`` (radians, None
        beyond the LOT fold), ``z0``.
    """
    from reduced.lot import lot_tt_angle
    from reduced.stability import tt_angle, tt_state

    delta, lam, ca = float(delta), float(lam), float(ca)
    fp = tt_state(delta, lam, math.sqrt(delta) / ca, require_stable=False)
    lot = lot_tt_angle(lam, delta)
    return {"delta": delta, "lam": lam, "ca": ca,
            "reduced": float(tt_angle(fp.c)) if fp.converged else None,
            "z0": float(fp.z0) if fp.converged else None,
            "lot": None if math.isnan(lot) else float(lot)}


def full_lambda_c_kappa(delta, kappa_bar, degree=8, lam_start=1.0, classes=None,
                        rtol=1e-4, check=True, record_failure=False,
                        coarse_degree=None) -> dict:
    """The full equations' λ_c at (Δ, κ̄ = εκ), degree p (:func:`bim.critical_lambda`).

    Parameters
    ----------
    delta, kappa_bar : excess area and reduced bending rigidity (κ = κ̄/ε = 1/Ca)
    degree : SH degree p of the location (the bracket runs at min(p, coarse_degree))
    lam_start : λ where the branch is entered (must be stable there)
    classes : symmetry classes monitored (None: all four, :func:`bim.steady.symmetry_classes`)
    rtol : relative accuracy of the location in λ
    check : raise :class:`UnresolvedShapeError` when the state nearest below λ_c is not
        resolved (:func:`check_resolved`)
    coarse_degree : degree of the bracketing march (None: bim.critical_lambda's 6). At
        Δ = 0.2, κ̄ ≥ 50 degree 6 puts the fold 10% too high (11.39 at κ̄ = 100, against
        10.28 at p = 8 and κ̄ = 25), too far for the final degree's 1% bracket
    record_failure : return ``{"lambda_c": None, "failure": message}`` instead of raising
        when the branch cannot be followed (:class:`bim.NoSteadyState`, or no stable state at
        ``lam_start``) or the shape is not resolved (a study reports them; a result, so the
        store keeps it until the code changes)

    Returns
    -------
    dict
        ``lambda_c``, ``kind``, ``block``, ``error_estimate`` (location), ``bracket``,
        ``eigenvalue`` ([re, im]), ``inclination`` (of the state below λ_c), ``tail``,
        ``n_evaluations``, ``seconds``, and the inputs.
    """
    import bim

    delta = _check_delta(delta)
    eps = math.sqrt(delta)
    t0 = time.perf_counter()
    inputs = {"delta": delta, "kappa_bar": float(kappa_bar), "degree": int(degree),
              "lam_start": float(lam_start),
              "classes": None if classes is None else [int(c) for c in classes]}
    extra = {}
    if coarse_degree is not None:  # only then in the inputs: the stored keys stay as they were
        inputs["coarse_degree"] = extra["coarse_degree"] = int(coarse_degree)
    try:
        cr = bim.critical_lambda(delta, float(kappa_bar) / eps, int(degree),
                                 lam_start=float(lam_start), classes=inputs["classes"],
                                 rtol=float(rtol), **extra)
        surf = cr.state.surface
        tail = check_resolved(surf, degree, "the TT shape at lambda_c") if check \
            else shape_tail(surf)
    except (ValueError, RuntimeError) as exc:
        if not record_failure:
            raise
        return dict(inputs, lambda_c=None, failure=f"{type(exc).__name__}: {exc}",
                    seconds=time.perf_counter() - t0)
    return {**inputs, "lambda_c": float(cr.lambda_c), "kind": cr.kind, "block": int(cr.block),
            "error_estimate": float(cr.error_estimate),
            "bracket": [float(b) for b in cr.bracket],
            "eigenvalue": [float(np.real(cr.eigenvalue)), float(np.imag(cr.eigenvalue))],
            "inclination": float(cr.state.inclination), "tail": tail,
            "n_evaluations": len(cr.history), "seconds": time.perf_counter() - t0}


def full_branch_scan(delta, kappa_bar, degree, lams, classes=(0,), n_eigs=4) -> dict:
    """The TT branch of the full equations at (Δ, κ̄) followed over ``lams`` (ascending), with
    the leading eigenvalues at each λ: the raw material of the Ca → ∞ question, where the
    leading pair is within 1e-3 of the imaginary axis and λ_c is a sign change of Re σ.

    The first λ is entered by :func:`bim.tank_treading` (branch following), then a short step
    (half :data:`BRANCH_SCAN_SHORT_STEP` of λ) makes a second state; each next one by
    Newton from the linear extrapolation of the last two states, the step halved (the
    intermediate λ recorded too) when Newton fails or lands more than
    :data:`bim.steady.BRANCH_JUMP` steps from the predictor (measured: at Δ = 0.05,
    κ̄ = 2e-3, p = 6 a step of 2.1 across the inclination collapse near λ = 16.5 landed on
    another steady state, with a real eigenvalue +7.5e-3), down to
    :data:`BRANCH_SCAN_MIN_STEP` of λ, where the branch is declared ended (``ended``).

    Returns
    -------
    dict
        the inputs and ``rows``: per λ ``lam``, ``inclination``, ``tension_mean``,
        ``f2_inclination``, ``residual``, ``tail`` and, unless ``classes`` is ``[]`` (no
        spectrum), ``eigenvalues`` (the ``n_eigs`` of largest real part, as [re, im]),
        ``blocks`` (their classes), ``re_over_kappa_bar`` (leading Re σ / κ̄);
        ``crossings`` (linear interpolation of the leading Re σ's sign changes between rows),
        ``ended``, ``seconds``.
    """
    import bim
    from bim.steady import BRANCH_JUMP

    delta = _check_delta(delta)
    eps = math.sqrt(delta)
    kb = float(kappa_bar)
    if not kb > 0:
        raise ValueError(f"kappa_bar must be > 0, got {kappa_bar!r}")
    lams = [float(x) for x in lams]
    if len(lams) < 2 or any(b <= a for a, b in zip(lams, lams[1:], strict=False)):
        raise ValueError("lams must be at least two ascending values")
    t0 = time.perf_counter()
    kappa, p = kb / eps, int(degree)
    cls = None if classes is None else [int(c) for c in classes]
    rows, states, ended = [], [], None
    todo = list(lams)
    while todo and ended is None:
        lam = todo[0]
        if len(states) == 1 and lam - states[0][0] > BRANCH_SCAN_SHORT_STEP * lam:
            # a long first step has no predictor to test the corrector against (from
            # Δ = 0.43, λ = 6.39 a step to 7.18 across the collapse landed on the mirror
            # state): take a short one first, which makes the secant predictor
            todo.insert(0, states[0][0] + 0.5 * BRANCH_SCAN_SHORT_STEP * lam)
            lam = todo[0]
        guess = None
        # a linear predictor, except for steps refined below BRANCH_SCAN_SHORT_STEP of λ,
        # which start from the last state: right after the collapse the last two states
        # straddle its kink and extrapolating them points the wrong way
        short = bool(states) and lam - states[-1][0] < BRANCH_SCAN_SHORT_STEP * lam
        if len(states) >= 2 and not short:
            (l1, c1), (l2, c2) = states[-2], states[-1]
            guess = c2 + (lam - l2) / (l2 - l1) * (c2 - c1)
        elif states:
            guess = states[-1][1]
        try:
            tt = bim.tank_treading(delta, lam, kappa, p, guess=guess)
            if len(states) >= 2 and not short:  # the corrector must stay near the predictor
                c = tt.surface.coeffs
                jump = (np.linalg.norm(c - guess)
                        / max(np.linalg.norm(c - states[-1][1]), 1e-300))
                if jump > BRANCH_JUMP:
                    raise bim.NoSteadyState(f"corrector {jump:.2f} steps from the predictor "
                                            f"at λ = {lam:g}")
        except bim.NoSteadyState as exc:
            gap = lam - states[-1][0] if states else 0.0
            if states and gap > BRANCH_SCAN_MIN_STEP * lam:  # refine towards the target
                todo.insert(0, states[-1][0] + 0.5 * gap)
                continue
            ended = {"lam": lam, "failure": str(exc)}
            break
        todo.pop(0)
        states.append((lam, tt.surface.coeffs))
        row = {"lam": lam, "inclination": float(tt.inclination),
               "f2_inclination": f2_inclination(tt.surface),
               "tension_mean": float(tt.tension_mean), "residual": float(tt.residual),
               "tail": shape_tail(tt.surface)}
        if cls != []:
            sp = bim.spectrum(tt, cls)
            ev, bl = sp.eigenvalues[:int(n_eigs)], sp.blocks[:int(n_eigs)]
            row.update(eigenvalues=[[float(z.real), float(z.imag)] for z in ev],
                       blocks=[int(b) for b in bl],
                       re_over_kappa_bar=float(ev[0].real) / kb)
        rows.append(row)
    crossings = []
    for a, b in zip(rows, rows[1:] if cls != [] else [], strict=False):
        ra, rb = a["eigenvalues"][0][0], b["eigenvalues"][0][0]
        if (ra < 0) != (rb < 0):
            crossings.append(a["lam"] + (b["lam"] - a["lam"]) * ra / (ra - rb))
    return {"delta": delta, "kappa_bar": kb, "degree": p, "lams": lams, "classes": cls,
            "rows": rows, "crossings": crossings, "ended": ended,
            "seconds": time.perf_counter() - t0}


full_tt_angle.sweep_deps = full_branch_scan.sweep_deps = full_lambda_c_kappa.sweep_deps = _FULL_DEPS
reduced_tt_angle.sweep_deps = _REDUCED_DEPS


# --------------------------------------------------------------------------- limits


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


def reduced_branch_scan(delta, kappa_bar, lams) -> dict:
    """The reduced model's counterpart of :func:`full_branch_scan`: its TT fixed point followed
    over ``lams`` (each λ from the state of the one below) and the leading eigenvalue of its
    spectrum, as ``rows`` with ``lam``, ``inclination``, ``z0``, ``eigenvalues`` ([re, im] of
    the two of largest real part) and ``re_over_kappa_bar``; a λ without a fixed point ends
    the scan."""
    from reduced.coefficients import CoefficientSet
    from reduced.dynamics import tt_angle
    from reduced.model import ReducedModel
    from reduced.stability import tt_spectrum, tt_state

    delta, kb = float(delta), float(kappa_bar)
    rows, guess = [], None
    for lam in (float(x) for x in lams):
        fp = tt_state(delta, lam, kb, guess=guess)
        if not fp.converged:
            break
        guess = fp.c
        ev = tt_spectrum(ReducedModel(delta, coeffs=CoefficientSet.paper(lam), kappa_bar=kb),
                         fp.c)[0]
        rows.append({"lam": lam, "inclination": float(tt_angle(fp.c)), "z0": float(fp.z0),
                     "eigenvalues": [[float(z.real), float(z.imag)] for z in ev[:2]],
                     "re_over_kappa_bar": float(ev[0].real) / kb})
    return {"delta": delta, "kappa_bar": kb, "rows": rows}


def _lam_start(delta, ca):
    """A λ safely below λ_c where TT is stable: half the reduced model's λ_c (at least 1)."""
    from validation.tasks import lambda_c_point

    lc, _ = lambda_c_point(float(delta), float(ca))
    return max(1.0, 0.5 * lc), lc


def full_lambda_c(delta, ca, degree=8, sweeper=None, classes=None, rtol=1e-4,
                  lam_start=None) -> dict:
    """The full equations' λ_c at (Δ, Ca) (Ca a number, 0 or inf), beside the reduced model's.

    The limits are several :func:`full_lambda_c_kappa` tasks (one per κ̄ of
    :func:`limit_kappa_bars`) combined by :func:`extrapolate_limit`; ``sweeper`` runs them
    (default: one after another here). ``lam_start`` defaults to half the reduced model's λ_c.

    Returns
    -------
    dict
        ``lambda_c``, ``kind``, ``error_estimate`` (extrapolation + location), ``degree``,
        ``reduced`` {``lambda_c``, ``kind``}, ``points`` (the κ̄ tasks' results), ``delta``,
        ``ca``.
    """
    from reduced.tables import lambda_c as reduced_lambda_c

    delta = _check_delta(delta)
    ca = float(ca)
    red = reduced_lambda_c(delta, ca)
    start = max(1.0, 0.5 * red["lambda_c"]) if lam_start is None else float(lam_start)
    kbs = limit_kappa_bars(ca) or [math.sqrt(delta) / ca]
    inputs = [{"delta": delta, "kappa_bar": float(k), "degree": int(degree), "lam_start": start,
               "classes": classes, "rtol": rtol, "check": False} for k in kbs]
    pts = _map(sweeper, full_lambda_c_kappa, inputs, f"full lambda_c delta={delta:g}")
    loc = max(p["error_estimate"] for p in pts)
    if len(pts) == 1:
        value, extra = pts[0]["lambda_c"], 0.0
    else:
        value, extra = extrapolate_limit("ca0" if ca == 0 else "cainf", kbs,
                                         [p["lambda_c"] for p in pts])
    last = pts[int(np.argmax(kbs))] if ca == 0 else pts[int(np.argmin(kbs))]
    return {"delta": delta, "ca": "inf" if math.isinf(ca) else ca, "degree": int(degree),
            "lambda_c": value, "kind": last["kind"], "block": last["block"],
            "error_estimate": extra + loc, "extrapolation_error": extra,
            "location_error": loc, "tail": max(p["tail"] for p in pts), "tail_tol": TAIL_TOL,
            "resolved": bool(max(p["tail"] for p in pts) <= TAIL_TOL),
            "reduced": {"lambda_c": red["lambda_c"], "kind": red["kind"]},
            "points": pts, "lam_start": start,
            "seconds_tasks": sum(p["seconds"] for p in pts)}


def _map(sweeper, fn, inputs, desc):
    if sweeper is None:
        return [fn(**kw) for kw in inputs]
    return sweeper.map(fn, inputs, desc=desc)


# --------------------------------------------------------------------------- fits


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
    e = np.sqrt(d)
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


def fit_fixed_slope(deltas, values, slope, errors=None):
    """Least-squares fit ``λ_c − s/ε = o + c·ε`` (ε = √Δ) with the slope s fixed (the closed
    form), unweighted.

    Returns ``(o, c, error of o, model error of o)``: the error combines in quadrature the
    point errors propagated through the estimator (``errors``; none: 0) with the model
    error, the change of o when a c2·ε² term is added (the truncation of the fit itself;
    needs three points, else 0).
    """
    e = np.sqrt(np.asarray(deltas, float))
    y = np.asarray(values, float) - slope / e
    if e.size < 2:
        raise ValueError("the fit o + c*eps needs at least two excess areas")
    P = np.linalg.pinv(np.stack([np.ones_like(e), e], axis=1))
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
                        error=_combine(k_err, p_err, best["interpolation_error"])))
    return out


def _combine(*parts):
    vals = [p for p in parts if p is not None]
    return float(np.sqrt(np.sum(np.square(vals)))) if vals else None


# --------------------------------------------------------------------------- studies

#: the short version run by ``make run`` (``python -m validation run``): two Δ for the angle
#: exponent is not enough, so the angle uses four small Δ at one (λ, Ca); λ_c uses three Δ
QUICK_STUDY = {"lc_deltas": (0.01, 0.02, 0.05), "degrees": (6,), "lc_classes": (0,),
               "angle_deltas": (0.005, 0.01, 0.02, 0.05), "angle_lams": (1.0,),
               "angle_cas": (10.0,), "angle_degree": 6, "curve_deltas": (),
               "curve_cas": (), "curve_n": 0}
#: the full study (scripts/full_study.py)
FULL_STUDY = {"lc_deltas": (0.01, 0.015, 0.02, 0.03, 0.05, 0.07, 0.1), "degrees": (6, 8),
              "lc_classes": None,
              "angle_deltas": (0.0025, 0.005, 0.01, 0.02, 0.05, 0.1),
              "angle_lams": (0.0, 1.0, 4.0), "angle_cas": (10.0, 100.0), "angle_degree": 8,
              "curve_deltas": (0.02, 0.05, 0.15, 0.24, 0.42), "curve_cas": (10.0, 100.0),
              "curve_n": 8, "curve_degree": 12}


def lambda_c_study(sweeper=None, deltas=QUICK_STUDY["lc_deltas"],
                   degrees=QUICK_STUDY["degrees"], classes=QUICK_STUDY["lc_classes"],
                   rtol=1e-5) -> dict:
    """λ_c0 and λ_c∞ from the full equations at each Δ and degree, the reduced model's at the
    same Δ, the fits ``s/ε + o + c·ε`` of both, and the printed Tables 1 and 2.

    Every (Δ, κ̄, p) is one :func:`full_lambda_c_kappa` task, all in one sweep. The shapes'
    tails are recorded, not enforced (each row's ``tail`` against :data:`TAIL_TOL`; the
    markdown says which rows meet it), so that a modest degree still gives its numbers and
    its p-error. The full fit's
    error bars: ``*_error_fit`` (point errors propagated; the residual-scaled one when larger),
    ``*_error_degree`` (change from the next lower degree), ``*_error_window`` (change when the
    largest Δ is dropped), ``*_error_order`` (the fit's truncation: change when its last term
    is dropped, :func:`fit_inverse_eps`); ``*_error`` combines them in quadrature.

    Returns
    -------
    dict with ``lambda_c0``, ``lambda_cinf`` (each: ``full``, ``full_by_degree``, ``present``,
    ``paper``, ``closed_form_slope``, ``gaps``), ``settings``, ``seconds``.
    """
    from reduced.tables import paper_tables

    from validation.tasks import lambda_c_point

    t0 = time.perf_counter()
    deltas = [float(d) for d in deltas]
    for d in deltas:
        _check_delta(d)
    degrees = sorted(int(p) for p in degrees)
    red = _map(sweeper, lambda_c_point, [{"delta": d, "ca": ca} for ca in (0.0, math.inf)
                                         for d in deltas], "reduced lambda_c")
    red = dict(zip([(ca, d) for ca in (0.0, math.inf) for d in deltas], red, strict=True))
    inputs, where = [], []
    for ca in (0.0, math.inf):
        for d in deltas:
            start = max(1.0, 0.5 * red[(ca, d)][0])
            for p in degrees:
                for k in limit_kappa_bars(ca):
                    inputs.append({"delta": d, "kappa_bar": float(k), "degree": p,
                                   "lam_start": start,
                                   "classes": None if classes is None else list(classes),
                                   "rtol": rtol, "record_failure": True,
                                   "check": False})
                    where.append((ca, d, p))
    found = _map(sweeper, full_lambda_c_kappa, inputs, "full lambda_c")
    groups = {}
    for w, r in zip(where, found, strict=True):
        groups.setdefault(w, []).append(r)
    paper = paper_tables()
    slopes = closed_form_slopes()
    out = {"settings": {"deltas": deltas, "degrees": degrees, "classes": classes, "rtol": rtol,
                        "kappa_bar_ca0": limit_kappa_bars(0.0),
                        "kappa_bar_cainf": limit_kappa_bars(math.inf),
                        "tail_tol": TAIL_TOL}}
    failures = []
    out["failures"] = failures
    for key, ca, limit in (("lambda_c0", 0.0, "ca0"), ("lambda_cinf", math.inf, "cainf")):
        by_p = {}
        for p in degrees:
            rows = []
            for d in deltas:
                g = groups[(ca, d, p)]
                bad = [r for r in g if r["lambda_c"] is None]
                if bad:
                    failures.append({"table": key, "delta": d, "degree": p,
                                     "kappa_bar": [r["kappa_bar"] for r in bad],
                                     "failure": bad[0]["failure"]})
                    continue
                val, extra = extrapolate_limit(limit, [r["kappa_bar"] for r in g],
                                               [r["lambda_c"] for r in g])
                loc = max(r["error_estimate"] for r in g)
                last = g[int(np.argmax([r["kappa_bar"] for r in g]))] if ca == 0 else \
                    g[int(np.argmin([r["kappa_bar"] for r in g]))]
                rows.append({"delta": d, "lambda_c": val, "extrapolation_error": extra,
                             "location_error": loc, "kind": last["kind"],
                             "block": last["block"], "tail": max(r["tail"] for r in g),
                             "seconds": sum(r["seconds"] for r in g),
                             "by_kappa_bar": [[r["kappa_bar"], r["lambda_c"]] for r in g]})
            by_p[p] = rows
        top = by_p[degrees[-1]]
        low = {r["delta"]: r for r in by_p[degrees[-2]]} if len(degrees) > 1 else {}
        for r in top:
            if r["delta"] in low:
                r["degree_error"] = abs(r["lambda_c"] - low[r["delta"]]["lambda_c"])
        dd = [r["delta"] for r in top]
        rlc = [red[(ca, d)][0] for d in deltas]
        present = fit_inverse_eps(deltas, rlc) if len(deltas) >= 3 else None
        if present is not None:
            present["points"] = [[d, v] for d, v in zip(deltas, rlc, strict=True)]
            present["kind"] = sorted({red[(ca, d)][1] for d in deltas})
        point_err = [_combine(r["extrapolation_error"], r["location_error"]) for r in top]
        fit = None
        if len(top) >= 3:
            fit = fit_inverse_eps(dd, [r["lambda_c"] for r in top], point_err)
            both = [r for r in top if r["delta"] in low]
            fit_low = (fit_inverse_eps([r["delta"] for r in both],
                                       [low[r["delta"]]["lambda_c"] for r in both])
                       if len(degrees) > 1 and len(both) == len(top) else None)
            for n in ("slope", "offset", "eps_coeff"):
                f_err = max(v for v in (fit[f"{n}_error_points"], fit[f"{n}_error_residual"])
                            if v is not None)
                fit[f"{n}_error_fit"] = f_err
                fit[f"{n}_error_degree"] = None if fit_low is None else abs(fit[n] - fit_low[n])
                fit[f"{n}_error"] = _combine(f_err, fit[f"{n}_error_degree"],
                                             fit[f"{n}_error_window"], fit[f"{n}_error_order"])
            fit["points"] = [[r["delta"], r["lambda_c"]] for r in top]
            fit["degree"] = degrees[-1]
        gaps = [{"delta": r["delta"], "full": r["lambda_c"], "reduced": red[(ca, r["delta"])][0],
                 "gap": r["lambda_c"] - red[(ca, r["delta"])][0],
                 "gap_error": _combine(point_err[i], r.get("degree_error")), "kind": r["kind"],
                 "reduced_kind": red[(ca, r["delta"])][1], "tail": r["tail"]}
                for i, r in enumerate(top)]
        out[key] = {"full": fit, "full_by_degree": {str(p): rows for p, rows in by_p.items()},
                    "present": present, "paper": paper[key],
                    "closed_form_slope": slopes[key], "gaps": gaps,
                    "slope_within_error": None if fit is None else
                    bool(abs(fit["slope"] - slopes[key]) <= fit["slope_error"])}
    out["seconds"] = time.perf_counter() - t0
    return out


def _exponent(x, y):
    """Least-squares slope of log|y| against log x."""
    x, y = np.asarray(x, float), np.abs(np.asarray(y, float))
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def angle_study(sweeper=None, deltas=QUICK_STUDY["angle_deltas"],
                lams=QUICK_STUDY["angle_lams"], cas=QUICK_STUDY["angle_cas"],
                degree=QUICK_STUDY["angle_degree"], curve_deltas=(), curve_cas=(),
                curve_n=0, curve_degree=None) -> dict:
    """TT inclination from the full equations, the reduced model and LOT.

    ``deltas`` × ``lams`` × ``cas``: the small-Δ convergence, with the fitted exponents (in Δ)
    of full-minus-reduced for the f2 angles (theory: 3/2) and for the volume's axis. The
    curves: at each Δ of ``curve_deltas`` and Ca of ``curve_cas``, ``curve_n`` λ from 0 to 0.9
    of the reduced λ_c, against λ and Λ, at ``curve_degree`` (default ``degree``), each curve
    one :func:`full_branch_scan` (a λ where the branch ended has no full value).

    Returns
    -------
    dict with ``convergence`` (per (λ, Ca): rows and ``exponent_f2``, ``exponent_volume``),
    ``curves``, ``limit_check`` ((π/4 − ψ)/ε against (23λ+32)/(16√(30π))), ``seconds``.
    """
    from reduced.lot import big_lambda

    from validation.tasks import lambda_c_point

    t0 = time.perf_counter()
    conv_in = [{"delta": float(d), "lam": float(lam), "ca": float(ca)} for lam in lams
               for ca in cas for d in deltas]
    curve_in, scans_in = [], []
    cdeg = int(degree if curve_degree is None else curve_degree)
    for d in curve_deltas:
        for ca in curve_cas:
            lc = lambda_c_point(float(d), float(ca))[0]
            grid = [float(x) for x in np.linspace(0.0, 0.9 * lc, int(curve_n))]
            curve_in += [{"delta": float(d), "lam": lam, "ca": float(ca)} for lam in grid]
            scans_in.append({"delta": float(d), "kappa_bar": math.sqrt(d) / float(ca),
                             "degree": cdeg, "lams": grid, "classes": []})
    allin = conv_in + curve_in
    full = _map(sweeper, full_tt_angle, [dict(kw, degree=int(degree), check=False)
                                         for kw in conv_in], "full TT angle")
    # a curve is one branch (one task per (Δ, Ca)): each λ starts from the one below
    scans = _map(sweeper, full_branch_scan, scans_in, "full TT angle curves")
    for sc in scans:
        by_lam = {r["lam"]: r for r in sc["rows"]}
        for lam in sc["lams"]:
            r = by_lam.get(lam)
            full.append({"inclination": None, "f2_inclination": None,
                         "tail": None, "residual": None} if r is None else r)
    red = _map(sweeper, reduced_tt_angle, allin, "reduced TT angle")
    rows = []
    for kw, f, r in zip(allin, full, red, strict=True):
        eps = math.sqrt(kw["delta"])
        lim = (23 * kw["lam"] + 32) / (16 * math.sqrt(30 * math.pi))
        none = r["reduced"] is None or f["inclination"] is None
        rows.append(dict(kw, full=f["inclination"], full_f2=f["f2_inclination"],
                         reduced=r["reduced"], lot=r["lot"], tail=f["tail"],
                         residual=f["residual"], Lambda=big_lambda(kw["lam"], kw["delta"]),
                         diff_f2=None if none else f["f2_inclination"] - r["reduced"],
                         diff_volume=None if none else f["inclination"] - r["reduced"],
                         scaled_deviation=None if f["inclination"] is None else
                         (math.pi / 4 - f["inclination"]) / eps - lim))
    n_conv = len(conv_in)
    conv = []
    for lam in lams:
        for ca in cas:
            rs = [r for r in rows[:n_conv] if r["lam"] == float(lam) and r["ca"] == float(ca)]
            ok = [r for r in rs if r["reduced"] is not None]
            dd = [r["delta"] for r in ok]
            item = {"lam": float(lam), "ca": float(ca), "rows": rs,
                    "exponent_f2": _exponent(dd, [r["diff_f2"] for r in ok]) if len(ok) > 1
                    else None,
                    "exponent_volume": _exponent(dd, [r["diff_volume"] for r in ok])
                    if len(ok) > 1 else None,
                    "exponent_scaled_deviation": _exponent(dd, [r["scaled_deviation"]
                                                                for r in ok]) if len(ok) > 1
                    else None}
            conv.append(item)
    return {"degree": int(degree), "curve_degree": cdeg, "convergence": conv,
            "curves": rows[n_conv:],
            "theory_exponent_f2": 1.5, "seconds": time.perf_counter() - t0}


# --------------------------------------------------------------------------- output


def _fmt(v, spec=".4g"):
    return "—" if v is None else format(v, spec)


def study_markdown(result) -> str:
    """The study (``lambda_c`` and/or ``angles`` parts) as Markdown tables."""
    lines = ["# Full equations, reduced model and paper side by side", ""]
    lc = result.get("lambda_c")
    if lc:
        st = lc["settings"]
        lines += [f"λ_c from the full equations at degrees p = {st['degrees']} (the fit uses "
                  f"p = {st['degrees'][-1]}), symmetry classes monitored: "
                  f"{'all four' if st['classes'] is None else st['classes']}; limits by "
                  f"extrapolation from κ̄ = {st['kappa_bar_ca0']} (Ca → 0) and "
                  f"{st['kappa_bar_cainf']} (Ca → ∞); TT shapes resolved to tail ≤ "
                  f"{st['tail_tol']:.0e}.", "",
                  "| table | source | slope | offset | ε coeff |", "|---|---|---|---|---|"]
        for key, name in (("lambda_c0", "λ_c0 (Ca → 0)"), ("lambda_cinf", "λ_c∞ (Ca → ∞)")):
            e = lc[key]
            f = e["full"]
            if f is None:
                lines.append(f"| {name} | full equations | fewer than 3 excess areas computed "
                             "(see failures) | — | — |")
            else:
                lines.append(f"| {name} | full equations | {f['slope']:.4f} ± "
                             f"{_fmt(f['slope_error'], '.2g')} | {f['offset']:.3f} ± "
                             f"{_fmt(f['offset_error'], '.2g')} | {f['eps_coeff']:.3g} ± "
                             f"{_fmt(f['eps_coeff_error'], '.2g')} |")
            pr = e["present"]
            if pr is not None:
                lines.append(f"| {name} | reduced model, same Δ and fit | {pr['slope']:.4f} | "
                             f"{pr['offset']:.3f} | {pr['eps_coeff']:.3g} |")
            lines.append(f"| {name} | closed form (Lebedev et al.) | {e['closed_form_slope']:.4f}"
                         f" | — | — |")
            pp = e["paper"]["Present"]
            lines.append(f"| {name} | printed (paper, 'Present') | {pp['slope']} | "
                         f"{pp['offset']} | — |")
        lines += ["", f"Tail: fraction of the TT shape's L2 norm in its two top degrees at λ_c; "
                  f"resolved to the criterion when ≤ {TAIL_TOL:.0e}.", "",
                  "| table | Δ | full λ_c | ± | reduced λ_c | full − reduced | kind | tail |",
                  "|---|---|---|---|---|---|---|---|"]
        for key in ("lambda_c0", "lambda_cinf"):
            for g in lc[key]["gaps"]:
                lines.append(f"| {key} | {g['delta']:g} | {g['full']:.5f} | "
                             f"{_fmt(g['gap_error'], '.1e')} | {g['reduced']:.5f} | "
                             f"{g['gap']:+.4f} | {g['kind']} | {g['tail']:.1e} |")
        for fl in lc.get("failures", []):
            lines.append(f"\n- not computed: {fl['table']} at Δ = {fl['delta']:g}, p = "
                         f"{fl['degree']}, κ̄ = {fl['kappa_bar']}: {fl['failure']}")
        lines.append("")
    an = result.get("angles")
    if an:
        lines += [f"TT inclination (radians) at p = {an['degree']}: full (volume's long axis), "
                  "full f2 axis, reduced model (f2 axis), LOT; theory: the f2 angles differ "
                  f"as Δ^{an['theory_exponent_f2']}.", "",
                  "| λ | Ca | Δ | full | full f2 | reduced | LOT | full f2 − reduced | "
                  "full − reduced |", "|---|---|---|---|---|---|---|---|---|"]
        for c in an["convergence"]:
            for r in c["rows"]:
                lines.append(f"| {r['lam']:g} | {r['ca']:g} | {r['delta']:g} | {r['full']:.7f} | "
                             f"{r['full_f2']:.7f} | {_fmt(r['reduced'], '.7f')} | "
                             f"{_fmt(r['lot'], '.7f')} | {_fmt(r['diff_f2'], '.2e')} | "
                             f"{_fmt(r['diff_volume'], '.2e')} |")
        lines += ["", "| λ | Ca | exponent in Δ, f2 angles | exponent, volume axis |",
                  "|---|---|---|---|"]
        for c in an["convergence"]:
            lines.append(f"| {c['lam']:g} | {c['ca']:g} | {_fmt(c['exponent_f2'], '.3f')} | "
                         f"{_fmt(c['exponent_volume'], '.3f')} |")
        if an["curves"]:
            lines += ["", f"TT inclination (radians) against λ, curves at p = "
                          f"{an.get('curve_degree', an['degree'])} (tail: top-degree fraction, "
                          f"resolved at ≤ {TAIL_TOL:.0e}; — where the branch ended):", "",
                      "| Δ | Ca | λ | Λ | full | reduced | LOT | tail |",
                      "|---|---|---|---|---|---|---|---|"]
            for r in an["curves"]:
                lines.append(f"| {r['delta']:g} | {r['ca']:g} | {r['lam']:.3g} | "
                             f"{r['Lambda']:.3f} | {_fmt(r['full'], '.5f')} | "
                             f"{_fmt(r['reduced'], '.5f')} | {_fmt(r['lot'], '.5f')} | "
                             f"{_fmt(r['tail'], '.1e')} |")
        lines.append("")
    return "\n".join(lines)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_lambda_c_full(path, lc):
    """λ_c against Δ^(−1/2): full points with error bars and fit, reduced, printed lines."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.5))
    for ax, key, title in ((axes[0], "lambda_c0", "Ca → 0"), (axes[1], "lambda_cinf", "Ca → ∞")):
        e = lc[key]
        x = np.array([g["delta"] for g in e["gaps"]]) ** -0.5
        y = np.array([g["full"] for g in e["gaps"]])
        err = [g["gap_error"] or 0.0 for g in e["gaps"]]
        xr = np.array([g["delta"] for g in e["gaps"]] or [1.0]) ** -0.5
        xs = np.linspace(0.0, 1.1 * max(xr.max(), 1.0), 100)
        ax.errorbar(x, y, yerr=err, fmt="o", label="full equations")
        f = e["full"]
        if f is not None:  # the fit over the range of its data only (no extrapolation)
            xf = np.linspace(0.9 * x.min(), 1.05 * x.max(), 50) if x.size else xs[1:]
            ax.plot(xf, f["slope"] * xf + f["offset"] + f["eps_coeff"] / xf, "C0-",
                    lw=0.8, label=f"full fit {f['slope']:.3f}/ε + {f['offset']:.2f} + c ε")
        ax.plot(x, [g["reduced"] for g in e["gaps"]], "s", mfc="none", label="reduced model")
        pp = e["paper"]["Present"]
        ax.plot(xs, pp["slope"] * xs + pp["offset"], "k--", lw=0.8,
                label=f"printed {pp['slope']}/ε + {pp['offset']}")
        ax.set_xlabel(r"$\Delta^{-1/2}$")
        ax.set_ylabel(r"$\lambda_c$")
        ax.set_title(title)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_angles(path, an):
    """|full − reduced| angle against Δ (log-log), and the curves against Λ."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.5))
    ax = axes[0]
    for i, c in enumerate(an["convergence"]):
        ok = [r for r in c["rows"] if r["reduced"] is not None]
        d = [r["delta"] for r in ok]
        ax.loglog(d, [abs(r["diff_f2"]) for r in ok], f"C{i}o-",
                  label=f"f2 axes, λ={c['lam']:g}, Ca={c['ca']:g} "
                        f"(Δ^{_fmt(c['exponent_f2'], '.2f')})")
        ax.loglog(d, [abs(r["diff_volume"]) for r in ok], f"C{i}x:",
                  label=f"volume axis (Δ^{_fmt(c['exponent_volume'], '.2f')})")
    ax.set_xlabel(r"$\Delta$")
    ax.set_ylabel("|full − reduced| TT angle (rad)")
    ax.legend(fontsize=7)
    ax = axes[1]
    curves = {}
    for r in an["curves"]:
        curves.setdefault((r["delta"], r["ca"]), []).append(r)
    def deg(v):
        return np.degrees([np.nan if x is None else x for x in v])

    for i, ((d, ca), rs) in enumerate(sorted(curves.items())):
        lam = [r["lam"] for r in rs]
        L = [r["Lambda"] for r in rs]
        for a, x in ((axes[1], lam), (axes[2], L)):
            a.plot(x, deg([r["full"] for r in rs]), f"C{i % 10}o-", ms=3,
                   label=f"full Δ={d:g} Ca={ca:g}")
            a.plot(x, deg([r["reduced"] for r in rs]), f"C{i % 10}--")
            a.plot(x, deg([r["lot"] for r in rs]), f"C{i % 10}:", lw=0.8)
    axes[1].set_xlabel(r"$\lambda$")
    axes[1].set_ylabel("TT inclination (degrees); dashed: reduced, dotted: LOT")
    axes[1].legend(fontsize=6)
    ax = axes[2]
    Ls = np.linspace(0, 1, 100)
    ax.plot(Ls, np.degrees(0.5 * np.arccos(Ls)), "k:", label="LOT")
    ax.set_xlabel(r"$\Lambda$")
    ax.set_ylabel("TT inclination (degrees); dashed: reduced")
    ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


#: the short full-equation part of ``make run`` (``python -m validation run``), sized for its
#: 10-minute budget on 2 cores: (a) the TT angle at four small Δ (p = 6, λ = 1, Ca = 10) and
#: its exponent; (b) λ_c at Δ = 0.02 and 0.05 (p = 6, the TT block) at one κ̄ near each limit,
#: κ̄ = 100 for Ca → 0 (within 0.03 of the extrapolated limit at these Δ, stored study) and
#: κ̄ = 2e-3 for Ca → ∞ (Re σ/κ̄ does not depend on κ̄ there: κ̄ = 5e-4 moves λ_c by 3e-3),
#: each beside the reduced model at the same κ̄; the stored full study is quoted beside it
SHORT_STUDY = {"angle_deltas": (0.005, 0.01, 0.02, 0.05), "angle_lams": (1.0,),
               "angle_cas": (10.0,), "angle_degree": 6,
               "lc_points": ((0.02, 100.0), (0.05, 100.0), (0.02, 2e-3), (0.05, 2e-3)),
               "lc_degree": 6}


def short_study(sweeper=None, settings=None) -> dict:
    """The short full-equation study of ``make run`` (:data:`SHORT_STUDY`).

    Returns
    -------
    dict with ``angles`` (:func:`angle_study`), ``lambda_c`` (per point: the inputs, the full
    result of :func:`full_lambda_c_kappa`, ``reduced`` λ_c at the same κ̄ and its kind,
    ``gap``), ``settings``, ``seconds``.
    """
    from reduced.stability import lambda_c_at_kappa

    st = dict(SHORT_STUDY if settings is None else settings)
    t0 = time.perf_counter()
    an = angle_study(sweeper, deltas=st["angle_deltas"], lams=st["angle_lams"],
                     cas=st["angle_cas"], degree=st["angle_degree"])
    pts = []
    inputs = []
    area_f4 = {"omega_in_f4": True, "leading_order": False, "area_f4": True}
    for d, kb in st["lc_points"]:
        red = lambda_c_at_kappa(float(d), float(kb))
        # the reduced model with the f4 part of the excess area in its constraint (FINDINGS §3.3)
        red4 = lambda_c_at_kappa(float(d), float(kb), omega_in_f4=area_f4)
        pts.append({"delta": float(d), "kappa_bar": float(kb),
                    "limit": "ca0" if kb >= 1.0 else "cainf",
                    "reduced": float(red.lambda_c), "reduced_kind": red.kind,
                    "reduced_area_f4": float(red4.lambda_c)})
        inputs.append({"delta": float(d), "kappa_bar": float(kb),
                       "degree": int(st["lc_degree"]),
                       "lam_start": max(1.0, 0.5 * float(red.lambda_c)), "classes": [0],
                       "rtol": 1e-5, "record_failure": True, "check": False})
    found = _map(sweeper, full_lambda_c_kappa, inputs, "full lambda_c (short)")
    for p, f in zip(pts, found, strict=True):
        p["full"] = f
        p["gap"] = None if f["lambda_c"] is None else f["lambda_c"] - p["reduced"]
        p["gap_area_f4"] = (None if f["lambda_c"] is None
                            else f["lambda_c"] - p["reduced_area_f4"])
    return {"angles": an, "lambda_c": pts,
            "settings": {k: (list(v) if isinstance(v, tuple) else v) for k, v in st.items()},
            "seconds": time.perf_counter() - t0}


def short_study_markdown(result, stored=None) -> str:
    """The short study as Markdown; ``stored`` (data/full_summary.json, optional) is quoted
    beside it, labelled as stored with the command that remakes it."""
    an = result["angles"]
    lines = ["# Full equations in this run (short study) beside the reduced model", "",
             f"TT inclination at λ = 1, Ca = 10, p = {an['degree']} (full: f2 axes; the theory "
             "says full − reduced = O(Δ^1.5)):", "",
             "| Δ | full (f2 axes) | reduced | full − reduced | tail |", "|---|---|---|---|---|"]
    for c in an["convergence"]:
        for r in c["rows"]:
            lines.append(f"| {r['delta']:g} | {_fmt(r['full_f2'], '.7f')} | "
                         f"{_fmt(r['reduced'], '.7f')} | {_fmt(r['diff_f2'], '.2e')} | "
                         f"{_fmt(r['tail'], '.1e')} |")
        lines += ["", f"Fitted exponent of |full − reduced| in Δ: "
                      f"{_fmt(c['exponent_f2'], '.3f')} (f2 axes), "
                      f"{_fmt(c['exponent_volume'], '.3f')} (volume axis); theory 1.5 "
                      f"(p = {an['degree']} is below the resolved degree: the stored study "
                      "uses p = 8).", ""]
    lines += [f"λ_c at one κ̄ near each limit (p = {result['settings']['lc_degree']}, TT block; "
              "not extrapolated). \"f4 area\": the reduced model with the f4 part of the "
              "excess area in its constraint (`ReducedModel(area_f4=True)`, docs/FINDINGS.md "
              "§3.3):", "",
              "| limit | Δ | κ̄ | full λ_c | ± (location) | kind | reduced, same κ̄ | "
              "full − reduced | reduced, f4 area | full − that | task s |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for p in result["lambda_c"]:
        f = p["full"]
        r4 = p.get("reduced_area_f4")
        r4s = _fmt(r4, ".4f")
        if f["lambda_c"] is None:
            lines.append(f"| {p['limit']} | {p['delta']:g} | {p['kappa_bar']:g} | failed: "
                         f"{f['failure']} | | | {p['reduced']:.4f} | | {r4s} | | "
                         f"{f['seconds']:.0f} |")
            continue
        g4 = p.get("gap_area_f4")
        lines.append(f"| {p['limit']} | {p['delta']:g} | {p['kappa_bar']:g} | "
                     f"{f['lambda_c']:.4f} | {f['error_estimate']:.1e} | {f['kind']} | "
                     f"{p['reduced']:.4f} | {p['gap']:+.4f} | {r4s} | "
                     f"{'—' if g4 is None else format(g4, '+.4f')} | {f['seconds']:.0f} |")
    for limit in ("ca0", "cainf"):
        ok = [p for p in result["lambda_c"] if p["limit"] == limit and p.get("gap") is not None
              and p.get("gap_area_f4") is not None]
        if ok:
            a = max(abs(p["gap"]) for p in ok)
            b = max(abs(p["gap_area_f4"]) for p in ok)
            lines += ["", f"{limit}: largest |full − reduced| {a:.3f}; with the f4 area in the "
                          f"reduced model's constraint {b:.3f} (this run, p = "
                          f"{result['settings']['lc_degree']})."]
    if stored:
        lines += ["", f"Stored full study (not recomputed here; `{stored['command']}` from the "
                      "stored studies, each with its own command in data/):", ""]
        for key in ("lambda_c0", "lambda_cinf"):
            v = stored.get("verdict", {}).get(key)
            if v:
                lines.append(f"- stored: {v}")
    lines.append("")
    return "\n".join(lines)


def run_study(out, sweeper=None, settings=None, progress_log=None) -> dict:
    """Both parts ((a) angles, (b) λ_c) with ``settings`` (default :data:`QUICK_STUDY`);
    writes ``full_study.md``, ``full_study.json``, ``full_lambda_c.png`` and
    ``full_tt_angle.png`` under ``out`` (when given) and returns the result."""
    import json
    import os

    from validation.engine.output import to_jsonable

    st = dict(QUICK_STUDY if settings is None else settings)
    say = progress_log or (lambda msg: None)
    t0 = time.perf_counter()
    an = lc = None
    if st["angle_deltas"] or st["curve_deltas"]:
        say("full equations: TT inclination against the reduced model and LOT")
        an = angle_study(sweeper, deltas=st["angle_deltas"], lams=st["angle_lams"],
                         cas=st["angle_cas"], degree=st["angle_degree"],
                         curve_deltas=st["curve_deltas"], curve_cas=st["curve_cas"],
                         curve_n=st["curve_n"], curve_degree=st.get("curve_degree"))
    if st["lc_deltas"]:
        say(f"full equations: lambda_c0 and lambda_cinf at Delta = {list(st['lc_deltas'])}, "
            f"p = {list(st['degrees'])}")
        lc = lambda_c_study(sweeper, deltas=st["lc_deltas"], degrees=st["degrees"],
                            classes=st["lc_classes"])
    result = {"settings": {k: (list(v) if isinstance(v, tuple) else v) for k, v in st.items()},
              "angles": an, "lambda_c": lc, "seconds": time.perf_counter() - t0}
    if out:
        os.makedirs(out, exist_ok=True)
        with open(os.path.join(out, "full_study.md"), "w") as fh:
            fh.write(study_markdown(result))
        with open(os.path.join(out, "full_study.json"), "w") as fh:
            json.dump(to_jsonable(result), fh, indent=1)
        if lc is not None:
            plot_lambda_c_full(os.path.join(out, "full_lambda_c.png"), lc)
        if an is not None:
            plot_angles(os.path.join(out, "full_tt_angle.png"), an)
    return result
