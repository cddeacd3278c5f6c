"""The speed paths of the solver give the serial path's answers (issue 12): threaded assembly
and products vs one thread, half storage of centro-symmetric shapes vs full storage, and the
cached transform tables are read-only."""

import numpy as np
import pytest

import bim
from bim import operators as op
from bim import quadrature as qd
from bim import workers as wk
from bim.sh import degree_order

STRAIN = np.array([[0.3, 0.1, 0.0], [0.1, -0.5, 0.2], [0.0, 0.2, 0.2]])
# threaded vs serial assembly: the same operations per latitude, only the order of the
# latitudes over threads differs; measured 0 (bitwise) for the functionals
THREADED_FUNCTIONAL_TOL = 1e-15
# solutions through GMRES (tolerance 1e-13): measured ≤ 3e-14 relative
THREADED_SOLVE_TOL = 1e-13


def _coeffs(p, seed, even):
    rng = np.random.default_rng(seed)
    l_of, _ = degree_order(p)
    a = 0.15 * rng.standard_normal((p + 1) ** 2) * 3.0 ** -l_of
    if even:
        a[l_of % 2 == 1] = 0.0
    a[0] = 0.0
    return a


@pytest.fixture
def restore_threads():
    old = wk.THREADS, wk.PARALLEL_MIN_DEGREE, wk.PRODUCT_MIN_DEGREE
    yield
    wk.THREADS, wk.PARALLEL_MIN_DEGREE, wk.PRODUCT_MIN_DEGREE = old


@pytest.mark.parametrize("even", [False, True])
def test_threaded_assembly_equals_serial(even, restore_threads):
    p = 9
    a = _coeffs(p, 4, even)
    wk.PARALLEL_MIN_DEGREE = 0
    wk.set_threads(1)
    A = op.assemble_layers(a, p)
    wk.set_threads(2)
    B = op.assemble_layers(a, p)
    assert A.timings["threads"] == 1 and B.timings["threads"] == 2
    assert A.sym == B.sym == even
    for x, y in ((A.S_fun, B.S_fun), (A.D_fun, B.D_fun), (A.local, B.local)):
        assert np.abs(x - y).max() <= THREADED_FUNCTIONAL_TOL * np.abs(x).max()


def test_threaded_products_equal_serial(restore_threads):
    p = 8
    ops = op.assemble_layers(_coeffs(p, 5, False), p)
    rng = np.random.default_rng(3)
    dens = rng.standard_normal((3 * (p + 2) ** 2, 2))
    V = rng.standard_normal((3 * (p + 1) ** 2, 1))
    wk.PRODUCT_MIN_DEGREE = 0
    wk.set_threads(1)
    s1, d1 = ops.single_values(dens), ops.double_values(V)
    wk.set_threads(2)
    s2, d2 = ops.single_values(dens), ops.double_values(V)
    np.testing.assert_allclose(s2, s1, rtol=0, atol=1e-15 * np.abs(s1).max())
    np.testing.assert_allclose(d2, d1, rtol=0, atol=1e-15 * np.abs(d1).max())


@pytest.mark.parametrize("even", [False, True])
def test_threaded_solve_equals_serial(even, restore_threads):
    p = 10
    surf = bim.Surface(_coeffs(p, 6, even), p)
    wk.PARALLEL_MIN_DEGREE = 0
    wk.PRODUCT_MIN_DEGREE = 0
    sols = []
    for n in (1, 2):
        wk.set_threads(n)
        sols.append(bim.solve(surf, 3.0, 1.0, STRAIN, method="gmres"))
    a, b = sols
    for x, y in ((a.dfdt, b.dfdt), (a.velocity, b.velocity), (a.tension, b.tension)):
        assert np.abs(x - y).max() <= THREADED_SOLVE_TOL * np.abs(x).max()


def test_half_storage_and_estimate():
    p = 8
    ops = op.assemble_layers(_coeffs(p, 7, True), p)
    assert ops.sym and ops.S_fun.shape == (2 * p + 2, (p + 2) // 2, 6, (p + 2) ** 2)
    assert ops.D_fun.shape == ops.S_fun.shape
    stored = bim.solver._stored_bytes(p, 5.0, False, True)
    assert ops.S_fun.nbytes + ops.D_fun.nbytes == stored
    assert bim.solver.memory_estimate(p, 5.0, symmetric=True) > stored


def test_cached_tables_are_read_only():
    g = qd.sphere_grid(6)
    for arr in (g.P, g.PT, g.points, g.weights, g.theta):
        assert not arr.flags.writeable
    rg, W = qd.rotated_grid(7, 7)
    assert not W.flags.writeable and not rg.dPT.flags.writeable
    partner, m_of = qd.partner_index(5)
    assert not partner.flags.writeable and not m_of.flags.writeable
    assert not qd.grid_wigner(5)[0][2].flags.writeable
    with pytest.raises(ValueError):
        g.P[0, 0, 0] = 1.0
