"""The task catalogue: every sweep task of the project, and the sweeps built from them.

A *task* is a module-level function of plain-data inputs that returns plain data
(:class:`validation.engine.sweep.Sweeper` runs it locally, on a cluster or serially, and stores
its result). Its result is keyed by the sources it can run, which the engine derives from the
imports (:mod:`validation.engine.deps`): no task names its dependencies by hand. A task that
reads a data file declares it (``fn.sweep_data``: :func:`lambda_c_point` with
``coeffs="corrected"`` reads :data:`validation.bridge.reference.REFERENCE_FILE`).

:data:`TASKS` lists every task by name. Those of the studies are defined in their subject
modules and registered here; the front's own (:func:`coefficient_comparison`,
:func:`convergence_point`, :func:`bench_task`) are defined here:

- reduced model (:mod:`validation.studies.reduced_points`): ``lambda_c_point`` (one λ_c at
  (Δ, Ca), for the tables), ``phase_border``, ``phase_point`` (the phase diagram),
  ``reduced_tt_angle``, ``reduced_branch_scan``;
- full equations (:mod:`validation.studies.full_points`): ``full_tt_angle``,
  ``full_lambda_c_kappa`` (λ_c at one κ̄), ``full_branch_scan``, ``full_critical_rotation``
  (the critical ω0/s0 of a planar flow);
- motion above the TT border (:mod:`validation.studies.motion`): ``reduced_start``,
  ``full_evolution_point``, ``full_motion_point`` (:func:`bim.motion` at one point); Fig. 1
  (:mod:`validation.studies.fig1`): ``block_check``; the VB/TB border
  (:mod:`validation.studies.phase_diagram`): ``vbtb_border_point``;
- term by term (:mod:`validation.studies.termwise`): ``hybrid_lambda_c``,
  ``hybrid_fold_lambda``, ``constraint_lambda_c``;
- coefficient bridge: :func:`coefficient_comparison` (every coefficient extracted from the full
  solver at one λ), :func:`convergence_point` (one λ's ε-convergence study);
  :func:`bench_task` (the work-precision benchmark: one task, as timings of tasks that share
  the cores are not benchmarks).

The sweeps (:func:`sweep_tables`, :func:`sweep_phase_diagram`, :func:`sweep_coefficients`,
:func:`sweep_convergence`) return exactly what the serial functions of ``reduced`` and
``validation`` return (the tests check it bitwise). A new task is a function of plain data in
its subject module, added to :data:`TASKS`, and mapped with ``Sweeper.map``.
"""

from __future__ import annotations

import numpy as np

from validation.bridge.reference import REFERENCE_FILE
from validation.studies.fig1 import block_check
from validation.studies.full_points import (
    full_branch_scan,
    full_critical_rotation,
    full_lambda_c_kappa,
    full_tt_angle,
)
from validation.studies.motion import full_evolution_point, full_motion_point, reduced_start
from validation.studies.phase_diagram import vbtb_border_point
from validation.studies.reduced_points import (
    COEFFICIENT_SETS,
    lambda_c_point,
    phase_border,
    phase_point,
    reduced_branch_scan,
    reduced_tt_angle,
)
from validation.studies.termwise import constraint_lambda_c, hybrid_fold_lambda, hybrid_lambda_c

__all__ = ["TASKS", "lambda_c_point", "phase_border", "phase_point", "reduced_tt_angle",
           "reduced_branch_scan", "full_tt_angle", "full_lambda_c_kappa", "full_branch_scan",
           "full_critical_rotation", "reduced_start", "full_evolution_point",
           "full_motion_point",
           "vbtb_border_point", "block_check", "hybrid_lambda_c",
           "hybrid_fold_lambda", "constraint_lambda_c", "coefficient_comparison",
           "convergence_point", "bench_task", "sweep_tables", "sweep_phase_diagram",
           "sweep_coefficients", "sweep_convergence", "PHASE_DIAGRAM_DEFAULTS",
           "COEFFICIENT_SETS"]


#: the phase diagram's defaults (those of :func:`reduced.figures.phase_diagram`).
PHASE_DIAGRAM_DEFAULTS = {"ca_range": (0.1, 100.0), "lam_range": (0.5, 20.0),
                          "t_transient": 300.0, "t_window": 150.0}


def coefficient_comparison(lam, degree=10, n_states=4, n_flows=2, radius=0.1, n_points=16,
                           max_order=2, seed=0, flag_tol=1e-6):
    """Every appendix coefficient extracted from the full solver at ``lam``, against the paper.

    Returns
    -------
    dict
        ``lam``, ``degree``, ``radius``, ``n_points``, ``n_states``, ``max_order``,
        ``taylor_error``, ``flag_rel_tol``, ``coefficients``
        (:func:`validation.bridge.extraction.compare`), ``residual`` (``"part/eq/orderN"`` ->
        relative residual) and ``condition`` (the fit matrices' condition numbers, same keys).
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


def convergence_point(lam, degree=16, n_states=2, seed=0):
    """One λ's ε-convergence study (:func:`validation.bridge.convergence.convergence_study`)."""
    from validation.bridge.convergence import convergence_study

    return convergence_study(lam=lam, degree=degree, n_states=n_states, seed=seed)


