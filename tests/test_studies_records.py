"""The library side of the study scripts: portable records, the angle study from a store, the
Fig. 1 border from a store, the stored λ_c0 fits and Fig. 1 task seconds recomputed."""

import hashlib
import json
import math
from pathlib import Path

import pytest

from validation.engine.store import ResultStore
from validation.studies.records import OUTSIDE, command_line, portable_path, portable_settings

ROOT = Path(__file__).resolve().parents[1]


def test_portable_path_keeps_no_machine_folder(tmp_path):
    assert portable_path(ROOT / "data" / "x.json", ROOT) == "data/x.json"
    assert portable_path("out/store", ROOT) == "out/store"  # relative: as given
    assert portable_path(tmp_path / "s", ROOT) == f"{OUTSIDE}/s"
    assert portable_path(None, ROOT) is None
    st = portable_settings({"store": str(tmp_path / "st"), "data": str(ROOT / "data/a.json"),
                            "n": 3, "label": "x"}, ROOT)
    assert st == {"store": f"{OUTSIDE}/st", "data": "data/a.json", "n": 3, "label": "x"}
    cmd = command_line("scripts/s.py", ["--data", str(tmp_path / "d.json"),
                                        f"--out={ROOT / 'out'}", "--n", "3"], ROOT)
    assert cmd == f"python scripts/s.py --data {OUTSIDE}/d.json --out=out --n 3"
    assert str(tmp_path) not in cmd


def _put(rs, fn, inputs, value, version="v1", stored=1.0):
    k = hashlib.sha256(f"{fn}{json.dumps(inputs, sort_keys=True)}{stored}".encode()).hexdigest()
    rs.put(k, value, {"fn": fn, "inputs": inputs, "code_version": version,
                      "degree": inputs.get("degree"), "stored": stored})
    return k


def test_stored_only_verifies_checksums_and_matches_by_function_name(tmp_path):
    from validation.studies.angles_store import NOT_COMPUTED, StoredOnly
    from validation.studies.full_points import full_branch_scan, full_tt_angle

    rs = ResultStore(tmp_path)
    kw = {"delta": 0.01, "lam": 1.0, "ca": 10.0, "degree": 8, "check": False}
    _put(rs, "validation.full.full_tt_angle", kw, {"inclination": 0.7})  # an older module
    bad = _put(rs, "validation.studies.full.full_tt_angle", dict(kw, lam=2.0), {"x": 1}, "v2")
    p = rs.path(bad)
    raw = bytearray(p.read_bytes())
    raw[-2] ^= 0xFF  # the payload no longer matches its checksum
    p.write_bytes(bytes(raw))
    sw = StoredOnly(tmp_path)
    assert sw.corrupt == [bad] and p.exists()  # skipped, the store left as it is
    assert sw.map(full_tt_angle, [kw]) == [{"inclination": 0.7}]
    assert set(sw.versions.values()) == {"v1"}
    scan = {"delta": 0.05, "kappa_bar": 0.02, "degree": 12, "lams": [0.0], "classes": []}
    out = sw.map(full_branch_scan, [scan])
    assert sw.missing == [scan] and out[0]["ended"]["failure"] == NOT_COMPUTED


def test_border_from_store_takes_the_newest_entry_of_each_task(tmp_path):
    from validation.studies.fig1 import QUICK_FIG1, border_inputs
    from validation.studies.study_runs import border_from_store

    rs = ResultStore(tmp_path)
    inputs = border_inputs(QUICK_FIG1)
    with pytest.raises(LookupError):
        border_from_store(tmp_path, QUICK_FIG1)
    for i, kw in enumerate(inputs):
        _put(rs, "validation.studies.full.full_lambda_c_kappa", kw, {"i": i, "new": False},
             "old", stored=1.0)
        _put(rs, "validation.studies.full_points.full_lambda_c_kappa", kw,
             {"i": i, "new": True}, "new", stored=2.0)
    _put(rs, "validation.studies.full_points.full_branch_scan", inputs[0], {"no": 1},
         stored=9.0)
    values, versions, entries = border_from_store(tmp_path, QUICK_FIG1)
    assert [v["i"] for v in values] == list(range(len(inputs)))
    assert all(v["new"] for v in values) and versions == ["new"]
    assert [e["stored"] for e in entries] == [2.0] * len(inputs)


def test_lambda_c0_fits_recomputed_from_the_stored_rows_equal_the_stored_ones():
    from validation.studies.degree_study import lambda_c0_record

    stored = json.loads((ROOT / "data" / "full_lambda_c0.json").read_text())
    out = json.loads(json.dumps(lambda_c0_record([], {}, 0.0, "now", stored["machine"],
                                                 old=json.loads(json.dumps(stored))),
                                default=float))
    for key in ("rows", "best", "fits", "reduced_fixed_slope", "closed_form_slope"):
        assert out[key] == stored[key], key
    assert out["command"][-1] == "now" and out["wall_seconds"] == stored["wall_seconds"]


