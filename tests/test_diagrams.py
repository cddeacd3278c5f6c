"""validation.studies.diagrams and the S, S̃, Λ̃ helpers of reduced.lot: the formulas, the study's
grid and settings, the verdicts on synthetic rows, the recording of failed points, and the
quick study (one Δ, two S, p = 6) with its Markdown and plot (the full study takes hours:
scripts/full_diagrams.py)."""

import math

import numpy as np
import pytest

from reduced.lot import (
    PLANAR_S_FACTOR,
    SHEAR_S_FACTOR,
    big_lambda,
    big_lambda_tilde,
    ca_from_planar_s_tilde,
    ca_from_shear_s,
    lot_lambda_c,
    planar_s_tilde,
    shear_s,
)
from validation.studies import diagrams as dg
from validation.studies.full_points import full_critical_rotation

#: round trips S -> Ca -> S of closed forms in floating point
ROUND_TRIP_RTOL = 1e-14
#: the Ca range the study's S grid must keep for every Δ (the brief: ~0.5 … 100)
CA_RANGE = (0.5, 100.0)
#: largest |reduced − full| of Λ_c accepted in the quick study (Δ = 0.15, p = 6), per
#: constraint; measured 0.020 / 0.054 (paper's, S = 15 / 80) and 0.025 / 0.014 (f4 area)
SHEAR_GAP_TOL = {"paper": 0.08, "area_f4": 0.04}
#: largest |reduced − full| of Λ̃_c accepted in the quick study (Δ = 0.15, p = 6, λ = 1), per
#: constraint; measured 0.012 / 0.102 (paper's, S̃ = 30 / 160) and 0.018 / 0.003 (f4 area)
ROTATION_GAP_TOL = {"paper": 0.15, "area_f4": 0.03}
#: the rotation border of the quick study lies within this relative distance of its small-Δ
#: limit √2: measured Λ̃_c = 1.3865 and 1.4370 (−2.0%, +1.6%)
SMALL_DELTA_BORDER_RTOL = 0.05


@pytest.mark.parametrize("delta", [0.01, 0.15, 0.43])
@pytest.mark.parametrize("ca", [0.5, 3.0, 100.0])
def test_s_and_s_tilde_formulas_and_round_trips(delta, ca):
    assert SHEAR_S_FACTOR == pytest.approx(7 * math.pi / (3 * math.sqrt(3)), rel=1e-15)
    assert PLANAR_S_FACTOR == pytest.approx(14 * math.pi / (3 * math.sqrt(3)), rel=1e-15)
    s = shear_s(ca, delta)
    assert s == pytest.approx(7 * math.pi / (3 * math.sqrt(3)) * ca / delta, rel=1e-15)
    assert ca_from_shear_s(s, delta) == pytest.approx(ca, rel=ROUND_TRIP_RTOL)
    st = planar_s_tilde(ca, delta)
    assert st == pytest.approx(2 * s, rel=1e-15)  # Ca in shear is built on γ̇ = 2 s0
    assert ca_from_planar_s_tilde(st, delta) == pytest.approx(ca, rel=ROUND_TRIP_RTOL)


def test_lambda_tilde_and_the_borders_the_code_states():
    from bim.stability import lot_omega_ratio

    for delta in (0.15, 0.24, 0.43):
        for lam in (0.0, 1.0, 4.0):
            assert big_lambda_tilde(1.0, lam, delta) == big_lambda(lam, delta)  # shear: Λ̃ = Λ
            assert big_lambda_tilde(2.5, lam, delta) == pytest.approx(
                2.5 * 4 / math.sqrt(30 * math.pi) * (1 + 23 * lam / 32) * math.sqrt(delta),
                rel=1e-15)
            # the leading-order border in both planes is 1 ...
            assert big_lambda_tilde(lot_omega_ratio(delta, lam), lam, delta) == \
                pytest.approx(dg.LOT_BORDER, rel=1e-14)
        assert big_lambda(lot_lambda_c(delta), delta) == pytest.approx(dg.LOT_BORDER, rel=1e-14)
    # ... and the measured small-Δ rotation border is √2
    assert dg.SMALL_DELTA_ROTATION_BORDER == pytest.approx(math.sqrt(2.0), rel=1e-15)


@pytest.mark.parametrize("bad", [
    lambda: shear_s(0.0, 0.2), lambda: shear_s(1.0, -0.1), lambda: ca_from_shear_s(-1, 0.2),
    lambda: planar_s_tilde(math.inf, 0.2), lambda: ca_from_planar_s_tilde(math.nan, 0.2),
    lambda: big_lambda_tilde(-1.0, 1.0, 0.2)])
