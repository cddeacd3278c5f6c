"""The study scripts' bookkeeping (no full solves): what they read back, what they recompute."""

import importlib.util
import math
import os

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _script(name):
    spec = importlib.util.spec_from_file_location(name, os.path.join(ROOT, "scripts",
                                                                     f"{name}.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


class _Recorder:
    """A sweeper that answers every task with a marker and records the inputs."""

    def __init__(self):
        self.calls = []

    def map(self, fn, inputs, desc=""):
        self.calls += list(inputs)
        return [dict(kw, rows=[{"lam": kw["lams"][0], "computed": True}]) for kw in inputs]


def _assembly():
    """An assembly with one stored curve (Δ = 0.05, Ca = 10) and one not computed."""
    row = {"delta": 0.05, "ca": 10.0, "full": 0.7, "full_f2": 0.69, "tail": 1e-6,
           "residual": 1e-11}
    conv = {"delta": 0.01, "lam": 1.0, "ca": 10.0, "full": 0.75, "full_f2": 0.75,
            "tail": 1e-8, "residual": 1e-12}
    missing = {"delta": 0.42, "kappa_bar": math.sqrt(0.42) / 10.0, "degree": 12,
               "lams": [0.0, 1.0], "classes": []}
    return {"angles": {"degree": 8, "convergence": [{"rows": [conv]}],
                       "curves": [dict(row, lam=0.0), dict(row, lam=2.0, full=0.6),
                                  dict(row, lam=4.0, full=None)]},
            "not_computed": [missing]}, missing


def test_complete_reads_stored_curves_back_and_computes_only_the_missing_ones():
    from validation.studies import angles_store as mod
    from validation.studies.full_points import full_branch_scan, full_tt_angle

    data, missing = _assembly()
    rec = _Recorder()
    sw = mod.FromData(data, rec)
    stored = {"delta": 0.05, "kappa_bar": math.sqrt(0.05) / 10.0, "degree": 12,
              "lams": [0.0, 2.0, 4.0], "classes": []}
    out = sw.map(full_branch_scan, [stored, dict(missing)])
    assert rec.calls == [missing]  # only the curve listed as not computed is run
    assert [r["lam"] for r in out[0]["rows"]] == [0.0, 2.0]  # λ = 4 had no full value
    assert [r["inclination"] for r in out[0]["rows"]] == [0.7, 0.6]
    assert out[1]["rows"][0]["computed"] and sw.computed == [out[1]]
    # the convergence tasks come back from the assembly, not from a solve
    conv = sw.map(full_tt_angle, [{"delta": 0.01, "lam": 1.0, "ca": 10.0, "degree": 8,
                                   "check": False}])
    assert conv[0]["inclination"] == 0.75 and rec.calls == [missing]


def test_complete_and_store_are_exclusive(tmp_path):
    mod = _script("full_angles_from_store")
    with pytest.raises(SystemExit):
        mod.main(["--data", str(tmp_path / "x.json")])
    with pytest.raises(SystemExit):
        mod.main([str(tmp_path), "--complete"])



def test_merge_keeps_the_stored_rows_not_recomputed_and_lists_the_commands():
    from validation.engine.output import command_history, merge_rows

    old = [{"delta": 0.01, "p": 6, "v": 1}, {"delta": 0.02, "p": 6, "v": 2}]
    new = [{"delta": 0.02, "p": 6, "v": 3}, {"delta": 0.05, "p": 8, "v": 4}]
    out = merge_rows(old, new, lambda r: (r["delta"], r["p"]))
    assert [r["v"] for r in out] == [1, 3, 4]
    assert command_history("a", "b") == ["a", "b"]
    assert command_history(["a", "b"], "c") == ["a", "b", "c"]
    from validation.engine.output import history

    assert history({"n": 1}, {"n": 2}) == [{"n": 1}, {"n": 2}]  # settings: dicts, not keys
    assert history([{"n": 1}], {"n": 2}) == [{"n": 1}, {"n": 2}]


def _terms_result():
    rows = []
    for d, red, full, con in ((0.01, 47.35, 50.52, 50.08), (0.02, 33.44, 36.6, 33.9)):
        rows += [{"delta": d, "name": "reduced", "direction": "base", "lambda_c": red},
                 {"delta": d, "name": "full", "direction": "base", "lambda_c": full},
                 {"delta": d, "name": "constraint", "direction": "into reduced",
                  "lambda_c": con}]
    rows.append({"delta": 0.01, "name": "full, degree 8", "direction": "check",
                 "hydro_degree": 8, "lambda_c": 50.50})
    from validation.studies.termwise import swap_summary

    return {"kappa_bar": 2e-3, "hydro_degree": 4, "rows": rows,
            "summary": {str(k): v for k, v in swap_summary(rows).items()}, "seconds": 10.0,
            "command": "python scripts/full_cainf_terms.py", "machine": "2 cores"}


def test_cainf_terms_reading_is_generated_with_its_threshold(tmp_path):
    from validation.studies.cainf_terms import terms_markdown

    mod = _script("full_cainf_terms")
    res = _terms_result()
    text = terms_markdown(res)
    # 2.73 of 3.17 at Δ = 0.01 is above MAJOR_SHARE, 0.46 of 3.16 at Δ = 0.02 is not
    assert "the constraint moves λ_c∞ by more than 50% of the gap (MAJOR_SHARE) at Δ = 0.01 " \
        "(86%), of the 2 Δ computed" in text
    assert "| into reduced: constraint | +2.730 (86%) | +0.460 (15%) |" in text
    assert "degree 8: λ_c∞ = 50.5000 (-0.0200 from degree 4)" in text
    assert "out of full: no single part" in text
    data = tmp_path / "terms.json"
    import json

    data.write_text(json.dumps(res))
    plot = tmp_path / "terms.png"
    assert mod.main(["--replot", "--data", str(data), "--out", str(tmp_path),
                     "--plot", str(plot)]) == 0
    assert plot.stat().st_size > 0 and (tmp_path / "full_cainf_terms.md").exists()
    assert (tmp_path / "terms_growth.png").stat().st_size > 0
