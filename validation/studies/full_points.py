"""The full equations' one-point tasks: a TT state, a λ_c at one κ̄, a branch followed in λ.

Every independent solve is a module-level function of plain data returning plain data
(:func:`full_tt_angle`, :func:`full_lambda_c_kappa`, :func:`full_branch_scan`), so that
:class:`validation.engine.sweep.Sweeper` runs them unchanged on a local cluster, a remote one
or serially, and stores them (docs/sweeps.md); :mod:`validation.tasks` lists them. A limit
Ca → 0 or Ca → ∞ is several tasks, one per κ̄, combined by
:func:`validation.studies.fits.extrapolate_limit`.

Conventions. κ = 1/Ca in :mod:`bim`; κ̄ = ε/Ca in the reduced model. The full inclination is
the long axis of the volume's second moments (:func:`bim.diagnostics.inclination`); the full
shape's own f2 axis (:func:`validation.studies.shape.f2_inclination`) is reported too.
"""

from __future__ import annotations

import math
import time

import numpy as np

from reduced.units import eps_from_delta, kappa_from_ca, kappa_from_kappa_bar
from validation.studies.shape import check_delta, check_resolved, f2_inclination, shape_tail

__all__ = ["BRANCH_SCAN_MIN_STEP", "BRANCH_SCAN_SHORT_STEP", "full_tt_angle",
           "full_lambda_c_kappa", "full_branch_scan", "full_critical_rotation"]

#: smallest λ step (relative) of :func:`full_branch_scan` before the branch is declared ended
BRANCH_SCAN_MIN_STEP = 1e-3

#: relative λ step below which :func:`full_branch_scan` predicts by the last state alone
BRANCH_SCAN_SHORT_STEP = 1e-2


def _kappa(ca):
    ca = float(ca)
    if not ca > 0 or math.isinf(ca):
        raise ValueError(f"a finite capillary number > 0 is needed here, got {ca!r}")
    return kappa_from_ca(ca)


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

    delta = check_delta(delta)
    t0 = time.perf_counter()
    tt = bim.tank_treading(delta, float(lam), _kappa(ca), int(degree))
    tail = check_resolved(tt.surface, degree) if check else shape_tail(tt.surface)
    return {"delta": delta, "lam": float(lam), "ca": float(ca), "degree": int(degree),
            "inclination": float(tt.inclination), "f2_inclination": f2_inclination(tt.surface),
            "tension_mean": float(tt.tension_mean), "residual": float(tt.residual),
            "tail": tail, "seconds": time.perf_counter() - t0}


def full_lambda_c_kappa(delta, kappa_bar, degree=8, lam_start=1.0, classes=None,
                        rtol=1e-4, check=True, record_failure=False,
                        coarse_degree=None) -> dict:
    """The full equations' λ_c at (Δ, κ̄ = εκ), degree p (:func:`bim.critical_lambda`).

    Parameters
    ----------
    delta, kappa_bar : excess area and reduced bending rigidity (κ = κ̄/ε = 1/Ca)
    degree : SH degree p of the location (the bracket runs at min(p, coarse_degree))
    lam_start : λ where the branch is entered (must be stable there)
    classes : symmetry classes monitored (None: all four,
        :func:`bim.linearisation.symmetry_classes`)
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

    delta = check_delta(delta)
    eps = eps_from_delta(delta)
    t0 = time.perf_counter()
    inputs = {"delta": delta, "kappa_bar": float(kappa_bar), "degree": int(degree),
              "lam_start": float(lam_start),
              "classes": None if classes is None else [int(c) for c in classes]}
    extra = {}
    if coarse_degree is not None:  # only then in the inputs: the stored keys stay as they were
        inputs["coarse_degree"] = extra["coarse_degree"] = int(coarse_degree)
    try:
        cr = bim.critical_lambda(delta, kappa_from_kappa_bar(kappa_bar, eps), int(degree),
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

    delta = check_delta(delta)
    eps = eps_from_delta(delta)
    kb = float(kappa_bar)
    if not kb > 0:
        raise ValueError(f"kappa_bar must be > 0, got {kappa_bar!r}")
    lams = [float(x) for x in lams]
    if len(lams) < 2 or any(b <= a for a, b in zip(lams, lams[1:], strict=False)):
        raise ValueError("lams must be at least two ascending values")
    t0 = time.perf_counter()
    kappa, p = kappa_from_kappa_bar(kb, eps), int(degree)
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


def full_critical_rotation(delta, ca, lam=1.0, degree=8, check_degree=None) -> dict:
    """The full equations' critical ω0/s0 at (Δ, Ca, λ) (:func:`bim.critical_rotation`; s0 = 1,
    κ = 1/Ca with Ca built on s0), and, with ``check_degree``, the same at that degree: the
    degree error is their difference.

    Returns
    -------
    dict
        ``omega_ratio``, ``kind``, ``error_estimate`` (location, plus the degree error where
        checked), ``location_error``, ``degree_error``, ``lambda_tilde``, ``bracket``,
        ``eigenvalue`` ([re, im]), ``tail`` (the shape tail of the state below the border),
        ``check`` (the check degree's ``omega_ratio``), the inputs and ``seconds``.
    """
    import bim

    delta = check_delta(delta)
    t0 = time.perf_counter()
    cr = bim.critical_rotation(delta, _kappa(ca), int(degree), lam=float(lam))
    loc = float(cr.error_estimate)
    check = derr = None
    if check_degree is not None and int(check_degree) != int(degree):
        cc = bim.critical_rotation(delta, _kappa(ca), int(check_degree), lam=float(lam))
        check, derr = float(cc.omega_ratio), abs(float(cr.omega_ratio) - float(cc.omega_ratio))
    return {"delta": delta, "ca": float(ca), "lam": float(lam), "degree": int(degree),
            "check_degree": None if check_degree is None else int(check_degree),
            "omega_ratio": float(cr.omega_ratio), "kind": cr.kind,
            "error_estimate": loc + (derr or 0.0), "location_error": loc,
            "degree_error": derr, "check": check, "lambda_tilde": float(cr.lambda_tilde),
            "bracket": [float(b) for b in cr.bracket],
            "eigenvalue": [float(np.real(cr.eigenvalue)), float(np.imag(cr.eigenvalue))],
            "tail": shape_tail(cr.state.surface), "seconds": time.perf_counter() - t0}
