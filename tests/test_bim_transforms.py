"""The fused one-column kernels of bim._transforms against the numpy transforms they
replace, stage by stage (p = 6, 11, 16: even and odd degrees, below and in the GMRES range)
and as the whole free-tension product (p = 9), for shapes with and without the inversion
symmetry, λ = 0, 0.5, 1 (no double layer), 5, free and prescribed tension, real and
complex shapes; and the GMRES solves with the fused product against the numpy product
(p = 12, 16)."""

import numpy as np
import pytest
from _shapes import speed_shape

import bim
from bim import _product
from bim import _transforms as tk
from bim import constraint as cn
from bim import fields as fl
from bim import operators as op
from bim import saddle as sd
from validation.bench import bench_shape

# the same sums in another order (numba loops and one BLAS product per φ step instead of
# the batched numpy steps): measured <= 2.6e-15 relative to the largest entry (stages at
# p = 6..20, whole products at p = 9; real and complex)
KERNEL_TOL = 1e-14
# GMRES solves with the fused against the numpy product, both to the 1e-13 tolerance from
# the same start: the Krylov paths differ by rounding only; measured <= 2.1e-15 (p = 12, 16)
SOLVE_TOL = 1e-14


def _rel(x, y):
    return np.abs(x - y).max() / np.abs(y).max()


def _prepared(p, odd, lam, seed=1, cplx=False):
    surf = bim.Surface(speed_shape(p, seed, odd=odd, cplx=cplx, scale=0.1), p)
    return bim.prepare(surf, lam, method="gmres", lam1_shortcut=False)


@pytest.mark.parametrize("p", [6, 11, 16])
@pytest.mark.parametrize("odd", [False, True])
@pytest.mark.parametrize("cplx", [False, True])
def test_stages_match_numpy(p, odd, cplx):
    P = _prepared(p, odd, 5.0, cplx=cplx)
    fp = _product.fused_product(P)
    assert fp is not None and fp.sym == (not odd)
    rng = np.random.default_rng(p)
    ncoef, ncd = (p + 1) ** 2, (p + 2) ** 2
    v = rng.standard_normal((3, ncoef))
    v[1:, 0] = 0.0
    z = rng.standard_normal(ncoef)
    if cplx:
        v, z = v * np.exp(0.4j), z * np.exp(-0.2j)
    cart = P.ops.velocity_cartesian(v.reshape(-1, 1))[:, 0]
    assert _rel(tk.csr_matvec(fp.indptr, fp.indices, fp.data, v.reshape(-1)), cart) < KERNEL_TOL
    F = cn._tforce(P, z)
    dens = fl.cart_analysis(P.dgrid, F)
    got = tk.tension_density(z, fp.tabs_z, fp.Et_z, fp.H, fp.N, fp.u, fp.e_t, fp.e_p, fp.w,
                             fp.tabT_d, fp.E_d)
    assert got.shape == (3, ncd) and _rel(got, dens) < KERNEL_TOL
    got = tk.cart_analysis(np.ascontiguousarray(F), fp.w, fp.tabT_d, fp.E_d, fp.nphi_g)
    assert got.dtype == dens.dtype
    assert _rel(got, dens) < KERNEL_TOL
    # the two layers and the local part, on every target (the inverted ones included)
    vals = np.empty((fp.nlat, fp.nphi, 3), dtype=dens.dtype)
    _product._layer(fp, P, fp.S, dens.reshape(-1), 2.0, vals, False)
    want = P.ops.single_values(2.0 * dens.reshape(-1, 1))[..., 0]
    assert _rel(vals, want) < KERNEL_TOL
    _product._layer(fp, P, fp.D, cart, -3.0, vals, True)
    tk.add_local(cart, -3.0, fp.tab_cs, fp.Et_cs, fp.local, vals)
    want = want + P.ops.double_values(None, cart=-3.0 * cart[:, None],
                                      grid_values=P.ops.grid_values_of_cartesian(
                                          -3.0 * cart[:, None]))[..., 0]
    assert _rel(vals, want) < KERNEL_TOL
    got = tk.vsh_analysis(vals, fp.points, fp.te, fp.tp, fp.tw, fp.tabT_v, fp.E_v,
                          fp.inv_sqrtL)
    assert _rel(got, fl.vsh_analysis(P.ops.grid, vals.reshape(-1, 3))) < KERNEL_TOL
    got = tk.constraint(cart, fp.tabs_c, fp.Et_c, fp.a_t, fp.a_p, fp.w, fp.tabT_z, fp.E_z)
    assert _rel(got, cn._constraint(P, v, cart[:, None])) < KERNEL_TOL
    Fb = bim.force.bending_force(P.sg)
    want = P.ops.single_from_coeffs(fl.cart_analysis(P.dgrid, Fb).reshape(-1))
    assert _rel(_product.single_fused(fp, P, Fb), want) < KERNEL_TOL


