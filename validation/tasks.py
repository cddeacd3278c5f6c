"""The project's sweepable tasks and the studies built from them (see :mod:`validation.engine.sweep`).

Each task is a module-level function of plain-data inputs that returns plain data; its
``sweep_deps`` names the sources its result depends on (they key the result store):

- :func:`lambda_c_point`: one reduced-model λ_c at (Δ, Ca), for the tables;
- :func:`phase_border`, :func:`phase_point`: the TT border at one Ca, and the motion at one
  (Ca, λ) point above it, for the reduced phase diagram;
- :func:`coefficient_comparison`: every coefficient extracted from the full solver at one λ;
- :func:`convergence_point`: one λ's ε-convergence study (as
  :func:`validation.bridge.convergence.convergence_study`);
- :func:`bench_task`: the full solver's work-precision benchmark (one task: timings of tasks that
  share the cores are not benchmarks).

The studies (:func:`sweep_tables`, :func:`sweep_phase_diagram`, :func:`sweep_coefficients`,
:func:`sweep_convergence`) return exactly what the serial functions of ``reduced`` and
``validation`` return (the tests check it bitwise). A future full-equation sweep (``full-tables``)
adds one task function here, e.g. ``full_lambda_c_point(delta, ca, degree)``, and maps it with
``Sweeper.map``.
"""

from __future__ import annotations

import math

import numpy as np

from validation.bridge.reference import REFERENCE_FILE

__all__ = ["lambda_c_point", "phase_border", "phase_point", "coefficient_comparison",
           "convergence_point", "bench_task", "sweep_tables", "sweep_phase_diagram",
           "sweep_coefficients", "sweep_convergence", "PHASE_DIAGRAM_DEFAULTS", "COEFFICIENT_SETS"]

#: the coefficient sets a reduced-model task can name: the appendix's, or the one rebuilt from
#: the integer numerators recovered from the full solver (data/coefficients_reference.json).
COEFFICIENT_SETS = ("paper", "corrected")
_REDUCED_DEPS = ("reduced", "validation.tasks")
_CORRECTED_DEPS = _REDUCED_DEPS + ("validation.bridge.reference", "validation.bridge.rational",
                                   str(REFERENCE_FILE))
_FULL_DEPS = ("bim", "reduced", "validation")
_corrected_cache = {}


def _coeffs(name):
    """``None`` (the appendix's set) or the corrected ``lam -> CoefficientSet``."""
    if name == "paper":
        return None
    if name == "corrected":
        if "make" not in _corrected_cache:
            from validation.bridge.reference import corrected_coefficients, load_reference

            _corrected_cache["make"] = corrected_coefficients(load_reference())
        return _corrected_cache["make"]
    raise ValueError(f"unknown coefficient set {name!r}; expected one of {COEFFICIENT_SETS}")


def lambda_c_point(delta, ca, omega_in_f4=True, coeffs="paper"):
    """The reduced model's ``(lambda_c, kind)`` at excess area ``delta`` and capillary ``ca``.

    ``ca`` may be ``0.0`` or ``inf`` (the limits); ``coeffs`` names the coefficient set
    (:data:`COEFFICIENT_SETS`).
    """
    from reduced.stability import lambda_c_ca

    r = lambda_c_ca(float(delta), float(ca), coeffs=_coeffs(coeffs),
                    omega_in_f4=bool(omega_in_f4))
    return float(r.lambda_c), r.kind


lambda_c_point.sweep_deps = lambda inputs: (_CORRECTED_DEPS if inputs.get("coeffs") == "corrected"
                                            else _REDUCED_DEPS)


#: the phase diagram's defaults (those of :func:`reduced.figures.phase_diagram`).
PHASE_DIAGRAM_DEFAULTS = {"ca_range": (0.1, 100.0), "lam_range": (0.5, 20.0),
                          "t_transient": 300.0, "t_window": 150.0}


def phase_border(delta, ca):
    """The TT border of the phase diagram at one Ca: ``{"ca", "lambda_c", "kind"}``.

    As in :func:`reduced.figures.phase_diagram`: λ_c by continuation at κ̄ = ε/Ca, or
    ``lambda_c = None`` and ``kind = "none (...)"`` when there is no TT branch to continue.
    """
    from reduced.stability import lambda_c_at_kappa

    try:
        lc = lambda_c_at_kappa(delta, math.sqrt(delta) / ca)
        border, kind = lc.lambda_c, lc.kind
    except RuntimeError as exc:  # no TT branch to continue: classify every point
        border, kind = -math.inf, f"none ({exc})"
    return {"ca": float(ca), "lambda_c": border if math.isfinite(border) else None,
            "kind": kind}


def phase_point(delta, ca, lam, t_transient=300.0, t_window=150.0):
    """The motion (:func:`reduced.dynamics.classify`) at one (Ca, λ) above the TT border."""
    from reduced.coefficients import CoefficientSet
    from reduced.dynamics import classify
    from reduced.model import ReducedModel

    m = ReducedModel(delta, coeffs=CoefficientSet.paper(float(lam)), ca=float(ca))
    return classify(m, t_transient=t_transient, t_window=t_window)["kind"]


phase_border.sweep_deps = phase_point.sweep_deps = _REDUCED_DEPS


