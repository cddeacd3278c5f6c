"""Fig. 1 at Δ = 0.43 from the full equations (validation/studies/fig1.py, issue 9 c).

Fast: the TB/VB/TT classifier on synthetic direction signals and on synthetic rotating and
oscillating shapes (through the SH coefficients, as the full runs use it), the mapping of a
reduced state into the full shape's coefficients, the reduced start at a TB and a blow-up
point, a one-strain-unit full run from the reduced attractor, the Markdown writer and the plot
on a synthetic result, and the tasks' input checks. The study itself is
``python scripts/full_fig1.py`` (data/full_fig1.json), not a test.
"""

import math

import numpy as np
import pytest

from validation.studies import fig1, motion
from validation.tasks import TASKS

N_CIRCLE_STEP = 2 * np.pi / 1440  # resolution of inplane_max_direction


def _wrap(a):
    return np.mod(np.asarray(a) + 0.5 * np.pi, np.pi) - 0.5 * np.pi


# ---------------------------------------------------------------- classifier on signals


def test_rotating_direction_is_tb_with_one_pass_per_half_turn():
    t = np.linspace(0.0, 40.0, 401)
    psi = _wrap(0.25 * np.pi - 0.3 * t)  # rotates with the vorticity (clockwise)
    c = motion.classify_motion(t, psi)
    assert c["kind"] == "TB"
    # passes through -pi/2 at 0.3 t = 3/4 pi + k pi
    expect = [(0.75 * np.pi + k * np.pi) / 0.3 for k in range(4)]
    assert len(c["passes"]) == 4
    assert np.allclose(c["passes"], expect, atol=0.1)


def test_oscillation_about_the_flow_direction_is_vb():
    t = np.linspace(0.0, 60.0, 601)
    psi = 0.02 + 0.4 * np.sin(2 * np.pi * t / 15.0)
    c = motion.classify_motion(t, psi, t_skip=10.0)
    assert c["kind"] == "VB" and c["passes"] == []
    assert c["window"] == [10.0, 60.0]
    assert c["angle_range"][0] == pytest.approx(-0.38, abs=1e-3)
    assert c["angle_range"][1] == pytest.approx(0.42, abs=1e-3)
    assert np.allclose(c["half_swings"], 0.8, atol=2e-3)
    assert len(c["extrema"]) >= 6


def test_decaying_oscillation_is_vb_with_shrinking_swings():
    t = np.linspace(0.0, 60.0, 601)
    psi = 0.3 * np.exp(-0.03 * t) * np.cos(2 * np.pi * t / 12.0)
    c = motion.classify_motion(t, psi)
    assert c["kind"] == "VB"
    assert all(b < a for a, b in zip(c["half_swings"][:-1], c["half_swings"][1:], strict=True))


def test_steady_direction_is_tt_and_a_one_sided_drift_is_undecided():
    t = np.linspace(0.0, 20.0, 101)
    assert motion.classify_motion(t, 0.05 + 1e-5 * np.sin(t))["kind"] == "TT"
    drift = motion.classify_motion(t, 0.05 + 0.01 * t)
    assert drift["kind"] == "undecided" and drift["passes"] == []
    # an oscillation that never crosses the flow direction is not "about" it
    assert motion.classify_motion(t, 0.3 + 0.1 * np.sin(t))["kind"] == "undecided"


def test_classifier_agrees_with_the_reduced_models_rule():
    """reduced.dynamics.classify calls a jump of more than pi/2 a pass: same rule here."""
    from reduced.dynamics import classify, initial_state, inplane_axis_angle, integrate
    from reduced.model import ReducedModel

    for lam, kind in ((12.0, "TB"), (9.6, "VB")):
        m = ReducedModel(0.43, lam=lam, ca=1.0)
        assert classify(m, t_transient=150.0, t_window=60.0)["kind"] == kind
        t = np.linspace(150.0, 210.0, 601)
        tr = integrate(m, initial_state(m), 210.0, t_eval=t, rtol=1e-7, atol=1e-9)
        assert motion.classify_motion(t, inplane_axis_angle(m, tr.c))["kind"] == kind


