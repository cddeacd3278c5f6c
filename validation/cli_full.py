"""The full-equation subcommands of the command line (:mod:`validation.cli` registers them):
``full-lambda-c``, ``full-tables``, ``tt-angle``, ``full-motion``, ``full-phase-diagram``,
``full-critical-rotation``, ``full-fig3``, ``full-diagrams``.

Each runs the full equations and, beside them, the reduced model (``--area-f4``: with the f4
part of the excess area in its constraint); the keys of their ``--json`` objects are those of
docs/interface.md.
"""

from __future__ import annotations

import math
import os
import time

from validation._cli_support import (
    NoSolutionError,
    UsageError,
    _check_delta,
    _emit,
    _finite_float,
    _full_error,
    _int_at_least,
    _log,
    _nonneg_float,
    _out_dir,
    _positive_float,
    _sweep_info,
    _sweeper,
    _write_table,
    parse_capillary,
)

__all__ = ["FULL_COMMANDS", "FULL_SWEEP_COMMANDS", "add_full_parsers"]

#: the subcommands of this module
FULL_COMMANDS = ("full-lambda-c", "full-tables", "tt-angle", "full-motion",
                 "full-phase-diagram", "full-critical-rotation", "full-fig3", "full-diagrams")
#: those that run through validation.engine.sweep (and take its options)
FULL_SWEEP_COMMANDS = ("full-lambda-c", "full-tables", "full-motion", "full-phase-diagram",
                       "full-critical-rotation", "full-fig3", "full-diagrams")


def _study_settings(base, args, keys, sequences=()):
    """A study's settings: ``base`` with each of ``keys`` the command line gave (those in
    ``sequences`` as tuples)."""
    st = dict(base)
    for key in keys:
        v = getattr(args, key)
        if v is not None:
            st[key] = tuple(v) if key in sequences else v
    return st


def _write_study(args, result, name, md, plot):
    """``name``.(md, json, png) under the output folder (none with --no-files), then the
    result on stdout."""
    out = _out_dir(args)
    if out:
        _write_table(out, name, md, result)
        plot(os.path.join(out, f"{name}.png"), result)
        _log(f"wrote {out}/{name}.(md, json, png)")
    _emit(result, args.json, md)


def cmd_full_lambda_c(args):
    from validation.studies.full import full_lambda_c
    from validation.studies.shape import preflight

    t0 = time.perf_counter()
    try:
        preflight(args.delta, args.ca, args.degree)
    except ValueError as exc:
        raise _full_error(exc) from exc
    with _sweeper(args) as sw:
        result = full_lambda_c(args.delta, args.ca, degree=args.degree, sweeper=sw,
                               area_f4=args.area_f4)
    result["seconds"] = time.perf_counter() - t0
    result["sweep"] = _sweep_info(sw)
    red = result["reduced"]
    summary = (f"full: lambda_c = {result['lambda_c']:.6g} +- {result['error_estimate']:.1e} "
               f"({result['kind']}, p = {result['degree']}); reduced: {red['lambda_c']:.6g} "
               f"({red['kind']})")
    out = _out_dir(args)
    if out:
        name = f"full_lambda_c_delta{args.delta:g}_ca{args.ca:g}"
        _write_table(out, name,
                     "| Delta | Ca | p | full lambda_c | error | kind | reduced lambda_c | kind |\n"
                     "|---|---|---|---|---|---|---|---|\n"
                     f"| {args.delta:g} | {args.ca:g} | {args.degree} | "
                     f"{result['lambda_c']:.6g} | {result['error_estimate']:.1e} | "
                     f"{result['kind']} | {red['lambda_c']:.6g} | {red['kind']} |\n", result)
    _emit(result, args.json, summary)
    return 0



