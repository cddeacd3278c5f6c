"""The dynamics fast paths give the reference path's answers: the linearised complex-step
solves (bim.complex_step.solve_complex_steps, bim.linearisation.complex_step_block) against
one complex solve per step, the dense matrices from cached unit-vector tables (bim.dense) against
the batched maps of the identity, and the grouped-latitude assembly against one latitude at a
time. Every degree up to the one named, even and odd shapes, real and complex shapes."""

import warnings

import numpy as np
import pytest

import bim
from bim import dense as dn
from bim import operators as op
from bim import quadrature as qd
from bim import sh
from bim import workers as wk
from bim.complex_step import solve_complex_steps
from bim.linearisation import COMPLEX_STEP, complex_step_block
from bim.rates import dfdt_coeffs
from bim.sh import degree_order

STRAIN = np.array([[0.3, 0.1, 0.0], [0.1, -0.5, 0.2], [0.0, 0.2, 0.2]])
# the linearised complex step (x0 + i h x1, A0 x1 = b1 - A1 x0) against the complex LU solve
# of the same system: both exact to rounding for h = 1e-20, they differ by the rounding of
# two different factorisations (condition numbers 3e4-8e4 for p = 2..8); measured <= 1.2e-13
# (p = 5, even, the tension derivative; ∂t f and v <= 4e-14)
LINEARISED_STEP_TOL = 4e-13
# the same at p = 1, whose system is ill-conditioned (condition 3.4e7: a degree-1 shape is a
# displaced sphere): measured <= 4.0e-12 (the real part of the tension, LU against LU)
LINEARISED_STEP_DEGREE1_TOL = 2e-11
# the linearised steps with GMRES (tolerance 1e-13), p = 10, against the complex LU solves:
# measured 2.3e-13 (the tension derivative; 1.4e-12 with the unit-sphere preconditioner
# alone, before the mean-tension correction of bim.saddle._zbar_coupling)
LINEARISED_STEP_GMRES_TOL = 2e-12
# complex GMRES solves of the complex-step shapes against the complex LU solves: the
# imaginary part (O(h) of the real one) is not monitored by the residual, whose imaginary
# part stays at ~1e-12 of its own size; measured 3.3e-11 in the tension derivative (6.6e-12
# with the unit-sphere preconditioner alone), ∂t f and v 5.3e-13
COMPLEX_GMRES_STEP_TOL = 1e-10
# the cached-table dense matrices against the batched maps of the identity: the same
# operations column by column, measured bitwise equal
DENSE_TABLE_TOL = 1e-15
# grouped latitudes against one latitude at a time: the same operations per target,
# measured bitwise equal
GROUPED_ASSEMBLY_TOL = 1e-15


def _coeffs(p, seed, even, amp=0.15):
    rng = np.random.default_rng(seed)
    l_of, _ = degree_order(p)
    a = amp * rng.standard_normal((p + 1) ** 2) * 3.0 ** -l_of
    if even:
        a[l_of % 2 == 1] = 0.0
    a[0] = 0.0
    return a


def _max_rel(a, b):
    scale = np.abs(b).max()
    return np.abs(a - b).max() / scale if scale > 0 else np.abs(a).max()


def _reference_steps(surf, lam, kappa, flow, dirs, h, tension_mean=None, method="direct"):
    out = []
    for d in dirs:
        s = bim.Surface(surf.coeffs + 1j * h * d, surf.degree)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", bim.ConvergenceWarning)
            out.append(bim.solve(s, lam, kappa, flow, tension_mean, method=method))
    return out


def _compare(sols, refs, h, tol):
    """Derivatives (Im / h) relative to their largest value over all directions (a
    direction along which a quantity hardly changes carries the rounding of the others),
    real parts relative to their own size."""
    for name in ("dfdt", "velocity", "tension"):
        a = np.array([getattr(s, name) for s in sols])
        b = np.array([getattr(s, name) for s in refs])
        assert _max_rel(a.imag / h, b.imag / h) <= tol
        assert _max_rel(a.real, b.real) <= tol