def coefficient_comparison(lam, degree=10, n_states=4, n_flows=2, radius=0.1, n_points=16,
                           max_order=2, seed=0, flag_tol=1e-6):
    """Every appendix coefficient extracted from the full solver at ``lam``, against the paper.

    Returns
    -------
    dict
        ``lam``, ``degree``, ``radius``, ``n_points``, ``n_states``, ``max_order``,
        ``taylor_error``, ``flag_rel_tol``, ``coefficients`` (:func:`validation.bridge.extraction.compare`)
        ``residual`` (``"part/eq/orderN"`` -> relative residual) and ``condition`` (the fit
        matrices' condition numbers, same keys).
    """
    from reduced.coefficients import CoefficientSet
    from validation.bridge.extraction import bim_sampler, compare, extract

    res = extract(bim_sampler(lam, degree), n_states=n_states, n_flows=n_flows, radius=radius,
                  n_points=n_points, max_order=max_order, seed=seed)
    return {"lam": lam, "degree": degree, "radius": radius, "n_points": n_points,
            "n_states": n_states, "max_order": max_order, "taylor_error": res.taylor_error,
            "flag_rel_tol": flag_tol,
            "coefficients": compare(res, CoefficientSet.paper(lam), flag_tol),
            "residual": {f"{p}/{e}/order{o}": r for (p, e, o), r in res.residual.items()},
            "condition": {f"{p}/{e}/order{o}": c for (p, e, o), c in res.condition.items()}}


coefficient_comparison.sweep_deps = _FULL_DEPS


def convergence_point(lam, degree=16, n_states=2, seed=0):
    """One λ's ε-convergence study (:func:`validation.bridge.convergence.convergence_study`)."""
    from validation.bridge.convergence import convergence_study

    return convergence_study(lam=lam, degree=degree, n_states=n_states, seed=seed)


convergence_point.sweep_deps = _FULL_DEPS


def bench_task(degrees=(8, 12, 16, 24, 32)):
    """The work-precision benchmark (:func:`validation.bench.run_bench`) as one task."""
    from validation.bench import run_bench

    return run_bench(degrees=tuple(int(p) for p in degrees), progress=False)


bench_task.sweep_deps = _FULL_DEPS


# ---------------------------------------------------------------------- studies


def _lambda_c_map(sweeper, coeffs, desc):
    def run(points):
        return sweeper.map(lambda_c_point, [{"delta": d, "ca": ca, "omega_in_f4": o4,
                                             "coeffs": coeffs} for d, ca, o4 in points],
                           desc=desc)

    return run


def sweep_tables(sweeper, omega_in_f4=True, corrected=True, **kw) -> dict:
    """:func:`reduced.tables.tables` with every λ_c point a task of ``sweeper``.

    With ``corrected`` (and a stored reference) the ``"corrected"`` rows are added as
    :func:`validation.bridge.reference.add_corrected_tables` adds them; ``kw`` goes to ``tables``.
    """
    from reduced import tables as rt
    from validation.bridge.reference import add_corrected_tables

    result = rt.tables(progress=False, omega_in_f4=omega_in_f4,
                       lambda_c_map=_lambda_c_map(sweeper, "paper", "lambda_c"), **kw)
    if corrected and REFERENCE_FILE.exists():
        add_corrected_tables(result, progress=False, omega_in_f4=omega_in_f4,
                             lambda_c_map=_lambda_c_map(sweeper, "corrected",
                                                        "lambda_c corrected"))
    return result


def sweep_phase_diagram(sweeper, delta=0.43, n_ca=40, n_lam=40, ca_values=None,
                        lam_values=None, **kw) -> dict:
    """:func:`reduced.figures.phase_diagram` as two sweeps, with the same result.

    First one task per Ca (the TT border, :func:`phase_border`), then one task per (Ca, λ)
    point above it (:func:`phase_point`); the points below the border are TT.
    """
    from reduced.model import check_delta

    opts = dict(PHASE_DIAGRAM_DEFAULTS, **kw)
    delta = check_delta(delta)
    if ca_values is None:
        ca_values = np.geomspace(opts["ca_range"][0], opts["ca_range"][1], int(n_ca))
    if lam_values is None:
        lam_values = np.linspace(opts["lam_range"][0], opts["lam_range"][1], int(n_lam))
    ca = [float(c) for c in ca_values]
    lam = [float(v) for v in lam_values]
    if not ca or not lam or min(ca) <= 0:
        raise ValueError("need at least one Ca > 0 and one lambda")
    borders = sweeper.map(phase_border, [{"delta": delta, "ca": c} for c in ca],
                          desc=f"TT border delta={delta}")
    kinds = [["TT"] * len(ca) for _ in lam]
    above = [(i, j) for j, b in enumerate(borders) for i, v in enumerate(lam)
             if b["lambda_c"] is None or not v < b["lambda_c"]]
    found = sweeper.map(phase_point, [{"delta": delta, "ca": ca[j], "lam": lam[i],
                                       "t_transient": opts["t_transient"],
                                       "t_window": opts["t_window"]} for i, j in above],
                        desc=f"phase diagram delta={delta}")
    for (i, j), kind in zip(above, found, strict=True):
        kinds[i][j] = kind
    return {"delta": delta, "ca": ca, "lam": lam, "kind": kinds, "tt_border": borders}


def sweep_coefficients(sweeper, lams, **kw) -> list:
    """:func:`coefficient_comparison` at every λ of ``lams`` (one task each)."""
    return sweeper.map(coefficient_comparison, [dict(kw, lam=float(lam)) for lam in lams],
                       desc="coefficients")


def sweep_convergence(sweeper, lams, **kw) -> list:
    """:func:`convergence_point` at every λ of ``lams`` (one task each)."""
    return sweeper.map(convergence_point, [dict(kw, lam=float(lam)) for lam in lams],
                       desc="convergence")