def cmd_full_tables(args):
    from validation.studies.full import (
        FULL_STUDY,
        QUICK_STUDY,
        lambda_c_study,
        plot_lambda_c_full,
        study_markdown,
    )

    t0 = time.perf_counter()
    st = QUICK_STUDY if args.quick else FULL_STUDY
    deltas = tuple(args.deltas) if args.deltas else st["lc_deltas"]
    if len(deltas) < 3:
        raise UsageError("--deltas: the fit s/eps + o + c*eps needs at least three excess areas")
    degrees = ((args.degree,) if args.quick else (args.degree - 2, args.degree)) \
        if args.degree else st["degrees"]
    try:

        for d in deltas:
            _check_delta(d)
    except ValueError as exc:
        raise _full_error(exc) from exc
    with _sweeper(args) as sw:
        lc = lambda_c_study(sw, deltas=deltas, degrees=degrees, classes=st["lc_classes"],
                            area_f4=args.area_f4)
    result = {"lambda_c0": lc["lambda_c0"], "lambda_cinf": lc["lambda_cinf"],
              "settings": lc["settings"], "failures": lc["failures"],
              "seconds": time.perf_counter() - t0, "sweep": _sweep_info(sw)}
    md = study_markdown({"lambda_c": lc})
    out = _out_dir(args)
    if out:
        _write_table(out, "full_tables", md, result)
        plot_lambda_c_full(os.path.join(out, "full_lambda_c.png"), lc)
        _log(f"wrote {out}/full_tables.md, {out}/full_tables.json, {out}/full_lambda_c.png")
    _emit(result, args.json, md)
    return 0



def cmd_tt_angle(args):
    from validation.studies.full_points import full_tt_angle
    from validation.studies.reduced_points import reduced_tt_angle

    if not (0 < args.ca < math.inf):
        raise UsageError(f"--ca: the TT angle needs a finite capillary number > 0, got {args.ca}")
    t0 = time.perf_counter()
    import bim

    try:
        full = full_tt_angle(args.delta, args.lam, args.ca, degree=args.degree)
    except ValueError as exc:
        raise _full_error(exc) from exc
    except bim.NoSteadyState as exc:
        raise NoSolutionError(
            f"the full equations have no steady TT state at Delta = {args.delta:g}, lambda = "
            f"{args.lam:g}, Ca = {args.ca:g}, p = {args.degree} (the solver, on its way there: "
            f"{exc})") from exc
    red = reduced_tt_angle(args.delta, args.lam, args.ca, area_f4=args.area_f4)
    result = {"full": full["inclination"], "reduced": red["reduced"], "lot": red["lot"],
              "full_f2": full["f2_inclination"], "degree": args.degree,
              "details": {"full": full, "reduced": red}, "seconds": time.perf_counter() - t0}

    def deg(v):
        return "none" if v is None else f"{math.degrees(v):.5f} deg"

    summary = (f"TT inclination at Delta = {args.delta:g}, lambda = {args.lam:g}, Ca = "
               f"{args.ca:g}: full {deg(result['full'])} (p = {args.degree}), reduced "
               f"{deg(result['reduced'])}, LOT {deg(result['lot'])}")
    out = _out_dir(args)
    if out:
        name = f"tt_angle_delta{args.delta:g}_lam{args.lam:g}_ca{args.ca:g}"
        _write_table(out, name,
                     "| Delta | lambda | Ca | p | full (rad) | reduced (rad) | LOT (rad) |\n"
                     "|---|---|---|---|---|---|---|\n"
                     f"| {args.delta:g} | {args.lam:g} | {args.ca:g} | {args.degree} | "
                     f"{result['full']:.7f} | {result['reduced']} | {result['lot']} |\n", result)
    _emit(result, args.json, summary)
    return 0


def _motion_line(name, r):
    per = "-" if r.get("period") is None else f"{r['period']:.4g}"
    inc = r.get("inclination")
    inc = "-" if inc is None else f"[{inc[0]:.4f}, {inc[1]:.4f}]"
    return f"| {name} | {r['kind']} | {per} | {inc} |"


def cmd_full_motion(args):
    from validation.studies.motion import full_motion_point, reduced_motion_point
    from validation.studies.shape import check_delta

    t0 = time.perf_counter()
    if not 0 < args.ca < math.inf:
        raise UsageError(f"--ca: the motion needs a finite capillary number > 0, got {args.ca}")
    try:
        check_delta(args.delta)  # the resolution is the evolution's to judge (shape_tail)
    except ValueError as exc:
        raise _full_error(exc) from exc
    inputs = {"delta": args.delta, "ca": args.ca, "lam": args.lam, "degree": args.degree,
              "t_max": args.t_max}
    if args.omega_ratio is not None:
        inputs["omega_ratio"] = args.omega_ratio
    with _sweeper(args) as sw:
        [full] = sw.map(full_motion_point, [inputs], desc="full-motion")
    red = reduced_motion_point(args.delta, args.ca, args.lam, omega_ratio=args.omega_ratio,
                               area_f4=args.area_f4)
    result = {"full": full, "reduced": red, "degree": args.degree,
              "flow": "simple shear" if args.omega_ratio is None else
              f"planar, s0 = 1, omega0/s0 = {args.omega_ratio:g}",
              "seconds": time.perf_counter() - t0, "sweep": _sweep_info(sw)}
    md = ("| model | kind | period | inclination (rad) |\n|---|---|---|---|\n"
          + _motion_line(f"full (p = {args.degree})", full) + "\n"
          + _motion_line("reduced" + (" (area_f4)" if args.area_f4 else ""), red) + "\n")
    out = _out_dir(args)
    if out:
        name = (f"full_motion_delta{args.delta:g}_lam{args.lam:g}_ca{args.ca:g}"
                + ("" if args.omega_ratio is None else f"_omega{args.omega_ratio:g}"))
        _write_table(out, name, md, result)
    _emit(result, args.json, md + f"full: {full['reason']}")
    return 0