@pytest.mark.parametrize("p", range(1, 9))
@pytest.mark.parametrize("even", [True, False])
def test_linearised_steps_equal_complex_solves(p, even):
    if p == 1 and even:
        pytest.skip("an even degree-1 shape is the sphere (singular free-tension system)")
    surf = bim.Surface(_coeffs(p, 10 + p, even), p)
    ncoef = (p + 1) ** 2
    rng = np.random.default_rng(p)
    dirs = np.vstack([np.eye(ncoef)[[0, ncoef - 1]], rng.standard_normal((1, ncoef))])
    with warnings.catch_warnings():  # low-degree shapes: resolution warnings
        warnings.simplefilter("ignore", bim.ConvergenceWarning)
        base, sols = solve_complex_steps(surf, 3.0, 0.5, STRAIN, dirs, COMPLEX_STEP,
                                            method="direct")
        ref0 = bim.solve(surf, 3.0, 0.5, STRAIN, method="direct")
    np.testing.assert_array_equal(base.dfdt, ref0.dfdt)
    _compare(sols, _reference_steps(surf, 3.0, 0.5, STRAIN, dirs, COMPLEX_STEP),
             COMPLEX_STEP, LINEARISED_STEP_DEGREE1_TOL if p == 1 else LINEARISED_STEP_TOL)


@pytest.mark.parametrize("lam, tension_mean", [(1.0, None), (1.0, 2.0), (0.0, 2.0),
                                               (5.0, None)])
def test_linearised_steps_tension_modes_and_shortcut(lam, tension_mean):
    p = 5
    surf = bim.Surface(_coeffs(p, 3, False), p)
    dirs = np.eye((p + 1) ** 2)[[4, 9, 20]]
    h = 1e-12  # a larger step: still below COMPLEX_STEP_MAX, O(h^2) invisible
    _, sols = solve_complex_steps(surf, lam, 0.3, bim.SHEAR, dirs, h,
                                     tension_mean=tension_mean)
    _compare(sols, _reference_steps(surf, lam, 0.3, bim.SHEAR, dirs, h, tension_mean), h,
             LINEARISED_STEP_TOL)


def test_linearised_steps_gmres():
    p = 10
    surf = bim.Surface(_coeffs(p, 7, True), p)
    dirs = np.eye((p + 1) ** 2)[[6, 30]]
    _, sols = solve_complex_steps(surf, 2.0, 0.4, bim.SHEAR, dirs, COMPLEX_STEP,
                                     method="gmres")
    refs = _reference_steps(surf, 2.0, 0.4, bim.SHEAR, dirs, COMPLEX_STEP, method="direct")
    _compare(sols, refs, COMPLEX_STEP, LINEARISED_STEP_GMRES_TOL)
    cg = _reference_steps(surf, 2.0, 0.4, bim.SHEAR, dirs, COMPLEX_STEP, method="gmres")
    _compare(cg, refs, COMPLEX_STEP, COMPLEX_GMRES_STEP_TOL)


def test_complex_step_block_equals_columnwise_solves():
    p = 6
    c = _coeffs(p, 2, True)
    idx = np.array([4, 6, 8, 16, 20, 30])
    J = complex_step_block(c, p, 4.0, 2.0, bim.SHEAR, idx)
    ref = np.empty_like(J)
    for j, k in enumerate(idx):
        e = c.astype(complex)
        e[k] += 1j * COMPLEX_STEP
        F, _ = dfdt_coeffs(e, p, 4.0, 2.0, bim.SHEAR)
        ref[:, j] = F[idx].imag / COMPLEX_STEP
    assert _max_rel(J, ref) <= LINEARISED_STEP_TOL


def test_linearised_steps_reject_bad_input():
    p = 3
    surf = bim.Surface(_coeffs(p, 1, True), p)
    d = np.eye(16)[:1]
    with pytest.raises(ValueError, match="real base shape"):
        solve_complex_steps(bim.Surface(surf.coeffs.astype(complex), p), 1.0, 1.0,
                               bim.SHEAR, d, 1e-20)
    with pytest.raises(ValueError, match="step"):
        solve_complex_steps(surf, 1.0, 1.0, bim.SHEAR, d, 1e-3)
    with pytest.raises(ValueError, match="directions"):
        solve_complex_steps(surf, 1.0, 1.0, bim.SHEAR, np.eye(15)[:1], 1e-20)


@pytest.mark.parametrize("p", list(range(1, 9)) + [dn.TABLE_MAX_DEGREE])
@pytest.mark.parametrize("kind", ["even", "odd", "complex"])
def test_dense_tables_equal_batched_maps(p, kind):
    a = _coeffs(p, 20 + p, kind == "even")
    if kind == "complex":
        a = a + 0.05j * _coeffs(p, 40 + p, False)
    surf = bim.Surface(a, p)
    P = bim.prepare(surf, 3.0, method="gmres")
    nv, ncoef = 3 * (p + 1) ** 2, (p + 1) ** 2
    with bim.blas_threads(1):  # as inside bim.solve
        pairs = [(dn.double_matrix(P.ops), dn.double_batch(P.ops, np.eye(nv))),
                 (dn.constraint_matrix(P.sg, P.grid),
                  dn.constraint_batch(P.sg, P.grid, np.eye(nv))),
                 (dn.tension_force_matrix(P.sg), dn.tension_force_batch(P.sg, np.eye(ncoef)))]
    for fast, ref in pairs:
        assert _max_rel(fast, ref) <= DENSE_TABLE_TOL