def test_classifier_input_errors():
    t = np.linspace(0.0, 1.0, 5)
    with pytest.raises(ValueError, match="one length"):
        motion.classify_motion(t, np.zeros(4))
    with pytest.raises(ValueError, match="fewer than 3 samples"):
        motion.classify_motion(t, np.zeros(5), t_skip=0.9)
    with pytest.raises(ValueError, match="finite"):
        motion.classify_motion(t, np.array([0, 0, np.nan, 0, 0.0]))
    with pytest.raises(ValueError, match="increasing"):
        motion.classify_motion(t[::-1], np.zeros(5))


# ---------------------------------------------------------------- through SH coefficients


def _ellipse(theta, p=6, a=0.2, b=0.05):
    """f = a(x·e)² − b(x·e⊥)² with e at angle theta in the shear plane (degree 2)."""
    import bim

    e = np.array([math.cos(theta), math.sin(theta), 0.0])
    en = np.array([-math.sin(theta), math.cos(theta), 0.0])
    return bim.Surface.from_function(lambda x: a * (x @ e) ** 2 - b * (x @ en) ** 2, p).coeffs


def test_inplane_max_direction_of_a_tilted_shape():
    for theta in (0.3, -0.7, 1.2, 1.5):
        psi = motion.inplane_max_direction(_ellipse(theta))
        assert abs(_wrap(psi - theta)) <= N_CIRCLE_STEP
    stack = np.array([_ellipse(th) for th in (0.1, 0.2)])
    assert np.allclose(motion.inplane_max_direction(stack), [0.1, 0.2], atol=N_CIRCLE_STEP)
    with pytest.raises(ValueError, match="coefficients"):
        motion.inplane_max_direction(np.zeros(10), degree=6)


def test_synthetic_shape_trajectories_tb_and_vb():
    t = np.linspace(0.0, 30.0, 121)
    tb = np.array([_ellipse(0.7 - 0.35 * tk) for tk in t])
    vb = np.array([_ellipse(0.35 * math.sin(2 * math.pi * tk / 10.0), b=0.1) for tk in t])
    assert motion.classify_motion(t, motion.inplane_max_direction(tb))["kind"] == "TB"
    c = motion.classify_motion(t, motion.inplane_max_direction(vb))
    assert c["kind"] == "VB" and c["angle_range"][1] == pytest.approx(0.35, abs=0.01)


# ---------------------------------------------------------------- reduced -> full


def test_reduced_to_full_is_on_the_manifold_and_keeps_the_direction():
    import bim
    from reduced.dynamics import initial_state, inplane_axis_angle
    from reduced.model import ReducedModel

    m = ReducedModel(0.43, lam=9.6, ca=1.0)
    c = initial_state(m, angle=0.4)
    c[5:] = 0.1 * np.arange(1, 10) / 9.0  # some f4
    c = m.normalize(c)
    coeffs = motion.reduced_to_full(0.43, c, 8)
    s = bim.Surface(coeffs, 8, upsample=24)
    assert abs(s.volume() - 4 * np.pi / 3) < 1e-12
    assert abs(s.area() - 4 * np.pi - 0.43) < 1e-12
    assert abs(_wrap(motion.inplane_max_direction(coeffs) - inplane_axis_angle(m, c))) \
        <= 2 * N_CIRCLE_STEP
    assert np.abs(coeffs[25:]).max() < 1e-15  # the reduced shape has degree <= 4
    with pytest.raises(ValueError, match="14"):
        motion.reduced_to_full(0.43, np.zeros(5), 8)


def test_reduced_start_at_tb_and_blowup_points():
    tb = motion.reduced_start(0.43, 1.0, 12.0, t_transient=150.0, t_window=60.0, t_follow=30.0)
    assert tb["kind"] == "TB" and tb["start"] == "attractor"
    assert tb["follow"]["classification"]["kind"] == "TB" and len(tb["c0"]) == 14
    bu = motion.reduced_start(0.43, 30.0, 12.0, t_transient=150.0, t_window=60.0, t_follow=60.0)
    assert bu["kind"] == "blowup" and bu["start"] == "initial"
    assert bu["follow"]["status"] == "blowup"
    assert 0 < bu["follow"]["times"][-1] < bu["follow"]["t_blowup"] < 60.0
    assert {"reduced_start", "full_evolution_point"} <= set(TASKS)  # in the catalogue


