"""The full equations beside the reduced model (validation/studies/full.py, issue 9).

Fast: the fit s/ε + o + c·ε and its error bars on synthetic data, the limit extrapolation
against bim's, the TT inclinations at Δ = 0.01 against the reduced model at the order the
theory implies, the resolution guard and the CLI's JSON keys (tt-angle; the errors of
full-lambda-c). Slow: full-lambda-c's keys, and the fitted full slopes against the closed
forms (the quick study through the sweep layer).
"""

import json
import math

import numpy as np
import pytest

from validation.cli import main
from validation.studies import fits, full_points, reduced_points, shape

SWEEP = ["--serial", "--quiet"]


# ---------------------------------------------------------------- fits and limits


def test_fit_inverse_eps_recovers_coefficients_within_error_bars():
    rng = np.random.default_rng(3)
    d = np.array([0.01, 0.015, 0.02, 0.03, 0.05, 0.07])
    e = np.sqrt(d)
    sigma = 1e-3 * np.ones_like(d)
    hits = 0
    for _ in range(200):
        y = 3.9 / e + 1.35 + 2.0 * e + sigma * rng.standard_normal(d.size)
        f = fits.fit_inverse_eps(d, y, sigma)
        hits += abs(f["slope"] - 3.9) <= f["slope_error_points"]
    # a 1-sigma bar covers the truth in 68 % of the draws: 200 draws give 0.68 +- 0.033
    assert 0.58 < hits / 200 < 0.78


def test_fit_inverse_eps_is_exact_on_its_model_and_needs_three_points():
    d = np.array([0.01, 0.02, 0.05, 0.1])
    y = 4.7754 / np.sqrt(d) - 0.67 + 3.0 * np.sqrt(d)
    f = fits.fit_inverse_eps(d, y)
    assert abs(f["slope"] - 4.7754) < 1e-10 and abs(f["offset"] + 0.67) < 1e-9
    assert f["slope_error_window"] < 1e-9
    # one order less through the two smallest Δ misses by the cε term: exactly c·ε1·ε2 in the
    # slope and c·(ε1 + ε2) in the offset
    e1, e2 = np.sqrt(d[:2])
    assert abs(f["slope_error_order"] - 3.0 * e1 * e2) < 1e-9
    assert abs(f["offset_error_order"] - 3.0 * (e1 + e2)) < 1e-9
    with pytest.raises(ValueError, match="three"):
        fits.fit_inverse_eps(d[:2], y[:2])


def test_fit_fixed_slope_is_exact_on_its_model_and_measures_its_truncation():
    d = np.array([0.01, 0.02, 0.05, 0.1])
    e = np.sqrt(d)
    s = 4.7754
    o, c, err, model = fits.fit_fixed_slope(d, s / e - 0.67 + 3.0 * e, s)
    assert abs(o + 0.67) < 1e-12 and abs(c - 3.0) < 1e-12 and model < 1e-12
    # an ε² term the fit lacks: the model error is the change of o when it is added, which
    # recovers the exact offset here
    y = s / e - 0.67 + 3.0 * e + 5.0 * d
    o, c, err, model = fits.fit_fixed_slope(d, y, s)
    assert abs(o - model * np.sign(o + 0.67) + 0.67) < 1e-10 and err == model
    # point errors propagate through the estimator (linear in the errors)
    sigma = np.full(d.size, 1e-3)
    _, _, err2, _ = fits.fit_fixed_slope(d, s / e + 1.0 + e, s, sigma)
    P = np.linalg.pinv(np.stack([np.ones_like(e), e], axis=1))
    assert abs(err2 - 1e-3 * np.sqrt(np.sum(P[0] ** 2))) < 1e-15
    with pytest.raises(ValueError, match="two"):
        fits.fit_fixed_slope(d[:1], y[:1], s)


def test_extrapolate_limit_equals_bims_critical_lambda_limit(monkeypatch):
    """The task-split limit gives what bim.stability.critical_lambda_limit gives."""
    from bim import stability

    def law(kb):
        return 20.0 + 3.0 / kb**2 + 40.0 / kb**4 + 7.0 * kb**2 + 50.0 * kb**3

    def fake(excess_area, kappa, degree, **kw):
        kb = kappa * math.sqrt(excess_area)
        return stability.Critical(lambda_c=law(kb), kind="fold", eigenvalue=0j, block=0,
                                  bracket=(0, 1), error_estimate=0.0, history=[],
                                  timings={"total": 0.0})

    monkeypatch.setattr(stability, "critical_lambda", fake)
    for limit, kbs in (("ca0", fits.KAPPA_BAR_CA0), ("cainf", stability.KAPPA_BAR_CAINF)):
        ref = stability.critical_lambda_limit(0.05, 6, limit, kappa_bars=kbs)
        val, err = fits.extrapolate_limit(limit, kbs, [law(k) for k in kbs])
        assert abs(val - ref.lambda_c) < 1e-12 * abs(val)
        assert abs(err - ref.error_estimate) < 1e-12 * abs(val)


