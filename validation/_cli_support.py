"""Shared pieces of the command line (:mod:`validation.cli`, :mod:`validation.cli_full`):
option types, output helpers, the documented errors and the sweeper of a subcommand."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys

from validation.engine.output import to_jsonable
from validation.engine.sweep import sweeper_from_args

__all__ = ["UsageError", "NoSolutionError", "parse_capillary", "documented_errors"]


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



def _parse_float(text):
    """argparse: ``text`` as a float, or a message saying it is not a number."""
    try:
        return float(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from exc


def _positive_float(text):
    v = _parse_float(text)
    if not math.isfinite(v) or v <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive finite number, got {text!r}")
    return v



def _out_dir(args):
    if args.no_files:
        return None
    os.makedirs(args.out, exist_ok=True)
    return args.out



def _write_table(out, name, md, result):
    """Write ``name.md`` (a Markdown table) and ``name.json`` (the result) under ``out``."""
    with open(os.path.join(out, name + ".md"), "w") as fh:
        fh.write(md)
    with open(os.path.join(out, name + ".json"), "w") as fh:
        json.dump(to_jsonable(result), fh, indent=2)



def _sweep_info(sweeper):
    """The sweep's engine, store and task counts (for the JSON output)."""
    return {"engine": sweeper.engine,
            "store": None if sweeper.store is None else str(sweeper.store.root),
            **sweeper.stats}


# --------------------------------------------------------------------------- subcommands


#: what --quick changes (each makes the subcommand do less work; tests/test_cli.py checks it)



def _finite_float(text):
    v = _parse_float(text)
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return v


def _nonneg_float(text):
    v = _parse_float(text)
    if not math.isfinite(v) or v < 0:
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return v



def documented_errors():
    """The library's documented errors, as ``(bad input, no answer)`` tuples of classes: the
    command line ends on them with one line and exit code 2 or 4, and a sweep logs a task
    failing with one of them by its one-line cause (a bug keeps its traceback)."""
    import bim
    from validation.bridge.extraction import ExtractionError
    from validation.studies.shape import UnresolvedShapeError

    return (ExtractionError, UnresolvedShapeError), (bim.NoSteadyState, bim.EvolutionError)



def _sweeper(args):
    usage, no_answer = documented_errors()
    names = [f"{c.__module__}.{c.__qualname__}" for c in usage + no_answer]
    return sweeper_from_args(args, expected_errors=names)



class UsageError(ValueError):
    """Invalid input found by a subcommand (reported as one line, exit code 2)."""



class NoSolutionError(RuntimeError):
    """No answer at the user's inputs, said in their terms (one line, exit code 4)."""



def _int_at_least(lo, what, even=False):
    """argparse type: an integer >= ``lo`` (and even), with a message naming ``what``."""

    def parse(text):
        try:
            v = int(text)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(f"{what} must be an integer, got {text!r}") from exc
        if v < lo:
            raise argparse.ArgumentTypeError(f"{what} must be >= {lo}, got {v}")
        if even and v % 2:
            raise argparse.ArgumentTypeError(f"{what} must be even, got {v}")
        return v

    return parse



def _full_error(exc):
    """An input the full equations cannot take (Δ, degree) as a one-line usage error."""
    return UsageError(str(exc))



def _check_delta(delta):
    from reduced.model import check_delta

    try:
        return check_delta(delta)
    except ValueError as exc:
        raise UsageError(f"--delta: {exc}") from exc