def cmd_full_phase_diagram(args):
    from validation.studies.phase_diagram import (
        PHASE_STUDY,
        QUICK_PHASE,
        phase_diagram_markdown,
        phase_diagram_study,
        plot_phase_diagram_full,
    )
    from validation.studies.shape import check_delta

    t0 = time.perf_counter()
    st = _study_settings(QUICK_PHASE if args.quick else PHASE_STUDY, args,
                         ("cas", "degree", "lam_tol", "t_max", "lam_lo"), ("cas",))
    try:
        check_delta(args.delta)
    except ValueError as exc:
        raise _full_error(exc) from exc
    with _sweeper(args) as sw:
        result = phase_diagram_study(args.delta, sweeper=sw, settings=st)
    result["seconds"] = time.perf_counter() - t0
    result["sweep"] = _sweep_info(sw)
    reduced = result["reduced_constraints"]["area_f4" if args.area_f4 else "paper"]
    result["reduced"] = reduced
    result["reduced_constraint"] = "area_f4" if args.area_f4 else "paper"
    _write_study(args, result, f"full_phase_diagram_delta{args.delta:g}",
                 phase_diagram_markdown(result), plot_phase_diagram_full)
    return 0


def cmd_full_critical_rotation(args):
    from reduced.stability import critical_rotation as reduced_critical_rotation
    from validation.studies.full_points import full_critical_rotation
    from validation.studies.shape import check_delta

    t0 = time.perf_counter()
    if not 0 < args.ca < math.inf:
        raise UsageError(f"--ca: needs a finite capillary number > 0, got {args.ca}")
    try:
        check_delta(args.delta)
    except ValueError as exc:
        raise _full_error(exc) from exc
    inputs = {"delta": args.delta, "ca": args.ca, "lam": args.lam, "degree": args.degree}
    if args.check_degree is not None:
        inputs["check_degree"] = args.check_degree
    with _sweeper(args) as sw:
        [full] = sw.map(full_critical_rotation, [inputs], desc="full-critical-rotation")
    try:
        red = reduced_critical_rotation(args.delta, args.ca, lam=args.lam, area_f4=args.area_f4)
    except RuntimeError as exc:
        raise NoSolutionError(f"the reduced model gives no critical rotation at Delta = "
                              f"{args.delta:g}, Ca = {args.ca:g}, lambda = {args.lam:g}: "
                              f"{exc}") from exc
    result = {"omega_ratio": full["omega_ratio"], "kind": full["kind"],
              "error_estimate": full["error_estimate"], "degree": args.degree,
              "lambda_tilde": full["lambda_tilde"], "tail": full["tail"],
              "reduced": {"omega_ratio": float(red.omega_ratio), "kind": red.kind,
                          "lambda_tilde": float(red.lambda_tilde), "area_f4": args.area_f4},
              "details": full, "seconds": time.perf_counter() - t0, "sweep": _sweep_info(sw)}
    md = ("| Delta | Ca | lambda | p | full omega0/s0 | error | kind | reduced omega0/s0 | "
          "kind |\n|---|---|---|---|---|---|---|---|---|\n"
          f"| {args.delta:g} | {args.ca:g} | {args.lam:g} | {args.degree} | "
          f"{full['omega_ratio']:.6g} | {full['error_estimate']:.1e} | {full['kind']} | "
          f"{red.omega_ratio:.6g} | {red.kind} |\n")
    out = _out_dir(args)
    if out:
        _write_table(out, f"full_critical_rotation_delta{args.delta:g}_ca{args.ca:g}_lam"
                     f"{args.lam:g}", md, result)
    _emit(result, args.json, md)
    return 0