# ---------------------------------------------------------------- TT inclination


@pytest.fixture(scope="module")
def angles_small_delta():
    """Full (p = 6) and reduced TT angles at λ = 1, Ca = 10 and Δ = 0.01, 0.04."""
    return {d: (full_points.full_tt_angle(d, 1.0, 10.0, degree=6, check=False),
                reduced_points.reduced_tt_angle(d, 1.0, 10.0)) for d in (0.01, 0.04)}


def test_tt_angle_full_and_reduced_agree_at_the_theorys_order(angles_small_delta):
    """The f2 angles differ at O(ε³) (F2's error is O(ε³)): doubling ε multiplies the
    difference by about 8, against 4 for a missing ε² term and 2 for ε."""
    (f1, r1), (f2, r2) = angles_small_delta[0.01], angles_small_delta[0.04]
    d1 = f1["f2_inclination"] - r1["reduced"]
    d2 = f2["f2_inclination"] - r2["reduced"]
    order = math.log(abs(d2 / d1)) / math.log(2.0)  # exponent in ε
    assert 2.6 < order < 3.4, (d1, d2, order)
    # and the angle itself is (π/4 − ψ)/ε ≈ (23λ + 32)/(16√(30π)) at leading order
    lim = 55.0 / (16.0 * math.sqrt(30.0 * math.pi))
    assert abs((math.pi / 4 - f1["inclination"]) / 0.1 - lim) < 0.05 * lim


