"""The stored cross-Δ diagrams (data/full_diagrams.json, ``python scripts/full_diagrams.py
--workers 2``) pinned: the reduced borders are recomputed (seconds), the verdicts follow from
the stored rows, one full point is rerun (its p = 6 λ_c, about 15 s), and the docs print the
stored spreads."""

import json
import math
from pathlib import Path

import pytest

from validation.studies.diagrams import diagram_inputs, diagram_verdicts
from validation.studies.reduced_points import lambda_c_point

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data" / "full_diagrams.json"


def _stored():
    with open(DATA) as fh:
        return json.load(fh)


def test_reduced_shear_borders_are_recomputed():
    for row in _stored()["shear"]:
        for name, a4 in (("paper", False), ("area_f4", True)):
            want = row["reduced"][name]["lambda"]
            if want is not None:
                got = lambda_c_point(row["delta"], row["ca"], area_f4=a4)[0]
                assert got == pytest.approx(want, rel=1e-12), (row["delta"], row["S"], name)


def test_verdicts_follow_from_the_stored_rows():
    st = _stored()
    assert diagram_verdicts(st["shear"], st["rotation"]) == st["verdicts"]


@pytest.mark.slow
def test_one_full_point_is_rerun():
    """The p = 6 shear task at the first (Δ, S), with the stored study's inputs: its λ_c within
    the location errors of the two runs."""
    from validation.studies.full_points import full_lambda_c_kappa

    st = _stored()
    inp = diagram_inputs(st["settings"])
    n = len(inp["points"])
    kw = inp["shear"][n]  # the check degree's first task
    row = st["shear"][0]
    assert kw["degree"] == st["settings"]["check_degree"] and kw["delta"] == row["delta"]
    r = full_lambda_c_kappa(**kw)
    stored = row["full"]["check_lambda"]
    assert r["lambda_c"] == pytest.approx(stored, abs=2 * r["error_estimate"] + 1e-12)


def test_docs_print_the_stored_full_borders():
    text = (ROOT / "docs" / "diagrams.md").read_text()
    for row in _stored()["shear"]:
        lam = row["full"]["Lambda"]
        if lam is not None and math.isfinite(lam):
            assert f"{lam:.3f}" in text, (row["delta"], row["S"])