def test_helpers_refuse_bad_input(bad):
    with pytest.raises(ValueError):
        bad()


def test_the_study_grid_keeps_ca_in_range_and_s_tilde_is_twice_s():
    inp = dg.diagram_inputs()
    cas = [ca for _, _, ca in inp["points"]]
    assert CA_RANGE[0] <= min(cas) and max(cas) <= CA_RANGE[1]
    assert len(dg.DIAGRAM_STUDY["s_values"]) == 6
    assert np.all(np.diff(np.log(dg.DIAGRAM_STUDY["s_values"])) > 0)
    # two λ_c tasks per point (p = 8 and its check p = 6), one rotation task with its check
    assert len(inp["shear"]) == 2 * len(inp["points"]) == 36
    assert {t["degree"] for t in inp["shear"]} == {8, 6}
    assert all(t["check_degree"] == 6 for t in inp["rotation"])
    for d, s, ca in inp["points"]:
        assert shear_s(ca, d) == pytest.approx(s, rel=ROUND_TRIP_RTOL)
        assert planar_s_tilde(ca, d) == pytest.approx(2 * s, rel=ROUND_TRIP_RTOL)


@pytest.mark.parametrize("settings, words", [
    ({"deltas": (-0.1,)}, "excess area"),
    ({"s_values": (0.0, 10.0)}, "S values"),
    ({"s_values": ()}, "at least one"),
    ({"degree": 6, "check_degree": 8}, "check_degree"),
    ({"lam": -1.0}, "lam"),
    ({"cas": (1.0,)}, "unknown"),
])
def test_bad_settings_give_a_clear_value_error_before_any_computation(settings, words):
    with pytest.raises(ValueError, match=words):
        dg.diagrams_study(settings=settings)


def _row(delta, s, big, err, resolved=True):
    full = {"Lambda": big, "Lambda_error": err, "resolved": resolved}
    red = {"Lambda": None if big is None else big + 0.01, "Lambda_error": 1e-7}
    return {"delta": delta, "S": s, "full": full, "reduced": {"paper": red, "area_f4": red}}


def _rot(row):
    f = row["full"]
    r = row["reduced"]["paper"]
    red = {"Lambda_tilde": r["Lambda"], "Lambda_tilde_error": 1e-7}
    return {"delta": row["delta"], "S": row["S"],
            "full": {"Lambda_tilde": f["Lambda"], "Lambda_tilde_error": f["Lambda_error"],
                     "resolved": f["resolved"]},
            "reduced": {"paper": red, "area_f4": red}}


def test_verdicts_compare_the_spread_with_the_combined_error():
    """S = 10: spread 0.1 against errors 0.01 (combined 0.014): Δ matters; S = 20: spread 0.02
    against 0.01: it does not; S = 30: one Δ failed, so one value and no verdict there."""
    rows = [_row(0.15, 10.0, 0.80, 0.01), _row(0.43, 10.0, 0.90, 0.01),
            _row(0.15, 20.0, 0.95, 0.01), _row(0.43, 20.0, 0.97, 0.01, resolved=False),
            _row(0.15, 30.0, 1.00, 0.01), _row(0.43, 30.0, None, None)]
    v = dg.diagram_verdicts(rows, [_rot(r) for r in rows])
    for name in ("shear", "rotation"):
        per = {r["S"]: r for r in v[name]["full"]["per_s"]}
        assert per[10.0]["spread"] == pytest.approx(0.1)
        assert per[10.0]["combined_error"] == pytest.approx(0.01 * math.sqrt(2))
        assert per[10.0]["delta_matters"] is True
        assert per[20.0]["delta_matters"] is False and per[20.0]["unresolved"] == [0.43]
        assert per[30.0]["delta_matters"] is None and per[30.0]["missing"] == [0.43]
        assert v[name]["full"]["summary"] == {"n_judged": 2, "n_delta_matters": 1,
                                              "max_spread": pytest.approx(0.1),
                                              "min_spread": pytest.approx(0.02)}
        assert v[name]["gap_reduced_full"]["paper"] == pytest.approx(0.01)
        assert v[name]["range"] == [0.8, 1.0]
    assert v["rotation"]["small_delta_border"] == dg.SMALL_DELTA_ROTATION_BORDER
    text = dg._sentence(v["shear"], "Claim 1", "Lambda")
    assert "by 0.02 to 0.1 per S" in text and "at 1 of 2 S" in text
    assert "from 0.8 to 1 (leading order: 1)" in text
    assert "small-Delta limit 1.4142" in dg._sentence(v["rotation"], "Claim 2", "Lambda~")