def test_tt_angle_cli_json_keys(capsys):
    code = main(["tt-angle", "--delta", "0.01", "--lam", "1", "--ca", "10", "--degree", "8",
                 "--no-files", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert {"full", "reduced", "lot"} <= set(out)
    assert 0 < out["lot"] < out["full"] < math.pi / 4


# ---------------------------------------------------------------- guards


def test_full_lambda_c_rejects_an_unresolved_degree(capsys):
    code = main(["full-lambda-c", "--delta", "0.05", "--ca", "1", "--degree", "4", "--no-files",
                 "--json"] + SWEEP)
    err = capsys.readouterr().err
    assert code == 2
    assert "not resolved" in err and "raise the degree" in err


def test_full_lambda_c_rejects_delta_beyond_the_radial_graph(capsys):
    code = main(["full-lambda-c", "--delta", "5", "--ca", "1", "--no-files", "--json"] + SWEEP)
    err = capsys.readouterr().err
    assert code == 2 and "MAX_EXCESS_AREA" in err


def test_shape_tail_of_a_pure_degree_two_shape_is_zero_and_of_a_top_degree_is_one():
    import bim

    c = np.zeros(49)
    c[6] = 0.1  # l = 2
    assert shape.shape_tail(bim.Surface(c, 6)) == 0.0
    c[36 + 6] = 0.1  # l = 6
    assert abs(shape.shape_tail(bim.Surface(c, 6)) - math.sqrt(0.5)) < 1e-12


# ---------------------------------------------------------------- slow


@pytest.mark.study
def test_full_lambda_c_cli_json_keys(capsys, tmp_path):
    code = main(["full-lambda-c", "--delta", "0.01", "--ca", "1", "--degree", "8",
                 "--out", str(tmp_path), "--json"] + SWEEP)
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert {"lambda_c", "kind", "error_estimate", "degree", "reduced"} <= set(out)
    assert {"lambda_c", "kind"} <= set(out["reduced"])
    assert out["kind"] in ("fold", "hopf") and out["degree"] == 8
    assert abs(out["lambda_c"] - out["reduced"]["lambda_c"]) < 0.05 * out["lambda_c"]


@pytest.mark.study
def test_full_tables_slopes_equal_the_closed_forms_within_their_error_bars(capsys, tmp_path):
    code = main(["full-tables", "--quick", "--out", str(tmp_path), "--json"] + SWEEP)
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    slopes = fits.closed_form_slopes()
    for key in ("lambda_c0", "lambda_cinf"):
        e = out[key]
        assert {"full", "present", "paper"} <= set(e)
        f = e["full"]
        assert {"slope", "offset", "slope_error", "offset_error", "points"} <= set(f)
        assert abs(f["slope"] - slopes[key]) <= f["slope_error"], (key, f)


@pytest.mark.parametrize("kwargs, match", [
    (dict(lams=[3.0]), "ascending"),
    (dict(lams=[3.0, 2.0]), "ascending"),
    (dict(kappa_bar=0.0), "kappa_bar"),
    (dict(delta=-0.1), "excess area"),
])
def test_branch_scan_rejects_bad_input(kwargs, match):
    args = dict(delta=0.05, kappa_bar=0.2, degree=4, lams=[2.0, 3.0])
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        full_points.full_branch_scan(**args)


def test_branch_scan_follows_the_same_state_as_tank_treading():
    """Each λ of the scan is Newton from the extrapolated branch; at λ = 3 it is the state
    bim.tank_treading finds on its own (both converged to Newton's 1e-10 on the projected
    residual: measured differences 1.3e-12 in the inclination, 3.3e-12 relative in the
    leading eigenvalue, p = 4)."""
    import bim

    d, kb, p = 0.05, 0.2, 4
    scan = full_points.full_branch_scan(d, kb, p, [1.0, 2.0, 3.0])
    tt = bim.tank_treading(d, 3.0, kb / math.sqrt(d), p)
    row = scan["rows"][-1]
    assert row["lam"] == 3.0 and scan["ended"] is None
    assert abs(row["inclination"] - tt.inclination) < 1e-10
    sig = bim.spectrum(tt, [0]).eigenvalues[0]
    assert abs(complex(*row["eigenvalues"][0]) - sig) < 1e-10 * abs(sig)
    assert row["re_over_kappa_bar"] == pytest.approx(sig.real / kb, rel=1e-8)


def _synthetic_scan(re_of_lam, lams, kappa_bar=1e-3, degree=6, delta=0.02, im=0.5):
    return {"delta": delta, "kappa_bar": kappa_bar, "degree": degree,
            "rows": [{"lam": x, "tail": 1e-5, "eigenvalues": [[re_of_lam(x), im]]}
                     for x in lams]}


def test_scan_crossing_finds_the_first_loss_of_stability_with_its_interpolation_error():
    """Re σ = (λ − 3)(λ + 1)/100 crosses 0 at λ = 3 (and is negative before): the linear
    interpolation between the rows at 2.5 and 3.5 misses by a known amount, which the
    quadratic through three rows (exact for this Re σ) reports as the error."""
    scan = _synthetic_scan(lambda x: (x - 3.0) * (x + 1.0) / 100, [1.5, 2.5, 3.5, 4.5])
    c = fits.scan_crossing(scan)
    lin = 2.5 + 1.0 * 0.0875 / (0.0875 + 0.1125)  # Re σ(2.5) = −0.0875, Re σ(3.5) = 0.1125
    assert c["lambda_c"] == pytest.approx(lin, abs=1e-12)
    assert c["interpolation_error"] == pytest.approx(abs(lin - 3.0), abs=1e-9)
    assert c["kind"] == "hopf" and c["bracket"] == [2.5, 3.5]
    assert fits.scan_crossing(_synthetic_scan(lambda x: -1.0, [1.0, 2.0, 3.0])) is None


def test_lambda_cinf_from_scans_takes_the_highest_degree_and_its_smallest_kappa_bar():
    scans = [_synthetic_scan(lambda x, s=s: x - s, [0.0, 10.0, 20.0], kappa_bar=kb, degree=p)
             for kb, p, s in ((1e-3, 6, 5.0), (1e-3, 8, 5.5), (5e-4, 6, 5.2), (5e-4, 8, 5.75))]
    (row,) = fits.lambda_cinf_from_scans(scans)
    assert (row["kappa_bar"], row["degree"]) == (5e-4, 8)
    assert row["lambda_c"] == pytest.approx(5.75)
    assert row["kappa_error"] == pytest.approx(0.25)  # from κ̄ = 1e-3 at p = 8
    assert row["degree_error"] == pytest.approx(0.55)  # from p = 6 at κ̄ = 5e-4
    assert row["error"] == pytest.approx(np.hypot(0.25, 0.55))
    # the second κ̄ only at the lower degree (as scripts/full_cainf.py runs it): the value at
    # p = 8, its κ̄ error from p = 6
    (row,) = fits.lambda_cinf_from_scans(scans[:3])
    assert (row["kappa_bar"], row["degree"]) == (1e-3, 8)
    assert row["lambda_c"] == pytest.approx(5.5)
    assert row["kappa_error"] == pytest.approx(0.2)
    assert row["kappa_error_from"] == "smaller κ̄ at p = 6"
    assert row["degree_error"] == pytest.approx(0.5)
    # a smaller κ̄ that jumps (another pair unstable first, as at Δ = 0.43): the value at the
    # highest degree carries that jump as its κ̄ error, not the change among the small κ̄
    # (the change between the two smallest κ̄, 0.05 here, would hide it)
    jump = scans[:2] + [_synthetic_scan(lambda x, s=s: x - s, [0.0, 10.0, 20.0], kappa_bar=kb,
                                        degree=6) for kb, s in ((5e-4, 2.05), (2.5e-4, 2.0))]
    (row,) = fits.lambda_cinf_from_scans(jump)
    assert (row["kappa_bar"], row["degree"]) == (1e-3, 8)
    assert row["kappa_error"] == pytest.approx(3.0)  # 5.0 at κ̄ = 1e-3 to 2.0, p = 6


def test_short_study_markdown_shows_the_f4_area_column_and_its_reading():
    from validation.studies.full import short_study_markdown

    full = {"lambda_c": 24.2, "error_estimate": 1e-4, "kind": "hopf", "seconds": 3.0}
    res = {"angles": {"degree": 6, "convergence": []}, "settings": {"lc_degree": 6},
           "lambda_c": [{"limit": "cainf", "delta": 0.05, "kappa_bar": 2e-3, "full": full,
                         "reduced": 21.17, "gap": 3.03, "reduced_area_f4": 23.55,
                         "gap_area_f4": 0.65},
                        {"limit": "ca0", "delta": 0.05, "kappa_bar": 100.0,
                         "full": dict(full, lambda_c=18.90, kind="fold"), "reduced": 18.96,
                         "gap": -0.06}]}  # a stored result without the new key
    text = short_study_markdown(res)
    assert "| 21.1700 | +3.0300 | 23.5500 | +0.6500 | 3 |" in text
    assert "| 18.9600 | -0.0600 | — | — | 3 |" in text
    assert "cainf: largest |full − reduced| 3.030; with the f4 area in the reduced model's " \
        "constraint 0.650" in text
    assert "ca0: largest" not in text


def test_branch_scan_takes_a_short_first_step_instead_of_jumping_to_another_state(monkeypatch):
    """A long first step has no predictor: from the entry state Newton's nearest state can be
    another branch (a mirror state). The scan must step short first and then follow the
    secant, staying on the branch."""
    import bim
    from validation.studies.full_points import full_branch_scan

    base = np.zeros(9)
    base[0], base[8] = -0.01, 0.2
    v = np.zeros(9)
    v[4] = 0.05  # the branch moves fast in λ
    mirror = base.copy()
    mirror[6] = 0.02  # another state near the entry state

    class TT:
        def __init__(self, c, on_branch):
            self.surface = bim.Surface(c, 2)
            self.inclination = 1.0 if on_branch else -1.0
            self.tension_mean, self.residual = 0.0, 0.0

    def fake(delta, lam, kappa, p, guess=None):
        on = base + (lam - 1.0) * v
        if guess is None or np.linalg.norm(guess - on) <= np.linalg.norm(guess - mirror):
            return TT(on, True)
        return TT(mirror, False)

    monkeypatch.setattr(bim, "tank_treading", fake)
    scan = full_branch_scan(0.05, 1e-3, 2, [1.0, 2.0, 3.0], classes=[])
    assert [r["inclination"] for r in scan["rows"]] == [1.0] * len(scan["rows"])
    assert [r["lam"] for r in scan["rows"]][-2:] == [2.0, 3.0]
    assert scan["rows"][1]["lam"] < 1.1  # the short first step, recorded


def test_lambda_c_study_takes_the_reduced_constraint(monkeypatch):
    """``area_f4`` reaches the reduced model's column of the full tables (the full tasks are
    replaced by a fake here): with it the reduced λ_c∞ offset moves by the +3 of
    docs/FINDINGS.md §3.3, λ_c0's barely, and ``present`` says which constraint it used."""
    from validation.studies import full as full_study

    def fake(delta, kappa_bar, degree, **kw):
        return {"lambda_c": 10.0, "kappa_bar": kappa_bar,
                "error_estimate": 1e-6, "kind": "hopf", "block": 0, "tail": 1e-5,
                "seconds": 0.0}

    monkeypatch.setattr(full_study, "full_lambda_c_kappa", fake)
    kw = dict(deltas=(0.01, 0.02, 0.05), degrees=(6,), classes=[0])
    paper = full_study.lambda_c_study(**kw)
    f4 = full_study.lambda_c_study(area_f4=True, **kw)
    for key in ("lambda_c0", "lambda_cinf"):
        assert paper[key]["present"]["area_f4"] is False
        assert f4[key]["present"]["area_f4"] is True
    shift = f4["lambda_cinf"]["present"]["offset"] - paper["lambda_cinf"]["present"]["offset"]
    assert 2.5 < shift < 3.5, shift
    assert abs(f4["lambda_c0"]["present"]["offset"]
               - paper["lambda_c0"]["present"]["offset"]) < 0.5