def bench_task(degrees=(8, 12, 16, 24, 32)):
    """The work-precision benchmark (:func:`validation.bench.run_bench`) as one task."""
    from validation.bench import run_bench

    return run_bench(degrees=tuple(int(p) for p in degrees), progress=False)


#: every sweep task, by name (its store key uses ``fn.__module__`` and ``fn.__qualname__``)
TASKS = {fn.__name__: fn for fn in (
    lambda_c_point, phase_border, phase_point, reduced_tt_angle, reduced_branch_scan,
    full_tt_angle, full_lambda_c_kappa, full_branch_scan, full_critical_rotation, reduced_start,
    full_evolution_point,
    full_motion_point, vbtb_border_point, block_check, hybrid_lambda_c, hybrid_fold_lambda,
    constraint_lambda_c, coefficient_comparison, convergence_point, bench_task)}


# ---------------------------------------------------------------------- studies


def _lambda_c_map(sweeper, coeffs, desc, area_f4=False):
    # the area_f4 input only where set: the paper's model keeps the task keys it always had
    extra = {"area_f4": True} if area_f4 else {}

    def run(points):
        return sweeper.map(lambda_c_point, [{"delta": d, "ca": ca, "omega_in_f4": o4,
                                             "coeffs": coeffs, **extra}
                                            for d, ca, o4 in points], desc=desc)

    return run


def sweep_tables(sweeper, omega_in_f4=True, corrected=True, area_f4=False, **kw) -> dict:
    """:func:`reduced.tables.tables` with every λ_c point a task of ``sweeper``.

    With ``corrected`` (and a stored reference) the ``"corrected"`` rows are added as
    :func:`validation.bridge.reference.add_corrected_tables` adds them; ``kw`` goes to ``tables``.
    """
    from reduced import tables as rt
    from validation.bridge.reference import add_corrected_tables

    result = rt.tables(progress=False, omega_in_f4=omega_in_f4, area_f4=area_f4,
                       lambda_c_map=_lambda_c_map(sweeper, "paper", "lambda_c", area_f4),
                       **kw)
    if corrected and REFERENCE_FILE.exists():
        add_corrected_tables(result, progress=False, omega_in_f4=omega_in_f4, area_f4=area_f4,
                             lambda_c_map=_lambda_c_map(sweeper, "corrected",
                                                        "lambda_c corrected", area_f4))
    return result


def sweep_phase_diagram(sweeper, delta=0.43, n_ca=40, n_lam=40, ca_values=None,
                        lam_values=None, area_f4=False, **kw) -> dict:
    """:func:`reduced.figures.phase_diagram` as two sweeps, with the same result.

    First one task per Ca and constraint (the TT borders, :func:`phase_border`), then one task
    per (Ca, λ) point above the border (:func:`phase_point`); the points below it are TT. The
    model is the paper's, or with ``area_f4`` the one with the f4 part of the excess area in its
    constraint; ``tt_border_other`` is the other constraint's border. The ``area_f4`` input goes
    to a task only where set, so the paper's model keeps its task keys.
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
    a4 = {"area_f4": True} if area_f4 else {}
    other = {} if area_f4 else {"area_f4": True}
    borders = sweeper.map(phase_border, [{"delta": delta, "ca": c, **a4} for c in ca] +
                          [{"delta": delta, "ca": c, **other} for c in ca],
                          desc=f"TT borders delta={delta}")
    borders, borders_other = borders[:len(ca)], borders[len(ca):]
    kinds = [["TT"] * len(ca) for _ in lam]
    above = [(i, j) for j, b in enumerate(borders) for i, v in enumerate(lam)
             if b["lambda_c"] is None or not v < b["lambda_c"]]
    found = sweeper.map(phase_point, [{"delta": delta, "ca": ca[j], "lam": lam[i],
                                       "t_transient": opts["t_transient"],
                                       "t_window": opts["t_window"], **a4}
                                      for i, j in above],
                        desc=f"phase diagram delta={delta}")
    for (i, j), kind in zip(above, found, strict=True):
        kinds[i][j] = kind
    return {"delta": delta, "ca": ca, "lam": lam, "kind": kinds, "tt_border": borders,
            "area_f4": bool(area_f4), "tt_border_other": borders_other}


def sweep_coefficients(sweeper, lams, **kw) -> list:
    """:func:`coefficient_comparison` at every λ of ``lams`` (one task each)."""
    return sweeper.map(coefficient_comparison, [dict(kw, lam=float(lam)) for lam in lams],
                       desc="coefficients")


def sweep_convergence(sweeper, lams, **kw) -> list:
    """:func:`convergence_point` at every λ of ``lams`` (one task each)."""
    return sweeper.map(convergence_point, [dict(kw, lam=float(lam)) for lam in lams],
                       desc="convergence")
