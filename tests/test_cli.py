"""The command-line contract of docs/interface.md: every subcommand runs and prints the documented keys.

Each subcommand is run once (quick settings, serial sweep, files under a temporary folder) and its
JSON checked against docs/interface.md; options a subcommand does not use are rejected,
``--quick`` does less work, invalid integers give clear errors, and only input errors become a
one-line "error:" (a bug keeps its traceback).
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
    r = _run_json(["run", "--quick", "--out", str(tmp_path)] + SWEEP, capsys)
    assert r["refuted"] == [] and r["undetermined"] == []
    assert r["numerators_equal_printed"] == 26
    text = (tmp_path / "errata.md").read_text()
    assert "FIT_RESIDUAL_TOL" in text and "INTEGER_TOL" in text


def test_json_alone_on_stdout():
    """``--json`` prints exactly one JSON object on stdout (a fresh process, as a user runs it)."""
    env = dict(os.environ, PYTHONPATH=ROOT)
    r = subprocess.run([sys.executable, "-m", "validation", "lambda-c", "--delta", "0.2",
                        "--ca", "0", "--json", "--no-files"], capture_output=True, text=True,
                       env=env, cwd=ROOT, timeout=120)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["kind"] in ("fold", "hopf")