def cmd_full_fig3(args):
    from validation.studies.fig3 import FIG3_STUDY, QUICK_FIG3, fig3_markdown, fig3_study, plot_fig3
    from validation.studies.shape import check_delta

    t0 = time.perf_counter()
    st = _study_settings(QUICK_FIG3 if args.quick else FIG3_STUDY, args,
                         ("deltas", "ca", "n", "degree"), ("deltas",))
    if not 0 < st["ca"] < math.inf:
        raise UsageError(f"--ca: needs a finite capillary number > 0, got {st['ca']}")
    try:
        for d in st["deltas"]:
            check_delta(d)
    except ValueError as exc:
        raise _full_error(exc) from exc
    with _sweeper(args) as sw:
        result = fig3_study(sweeper=sw, settings=st)
    result["seconds"] = time.perf_counter() - t0
    result["sweep"] = _sweep_info(sw)
    _write_study(args, result, "full_fig3", fig3_markdown(result), plot_fig3)
    return 0


def cmd_full_diagrams(args):
    from validation.studies.diagrams import (
        DIAGRAM_STUDY,
        QUICK_DIAGRAMS,
        diagrams_markdown,
        diagrams_study,
        plot_diagrams,
    )

    t0 = time.perf_counter()
    st = _study_settings(QUICK_DIAGRAMS if args.quick else DIAGRAM_STUDY, args,
                         ("deltas", "s_values", "degree", "check_degree"),
                         ("deltas", "s_values"))
    if args.degree is not None and args.check_degree is None:
        st["check_degree"] = min(st["check_degree"], st["degree"])
    try:
        with _sweeper(args) as sw:
            result = diagrams_study(sweeper=sw, settings=st)
    except ValueError as exc:
        raise _full_error(exc) from exc
    result["seconds"] = time.perf_counter() - t0
    result["sweep"] = _sweep_info(sw)
    _write_study(args, result, "full_diagrams", diagrams_markdown(result), plot_diagrams)
    return 0


