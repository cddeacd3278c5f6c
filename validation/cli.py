"""Command line of the verifier: ``python -m validation SUBCOMMAND [options] [--json]``.

Every subcommand prints one JSON object on stdout when ``--json`` is given (a short human summary
otherwise); progress bars and logs go to stderr. Plots (PNG) and human-readable tables are written
under ``--out`` (default ``out/``) unless ``--no-files`` is given.

Errors. The library's documented errors end the command with one line on stderr,
``error: SUBCOMMAND OPTIONS: what happened``, naming the options as given, and an exit code
(never a traceback; a bug keeps its traceback):

- 2 (:data:`EXIT_USAGE`): bad input: an option out of range, an excess area beyond what the
  model or the radial graph takes, a shape not resolved at the requested degree
  (:class:`validation.studies.shape.UnresolvedShapeError`), an extraction that cannot decide
  (:class:`validation.bridge.extraction.ExtractionError`);
- 3 (:data:`EXIT_SWEEP`): tasks of a sweep failed, or the scheduler did not answer
  (:class:`validation.engine.sweep.SweepError`; the finished results are in the store);
- 4 (:data:`EXIT_NO_SOLUTION`): no answer at these inputs: no steady TT state
  (:class:`bim.NoSteadyState`), an evolution that stopped (:class:`bim.EvolutionError`), no
  λ_c of the reduced model;
- 130: interrupted.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

from validation._cli_support import (
    NoSolutionError,
    UsageError,
    _check_delta,
    _emit,
    _int_at_least,
    _log,
    _nonneg_float,
    _out_dir,
    _positive_float,
    _sweep_info,
    _sweeper,
    _write_table,
    documented_errors,
    parse_capillary,
)
from validation.cli_full import FULL_COMMANDS, FULL_SWEEP_COMMANDS, add_full_parsers
from validation.engine.output import to_jsonable
from validation.engine.sweep import SweepError, add_sweep_arguments

__all__ = ["main", "build_parser", "invocation", "parse_capillary", "documented_errors",
           "UsageError", "NoSolutionError", "SWEEP_COMMANDS", "OPTION_USERS", "EXIT_USAGE",
           "EXIT_SWEEP", "EXIT_NO_SOLUTION", "EXIT_INTERRUPTED"]

DEFAULT_OUT = "out"
#: exit codes (module docstring)
EXIT_USAGE, EXIT_SWEEP, EXIT_NO_SOLUTION, EXIT_INTERRUPTED = 2, 3, 4, 130
#: options left out of the invocation an error line names (they change no result)
_QUIET_OPTIONS = ("--json", "--quiet", "--no-files")
#: the subcommands that run many independent tasks through validation.engine.sweep
SWEEP_COMMANDS = ("tables", "figures", "run", "coefficients", "convergence", "bench",
                  *FULL_SWEEP_COMMANDS)


def _omega_in_f4(args):
    return args.omega_f4 == "paper"


def _per_lam_result(found, seconds, sw):
    """One λ: the object of docs/interface.md; several: ``{"lams", "results"}``; both timed."""
    if len(found) == 1:
        return dict(found[0], seconds=seconds, sweep=_sweep_info(sw))
    return {"lams": [r["lam"] for r in found], "results": found, "seconds": seconds,
            "sweep": _sweep_info(sw)}


QUICK_TABLES = {"deltas": (0.05, 0.1, 0.2), "small_deltas": ()}
QUICK_GRID = 3
QUICK_TT_ANGLE = {"deltas": (0.15,), "n": 4}
DEFAULT_BENCH_DEGREES = (8, 12, 16, 24, 32)
QUICK_BENCH_DEGREES = (6, 8)


def coefficient_settings(args) -> dict:
    """The extraction settings of ``coefficients`` (``--quick`` resolved) and its solve count.

    Each state costs ``2 + n_flows`` parts, each ``n_points/2 + 1`` complex solves (conjugate
    symmetry gives the rest).
    """
    quick = args.quick
    st = {"n_states": args.states or (1 if quick else 4), "n_flows": 1 if quick else 2,
          "n_points": args.points or (12 if quick else 16), "max_order": 1 if quick else 2}
    st["n_solves"] = st["n_states"] * (2 + st["n_flows"]) * (st["n_points"] // 2 + 1)
    return st


def cmd_tables(args):
    from reduced import tables as rt
    from validation.tasks import sweep_tables

    t0 = time.perf_counter()
    kw = QUICK_TABLES if args.quick else {}
    with _sweeper(args) as sw:
        result = sweep_tables(sw, omega_in_f4=_omega_in_f4(args), area_f4=args.area_f4,
                              corrected=not args.no_corrected,
                              **kw)
    result["seconds"] = time.perf_counter() - t0
    result["sweep"] = _sweep_info(sw)
    md = rt.tables_markdown(result)
    out = _out_dir(args)
    if out:
        _write_table(out, "tables", md, result)
        if not args.no_plots:
            from reduced.figures import plot_lambda_c

            plot_lambda_c(os.path.join(out, "fig2_lambda_c.png"), result=result)
        _log(f"wrote {out}/tables.md, {out}/tables.json")
    _emit(result, args.json, md)
    return 0


def cmd_lambda_c(args):
    from reduced import tables as rt

    _check_delta(args.delta)
    try:
        result = rt.lambda_c(args.delta, args.ca, omega_in_f4=_omega_in_f4(args),
                             area_f4=args.area_f4)
    except RuntimeError as exc:  # reduced.stability: no TT branch, or no loss of stability
        raise NoSolutionError(f"the reduced model gives no lambda_c at Delta = {args.delta:g}, "
                              f"Ca = {args.ca:g}: {exc}") from exc
    summary = f"lambda_c = {result['lambda_c']:.6g} ({result['kind']})"
    out = _out_dir(args)
    if out:
        name = f"lambda_c_delta{args.delta:g}_ca{args.ca:g}"
        _write_table(out, name,
                     f"| Delta | Ca | omega in f4 | lambda_c | kind |\n|---|---|---|---|---|\n"
                     f"| {args.delta:g} | {args.ca:g} | {args.omega_f4} | "
                     f"{result['lambda_c']:.6g} | {result['kind']} |\n", result)
    _emit(result, args.json, summary)
    return 0


def cmd_figures(args):
    from reduced import figures as rf
    from validation.tasks import sweep_phase_diagram

    _check_delta(args.delta)
    out = args.out
    os.makedirs(out, exist_ok=True)
    paths = {}
    t0 = time.perf_counter()
    grid = QUICK_GRID if args.quick else args.grid
    paths["phase_diagram"] = os.path.join(out, "fig1_phase_diagram.png")
    with _sweeper(args) as sw:
        data = sweep_phase_diagram(sw, delta=args.delta, n_ca=grid, n_lam=grid,
                                   area_f4=args.area_f4)
    pd = rf.plot_phase_diagram(paths["phase_diagram"], data=data)
    paths["tt_angle"] = os.path.join(out, "fig3_tt_angle.png")
    rf.plot_tt_angle(paths["tt_angle"], progress=not args.quiet, area_f4=args.area_f4,
                     **(QUICK_TT_ANGLE if args.quick else {}))
    result = {"files": paths, "phase_diagram": pd, "seconds": time.perf_counter() - t0,
              "sweep": _sweep_info(sw)}
    _emit(result, args.json, "\n".join(f"wrote {p}" for p in paths.values()))
    return 0


def cmd_run(args):
    """The headline job on its embedded default: the errata report, tables and figures."""
    from reduced import figures as rf
    from reduced import tables as rt
    from validation.report import run_headline
    from validation.tasks import sweep_phase_diagram

    t0 = time.perf_counter()
    out = args.out
    os.makedirs(out, exist_ok=True)
    _log(f"== full solver vs paper: coefficients at lambda = {args.lams}, p = {args.degree} ==")
    grid = QUICK_GRID if args.quick else args.grid
    sw = _sweeper(args)
    with sw:
        full = args.full or ("quick" if args.with_full else ("none" if args.quick
                                                               else "short"))
        res = run_headline(out, lams=tuple(args.lams), degree=args.degree,
                           progress=not args.quiet, sweeper=sw, quick=args.quick,
                           full=None if full == "none" else full, area_f4=args.area_f4)
        data = sweep_phase_diagram(sw, delta=0.43, n_ca=grid, n_lam=grid,
                                   area_f4=args.area_f4)
    tab = res["tables"]
    _write_table(out, "tables", rt.tables_markdown(tab), tab)
    rf.plot_lambda_c(os.path.join(out, "fig2_lambda_c.png"), result=tab)
    _log(f"== reduced model: phase diagram at Delta = 0.43 ({grid} x {grid}) and TT angle ==")
    pd = rf.plot_phase_diagram(os.path.join(out, "fig1_phase_diagram.png"), data=data)
    rf.plot_tt_angle(os.path.join(out, "fig3_tt_angle.png"), progress=not args.quiet,
                     area_f4=args.area_f4, **(QUICK_TT_ANGLE if args.quick else {}))
    seconds = time.perf_counter() - t0
    with open(os.path.join(out, "errata.md")) as fh:
        report = fh.read()
    for name, key in (("full_study.md", "full_study"), ("full_short.md", "full_short")):
        if res.get(key) is not None:
            with open(os.path.join(out, name)) as fh:
                report += "\n" + fh.read()
    summary = {"seconds": seconds, "out": out, "lams": args.lams, "degree": args.degree,
               "quick": args.quick, "area_f4": args.area_f4,
               "refuted": sorted({n for c in res["comparisons"].values()
                                  for n, v in c["coefficients"].items() if v["flagged"]}),
               "undetermined": sorted({n for c in res["comparisons"].values()
                                       for n, v in c["coefficients"].items()
                                       if v["verdict"] == "undetermined"}),
               "numerators_equal_printed": (
                   None if res["numerators"] is None else
                   sum(v["matches_printed"] for v in res["numerators"].values())),
               "convergence": [{k: c[k] for k in ("lam", "order_F2", "order_F4",
                                                   "order_F2_truncated", "order_F4_truncated")}
                               for c in res["convergence"]],
               "phase_diagram": pd, "sweep": _sweep_info(sw)}
    fs = res.get("full_study")
    if fs is not None:
        summary["full_study"] = {
            k: {"full": None if fs["lambda_c"][k]["full"] is None else
                {n: fs["lambda_c"][k]["full"][n] for n in ("slope", "offset", "slope_error",
                                                           "offset_error")},
                "gaps": fs["lambda_c"][k]["gaps"]} for k in ("lambda_c0", "lambda_cinf")}
        summary["full_study"]["angle_exponents"] = [
            {k: c[k] for k in ("lam", "ca", "exponent_f2", "exponent_volume")}
            for c in fs["angles"]["convergence"]]
    fsh = res.get("full_short")
    if fsh is not None:
        summary["full_short"] = {
            "angle_exponents": [{k: c[k] for k in ("lam", "ca", "exponent_f2",
                                                   "exponent_volume")}
                                for c in fsh["angles"]["convergence"]],
            "lambda_c": [{"delta": p["delta"], "kappa_bar": p["kappa_bar"],
                          "limit": p["limit"], "full": p["full"]["lambda_c"],
                          "kind": p["full"].get("kind"), "reduced": p["reduced"],
                          "gap": p["gap"]} for p in fsh["lambda_c"]]}
    _emit(summary, args.json, report + f"\n(main job done in {seconds:.0f} s; files under {out}/)")
    return 0


def cmd_bench(args):
    from validation.bench import plot_bench
    from validation.tasks import bench_task

    degrees = args.degrees or (QUICK_BENCH_DEGREES if args.quick else DEFAULT_BENCH_DEGREES)
    with _sweeper(args) as sw:  # one task: concurrent timings are not benchmarks
        result = sw.map(bench_task, [{"degrees": list(degrees)}], desc="bench")[0]
    result["sweep"] = _sweep_info(sw)
    out = _out_dir(args)
    if out:
        with open(os.path.join(out, "bench.json"), "w") as fh:
            json.dump(to_jsonable(result), fh, indent=2)
        plot_bench(result, os.path.join(out, "bench.png"))
    rows = "\n".join(f"p={r['degree']:3d}  {r['seconds']:.3f} s  err={r['error']:.2e}"
                     for r in result["rows"])
    _emit(result, args.json, rows)
    return 0


def coefficients_markdown(result):
    """The per-coefficient comparison as a Markdown table."""
    from validation.bridge.reference import coefficient_rows

    lines = [f"# Coefficients extracted from the full solver at lambda = {result['lam']}", "",
             f"degree p = {result['degree']}, Cauchy circle |eps| = {result['radius']} with "
             f"{result['n_points']} points, {result['n_states']} random states; "
             f"largest Cauchy error estimate {result['taylor_error']:.1e}", "",
             "| coefficient | part | paper | extracted | rel. diff | fit residual | verdict |",
             "|---|---|---|---|---|---|---|"]
    for name, v in result["coefficients"].items():
        lines += coefficient_rows(name, v)
    lines += ["", "Fit residuals (relative):", ""]
    lines += [f"- {k}: {r:.1e}" for k, r in result["residual"].items()]
    return "\n".join(lines) + "\n"


def cmd_coefficients(args):
    from validation.tasks import sweep_coefficients

    t0 = time.perf_counter()
    st = coefficient_settings(args)
    with _sweeper(args) as sw:  # one task per lambda
        found = sweep_coefficients(sw, args.lam, degree=args.degree, radius=args.radius,
                                   seed=args.seed, flag_tol=args.flag_tol,
                                   **{k: st[k] for k in ("n_states", "n_flows", "n_points",
                                                         "max_order")})
    found = [dict(r, n_solves=st["n_solves"], quick=args.quick) for r in found]
    seconds = time.perf_counter() - t0
    out = _out_dir(args)
    mds = []
    for result in found:
        md = coefficients_markdown(result)
        mds.append(md)
        if out:
            lam = result["lam"]
            _write_table(out, f"coefficients_lam{lam:g}", md, result)
    _emit(_per_lam_result(found, seconds, sw), args.json, "\n".join(mds))
    return 0


def cmd_convergence(args):
    from validation.bridge.convergence import plot_convergence
    from validation.tasks import sweep_convergence

    t0 = time.perf_counter()
    degree = args.degree or (12 if args.quick else 16)
    states = args.states or (1 if args.quick else 2)
    with _sweeper(args) as sw:  # one task per lambda
        found = sweep_convergence(sw, args.lam, degree=degree, n_states=states,
                                  seed=args.seed)
    seconds = time.perf_counter() - t0
    out = _out_dir(args)
    lines = []
    for res in found:
        lam = res["lam"]
        if out:
            plot_convergence(res, os.path.join(out, f"convergence_lam{lam:g}.png"))
            with open(os.path.join(out, f"convergence_lam{lam:g}.json"), "w") as fh:
                json.dump(to_jsonable(res), fh, indent=2)
        lines.append(f"lambda = {lam:g}: order_F2 = {res['order_F2']:.3f}, order_F4 = "
                     f"{res['order_F4']:.3f} (truncated theory: {res['order_F2_truncated']:.3f}, "
                     f"{res['order_F4_truncated']:.3f})")
    _emit(_per_lam_result(found, seconds, sw), args.json, "\n".join(lines))
    return 0


def _extraction_degree(text):
    from validation.bridge.extraction import MIN_EXTRACTION_DEGREE

    return _int_at_least(MIN_EXTRACTION_DEGREE, "the solver degree p (--degree; the orders "
                         "0..2 of F2, F4 are not resolved below)")(text)


#: options of the shared parent parser and the subcommands that use them; given to another
#: subcommand, they are rejected rather than silently ignored.
OPTION_USERS = {"omega_f4": ("tables", "lambda-c"),
                "area_f4": ("tables", "lambda-c", "figures", "run", "full-lambda-c", "full-tables",
                            "tt-angle", "full-motion", "full-phase-diagram",
                            "full-critical-rotation"),
                "no_files": ("tables", "lambda-c", "coefficients", "convergence", "bench",
                             *FULL_COMMANDS)}


def _reject_unused(parser, args):
    given = {"omega_f4": args.omega_f4 != "paper", "area_f4": args.area_f4,
             "no_files": args.no_files}
    for opt, users in OPTION_USERS.items():
        if given[opt] and args.command not in users:
            parser.error(f"--{opt.replace('_', '-')} does not apply to {args.command!r} (used by: "
                         f"{', '.join(users)})")
    if getattr(args, "serial", False) and getattr(args, "scheduler", None):
        parser.error("--serial and --scheduler exclude each other")


# --------------------------------------------------------------------------- parser


def build_parser():
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    common.add_argument("--out", default=DEFAULT_OUT,
                        help="folder for plots and tables (default out/)")
    common.add_argument("--no-files", action="store_true", help="write nothing under --out")
    common.add_argument("--quiet", action="store_true", help="no progress bars")
    common.add_argument("--area-f4", action="store_true",
                        help="the reduced model with the f4 part of the excess area in its "
                             "constraint (default off: the paper's model)")
    common.add_argument("--omega-f4", choices=("paper", "plain"), default="paper",
                        help="rotation rate in the f4 equation: the paper's corrected omega "
                             "(default) or the plain vorticity Omega")

    p = argparse.ArgumentParser(prog="python -m validation", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("tables", parents=[common],
                       help="Tables 1 and 2 of the paper (reduced model)")
    s.add_argument("--quick", action="store_true",
                   help="3 excess areas (0.05, 0.1, 0.2), no small-Delta fit")
    s.add_argument("--no-plots", action="store_true")
    s.add_argument("--no-corrected", action="store_true",
                   help="skip the fits with the coefficient set recovered from the full solver")
    s.set_defaults(func=cmd_tables)

    s = sub.add_parser("lambda-c", parents=[common], help="critical viscosity contrast of TT loss")
    s.add_argument("--delta", type=_positive_float, required=True,
                   help="excess area (0 < D < 4 pi)")
    s.add_argument("--ca", type=parse_capillary, required=True,
                   help="capillary number: a positive number, 0 or inf for the limits")
    s.set_defaults(func=cmd_lambda_c)

    s = sub.add_parser("figures", parents=[common], help="phase diagram and TT angle figures")
    s.add_argument("--delta", type=_positive_float, default=0.43)
    s.add_argument("--grid", type=_int_at_least(2, "--grid"), default=40,
                   help="phase-diagram grid size per axis")
    s.add_argument("--quick", action="store_true",
                   help="a 3 x 3 phase diagram and a 4-point TT-angle curve at one Delta")
    s.set_defaults(func=cmd_figures)

    s = sub.add_parser("run", parents=[common], help="the main job on its embedded default")
    s.add_argument("--grid", type=_int_at_least(2, "--grid"), default=24,
                   help="phase-diagram grid size per axis")
    s.add_argument("--lams", type=_nonneg_float, nargs="+",
                   default=[0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 4.0],
                   help="viscosity contrasts of the coefficient extraction (>= 6 of them for "
                        "the integer numerators)")
    s.add_argument("--degree", type=_extraction_degree, default=8,
                   help="solver degree p of the extraction")
    s.add_argument("--quick", action="store_true",
                   help="quick tables (3 excess areas), one short convergence study, a 3 x 3 "
                        "phase diagram; the extraction is unchanged")
    s.add_argument("--full", choices=("short", "quick", "none"), default=None,
                   help="the full-equation part: 'short' (default; "
                        "validation.studies.full.SHORT_STUDY: "
                        "TT angles at 4 small excess areas and lambda_c at one kappa_bar near "
                        "each limit at 2 excess areas, p = 6, a few minutes), 'quick' "
                        "(validation.studies.full.QUICK_STUDY, lambda_c extrapolated to both "
                        "limits, "
                        "about an hour) or 'none'; --quick implies 'none'")
    s.add_argument("--with-full", action="store_true",
                   help="the same as --full quick (kept for earlier scripts)")
    s.set_defaults(func=cmd_run)

    s = sub.add_parser("coefficients", parents=[common],
                       help="every appendix coefficient extracted from the full solver")
    s.add_argument("--lam", type=_nonneg_float, nargs="+", required=True,
                   help="viscosity contrast(s): one task each")
    s.add_argument("--quick", action="store_true",
                   help="orders 0 and 1 only, with 12 Cauchy points, 1 state and 1 flow")
    s.add_argument("--degree", type=_extraction_degree, default=10,
                   help="solver degree p (the orders 0..2 are exact from p = 5 on)")
    s.add_argument("--states", type=_int_at_least(1, "--states"), default=None,
                   help="random states in the fits (default 4; 1 with --quick)")
    s.add_argument("--radius", type=_positive_float, default=0.1, help="Cauchy circle radius")
    s.add_argument("--points", type=_int_at_least(4, "--points", even=True), default=None,
                   help="points on the Cauchy circle (default 16; 12 with --quick)")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--flag-tol", type=_positive_float, default=1e-6,
                   help="relative difference above which a coefficient is refuted")
    s.set_defaults(func=cmd_coefficients)

    s = sub.add_parser("convergence", parents=[common],
                       help="full-vs-reduced F2/F4 differences over eps, fitted exponents")
    s.add_argument("--lam", type=_nonneg_float, nargs="+", required=True,
                   help="viscosity contrast(s): one task each")
    s.add_argument("--degree", type=_extraction_degree, default=None,
                   help="solver degree p (default 16; 12 with --quick)")
    s.add_argument("--states", type=_int_at_least(1, "--states"), default=None,
                   help="random states (default 2; 1 with --quick)")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--quick", action="store_true", help="p = 12 and 1 state unless given")
    s.set_defaults(func=cmd_convergence)

    s = sub.add_parser("bench", parents=[common], help="full solver: run time against error over p")
    s.add_argument("--degrees", type=_int_at_least(4, "--degrees"), nargs="+", default=None,
                   help="solver degrees p (default 8 12 16 24 32; 6 8 with --quick)")
    s.add_argument("--quick", action="store_true", help="p = 6 and 8 (reference p = 16)")
    s.set_defaults(func=cmd_bench)

    add_full_parsers(sub, common)
    for name in SWEEP_COMMANDS:
        add_sweep_arguments(sub.choices[name])
    return p


def invocation(argv) -> str:
    """The subcommand and options as the user gave them (less :data:`_QUIET_OPTIONS`)."""
    return " ".join(a for a in argv if a not in _QUIET_OPTIONS)


def _one_line(text) -> str:
    return " ".join(str(text).split())


def _sweep_message(exc) -> str:
    """A :class:`SweepError` in one line: how many tasks failed and the first cause."""
    if not exc.failures:
        return _one_line(exc)
    n = len(exc.failures)
    done = sum(r is not None for r in exc.results)
    return _one_line(f"{n} task{'s' if n > 1 else ''} failed ({done} finished, kept in the "
                     f"store if one is used); first cause: {exc.failures[0][1]}")


def main(argv=None):
    """Parse ``argv`` (default ``sys.argv[1:]``), run the subcommand, return its exit code
    (0, or one of the codes of the module docstring after one line on stderr)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args = parser.parse_args(argv)
    _reject_unused(parser, args)
    usage_errors, no_answer_errors = documented_errors()
    where = invocation(argv)
    try:
        return args.func(args)
    except SweepError as exc:  # failed tasks (their inputs and causes) or no scheduler
        _log(f"error: {where}: {_sweep_message(exc)}")
        return EXIT_SWEEP
    except KeyboardInterrupt:
        if getattr(args, "store", None) is not None or args.command in SWEEP_COMMANDS:
            _log("interrupted: every finished task is in the store; rerun the same command to "
                 "resume")
        return EXIT_INTERRUPTED
    except (UsageError, *usage_errors) as exc:  # bugs: a traceback
        _log(f"error: {where}: {_one_line(exc)}")
        return EXIT_USAGE
    except (NoSolutionError, *no_answer_errors) as exc:
        what = exc if isinstance(exc, NoSolutionError) else f"{type(exc).__name__}: {exc}"
        _log(f"error: {where}: {_one_line(what)}")
        return EXIT_NO_SOLUTION
