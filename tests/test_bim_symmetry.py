"""Inversion (centro-symmetry) shortcut of the layer assembly: for even shapes the southern
target latitudes come from the northern ones (bim.operators.assemble_layers, Notes); the
solution must equal the full assembly to rounding, and shapes with an odd part must not use it."""

import numpy as np
import pytest

import bim
from bim import operators as op
from bim.sh import degree_order

STRAIN = np.array([[0.3, 0.1, 0.0], [0.1, -0.5, 0.2], [0.0, 0.2, 0.2]])
# symmetric vs full assembly, layer functionals S_fun/D_fun (relative max): measured ≤ 3.1e-15
FUNCTIONAL_SYM_TOL = 1e-14
# the pointwise local double-layer matrix, absolute: its entries (≤ 1e-3 here) are the
# cancellation of O(1) terms against −½ I, so only an absolute bound is meaningful;
# measured ≤ 1.6e-15
LOCAL_SYM_TOL = 1e-14
# solutions (∂t f, velocity, tension; relative max, dense LU): measured ≤ 5.4e-15
SOLVE_SYM_TOL = 1e-13


def even_coeffs(p, seed, cplx=False, eps=0.15):
    """Seeded random f with only even degrees, decaying as 1/(1+l)²."""
    rng = np.random.default_rng(seed)
    l_of, _ = degree_order(p)
    a = eps * rng.standard_normal((p + 1) ** 2) / (1.0 + l_of) ** 2
    if cplx:
        a = a + 0.5j * eps * rng.standard_normal(a.size) / (1.0 + l_of) ** 2
    a[l_of % 2 == 1] = 0.0
    a[0] = 0.0
    return a


def rel(x, y):
    return np.abs(x - y).max() / np.abs(y).max()


@pytest.mark.parametrize("p", [8, 9])  # odd nlat (equator row computed) and even nlat
@pytest.mark.parametrize("cplx", [False, True])
def test_functionals_symmetric_equal_full(p, cplx):
    a = even_coeffs(p, 10 + p, cplx)
    A = op.assemble_layers(a, p, symmetry="auto")
    B = op.assemble_layers(a, p, symmetry="none")
    assert A.timings["symmetry"] and not B.timings["symmetry"]
    assert rel(A.S_fun, B.S_fun) < FUNCTIONAL_SYM_TOL
    assert rel(A.D_fun, B.D_fun) < FUNCTIONAL_SYM_TOL
    assert np.abs(A.local - B.local).max() < LOCAL_SYM_TOL


@pytest.mark.parametrize("cplx", [False, True])
@pytest.mark.parametrize("lam", [1.0, 3.0])
@pytest.mark.parametrize("tension_mean", [None, 2.0])
def test_solution_symmetric_equal_full(cplx, lam, tension_mean):
    p = 8
    surf = bim.Surface(even_coeffs(p, 3, cplx), p)
    sols = []
    for sym in ("auto", "none"):
        P = bim.prepare(surf, lam, method="direct", symmetry=sym)
        assert P.ops.timings["symmetry"] == (sym == "auto")
        sols.append(bim.solve(surf, lam, 1.0, STRAIN, tension_mean, prepared=P))
    s, f = sols
    assert rel(s.dfdt, f.dfdt) < SOLVE_SYM_TOL
    assert rel(s.velocity, f.velocity) < SOLVE_SYM_TOL
    assert rel(s.tension, f.tension) < SOLVE_SYM_TOL


def test_odd_part_disables_shortcut():
    p = 8
    l_of, _ = degree_order(p)
    a = even_coeffs(p, 5)
    assert op.is_centro_symmetric(a, p)
    a[(l_of == 3)] = 1e-12  # a tiny, genuine odd part
    assert not op.is_centro_symmetric(a, p)
    assert not op.assemble_layers(a, p, double=False).timings["symmetry"]
    a[(l_of == 3)] = 1e-13 * np.finfo(float).eps  # far below CENTRO_SYMMETRY_TOL: rounding
    assert op.is_centro_symmetric(a, p)


def test_symmetry_keyword_validated():
    surf = bim.Surface(even_coeffs(4, 1), 4)
    with pytest.raises(ValueError, match="symmetry"):
        bim.prepare(surf, 1.0, symmetry="yes")
    with pytest.raises(ValueError, match="symmetry"):
        op.assemble_layers(surf.coeffs, 4, symmetry=True)