def test_full_run_from_the_reduced_attractor_starts_where_the_reduced_model_is():
    """One strain unit at p = 6 (a few seconds): the full direction starts on the reduced one."""
    r = motion.reduced_start(0.43, 1.0, 12.0, t_transient=150.0, t_window=60.0, t_follow=1.0)
    f = motion.full_evolution_point(0.43, 1.0, 12.0, r["c0"], degree=6, t_end=1.0, dt_out=0.25,
                                  t_skip=0.0)
    assert f["status"] == "ok" and f["t_reached"] == 1.0 and len(f["times"]) == 5
    assert abs(_wrap(f["psi"][0] - r["follow"]["psi"][0])) <= 2 * N_CIRCLE_STEP
    assert f["max_area_drift"] < 1e-3 and f["max_volume_drift"] < 1e-3
    assert f["seconds_per_unit"] > 0


# ---------------------------------------------------------------- input checks


@pytest.mark.parametrize("kw, match", [
    ({"ca": 0.0}, "ca .*> 0"), ({"ca": -1.0}, "ca"), ({"lam": -1.0}, "lam"),
    ({"delta": float("nan")}, "delta must be finite"), ({"delta": 0.0}, "delta"),
    ({"ca": "ten"}, "ca must be a real number"), ({"lam": True}, "lam must be a real"),
    ({"c0": [0.0] * 5}, "14"), ({"degree": 3}, "degree"),
    ({"dt_out": 2.0, "t_end": 1.0}, "dt_out"), ({"t_end": -1.0}, "t_end"),
])
def test_full_evolution_point_rejects_bad_inputs(kw, match):
    args = {"delta": 0.43, "ca": 1.0, "lam": 10.0, "c0": [0.0] * 14, "degree": 6,
            "t_end": 1.0, "dt_out": 0.5}
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        motion.full_evolution_point(**args)


def test_reduced_start_and_block_check_reject_bad_inputs():
    with pytest.raises(ValueError, match="ca"):
        motion.reduced_start(0.43, 0.0, 10.0)
    with pytest.raises(ValueError, match="lam"):
        fig1.block_check(0.43, 1.0, float("inf"))


# ---------------------------------------------------------------- table and plot


def _synthetic_result():
    def lc(ca, p, value, kind="hopf", tail=2e-3):
        return {"delta": 0.43, "kappa_bar": math.sqrt(0.43) / ca, "degree": p,
                "lambda_c": value, "kind": kind, "error_estimate": 5e-5, "tail": tail,
                "seconds": 50.0}

    rows = [{"ca": 1.0, "kappa_bar": 0.656, "full": lc(1.0, 10, 8.5250, tail=3.5e-4),
             "check": lc(1.0, 8, 8.5227), "reduced": {"ca": 1.0, "lambda_c": 9.0496,
                                                       "kind": "hopf"},
             "degree_error": 2.3e-3, "full_minus_reduced": 8.5250 - 9.0496, "resolved": False},
            {"ca": 0.1, "kappa_bar": 6.56, "full": {"degree": 10, "lambda_c": None,
                                                    "failure": "NoSteadyState: boom",
                                                    "seconds": 3.0},
             "check": None, "reduced": {"ca": 0.1, "lambda_c": 8.419, "kind": "fold"},
             "degree_error": None, "full_minus_reduced": None, "resolved": False}]
    t = np.linspace(0, 60, 301)
    full = {"degree": 8, "t_end": 60.0, "t_reached": 60.0, "kind": "TB",
            "classification": motion.classify_motion(t, _wrap(0.7 - 0.3 * t), t_skip=20.0),
            "status": "ok", "error": None, "steps": 400, "rhs_calls": 801, "seconds": 150.0,
            "seconds_per_unit": 2.5, "times": t.tolist(), "psi": _wrap(0.7 - 0.3 * t).tolist()}
    blow = dict(full, kind="undecided", t_reached=12.5, status="EvolutionError",
                error="evolution failed at t = 12.5: spectral tail", seconds_per_unit=3.0,
                classification={"kind": "undecided", "reason": "fewer than 3 samples"})
    red = {"kind": "TB", "start": "attractor", "message": "",
           "follow": {"times": t.tolist(), "psi": _wrap(0.7 - 0.31 * t).tolist(),
                      "status": "ok", "message": "",
                      "classification": {"kind": "TB"}}}
    rblow = {"kind": "blowup", "start": "initial", "message": "Z0 diverges at t=41.18",
             "follow": {"times": [], "psi": [], "status": "blowup",
                        "message": "Z0 diverges at t=41.18", "classification": None}}
    return {"border": {"delta": 0.43, "degrees": [10, 8], "tail_tol": 1e-4, "rows": rows,
                       "reduced_curve": [r["reduced"] for r in rows],
                       "block_checks": [{"ca": 1.0, "lam": 8.44, "degree": 8,
                                         "leading": {"0": [-0.01, 0.36], "1": [-0.2, 0.0]},
                                         "leading_class": 0, "seconds": 60.0}]},
            "evolution": {"points": [{"ca": 1.0, "lam": 12.0, "reduced": red, "full": full},
                                     {"ca": 30.0, "lam": 12.0, "reduced": rblow,
                                      "full": blow}]}}