def test_fig1_task_seconds_of_the_stored_result_equal_the_stored_ones():
    from validation.studies.study_runs import fig1_task_seconds

    stored = json.loads((ROOT / "data" / "full_fig1.json").read_text())
    assert fig1_task_seconds(stored) == stored["task_seconds"]


def test_cainf_grid_and_merge():
    from validation.studies.cainf import cainf_grid, cainf_record

    grid = cainf_grid([0.01, 0.02], [6, 8], [2e-3, 5e-4], [0.01])
    assert [(g["delta"], g["degree"], g["kappa_bar"]) for g in grid] == [
        (0.01, 6, 2e-3), (0.01, 6, 5e-4), (0.01, 8, 2e-3), (0.02, 6, 2e-3), (0.02, 8, 2e-3)]
    old = cainf_record("points", [dict(grid[0], lambda_c=1.0), dict(grid[1], lambda_c=2.0)],
                       {"0.01": 5.0}, {"n": 1}, 10.0, {}, "a", "2 cores")
    new = cainf_record("points", [dict(grid[1], lambda_c=3.0)], {"0.02": 6.0}, {"n": 2}, 5.0,
                       {}, "b", "2 cores", old=old)
    assert [p["lambda_c"] for p in new["points"]] == [1.0, 3.0]
    assert new["reduced"] == {"0.01": 5.0, "0.02": 6.0} and new["wall_seconds"] == 15.0
    assert new["command"] == ["a", "b"] and new["settings"] == [{"n": 1}, {"n": 2}]


def test_study_settings_parts():
    from validation.studies.full import FULL_STUDY
    from validation.studies.study_runs import study_data_name, study_settings

    assert study_settings("angles")["lc_deltas"] == ()
    assert study_settings("lambda_c")["angle_deltas"] == () == \
        study_settings("lambda_c")["curve_deltas"]
    assert study_settings("all") == FULL_STUDY
    assert study_data_name("angles") == "full_angles.json"
    assert study_data_name("all", quick=True) == "full_study_quick.json"
    with pytest.raises(ValueError):
        study_settings("other")


def test_speed_reference_differences():
    import numpy as np

    from validation.benchmarks.speed_reference import largest_differences

    ref = {"a": np.array([1.0, -2.0]), "b": np.array([4.0])}
    d = largest_differences({"a": np.array([1.0, -2.5]), "b": np.array([4.0])}, ref)
    assert d == {"a": 0.25, "b": 0.0}
    assert math.isclose(largest_differences(ref, ref)["a"], 0.0)


class _Sweeper:
    """Answers the branch scans with one row and counts them; has the sweeper's ``stats``."""

    def __init__(self):
        self.calls, self.stats = [], {"tasks": 0}

    def map(self, fn, inputs, desc=""):
        self.calls += list(inputs)
        self.stats["tasks"] += len(inputs)
        return [dict(kw, rows=[{"lam": kw["lams"][0], "inclination": 0.6,
                                "f2_inclination": 0.61, "tail": 1e-6, "residual": 1e-12}],
                     crossings=[], ended=None, seconds=5.0) for kw in inputs]


def test_complete_angles_computes_the_listed_curves_and_records_their_version():
    import numpy as np

    from validation.engine.sweep import Task
    from validation.studies.angles_store import complete_angles
    from validation.studies.full_points import full_branch_scan
    from validation.tasks import lambda_c_point

    st = {"angle_deltas": (0.01,), "angle_lams": (1.0,), "angle_cas": (10.0,),
          "angle_degree": 8, "curve_deltas": (0.05,), "curve_cas": (10.0,), "curve_n": 2,
          "curve_degree": 12}
    grid = [float(x) for x in np.linspace(0.0, 0.9 * lambda_c_point(0.05, 10.0)[0], 2)]
    scan = {"delta": 0.05, "kappa_bar": math.sqrt(0.05) / 10.0, "degree": 12, "lams": grid,
            "classes": []}
    conv = {"delta": 0.01, "lam": 1.0, "ca": 10.0, "full": 0.75, "full_f2": 0.75,
            "tail": 1e-8, "residual": 1e-12}
    old = {"angles": {"degree": 8, "convergence": [{"rows": [conv]}], "curves": []},
           "not_computed": [scan], "wall_seconds": 100.0, "code_versions": ["v0"],
           "note": "n"}
    sw = _Sweeper()
    out = complete_angles(old, sw, settings=st)
    assert sw.calls == [scan] and out["not_computed"] == []
    assert out["wall_seconds"] == 105.0
    assert out["code_versions"] == sorted({"v0", Task(full_branch_scan, scan).code_version()})
    assert out["completed"]["curves"] == [{k: scan[k] for k in ("delta", "kappa_bar",
                                                                 "degree")}]
    assert [r["full"] for r in out["angles"]["curves"]] == [0.6, None]
    assert out["angles"]["convergence"][0]["rows"][0]["full"] == 0.75