def test_a_failed_point_is_recorded_with_its_reason_in_process_and_in_a_sweep():
    """Δ above the radial graph's limit: full_critical_rotation raises UnresolvedShapeError at
    once; the point comes back as its failure. An error that is not documented (a TypeError:
    an unknown keyword) raises."""
    from validation.engine.sweep import Sweeper, SweepError

    inputs = [{"delta": 5.0, "ca": 1.0, "lam": 1.0, "degree": 4}]
    [got] = dg._map(None, full_critical_rotation, inputs, "t")
    assert got["failure"].startswith("UnresolvedShapeError")
    with Sweeper(serial=True, progress=False) as sw:
        [swept] = dg._map(sw, full_critical_rotation, inputs, "t")
    assert "UnresolvedShapeError" in swept["failure"]
    row = dg._rotation_full(swept, 5.0, 1.0)
    assert row["omega_ratio"] is None and "UnresolvedShapeError" in row["reason"]
    with Sweeper(serial=True, progress=False) as sw, pytest.raises(SweepError):
        dg._map(sw, full_critical_rotation, [{"delta": 0.1, "ca": 1.0, "bogus": 1}], "t")


@pytest.fixture(scope="module")
def quick():
    return dg.diagrams_study(settings=dg.QUICK_DIAGRAMS)


@pytest.mark.slow
def test_quick_study_structure(quick):
    assert [(r["delta"], r["S"]) for r in quick["shear"]] == [(0.15, 15.0), (0.15, 80.0)]
    assert [(r["delta"], r["S"]) for r in quick["rotation"]] == [(0.15, 15.0), (0.15, 80.0)]
    for sh, ro in zip(quick["shear"], quick["rotation"], strict=True):
        assert sh["ca"] == ro["ca"] == pytest.approx(ca_from_shear_s(sh["S"], 0.15))
        assert ro["S_tilde"] == pytest.approx(2 * sh["S"])
        for row, key in ((sh, "Lambda"), (ro, "Lambda_tilde")):
            f = row["full"]
            assert f["reason"] == "" and f[key] is not None
            assert f["degree_error"] is None  # check_degree == degree: no degree check
            assert f["error_estimate"] == f["location_error"] > 0
            assert f["tail"] > 0 and set(row["reduced"]) == {"paper", "area_f4"}
        assert sh["full"]["Lambda"] == pytest.approx(big_lambda(sh["full"]["lambda"], 0.15))
        assert ro["full"]["Lambda_tilde"] == pytest.approx(
            big_lambda_tilde(ro["full"]["omega_ratio"], 1.0, 0.15))
    assert quick["verdicts"]["shear"]["full"]["summary"]["n_judged"] == 0  # one Δ only
    assert quick["settings"]["degree"] == 6


@pytest.mark.slow
def test_quick_study_full_and_reduced_borders_agree(quick):
    """At Δ = 0.15 the reduced model's borders are within the measured gaps of the full ones
    and of the same kind (Hopf); the full rotation border lies above the leading order's
    Λ̃ = 1, near its small-Δ limit √2. (Measured too: the shear border Λ_c = 1.699 and 1.738,
    far above the leading order's 1.)"""
    for row, key, tol in [(r, "Lambda", SHEAR_GAP_TOL) for r in quick["shear"]] + \
            [(r, "Lambda_tilde", ROTATION_GAP_TOL) for r in quick["rotation"]]:
        for part in ("paper", "area_f4"):
            red = row["reduced"][part]
            assert abs(red[key] - row["full"][key]) < tol[part], (row["S"], key, part)
            assert red["kind"] == row["full"]["kind"]
    for r in quick["rotation"]:
        assert r["full"]["Lambda_tilde"] > dg.LOT_BORDER
        assert r["full"]["Lambda_tilde"] == pytest.approx(dg.SMALL_DELTA_ROTATION_BORDER,
                                                          rel=SMALL_DELTA_BORDER_RTOL)


@pytest.mark.slow
def test_quick_study_markdown_plot_and_run(quick, tmp_path, monkeypatch):
    md = dg.diagrams_markdown(quick)
    assert "Claim 1" in md and "Claim 2" in md
    assert "no S has a full border at two or more Delta" in md  # one Δ: nothing to judge
    assert f"{quick['shear'][0]['full']['Lambda']:.5f}" in md
    assert dg.plot_diagrams(tmp_path / "d.png", quick).stat().st_size > 10_000
    monkeypatch.setattr(dg, "diagrams_study", lambda sweeper=None, settings=None: dict(quick))
    res = dg.run_diagrams(None, dg.QUICK_DIAGRAMS, tmp_path / "out", "cmd", name="q")
    assert res["command"] == "cmd"
    assert (tmp_path / "out" / "q.md").read_text() == md
    assert (tmp_path / "out" / "q.png").stat().st_size > 10_000
