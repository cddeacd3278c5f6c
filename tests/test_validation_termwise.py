"""validation.studies.termwise: the piece-by-piece split of the full and reduced vector fields.

Analytic and identity checks first (the all-reduced hybrid is the reduced model, the full
pieces recombine to the free-tension solve, the exact area's gradient and its ε⁴ f4 terms),
then the growth-rate statements the Ca → ∞ attribution rests on.
"""

import math
import warnings

import numpy as np
import pytest

import bim
from bim.rates import dfdt_coeffs
from reduced.coefficients import CoefficientSet
from reduced.flows import decompose, simple_shear
from reduced.model import ReducedModel
from reduced.projections import project_terms
from reduced.stability import lambda_c_at_kappa, tt_spectrum, tt_state
from validation.studies.termwise import (
    PIECES,
    Hybrid,
    _basis_maps,
    full_geometry,
    full_pieces,
    hybrid_growth,
    hybrid_lambda_c,
    reduced_pieces,
    swap_summary,
)

DELTA, LAM, KB = 0.01, 47.35, 2e-3  # on the collapsed Ca → ∞ branch, near λ_c∞
#: the split is exact algebra: rounding of O(1) rates
SPLIT_TOL = 1e-13
#: the full pieces are three linear solves (dense LU at degree 4) recombined
RECOMBINE_TOL = 1e-12
#: Richardson central difference (steps 1e-3, 2e-3) of the exact area against its gradient,
#: relative to the gradient (rounding floor ≈ 1e-16·A/h/|∇A| ≈ 6e-11)
AREA_GRADIENT_TOL = 1e-9
#: Re σ/κ̄ of a hybrid at κ̄ = 2e-3 and 5e-4 (measured differences ≤ 3e-6): a growth rate of
#: order κ̄, not an O(ε²)/κ̄ artefact
KAPPA_LIMIT_TOL = 2e-5
#: λ_c∞ of the all-reduced hybrid against reduced.stability (secant to xtol 1e-3 converging
#: superlinearly; measured 3e-7)
LAMBDA_C_TOL = 1e-5


@pytest.fixture(scope="module")
def tt():
    fp = tt_state(DELTA, LAM, KB)
    assert fp.converged
    return fp.c


def test_basis_maps_are_orthogonal_and_place_the_harmonics():
    from bim.sh import get_grid
    from reduced.basis import eval_y2, eval_y4

    idx2, T2, idx4, T4 = _basis_maps(6)
    assert np.allclose(T2.T @ T2, np.eye(5), atol=1e-13)
    assert np.allclose(T4.T @ T4, np.eye(9), atol=1e-13)
    g = get_grid(6)
    pts = np.asarray(g.points)
    x = np.zeros(49)
    x[idx2] = T2[:, 3]  # Y2[3] = xz of reduced.basis
    x[idx4] = T4[:, 7]  # Y4 m = 3
    assert np.allclose(g.synthesis(x), eval_y2(pts)[:, 3] + eval_y4(pts)[:, 7], atol=1e-13)


def test_all_reduced_hybrid_is_the_reduced_model(tt):
    rng = np.random.default_rng(11)
    for delta, lam, kb in ((DELTA, LAM, KB), (0.1, 15.0, 1.0)):
        m = ReducedModel(delta, coeffs=CoefficientSet.paper(lam), kappa_bar=kb)
        h = Hybrid(delta, lam, kb)
        for c in (tt, tt + 0.05 * rng.standard_normal(14)):
            ref, z0 = m.rhs_z0(c)
            f, z, C, _ = h.evaluate(c)
            assert np.abs(f - ref).max() < SPLIT_TOL * max(1.0, np.abs(ref).max())
            assert abs(z - z0) < SPLIT_TOL * max(1.0, abs(z0))
            assert C == m.excess_area_norm(c)


def test_all_reduced_spectrum_and_lambda_c_are_the_reduced_models(tt):
    m = ReducedModel(DELTA, coeffs=CoefficientSet.paper(LAM), kappa_bar=KB)
    ev = tt_spectrum(m, tt)[0]
    st = hybrid_growth(Hybrid(DELTA, LAM, KB), tt)
    assert abs(st["eigenvalues"][0] - ev[0]) < 1e-10
    ref = lambda_c_at_kappa(DELTA, KB).lambda_c
    assert abs(hybrid_lambda_c(DELTA, KB)["lambda_c"] - ref) < LAMBDA_C_TOL


def test_full_pieces_recombine_to_the_free_tension_solve(tt):
    eps = math.sqrt(DELTA)
    c = tt + 0.02 * np.random.default_rng(7).standard_normal(14)
    x, _, _ = full_geometry(c, eps)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref, sol = dfdt_coeffs(x, 4, LAM, KB / eps, bim.SHEAR)
    pc = full_pieces(c, DELTA, LAM, 4)
    idx2, T2, idx4, T4 = _basis_maps(4)
    want = np.concatenate([T2.T @ ref[idx2] / eps, T4.T @ ref[idx4] / eps**2])
    got = pc["G"] + eps * sol.tension_mean * pc["Z"] + KB * pc["K"]
    assert np.abs(got - want).max() < RECOMBINE_TOL * np.abs(want).max() / eps**2


