"""Inversion (centro-symmetry) shortcut of the layer assembly: for even shapes the southern
target latitudes come from the northern ones (bim.operators.assemble_layers, Notes); the
solution must equal the full assembly to rounding, and shapes with an odd part must not use it."""

import warnings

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
    """Seeded random f with only even degrees, decaying as 4^−l (smooth enough that the
    top degrees of ∂t f — whose bending rates grow like l³ — hold under 10% of it)."""
    rng = np.random.default_rng(seed)
    l_of, _ = degree_order(p)
    decay = 4.0 ** -l_of
    a = eps * rng.standard_normal((p + 1) ** 2) * decay
    if cplx:
        a = a + 0.5j * eps * rng.standard_normal(a.size) * decay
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
    assert A.sym and A.n_stored == (p + 2) // 2 and A.S_fun.shape[1] == A.n_stored
    SA, DA = A.full_functionals()
    assert rel(SA, B.S_fun) < FUNCTIONAL_SYM_TOL
    assert rel(DA, B.D_fun) < FUNCTIONAL_SYM_TOL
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


# complex-step derivative along an odd Y_lm from an even base (symmetry "auto") against the
# general path: the same numbers to rounding; measured 0 (the same path is taken)
ODD_STEP_SAME_TOL = 1e-13
# ... and against a fourth-order central finite difference of real solves (step 1e-4:
# truncation O(d⁴), rounding ~1e-16/d); measured ≤ 5.3e-11 relative
ODD_STEP_FD_TOL = 1e-9
# linearisation at an even, z-symmetric shape in shear: rows of the other parity class,
# relative to the column; measured ≤ 4e-15
PARITY_LEAK_TOL = 1e-12


def _dfdt_coeffs(coeffs, p, sym, lam=3.0, kappa=0.7, tension_mean=None):
    surf = bim.Surface(coeffs, p)
    with warnings.catch_warnings():  # a coarse p on purpose: structure, not accuracy
        warnings.simplefilter("ignore", bim.ConvergenceWarning)
        sol = bim.solve(surf, lam, kappa, STRAIN, tension_mean, method="direct",
                        symmetry=sym)
    return surf.grid.analysis(sol.dfdt)


def test_complex_step_along_odd_mode_takes_general_path():
    """Issue 7: an odd imaginary part (h = 1e-20) on an even real part is not even."""
    p, h, d = 6, 1e-20, 1e-4
    base = even_coeffs(p, 21, eps=2.0)
    l_of, m_of = degree_order(p)
    for l, m in ((1, 0), (3, -2), (5, 5)):
        e = np.zeros_like(base)
        e[l * l + l + m] = 1.0
        assert not op.is_centro_symmetric(base + 1j * h * e, p)
        dz_auto = _dfdt_coeffs(base + 1j * h * e, p, "auto").imag / h
        dz_none = _dfdt_coeffs(base + 1j * h * e, p, "none").imag / h
        fd = (8 * (_dfdt_coeffs(base + d * e, p, "none") - _dfdt_coeffs(base - d * e, p, "none"))
              - (_dfdt_coeffs(base + 2 * d * e, p, "none")
                 - _dfdt_coeffs(base - 2 * d * e, p, "none"))) / (12 * d)
        assert rel(dz_auto, dz_none) < ODD_STEP_SAME_TOL, (l, m)
        assert rel(dz_auto, fd) < ODD_STEP_FD_TOL, (l, m)
        # the derivative of ∂t f along an odd mode is odd (inversion symmetry of the base)
        assert np.abs(dz_auto[l_of % 2 == 0]).max() < PARITY_LEAK_TOL * np.abs(dz_auto).max()
    # an even step keeps the shortcut, and it stays exact
    e = np.zeros_like(base)
    e[4 * 4 + 4 - 1] = 1.0
    assert op.is_centro_symmetric(base + 1j * h * e, p)


def test_linearisation_block_diagonal_in_parity_classes():
    """Complex-step Jacobian of ∂t f at an even shape symmetric under z -> −z, in a flow in
    the (x, y) plane: no coupling between the four classes (inversion parity (−1)^l,
    reflection parity (−1)^(l+m) of the real SH) — symmetry "auto" everywhere."""
    p, h = 5, 1e-20
    l_of, m_of = degree_order(p)
    refl = (l_of + m_of) % 2  # z -> −z parity of the real harmonic (l, m)
    base = even_coeffs(p, 22, eps=2.0)
    base[refl == 1] = 0.0
    shear = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    cls = 2 * (l_of % 2) + refl
    worst = 0.0
    for k in range(1, (p + 1) ** 2):
        e = np.zeros(base.size, dtype=complex)
        e[k] = 1j * h
        surf = bim.Surface(base + e, p)
        with warnings.catch_warnings():  # a coarse p on purpose: structure, not accuracy
            warnings.simplefilter("ignore", bim.ConvergenceWarning)
            sol = bim.solve(surf, 2.0, 0.5, shear, method="direct")
        col = surf.grid.analysis(sol.dfdt).imag / h
        worst = max(worst, np.abs(col[cls != cls[k]]).max() / np.abs(col).max())
    assert worst < PARITY_LEAK_TOL
