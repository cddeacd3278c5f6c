"""Command line of the verifier: ``python -m validation SUBCOMMAND [options] [--json]``.

Every subcommand prints one JSON object on stdout when ``--json`` is given (a short human summary
otherwise); progress bars and logs go to stderr. Plots (PNG) and human-readable tables are written
under ``--out`` (default ``out/``) unless ``--no-files`` is given.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

from validation.output import progress_bar, to_jsonable

DEFAULT_OUT = "out"


def _log(msg):
    print(msg, file=sys.stderr, flush=True)


def _emit(result, as_json, summary):
    if as_json:
        json.dump(to_jsonable(result), sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        print(summary)


def parse_capillary(text):
    """Parse a capillary number: a positive number, ``0`` (Ca -> 0) or ``inf`` (Ca -> infinity).

    Raises
    ------
    argparse.ArgumentTypeError
        For anything else (negative, NaN, not a number).
    """
    t = str(text).strip().lower()
    if t in ("inf", "infinity", "+inf"):
        return math.inf
    try:
        ca = float(t)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(
            f"capillary number must be a number, 0 or inf, got {text!r}") from exc
    if math.isnan(ca) or ca < 0:
        raise argparse.ArgumentTypeError(f"capillary number must be >= 0 (or inf), got {text!r}")
    return ca


def _positive_float(text):
    try:
        v = float(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from exc
    if not math.isfinite(v) or v <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive finite number, got {text!r}")
    return v


def _out_dir(args):
    if args.no_files:
        return None
    os.makedirs(args.out, exist_ok=True)
    return args.out


def _omega_in_f4(args):
    return args.omega_f4 == "paper"


# --------------------------------------------------------------------------- subcommands


def cmd_tables(args):
    from reduced import tables as rt
    from validation.report import add_corrected_tables

    t0 = time.perf_counter()
    result = rt.tables(progress=not args.quiet, omega_in_f4=_omega_in_f4(args))
    if not args.no_corrected:
        add_corrected_tables(result, progress=not args.quiet, omega_in_f4=_omega_in_f4(args))
    result["seconds"] = time.perf_counter() - t0
    md = rt.tables_markdown(result)
    out = _out_dir(args)
    if out:
        with open(os.path.join(out, "tables.md"), "w") as fh:
            fh.write(md)
        with open(os.path.join(out, "tables.json"), "w") as fh:
            json.dump(to_jsonable(result), fh, indent=2)
        if not args.no_plots:
            from reduced.figures import plot_lambda_c

            plot_lambda_c(os.path.join(out, "fig2_lambda_c.png"), result=result)
        _log(f"wrote {out}/tables.md, {out}/tables.json")
    _emit(result, args.json, md)
    return 0


def cmd_lambda_c(args):
    from reduced import tables as rt

    result = rt.lambda_c(args.delta, args.ca, omega_in_f4=_omega_in_f4(args))
    _emit(result, args.json, f"lambda_c = {result['lambda_c']:.6g} ({result['kind']})")
    return 0


def cmd_figures(args):
    from reduced import figures as rf

    out = args.out
    os.makedirs(out, exist_ok=True)
    paths = {}
    t0 = time.perf_counter()
    paths["phase_diagram"] = os.path.join(out, "fig1_phase_diagram.png")
    pd = rf.plot_phase_diagram(paths["phase_diagram"], delta=args.delta, n_ca=args.grid,
                               n_lam=args.grid, progress=not args.quiet)
    paths["tt_angle"] = os.path.join(out, "fig3_tt_angle.png")
    rf.plot_tt_angle(paths["tt_angle"], progress=not args.quiet)
    result = {"files": paths, "phase_diagram": pd, "seconds": time.perf_counter() - t0}
    _emit(result, args.json, "\n".join(f"wrote {p}" for p in paths.values()))
    return 0


def cmd_run(args):
    """The headline job on its embedded default: the errata report, tables and figures."""
    from reduced import figures as rf
    from reduced import tables as rt
    from validation.report import run_headline

    t0 = time.perf_counter()
    out = args.out
    os.makedirs(out, exist_ok=True)
    _log(f"== full solver vs paper: coefficients at lambda = {args.lams}, p = {args.degree} ==")
    res = run_headline(out, lams=tuple(args.lams), degree=args.degree, progress=not args.quiet)
    tab = res["tables"]
    with open(os.path.join(out, "tables.md"), "w") as fh:
        fh.write(rt.tables_markdown(tab))
    with open(os.path.join(out, "tables.json"), "w") as fh:
        json.dump(to_jsonable(tab), fh, indent=2)
    rf.plot_lambda_c(os.path.join(out, "fig2_lambda_c.png"), result=tab)
    _log(f"== reduced model: phase diagram at Delta = 0.43 ({args.grid} x {args.grid}) and "
         "TT angle ==")
    pd = rf.plot_phase_diagram(os.path.join(out, "fig1_phase_diagram.png"), delta=0.43,
                               n_ca=args.grid, n_lam=args.grid, progress=not args.quiet)
    rf.plot_tt_angle(os.path.join(out, "fig3_tt_angle.png"), progress=not args.quiet)
    seconds = time.perf_counter() - t0
    with open(os.path.join(out, "errata.md")) as fh:
        report = fh.read()
    summary = {"seconds": seconds, "out": out, "lams": args.lams, "degree": args.degree,
               "refuted": sorted({n for c in res["comparisons"].values()
                                  for n, v in c["coefficients"].items() if v["flagged"]}),
               "convergence": [{k: c[k] for k in ("lam", "order_F2", "order_F4",
                                                   "order_F2_truncated", "order_F4_truncated")}
                               for c in res["convergence"]],
               "phase_diagram": pd}
    _emit(summary, args.json, report + f"\n(main job done in {seconds:.0f} s; files under {out}/)")
    return 0


def cmd_bench(args):
    from validation.bench import plot_bench, run_bench

    result = run_bench(degrees=tuple(args.degrees), progress=not args.quiet)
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
    from validation.report import coefficient_rows

    lines = [f"# Coefficients extracted from the full solver at lambda = {result['lam']}", "",
             f"degree p = {result['degree']}, Cauchy circle |eps| = {result['radius']} with "
             f"{result['n_points']} points, {result['n_states']} random states; "
             f"largest Cauchy error estimate {result['taylor_error']:.1e}", "",
             "| coefficient | part | paper | extracted | rel. diff | verdict |",
             "|---|---|---|---|---|---|"]
    for name, v in result["coefficients"].items():
        lines += coefficient_rows(name, v)
    lines += ["", "Fit residuals (relative):", ""]
    lines += [f"- {k}: {r:.1e}" for k, r in result["residual"].items()]
    return "\n".join(lines) + "\n"


def cmd_coefficients(args):
    from reduced.coefficients import CoefficientSet
    from validation.extraction import bim_sampler, compare, extract

    t0 = time.perf_counter()
    max_order = 1 if args.quick else 2
    res = extract(bim_sampler(args.lam, args.degree), n_states=args.states, n_flows=2,
                  radius=args.radius, n_points=args.points, max_order=max_order, seed=args.seed,
                  progress=None if args.quiet else progress_bar("coefficients"))
    cmp = compare(res, CoefficientSet.paper(args.lam), args.flag_tol)
    result = {"lam": args.lam, "degree": args.degree, "radius": args.radius,
              "n_points": args.points, "n_states": args.states, "max_order": max_order,
              "taylor_error": res.taylor_error, "flag_rel_tol": args.flag_tol,
              "coefficients": cmp,
              "residual": {f"{p}/{e}/order{o}": r for (p, e, o), r in res.residual.items()},
              "seconds": time.perf_counter() - t0}
    out = _out_dir(args)
    md = coefficients_markdown(result)
    if out:
        with open(os.path.join(out, f"coefficients_lam{args.lam:g}.md"), "w") as fh:
            fh.write(md)
        with open(os.path.join(out, f"coefficients_lam{args.lam:g}.json"), "w") as fh:
            json.dump(to_jsonable(result), fh, indent=2)
    _emit(result, args.json, md)
    return 0


def cmd_convergence(args):
    from validation.convergence import convergence_study, plot_convergence

    t0 = time.perf_counter()
    res = convergence_study(lam=args.lam, degree=args.degree, n_states=args.states,
                            seed=args.seed,
                            progress=None if args.quiet else progress_bar("convergence"))
    res["seconds"] = time.perf_counter() - t0
    out = _out_dir(args)
    if out:
        plot_convergence(res, os.path.join(out, f"convergence_lam{args.lam:g}.png"))
        with open(os.path.join(out, f"convergence_lam{args.lam:g}.json"), "w") as fh:
            json.dump(to_jsonable(res), fh, indent=2)
    _emit(res, args.json, f"order_F2 = {res['order_F2']:.3f}, order_F4 = {res['order_F4']:.3f} "
                          f"(truncated theory: {res['order_F2_truncated']:.3f}, "
                          f"{res['order_F4_truncated']:.3f})")
    return 0


def _nonneg_float(text):
    try:
        v = float(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from exc
    if not math.isfinite(v) or v < 0:
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return v


# --------------------------------------------------------------------------- parser


def build_parser():
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    common.add_argument("--out", default=DEFAULT_OUT,
                        help="folder for plots and tables (default out/)")
    common.add_argument("--no-files", action="store_true", help="write nothing under --out")
    common.add_argument("--quiet", action="store_true", help="no progress bars")
    common.add_argument("--omega-f4", choices=("paper", "plain"), default="paper",
                        help="rotation rate in the f4 equation: the paper's corrected omega "
                             "(default) or the plain vorticity Omega")

    p = argparse.ArgumentParser(prog="python -m validation", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("tables", parents=[common],
                       help="Tables 1 and 2 of the paper (reduced model)")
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
    s.add_argument("--grid", type=int, default=40, help="phase-diagram grid size per axis")
    s.set_defaults(func=cmd_figures)

    s = sub.add_parser("run", parents=[common], help="the main job on its embedded default")
    s.add_argument("--grid", type=int, default=24, help="phase-diagram grid size per axis")
    s.add_argument("--lams", type=_nonneg_float, nargs="+", default=[0.5, 1.0, 4.0],
                   help="viscosity contrasts of the coefficient extraction")
    s.add_argument("--degree", type=int, default=8, help="solver degree p of the extraction")
    s.set_defaults(func=cmd_run)

    s = sub.add_parser("coefficients", parents=[common],
                       help="every appendix coefficient extracted from the full solver")
    s.add_argument("--lam", type=_nonneg_float, required=True, help="viscosity contrast")
    s.add_argument("--quick", action="store_true", help="orders 0 and 1 only")
    s.add_argument("--degree", type=int, default=10,
                   help="solver degree p (orders <= 2 are exact from p = 8 on)")
    s.add_argument("--states", type=int, default=4, help="random states in the fits")
    s.add_argument("--radius", type=_positive_float, default=0.1, help="Cauchy circle radius")
    s.add_argument("--points", type=int, default=16, help="points on the Cauchy circle")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--flag-tol", type=_positive_float, default=1e-6,
                   help="relative difference above which a coefficient is refuted")
    s.set_defaults(func=cmd_coefficients)

    s = sub.add_parser("convergence", parents=[common],
                       help="full-vs-reduced F2/F4 differences over eps, fitted exponents")
    s.add_argument("--lam", type=_nonneg_float, required=True, help="viscosity contrast")
    s.add_argument("--degree", type=int, default=16)
    s.add_argument("--states", type=int, default=2)
    s.add_argument("--seed", type=int, default=0)
    s.set_defaults(func=cmd_convergence)

    s = sub.add_parser("bench", parents=[common], help="full solver: run time against error over p")
    s.add_argument("--degrees", type=int, nargs="+", default=[8, 12, 16, 24, 32])
    s.set_defaults(func=cmd_bench)
    return p


def main(argv=None):
    """Parse ``argv`` (default ``sys.argv[1:]``), run the subcommand, return its exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ValueError as exc:
        _log(f"error: {exc}")
        return 2