def test_full_geometry_volume_and_area_gradient(tt):
    eps = math.sqrt(DELTA)
    c = tt + 0.02 * np.random.default_rng(3).standard_normal(14)
    x, area, grad = full_geometry(c, eps)
    s = bim.Surface(x, 4, upsample=16)
    assert abs(s.volume() - 4.0 * math.pi / 3.0) < 1e-14
    fd = np.empty(14)
    for k in range(14):
        d = []
        for h in (1e-3, 2e-3):
            cp, cm = c.copy(), c.copy()
            cp[k] += h
            cm[k] -= h
            d.append((full_geometry(cp, eps)[1] - full_geometry(cm, eps)[1]) / (2 * h))
        fd[k] = (4 * d[0] - d[1]) / 3  # Richardson: truncation O(h⁴), rounding 1e-16·A/h
    assert np.abs(fd - grad).max() < AREA_GRADIENT_TOL * np.abs(grad).max()


def test_f4_part_of_the_area_is_the_next_order_of_n(tt):
    """∂A/∂c4 = ε⁴(18 c4 − 2 P4[f2²]) + O(ε⁵): the analytic "reduced+f4" constraint's f4
    terms against the exact area; the remainder must fall like ε (order ≈ 1)."""
    S, _ = decompose(simple_shear())
    t = project_terms(tt[:5], tt[5:], S)
    pred = 18.0 * tt[5:] - 2.0 * t["f2^2"][1]
    errs = []
    deltas = (0.01, 0.0025, 0.000625)
    for d in deltas:
        eps = math.sqrt(d)
        _, _, grad = full_geometry(tt, eps)
        red = reduced_pieces(tt, d, CoefficientSet.paper(LAM))
        got = (grad - eps**2 * red["grad_norm"])[5:] / eps**4
        errs.append(np.abs(got - pred).max())
        assert np.allclose(red["grad_norm_f4"][5:], eps**2 * pred)
    orders = [math.log(errs[i] / errs[i + 1]) / math.log(2.0) for i in range(2)]
    assert min(orders) > 0.9, orders
    assert errs[-1] < 0.01 * np.abs(pred).max()


@pytest.mark.parametrize("constraint", ["full", "full-f2", "reduced+f4"])
def test_constraint_swap_is_a_growth_rate_of_order_kappa(tt, constraint):
    g = []
    for kb in (KB, KB / 4):
        fp = tt_state(DELTA, LAM, kb)
        g.append(hybrid_growth(Hybrid(DELTA, LAM, kb, constraint=constraint), fp.c)
                 ["re_over_kappa_bar"])
    assert abs(g[0] - g[1]) < KAPPA_LIMIT_TOL


def test_hybrid_rejects_bad_input():
    with pytest.raises(ValueError, match="unknown pieces"):
        Hybrid(DELTA, LAM, KB, frozenset({"G3"}))
    with pytest.raises(ValueError, match="constraint"):
        Hybrid(DELTA, LAM, KB, constraint="exact")
    with pytest.raises(ValueError, match="kappa_bar"):
        Hybrid(DELTA, LAM, 0.0)
    with pytest.raises(ValueError, match="delta"):
        Hybrid(-0.1, LAM, KB)
    with pytest.raises(ValueError, match="hydro_degree"):
        full_pieces(np.zeros(14), DELTA, LAM, 3)
    assert set(PIECES) == {"G2", "G4", "Z2", "Z4", "K2", "K4"}


def test_swap_summary_shifts_and_shares():
    rows = [{"delta": 0.01, "name": "reduced", "direction": "base", "lambda_c": 47.0},
            {"delta": 0.01, "name": "full", "direction": "base", "lambda_c": 50.0},
            {"delta": 0.01, "name": "constraint", "direction": "into reduced",
             "lambda_c": 49.5},
            {"delta": 0.01, "name": "constraint", "direction": "out of full",
             "lambda_c": 47.5}]
    s = swap_summary(rows)[0.01]
    assert s["gap"] == 3.0
    assert s["shifts"]["into reduced"]["constraint"] == (2.5, 2.5 / 3.0)
    assert s["shifts"]["out of full"]["constraint"] == (2.5, 2.5 / 3.0)


def test_reduced_model_area_f4_option_is_the_reduced_f4_constraint(tt):
    """Two implementations of the corrected constraint (the numba kernel of
    reduced.ReducedModel(area_f4=True) and the projections of validation.studies.termwise) agree."""
    m = ReducedModel(DELTA, coeffs=CoefficientSet.paper(LAM), kappa_bar=KB, area_f4=True)
    h = Hybrid(DELTA, LAM, KB, constraint="reduced+f4")
    rng = np.random.default_rng(5)
    for c in (tt, tt + 0.05 * rng.standard_normal(14)):
        ref, z0 = m.rhs_z0(c)
        f, z, C, g = h.evaluate(c)
        assert np.abs(f - ref).max() < SPLIT_TOL * max(1.0, np.abs(ref).max())
        assert abs(z - z0) < SPLIT_TOL
        assert abs(m.excess_area_norm(c) - C) < SPLIT_TOL
        assert np.abs(m.excess_area_gradient(c) - g).max() < SPLIT_TOL
        assert abs(m.excess_area_norm(m.normalize(c)) - 1.0) < SPLIT_TOL
    opts = {"omega_in_f4": True, "leading_order": False, "area_f4": True}
    lc = lambda_c_at_kappa(DELTA, KB, omega_in_f4=opts).lambda_c
    assert abs(lc - hybrid_lambda_c(DELTA, KB, (), "reduced+f4")["lambda_c"]) < LAMBDA_C_TOL