@pytest.fixture
def restore_group():
    old = op.ASSEMBLY_GROUP, wk.THREADS
    yield
    op.ASSEMBLY_GROUP, wk.THREADS = old


@pytest.mark.parametrize("p", range(1, 11))
@pytest.mark.parametrize("kind", ["even", "odd", "complex"])
def test_grouped_assembly_equals_one_latitude(p, kind, restore_group):
    a = _coeffs(p, 30 + p, kind == "even")
    if kind == "complex":
        a = a + 1e-3j * _coeffs(p, 50 + p, True)
    wk.set_threads(1)
    op.ASSEMBLY_GROUP = 1
    A = op.assemble_layers(a, p)
    op.ASSEMBLY_GROUP = None
    B = op.assemble_layers(a, p)
    assert A.timings["groups"] == A.n_stored and (p < 2 or B.timings["groups"] < A.n_stored)
    for x, y in ((B.S_fun, A.S_fun), (B.D_fun, A.D_fun)):
        assert _max_rel(x, y) <= GROUPED_ASSEMBLY_TOL
    # the local part −Σ K N J W − I/2 is a quadrature residual (~1e-10): against its terms (½)
    assert np.abs(B.local - A.local).max() <= 0.5 * GROUPED_ASSEMBLY_TOL


# the φ step of the grid transforms as a matrix product against the FFT: rounding of two
# summation orders, measured <= 1.2e-15 of the largest value (every degree and grid below)
DFT_TRANSFORM_TOL = 1e-14


@pytest.fixture
def restore_dft():
    old = sh.DFT_MAX_NPHI
    yield
    sh.DFT_MAX_NPHI = old


@pytest.mark.parametrize("p", range(0, 14))
@pytest.mark.parametrize("cplx", [False, True])
def test_dft_transforms_equal_fft(p, cplx, restore_dft):
    rng = np.random.default_rng(p)
    grids = [sh.SHGrid(p), sh.SHGrid(p, 2 * p + 1, 4 * p + 2)]
    for g in grids:
        a = rng.standard_normal((g.ncoef, 3))
        if cplx:
            a = a + 1j * rng.standard_normal((g.ncoef, 3))
        vals = g.synthesis(a)
        res = []
        for lim in (sh.DFT_MAX_NPHI, 0):
            sh.DFT_MAX_NPHI = lim
            res.append((g.synthesis(a), g.analysis(vals), g.gradient(a)))
        for x, y in zip(*res, strict=True):
            assert _max_rel(x, y) <= DFT_TRANSFORM_TOL
    ext = sh.SHGrid._synthesis_only(p + 1, p + 1, 2 * p + 2)  # with the Nyquist bin
    a = rng.standard_normal((ext.ncoef, 2))
    sh.DFT_MAX_NPHI = 130
    x = ext.synthesis(a)
    sh.DFT_MAX_NPHI = 0
    assert _max_rel(x, ext.synthesis(a)) <= DFT_TRANSFORM_TOL


# bim.quadrature's one-product steps for few columns against its loops: rounding of two
# summation orders, measured <= 5e-16 of the largest value (p <= 12)
FEW_COLUMNS_TOL = 1e-14


@pytest.fixture
def restore_few():
    old = qd.FEW_COLUMNS
    yield
    qd.FEW_COLUMNS = old


@pytest.mark.parametrize("p", range(1, 17))
def test_few_column_transforms_equal_loops(p, restore_few):
    rng = np.random.default_rng(p)
    for nlat, nphi in ((p + 1, 2 * p + 2), (p + 2, 2 * p + 4), (2 * p + 1, 4 * p + 2)):
        g = qd.sphere_grid(p, nlat, nphi)
        for B in (1, 3, 12):
            a = rng.standard_normal(((p + 1) ** 2, B))
            G = rng.standard_normal((nlat, nphi, 3, B))
            res = []
            for lim in (64, 0):
                qd.FEW_COLUMNS = lim
                res.append([qd.synth(g, t, a) for t in (g.P, g.dP, g.Ps)]
                           + [qd.proj(g, t, G[:, :, 0]) for t in (g.PT, g.dPT, g.PsT)]
                           + [qd.vsh_proj(g, G), qd.vsh_synth(g, a, a, a)])
            for x, y in zip(*res, strict=True):
                assert _max_rel(x, y) <= FEW_COLUMNS_TOL