def add_full_parsers(sub, common):
    """Register the subcommands of this module on ``sub`` (argparse subparsers)."""
    s = sub.add_parser("full-lambda-c", parents=[common],
                       help="the full equations' critical viscosity contrast (and the reduced)")
    s.add_argument("--delta", type=_positive_float, required=True, help="excess area")
    s.add_argument("--ca", type=parse_capillary, required=True,
                   help="capillary number: a positive number, 0 or inf for the limits")
    s.add_argument("--degree", type=_int_at_least(4, "--degree"), default=8,
                   help="SH degree p of the full solver (default 8)")
    s.set_defaults(func=cmd_full_lambda_c)

    s = sub.add_parser("full-tables", parents=[common],
                       help="Tables 1 and 2 from the full equations (fit s/eps + o + c eps)")
    s.add_argument("--deltas", type=_positive_float, nargs="+", default=None,
                   help="excess areas (default 0.01 ... 0.1; 0.01 0.02 0.05 with --quick)")
    s.add_argument("--degree", type=_int_at_least(6, "--degree"), default=None,
                   help="top SH degree p (the error bars compare with p - 2; default 8, 6 "
                        "with --quick)")
    s.add_argument("--quick", action="store_true",
                   help="three excess areas at p = 6, TT block only")
    s.set_defaults(func=cmd_full_tables)

    s = sub.add_parser("tt-angle", parents=[common],
                       help="TT inclination: full equations, reduced model, LOT")
    s.add_argument("--delta", type=_positive_float, required=True, help="excess area")
    s.add_argument("--lam", type=_nonneg_float, required=True, help="viscosity contrast")
    s.add_argument("--ca", type=parse_capillary, required=True, help="capillary number (> 0)")
    s.add_argument("--degree", type=_int_at_least(4, "--degree"), default=8,
                   help="SH degree p of the full solver (default 8)")
    s.set_defaults(func=cmd_tt_angle)

    s = sub.add_parser("full-motion", parents=[common],
                       help="the attractor of the full dynamics (bim.motion) and the reduced")
    s.add_argument("--delta", type=_positive_float, required=True, help="excess area")
    s.add_argument("--lam", type=_nonneg_float, required=True, help="viscosity contrast")
    s.add_argument("--ca", type=parse_capillary, required=True, help="capillary number (> 0)")
    s.add_argument("--omega-ratio", type=_finite_float, default=None,
                   help="planar flow s0 = 1, omega0/s0 = R (Ca built on s0); default: shear")
    s.add_argument("--degree", type=_int_at_least(4, "--degree"), default=8,
                   help="SH degree p of the full solver (default 8)")
    s.add_argument("--t-max", type=_positive_float, default=600.0,
                   help="longest time followed before 'undetermined' (default 600)")
    s.set_defaults(func=cmd_full_motion)

    s = sub.add_parser("full-phase-diagram", parents=[common],
                       help="Fig. 1 from the full equations: TT and VB/TB borders in (Ca, lambda)")
    s.add_argument("--delta", type=_positive_float, required=True, help="excess area")
    s.add_argument("--cas", type=_positive_float, nargs="+", default=None,
                   help="capillary numbers (default 8 from 0.5 to 100; 10 with --quick)")
    s.add_argument("--degree", type=_int_at_least(4, "--degree"), default=None,
                   help="SH degree p (default 8; 6 with --quick)")
    s.add_argument("--lam-tol", type=_positive_float, default=None,
                   help="half-width of the VB/TB bracket (default 0.05; 1 with --quick)")
    s.add_argument("--t-max", type=_positive_float, default=None,
                   help="longest time of each motion (default 600; 150 with --quick)")
    s.add_argument("--lam-lo", type=_positive_float, default=None,
                   help="start of the VB/TB bracket (default just above the full TT border, "
                        "which is then not computed)")
    s.add_argument("--quick", action="store_true",
                   help="one Ca at p = 6 with a wide bracket: a smoke run")
    s.set_defaults(func=cmd_full_phase_diagram)

    s = sub.add_parser("full-critical-rotation", parents=[common],
                       help="the full equations' critical omega0/s0 of a planar flow")
    s.add_argument("--delta", type=_positive_float, required=True, help="excess area")
    s.add_argument("--ca", type=parse_capillary, required=True,
                   help="capillary number built on the strain rate s0 = 1 (> 0)")
    s.add_argument("--lam", type=_nonneg_float, default=1.0, help="viscosity contrast (1)")
    s.add_argument("--degree", type=_int_at_least(4, "--degree"), default=8,
                   help="SH degree p of the full solver (default 8)")
    s.add_argument("--check-degree", type=_int_at_least(4, "--check-degree"), default=None,
                   help="a second degree: its difference is the degree error")
    s.set_defaults(func=cmd_full_critical_rotation)

    s = sub.add_parser("full-fig3", parents=[common],
                       help="Fig. 3 from the full equations: TT inclination against Lambda")
    s.add_argument("--deltas", type=_positive_float, nargs="+", default=None,
                   help="excess areas (default 0.15 0.24 0.42; 0.15 with --quick)")
    s.add_argument("--ca", type=parse_capillary, default=None,
                   help="capillary number (default 100)")
    s.add_argument("--n", type=_int_at_least(2, "--n"), default=None,
                   help="lambda values per curve, from 0 past both reduced TT borders "
                        "(default 12; 4 with --quick)")
    s.add_argument("--degree", type=_int_at_least(4, "--degree"), default=None,
                   help="SH degree p (default 12; 6 with --quick)")
    s.add_argument("--quick", action="store_true",
                   help="one excess area, four lambda, p = 6: a smoke run")
    s.set_defaults(func=cmd_full_fig3)

    s = sub.add_parser("full-diagrams", parents=[common],
                       help="the TT borders in (S, Lambda) and (S~, Lambda~) across Delta")
    s.add_argument("--deltas", type=_positive_float, nargs="+", default=None,
                   help="excess areas (default 0.15 0.24 0.43; 0.15 with --quick)")
    s.add_argument("--s-values", type=_positive_float, nargs="+", default=None,
                   help="S = 7 pi/(3 sqrt 3) Ca/Delta of the shear diagram; the planar one "
                        "uses the same Ca, S~ = 2S (default 15 35 80 180 400 900)")
    s.add_argument("--degree", type=_int_at_least(4, "--degree"), default=None,
                   help="SH degree p (default 8; 6 with --quick)")
    s.add_argument("--check-degree", type=_int_at_least(4, "--check-degree"), default=None,
                   help="the degree of the degree error (default 6; equal to --degree: none)")
    s.add_argument("--quick", action="store_true",
                   help="one excess area, two S, p = 6 without a degree error: a smoke run")
    s.set_defaults(func=cmd_full_diagrams)
