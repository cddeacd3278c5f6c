"""The extraction pipeline (Cauchy integral + least squares) on data with known answers."""

import math

import numpy as np
import pytest

from reduced.coefficients import AFFINE_NAMES, ALL_NAMES, PLAIN_NAMES, CoefficientSet
from validation.bridge.extraction import compare, extract, reduced_sampler
from validation.bridge.orders import circle_points, taylor_coefficients

# rounding of a Cauchy rule on |eps| = r for O(1) data grows like (machine eps) / r^n
CAUCHY_ROUNDING_SCALE = 10 * np.finfo(float).eps
# the pipeline run on a reduced model reproduces its own set to rounding
SELF_EXTRACTION_TOL = 1e-11
# the size of the planted error, and the threshold that must flag it
PLANTED_REL_ERROR = 1e-4
FLAG_REL_TOL = 1e-6


def test_cauchy_taylor_of_known_function():
    # F(eps) = exp(eps)/(1 - eps/2): c_n = sum_k 1/k! (1/2)^(n-k); radius of analyticity 2
    pts = circle_points(0.1, 16)
    vals = np.exp(pts) / (1 - pts / 2)
    tr = taylor_coefficients(vals, pts, 4)
    exact = [sum(0.5 ** (n - k) / math.factorial(k) for k in range(n + 1)) for n in range(4)]
    err = np.abs(tr.coeffs - exact)
    assert np.all(err < CAUCHY_ROUNDING_SCALE / 0.1 ** np.arange(4))
    # the error estimates bound the true error, and are not wildly pessimistic
    assert np.all(tr.error >= err)
    assert np.all(tr.error < 1e3 * np.maximum(err, CAUCHY_ROUNDING_SCALE))
    assert np.all(tr.alias_error_half >= tr.alias_error)


def test_cauchy_rejects_bad_input():
    with pytest.raises(ValueError):
        circle_points(-1.0, 8)
    with pytest.raises(ValueError):
        circle_points(0.1, 7)
    with pytest.raises(ValueError):
        taylor_coefficients(np.ones(8), circle_points(0.1, 8), 4)


def _perturbed(ref: CoefficientSet, name: str, rel: float) -> CoefficientSet:
    d = ref.to_dict()["coefficients"]
    vals = {n: ((d[n]["z0_part"], d[n]["kappa_part"]) if n in AFFINE_NAMES else d[n])
            for n in ALL_NAMES}
    if name in AFFINE_NAMES:
        z, k = vals[name]
        vals[name] = (z * (1 + rel), k * (1 + rel))
    else:
        vals[name] = vals[name] * (1 + rel)
    return CoefficientSet.from_dict(ref.lam, vals, source="planted")


def test_self_extraction_reproduces_set():
    ref = CoefficientSet.paper(3.0)
    res = extract(reduced_sampler(ref), n_states=3, n_flows=2, seed=1)
    cmp = compare(res, ref, SELF_EXTRACTION_TOL)
    assert set(cmp) == set(ALL_NAMES)
    assert not any(v["flagged"] for v in cmp.values()), {k: v["rel_diff"] for k, v in cmp.items()}


@pytest.mark.parametrize("name", ["a3", "b4", "c2", "d5"])
def test_planted_error_is_flagged_alone(name):
    ref = CoefficientSet.paper(1.5)
    planted = _perturbed(ref, name, PLANTED_REL_ERROR)
    res = extract(reduced_sampler(planted), n_states=3, n_flows=2, seed=2)
    cmp = compare(res, ref, FLAG_REL_TOL)
    flagged = [n for n, v in cmp.items() if v["flagged"]]
    assert flagged == [name]
    assert cmp[name]["rel_diff"] == pytest.approx(PLANTED_REL_ERROR, rel=1e-4)


def test_plain_names_cover_paper():
    assert set(PLAIN_NAMES) | set(AFFINE_NAMES) == set(ALL_NAMES)


def test_corrected_set_equals_paper_set():
    """The set rebuilt from the numerators recovered from the full solver is the printed one,
    so tables and phase diagrams recomputed with it are the appendix-as-printed ones."""
    from validation.bridge.reference import corrected_coefficients, load_reference

    make = corrected_coefficients(load_reference())
    for lam in (0.0, 0.3, 1.0, 2.0, 7.5, 40.0):
        a, b = make(lam), CoefficientSet.paper(lam)
        np.testing.assert_allclose(a.z0_parts, b.z0_parts, rtol=1e-14, atol=0)
        np.testing.assert_allclose(a.kappa_parts, b.kappa_parts, rtol=1e-14, atol=0)
        np.testing.assert_allclose(a.plain, b.plain, rtol=1e-14, atol=1e-16)