def _numpy_ops(P, free, monkeypatch):
    """The numpy product of the same preparation (the fused path switched off)."""
    with monkeypatch.context() as mp:
        mp.setattr(_product, "FUSED_PRODUCT", False)
        fused, P._fused = P._fused, None
        A, _ = sd._full_ops(P, free)
        P._fused = fused
    return A


@pytest.mark.parametrize("lam", [0.0, 0.5, 1.0, 5.0])
@pytest.mark.parametrize("free", [True, False])
@pytest.mark.parametrize("kind", ["even", "odd", "complex"])
def test_product_matches_numpy(lam, free, kind, monkeypatch):
    p = 9
    surf = bim.Surface(speed_shape(p, 2, odd=kind != "even", cplx=kind == "complex",
                                   scale=0.1), p)
    P = bim.prepare(surf, lam, method="gmres", lam1_shortcut=False)
    A, _ = sd._full_ops(P, free)
    x = np.random.default_rng(5).standard_normal(4 * (p + 1) ** 2)
    if kind == "complex":
        x = x * np.exp(0.7j)
    got = A(x)
    assert P._fused  # the fused path ran
    assert _rel(got, _numpy_ops(P, free, monkeypatch)(x)) < KERNEL_TOL


def test_fused_path_not_used_where_it_does_not_apply(monkeypatch):
    p = 6
    lam1 = bim.prepare(bim.Surface(speed_shape(p, 3), p), 1.0, method="gmres")
    assert lam1.shortcut and _product.fused_product(lam1) is None
    real = bim.prepare(bim.Surface(speed_shape(p, 3), p), 5.0, method="gmres")
    fp = _product.fused_product(real)
    assert _product.applies(fp, real, np.zeros(3))
    assert not _product.applies(fp, real, np.zeros(3, dtype=complex))  # another kind
    monkeypatch.setattr(op, "MIXED_MIN_DEGREE", 6)  # single-precision high degrees
    mixed = bim.prepare(bim.Surface(speed_shape(p, 3), p), 5.0, method="gmres")
    assert mixed.ops.S_hi is not None and _product.fused_product(mixed) is None


@pytest.mark.parametrize("p", [12, 16])
@pytest.mark.parametrize("kind", ["even", "odd", "complex"])
def test_solves_match_numpy_product(p, kind, monkeypatch):
    f = bench_shape(0.2)  # resolved at these degrees (spectral tail <= 1e-3)
    surf = bim.Surface.from_function(
        (lambda x: f(x) + 0.02 * np.prod(x, axis=1)) if kind == "odd" else f, p)
    if kind == "complex":  # the order extraction's complex ε
        surf = bim.Surface(surf.coeffs * np.exp(0.3j), p)
    got = bim.solve(surf, 5.0, 1.0, bim.SHEAR, method="gmres")
    monkeypatch.setattr(_product, "FUSED_PRODUCT", False)
    want = bim.solve(surf, 5.0, 1.0, bim.SHEAR, method="gmres")
    assert got.iterations == want.iterations
    for name in ("dfdt", "tension", "velocity"):
        assert _rel(getattr(got, name), getattr(want, name)) < SOLVE_TOL
