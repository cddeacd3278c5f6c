"""The command-line contract of docs/interface.md: every subcommand runs and prints the
documented keys.

Each subcommand is run once (quick settings, serial sweep, files under a temporary folder) and its
JSON checked against docs/interface.md; options a subcommand does not use are rejected,
``--quick`` does less work, invalid integers give clear errors, and the library's documented
errors become a one-line "error:" naming the options as given, with the documented exit code,
in every subcommand (a bug keeps its traceback).
"""

import argparse
import json
import math
import os
import subprocess
import sys

import pytest

from validation import cli
from validation.cli import build_parser, coefficient_settings, main, parse_capillary

SWEEP = ["--serial", "--quiet"]
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _run_json(argv, capsys):
    code = main(argv + ["--json"])
    out = capsys.readouterr().out
    assert code == 0
    return json.loads(out)


@pytest.fixture(scope="module")
def outdir(tmp_path_factory):
    return str(tmp_path_factory.mktemp("cli_out"))


# ---------------------------------------------------------------- parsing


def test_parse_capillary_limits_and_numbers():
    assert parse_capillary("0") == 0.0
    assert parse_capillary("inf") == math.inf
    assert parse_capillary("12.5") == 12.5


@pytest.mark.parametrize("bad", ["-1", "nan", "abc"])
def test_parse_capillary_rejects(bad):
    with pytest.raises(argparse.ArgumentTypeError):
        parse_capillary(bad)


@pytest.mark.parametrize("delta", ["-0.3", "0", "nan", "inf"])
def test_lambda_c_rejects_bad_delta(delta, capsys):
    with pytest.raises(SystemExit) as exc:
        build_parser().parse_args(["lambda-c", "--delta", delta, "--ca", "1"])
    assert exc.value.code == 2
    assert "delta" in capsys.readouterr().err


def test_lambda_c_rejects_excess_area_beyond_sphere(capsys):
    # 0 < delta is accepted by the parser; delta >= 4*pi is refused with a one-line message
    assert main(["lambda-c", "--delta", "13", "--ca", "1", "--json"]) == 2
    err = capsys.readouterr().err
    assert "4*pi" in err and "Traceback" not in err


