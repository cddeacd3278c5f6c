"""Tables 1-2 machinery, the asymptotic slopes against Lebedev et al., and the figures."""

import json
import math

import numpy as np
import pytest

from reduced.figures import plot_phase_diagram, plot_tt_angle
from reduced.lot import LEBEDEV_SLOPE_C0, LEBEDEV_SLOPE_CINF, LOT_OFFSET, LOT_SLOPE
from reduced.stability import lambda_c_ca
from reduced.tables import (
    SMALL_DELTAS,
    fit_lambda_c,
    fit_small_delta,
    paper_tables,
    tables,
    tables_markdown,
)

FIT_TOL = 1e-10  # least squares on exact synthetic data
# small-Δ fits of λ_c (Δ = 2.5e-4..8e-3) against the closed forms; measured deviations 1e-4
ASYMPTOTIC_SLOPE_TOL = 2e-3


def test_fits_on_synthetic_data():
    d = np.array([0.01, 0.02, 0.05, 0.1, 0.2, 0.43])
    e = np.sqrt(d)
    f = fit_lambda_c(d, 3.0 / e + 2.0 + 0.5 * e)
    a = f["asymptotic"]
    assert abs(a["slope"] - 3) < FIT_TOL and abs(a["offset"] - 2) < FIT_TOL
    assert abs(a["eps_coeff"] - 0.5) < FIT_TOL
    # the straight line absorbs the curvature: its offset is biased
    assert abs(f["offset"] - 2) > 0.05
    s = fit_small_delta(d, 3.0 / e + 2.0 + 0.5 * e - 0.25 * d)
    assert abs(s["slope"] - 3) < FIT_TOL and abs(s["eps2_coeff"] + 0.25) < FIT_TOL


@pytest.mark.slow
def test_tables_structure_small():
    r = tables(progress=False, deltas=(0.1, 0.2, 0.3), small_deltas=(), omega_variants=False)
    json.dumps(r)  # JSON-serialisable
    paper = paper_tables()
    for key, kind in (("lambda_c0", "fold"), ("lambda_cinf", "hopf")):
        e = r[key]
        assert e["lot"]["slope"] == LOT_SLOPE and e["lot"]["offset"] == LOT_OFFSET
        assert e["paper"] == paper[key]
        assert e["present"]["kind"] == [kind]
        pts = e["present"]["points"]
        assert [p["delta"] for p in pts] == [0.1, 0.2, 0.3]
        again = lambda_c_ca(0.2, 0.0 if key == "lambda_c0" else math.inf).lambda_c
        assert pts[1]["lambda_c"] == again
    md = tables_markdown(r)
    assert "Table 1" in md and "Table 2" in md and "paper: Present" in md


def test_paper_values_file():
    p = paper_tables()
    assert "source" in p
    assert p["lambda_c0"]["Present"] == {"slope": 3.89, "offset": 1.54, "row": "Present"}
    assert p["lambda_cinf"]["Present"]["slope"] == 4.76


@pytest.mark.slow
def test_asymptotic_slopes_match_lebedev():
    """λ_c^(−1) of the cubic theory equals the O(ε) theories' closed forms (Lebedev et al.)."""
    for ca, ref in ((0.0, LEBEDEV_SLOPE_C0), (math.inf, LEBEDEV_SLOPE_CINF)):
        lc = [lambda_c_ca(d, ca).lambda_c for d in SMALL_DELTAS]
        fit = fit_small_delta(SMALL_DELTAS, lc)
        assert abs(fit["slope"] - ref) < ASYMPTOTIC_SLOPE_TOL, (ca, fit["slope"], ref)


def test_figures_small(tmp_path):
    d = plot_phase_diagram(tmp_path / "pd.png", delta=0.3, ca_values=[1.0, 10.0],
                           lam_values=[2.0, 14.0], progress=False, t_transient=100,
                           t_window=60)
    assert (tmp_path / "pd.png").stat().st_size > 1000
    assert d["kind"][0] == ["TT", "TT"] and all(k in ("TB", "VB", "blowup") for k in d["kind"][1])
    a = plot_tt_angle(tmp_path / "angle.png", deltas=(0.15,), ca=100.0, n=4)
    angles = [p["angle_deg"] for p in a["curves"][0]["points"]]
    assert (tmp_path / "angle.png").stat().st_size > 1000
    assert all(0 <= x < 45 for x in angles) and angles == sorted(angles, reverse=True)