def test_markdown_table_writer():
    md = fig1.fig1_markdown(_synthetic_result())
    lines = md.splitlines()
    row = next(x for x in lines if x.startswith("| 1 | 8.5250 |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[:6] == ["1", "8.5250", "hopf", "5.0e-05", "2.3e-03", "3.5e-04"]
    assert cells[6:10] == ["8.5227", "2.0e-03", "9.0496", "hopf"]
    assert cells[10] == "-0.5246" and cells[11] == "100"
    assert any(x.startswith("| 0.1 | not found: NoSteadyState: boom") for x in lines)
    assert any("| -1.00e-02 +0.360i | -2.00e-01 +0.000i |" in x for x in lines)
    assert "| — | — |" in next(x for x in lines if x.startswith("| 1 | 8.4400 |"))
    tb = next(x for x in lines if x.startswith("| 1 | 12 | TB | TB |"))
    assert "| 60 of 60 |" in tb and "| 20–60 |" in tb and "| 400 / 801 | 150 | 2.50 |" in tb
    assert "| — |" in tb  # no turning points when it tumbles
    bu = next(x for x in lines if x.startswith("| 30 | 12 | blowup | undecided |"))
    assert "12.5 of 60" in bu and "EvolutionError: evolution failed at t = 12.5" in bu
    assert any(x.startswith("| 30 | 12 | blowup | Z0 diverges") for x in lines)


def test_plot_writes_a_png(tmp_path):
    path = fig1.plot_fig1(tmp_path / "fig1.png", _synthetic_result())
    assert path.stat().st_size > 10_000


def test_border_study_assembles_rows_from_given_lambda_c_results():
    st = dict(fig1.FIG1_STUDY, cas=(1.0, 10.0), reduced_cas=(1.0,), block_check_cas=())
    inputs = fig1.border_inputs(st)
    assert [(kw["degree"], round(math.sqrt(0.43) / kw["kappa_bar"], 9)) for kw in inputs] == \
        [(10, 1.0), (10, 10.0), (8, 1.0), (8, 10.0)]
    assert all(kw["classes"] == [0] and kw["record_failure"] for kw in inputs)
    fake = [dict(kw, lambda_c=v, kind="hopf", error_estimate=1e-5, tail=t, seconds=1.0)
            for kw, v, t in zip(inputs, (8.5, 9.2, 8.4, 9.1), (3e-4, 5e-5, 2e-3, 2e-3),
                                strict=True)]
    fake[1] = dict(inputs[1], lambda_c=None, failure="NoSteadyState: x", seconds=1.0)
    b = fig1.border_study(None, st, lambda_c_results=fake)
    r1, r10 = b["rows"]
    assert r1["degree_error"] == pytest.approx(0.1) and r1["full"]["lambda_c"] == 8.5
    assert r1["full_minus_reduced"] == pytest.approx(8.5 - r1["reduced"]["lambda_c"])
    assert r1["reduced"]["kind"] == "hopf" and not r1["resolved"]
    assert r10["degree_error"] is None and r10["full_minus_reduced"] is None
    assert "not found: NoSteadyState: x" in fig1.fig1_markdown(
        {"border": b, "evolution": {"points": []}})
    with pytest.raises(ValueError, match="3 lambda_c results given for 4"):
        fig1.border_study(None, st, lambda_c_results=fake[:3])