@pytest.mark.parametrize("argv, option", [
    (["coefficients", "--lam", "1", "--states", "0"], "--states"),
    (["coefficients", "--lam", "1", "--degree", "1"], "degree"),
    (["coefficients", "--lam", "1", "--degree", "4"], "degree"),
    (["coefficients", "--lam", "1", "--points", "7"], "--points"),
    (["coefficients", "--lam", "1", "--states", "two"], "--states"),
    (["convergence", "--lam", "1", "--states", "0"], "--states"),
    (["convergence", "--lam", "1", "--degree", "1"], "degree"),
    (["run", "--degree", "1"], "degree"),
    (["run", "--grid", "0"], "--grid"),
    (["run", "--full", "all"], "--full"),
    (["figures", "--grid", "1"], "--grid"),
    (["bench", "--degrees", "8", "2"], "--degrees"),
])
def test_invalid_integers_give_clear_errors(argv, option, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert option in err and "Traceback" not in err


@pytest.mark.parametrize("argv, option", [
    (["coefficients", "--lam", "1", "--omega-f4", "plain"], "--omega-f4"),
    (["convergence", "--lam", "1", "--omega-f4", "plain"], "--omega-f4"),
    (["bench", "--omega-f4", "plain"], "--omega-f4"),
    (["figures", "--omega-f4", "plain"], "--omega-f4"),
    (["run", "--omega-f4", "plain"], "--omega-f4"),
    (["figures", "--no-files"], "--no-files"),
    (["run", "--no-files"], "--no-files"),
])
def test_unused_options_are_rejected(argv, option, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert option in capsys.readouterr().err


def test_option_table_matches_the_parser():
    """Every subcommand named in OPTION_USERS exists, and the parent options are everywhere."""
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    for users in cli.OPTION_USERS.values():
        assert set(users) <= set(sub.choices)
    for name, p in sub.choices.items():
        dests = {a.dest for a in p._actions}
        assert set(cli.OPTION_USERS) <= dests, name


def test_a_bug_keeps_its_traceback(monkeypatch):
    """Only input errors become a one-line 'error:'; a ValueError from a bug propagates."""
    import reduced.tables

    def broken(*a, **k):
        raise ValueError("an internal bug")

    monkeypatch.setattr(reduced.tables, "lambda_c", broken)
    with pytest.raises(ValueError, match="an internal bug"):
        main(["lambda-c", "--delta", "0.3", "--ca", "1", "--no-files"])


def test_quick_does_less_work():
    p = build_parser()
    full = coefficient_settings(p.parse_args(["coefficients", "--lam", "1"]))
    quick = coefficient_settings(p.parse_args(["coefficients", "--lam", "1", "--quick"]))
    assert quick["n_solves"] < full["n_solves"] / 4
    assert quick["max_order"] < full["max_order"]
    assert max(cli.QUICK_BENCH_DEGREES) < max(cli.DEFAULT_BENCH_DEGREES)
    from reduced.tables import SMALL_DELTAS, TABLE_DELTAS

    assert len(cli.QUICK_TABLES["deltas"]) < len(TABLE_DELTAS)
    assert len(cli.QUICK_TABLES["small_deltas"]) < len(SMALL_DELTAS)
    assert cli.QUICK_GRID < p.parse_args(["figures"]).grid
    assert cli.QUICK_GRID < p.parse_args(["run"]).grid


# ---------------------------------------------------------------- every subcommand


def test_tables_keys(outdir, capsys):
    r = _run_json(["tables", "--quick", "--no-plots", "--out", outdir] + SWEEP, capsys)
    for key in ("lambda_c0", "lambda_cinf"):
        e = r[key]
        for row in ("present", "lot"):
            assert isinstance(e[row]["slope"], float) and isinstance(e[row]["offset"], float)
        assert "Present" in e["paper"]
        assert {"slope", "offset"} <= set(e["corrected"])
        assert "stored" in e["corrected"]["source"]  # the stored reference says so
    assert os.path.exists(os.path.join(outdir, "tables.md"))


def test_lambda_c_keys_and_files(tmp_path, capsys):
    r = _run_json(["lambda-c", "--delta", "0.3", "--ca", "inf", "--out", str(tmp_path)], capsys)
    assert r["kind"] in ("fold", "hopf") and r["lambda_c"] > 0
    assert any(f.endswith(".md") for f in os.listdir(tmp_path))
    r = _run_json(["lambda-c", "--delta", "0.3", "--ca", "inf", "--omega-f4", "plain",
                   "--no-files", "--out", str(tmp_path / "none")], capsys)
    assert r["omega_in_f4"] is False  # --omega-f4 is honoured
    assert not (tmp_path / "none").exists()  # --no-files is honoured


def test_area_f4_moves_the_reduced_lambda_c(tmp_path, capsys):
    """--area-f4: the reduced model with the f4 part of the excess area (Ca -> inf: +2.1 at
    Δ = 0.1, docs/FINDINGS.md), said in the JSON."""
    plain = _run_json(["lambda-c", "--delta", "0.1", "--ca", "inf", "--no-files"], capsys)
    f4 = _run_json(["lambda-c", "--delta", "0.1", "--ca", "inf", "--area-f4", "--no-files"],
                   capsys)
    assert plain["area_f4"] is False and f4["area_f4"] is True
    assert f4["lambda_c"] - plain["lambda_c"] > 1.0


def test_full_motion_keys(tmp_path, capsys):
    """full-motion at a stable TT point (Δ = 0.1, λ = 1, Ca = 1, p = 6): both models say TT,
    with their inclinations; the full one through the sweep and its store."""
    r = _run_json(["full-motion", "--delta", "0.1", "--lam", "1", "--ca", "1", "--degree",
                   "6", "--t-max", "40", "--out", str(tmp_path), "--serial"], capsys)
    for model in ("full", "reduced"):
        assert {"kind", "period", "inclination"} <= set(r[model])
        assert r[model]["kind"] == "TT" and r[model]["period"] is None
    assert r["full"]["inclination"][0] == pytest.approx(r["reduced"]["inclination"][0],
                                                        abs=0.01)
    assert r["sweep"]["computed"] == 1
    assert any(f.startswith("full_motion") for f in os.listdir(tmp_path))


@pytest.mark.slow
def test_full_critical_rotation_keys(tmp_path, capsys):
    """full-critical-rotation at Δ = 0.05, Ca = 1, λ = 1, p = 4: the full and the reduced
    border in ω0/s0 beside each other; they differ at the reduced model's order, O(ε)
    relative (measured 9.022 against 8.785: 2.7%, ε = 0.22)."""
    r = _run_json(["full-critical-rotation", "--delta", "0.05", "--ca", "1", "--degree", "4",
                   "--serial", "--out", str(tmp_path)], capsys)
    assert {"omega_ratio", "kind", "error_estimate", "degree", "reduced"} <= set(r)
    assert r["kind"] in ("fold", "hopf") and r["degree"] == 4
    assert {"omega_ratio", "kind"} <= set(r["reduced"])
    assert r["omega_ratio"] == pytest.approx(r["reduced"]["omega_ratio"], rel=math.sqrt(0.05))


@pytest.mark.slow
def test_full_fig3_keys(tmp_path, capsys):
    """full-fig3 on one excess area, three λ at p = 4: per λ the full and both reduced
    inclinations and LOT; where both exist, full and reduced agree within the reduced
    model's order ε³ (the angle's error, docs/FINDINGS.md §3.4)."""
    r = _run_json(["full-fig3", "--deltas", "0.15", "--n", "3", "--degree", "4", "--serial",
                   "--out", str(tmp_path)], capsys)
    [cur] = r["curves"]
    assert cur["delta"] == 0.15 and cur["ca"] == 100.0 and cur["degree"] == 4
    assert len(cur["points"]) == 3
    eps3 = 0.15 ** 1.5
    for pt in cur["points"]:
        assert {"lam", "Lambda", "full", "full_f2", "tail", "resolved", "stable",
                "reduced_paper", "reduced_area_f4", "lot"} <= set(pt)
    first = cur["points"][0]
    assert first["lam"] == 0.0 and abs(first["full"] - first["reduced_paper"]) < eps3
    assert any(f == "full_fig3.png" for f in os.listdir(tmp_path))


@pytest.mark.slow
def test_full_diagrams_keys(tmp_path, capsys):
    """full-diagrams at one (Δ, S) at p = 4: the shear and the rotation border, full and
    reduced (both constraints), as Λ and Λ̃; the full and reduced borders agree within the
    reduced model's order, O(ε) relative (measured at p = 6: 1% to 7%, docs/diagrams.md)."""
    r = _run_json(["full-diagrams", "--deltas", "0.15", "--s-values", "15", "--degree", "4",
                   "--serial", "--out", str(tmp_path)], capsys)
    [sh], [ro] = r["shear"], r["rotation"]
    assert sh["S"] == 15.0 and ro["S_tilde"] == pytest.approx(30.0, rel=1e-12)
    for row, key in ((sh, "Lambda"), (ro, "Lambda_tilde")):
        assert set(row["reduced"]) == {"paper", "area_f4"}
        full, red = row["full"][key], row["reduced"]["paper"][key]
        assert full is not None and full == pytest.approx(red, rel=math.sqrt(0.15)), row
    assert "verdicts" in r and any(f.endswith(".png") for f in os.listdir(tmp_path))


@pytest.mark.slow
def test_full_phase_diagram_keys(tmp_path, capsys):
    """full-phase-diagram's keys on a run too short to classify (p = 6, 8 strain units): the
    VB/TB point is not located and says why; the reduced borders (both constraints) are."""
    r = _run_json(["full-phase-diagram", "--delta", "0.43", "--cas", "10", "--degree", "6",
                   "--t-max", "8", "--lam-tol", "1", "--lam-lo", "11", "--serial",
                   "--area-f4", "--out", str(tmp_path)], capsys)
    assert r["tt_border"] == []
    [vb] = r["vb_tb_border"]
    assert {"ca", "lambda", "kind", "error_estimate"} <= set(vb)
    assert vb["lambda"] is None and "undetermined" in vb["reason"]
    assert set(r["reduced"]) == {"tt_border", "vb_tb_border"}
    assert r["reduced_constraint"] == "area_f4"
    assert r["reduced"] == r["reduced_constraints"]["area_f4"]
    assert r["reduced"]["tt_border"][0]["lambda"] > 0
    assert any(f.endswith(".png") for f in os.listdir(tmp_path))


def test_coefficients_keys(outdir, capsys):
    r = _run_json(["coefficients", "--lam", "2", "--quick", "--degree", "8", "--out", outdir]
                  + SWEEP, capsys)
    assert set(r["coefficients"]) == {"a1", "b1", "a2", "b2", "c1", "c2", "d1"}
    for name, v in r["coefficients"].items():
        assert {"extracted", "paper", "rel_diff"} <= set(v)
        if name[0] in "ac":
            assert {"z0_part", "kappa_part"} <= set(v)
        assert v["verdict"] == "confirmed"
    assert r["n_solves"] == coefficient_settings(
        build_parser().parse_args(["coefficients", "--lam", "2", "--quick"]))["n_solves"]


def test_coefficients_no_files(tmp_path, capsys):
    _run_json(["coefficients", "--lam", "1", "--quick", "--degree", "6", "--no-files",
               "--store", str(tmp_path / "store"), "--out", str(tmp_path / "out")] + SWEEP,
              capsys)
    assert not (tmp_path / "out").exists()


def test_convergence_keys(outdir, capsys):
    r = _run_json(["convergence", "--lam", "1", "--quick", "--out", outdir] + SWEEP, capsys)
    assert len(r["eps"]) == len(r["err_F2"]) == len(r["err_F4"])
    assert r["order_F2"] > 2.9 and r["order_F4"] > 2.9


def test_bench_keys(outdir, capsys):
    r = _run_json(["bench", "--quick", "--out", outdir] + SWEEP, capsys)
    assert [row["degree"] for row in r["rows"]] == list(cli.QUICK_BENCH_DEGREES)
    for row in r["rows"]:
        assert row["seconds"] > 0 and 0 < row["error"] < 1


def test_figures_writes_its_figures(outdir, capsys):
    r = _run_json(["figures", "--quick", "--out", outdir] + SWEEP, capsys)
    for path in r["files"].values():
        assert os.path.getsize(path) > 0


@pytest.mark.slow
def test_run_quick(tmp_path, capsys):
    """``run --quick`` with the reduced model's f4 area (``--area-f4``): the extraction does
    not depend on the constraint, the tables say which one they used."""
    r = _run_json(["run", "--quick", "--area-f4", "--out", str(tmp_path)] + SWEEP, capsys)
    assert r["refuted"] == [] and r["undetermined"] == []
    assert r["numerators_equal_printed"] == 26 and r["area_f4"] is True
    text = (tmp_path / "errata.md").read_text()
    assert "FIT_RESIDUAL_TOL" in text and "INTEGER_TOL" in text
    assert "f4 area in the constraint" in (tmp_path / "tables.md").read_text()


def test_json_alone_on_stdout():
    """``--json`` prints exactly one JSON object on stdout (a fresh process, as a user runs it)."""
    env = dict(os.environ, PYTHONPATH=ROOT)
    r = subprocess.run([sys.executable, "-m", "validation", "lambda-c", "--delta", "0.2",
                        "--ca", "0", "--json", "--no-files"], capture_output=True, text=True,
                       env=env, cwd=ROOT, timeout=120)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["kind"] in ("fold", "hopf")


# ---------------------------------------------------------------- error paths


def _planted_sweep_error(*a, **k):
    from validation.engine.sweep import SweepError

    raise SweepError("1 of 2 tasks of 'x' failed:\n  task(delta=0.1): RuntimeError: planted",
                     failures=[("task(delta=0.1)", "RuntimeError: planted cause")],
                     results=[None, 1.0])


def _planted_extraction_error(*a, **k):
    from validation.bridge.extraction import ExtractionError

    raise ExtractionError("planted ill-conditioned fit")


def _planted_no_steady_state(*a, **k):
    import bim

    raise bim.NoSteadyState("no TT state at Δ = 3, λ = 0.139878, κ = 0.1: the branch ends")


def _planted_reduced_failure(*a, **k):
    raise RuntimeError("no TT fixed point at lam=1.0, delta=0.3, kappa_bar=0.5")


#: (argv, what to break: (module, attribute, replacement) or None, exit code, text the line says)
ERROR_PATHS = [
    (["tables", "--quick"], ("validation.tasks", "sweep_tables", _planted_sweep_error), 3,
     "1 task failed (1 finished"),
    (["lambda-c", "--delta", "0.3", "--ca", "1"],
     ("reduced.tables", "lambda_c", _planted_reduced_failure), 4,
     "no lambda_c at Delta = 0.3, Ca = 1"),
    (["lambda-c", "--delta", "13", "--ca", "1"], None, 2, "4*pi"),
    (["figures", "--delta", "13", "--quick"], None, 2, "--delta"),
    (["run", "--quick"], ("validation.report", "run_headline", _planted_extraction_error), 2,
     "planted ill-conditioned fit"),
    (["coefficients", "--lam", "1", "--quick"],
     ("validation.tasks", "sweep_coefficients", _planted_sweep_error), 3, "planted cause"),
    (["convergence", "--lam", "1", "--quick"],
     ("validation.tasks", "sweep_convergence", _planted_extraction_error), 2,
     "planted ill-conditioned fit"),
    (["bench", "--quick"], ("validation.bench", "run_bench", _planted_no_steady_state), 3,
     "NoSteadyState: no TT state"),
    (["full-lambda-c", "--delta", "3.5", "--ca", "1", "--degree", "4"], None, 2,
     "MAX_EXCESS_AREA"),
    (["full-tables", "--deltas", "0.01", "0.02"], None, 2, "three excess areas"),
    (["full-tables", "--deltas", "0.01", "0.02", "3.5"], None, 2, "MAX_EXCESS_AREA"),
    (["full-motion", "--delta", "3.5", "--lam", "1", "--ca", "1", "--degree", "4"], None, 2,
     "MAX_EXCESS_AREA"),
    (["full-phase-diagram", "--delta", "3.5", "--degree", "4"], None, 2, "MAX_EXCESS_AREA"),
    (["full-critical-rotation", "--delta", "3.5", "--ca", "1", "--degree", "4"], None, 2,
     "MAX_EXCESS_AREA"),
    (["full-fig3", "--deltas", "0.15", "3.5", "--degree", "4"], None, 2, "MAX_EXCESS_AREA"),
    (["full-diagrams", "--deltas", "0.15", "3.5", "--degree", "4"], None, 2, "MAX_EXCESS_AREA"),
    (["tt-angle", "--delta", "3", "--lam", "2", "--ca", "10"],
     ("bim", "tank_treading", _planted_no_steady_state), 4,
     "no steady TT state at Delta = 3, lambda = 2, Ca = 10, p = 8"),
]


@pytest.mark.parametrize("argv, broken, code, text", ERROR_PATHS,
                         ids=[" ".join(a[0][:3]) for a in ERROR_PATHS])
def test_each_subcommand_error_is_one_line_naming_the_inputs(argv, broken, code, text, capsys,
                                                              monkeypatch, tmp_path):
    import importlib

    if broken is not None:
        monkeypatch.setattr(importlib.import_module(broken[0]), broken[1], broken[2])
    rc = main(argv + ["--out", str(tmp_path), "--quiet", *SWEEP_IF_SWEEP(argv[0])])
    err = capsys.readouterr().err
    errors = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert rc == code, err
    # the command never ends in a traceback; a task that fails inside a sweep is reported by the
    # engine as it happens (docs/sweeps.md: inputs, cause and the task's own traceback)
    assert "Traceback" not in err.replace(err[err.find("sweep: task FAILED"):], "") \
        if "sweep: task FAILED" in err else "Traceback" not in err
    assert len(errors) == 1 and err.rstrip().endswith(errors[0]), err  # one line, the last
    assert errors[0].startswith(f"error: {' '.join(argv)}"), errors
    assert text in errors[0], errors[0]


def SWEEP_IF_SWEEP(command):  # noqa: N802 - reads as a constant in the call above
    return ["--serial"] if command in cli.SWEEP_COMMANDS else []


def test_every_subcommand_has_an_error_path_test():
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    assert {a[0][0] for a in ERROR_PATHS} == set(sub.choices)


def test_exit_codes_are_distinct_and_documented():
    codes = (cli.EXIT_USAGE, cli.EXIT_SWEEP, cli.EXIT_NO_SOLUTION, cli.EXIT_INTERRUPTED)
    assert len(set(codes)) == len(codes) and 0 not in codes
    for c in codes:
        assert f"- {c} " in cli.__doc__ or f"- {c}:" in cli.__doc__


@pytest.mark.slow
def test_tt_angle_without_a_steady_state_says_so_in_the_users_terms():
    """The issue's case (about a minute): no traceback, one line, the user's λ = 2."""
    r = subprocess.run([sys.executable, "-m", "validation", "tt-angle", "--delta", "3", "--lam",
                        "2", "--ca", "10", "--no-files"], capture_output=True, text=True,
                       cwd=ROOT, timeout=600)
    assert r.returncode == cli.EXIT_NO_SOLUTION, r.stderr[-2000:]
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in r.stderr
    assert lines[0].startswith("error: tt-angle --delta 3 --lam 2 --ca 10: ")
    assert "lambda = 2, Ca = 10" in lines[0]


def test_sweeps_log_the_documented_errors_by_their_cause(tmp_path):
    # the names the engine matches (module.QualName) are built from the classes the CLI catches
    import bim
    from validation.studies.shape import UnresolvedShapeError

    args = cli.build_parser().parse_args(["tables", "--serial", "--store", str(tmp_path)])
    with cli._sweeper(args) as sw:
        assert {"bim.errors.NoSteadyState", "bim.errors.EvolutionError",
                "validation.studies.shape.UnresolvedShapeError",
                "validation.bridge.extraction.ExtractionError"} == set(sw.expected_errors)
    usage, no_answer = cli.documented_errors()
    assert UnresolvedShapeError in usage and bim.NoSteadyState in no_answer
