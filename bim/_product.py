"""The free-tension saddle-point product by the fused kernels of :mod:`bim._transforms`.

:func:`fused_product` gathers, once per preparation, the contiguous tables and geometry the
kernels read, and returns None where the fused path does not apply (the λ = 1 Schur
shortcut, mixed-precision storage from :data:`bim.operators.MIXED_MIN_DEGREE`): the caller
then keeps the numpy path, as it does for vectors whose kind (real or complex) is not the
shape's (:func:`applies`). :func:`apply_fused` is the product ``A x`` of
:func:`bim.saddle._full_ops` on the same unknowns, equal to it to rounding
(tests/test_bim_transforms.py).
"""

from functools import lru_cache
from types import SimpleNamespace

import numpy as np

from . import _transforms as tk
from . import operators as op
from . import quadrature as qd
from . import workers as wk
from .constraint import _constraint_weights

#: use the fused product where it applies (set False to compare with the numpy path)
FUSED_PRODUCT = True


def _c(a):
    return np.ascontiguousarray(a)


@lru_cache(maxsize=8)
def _tables(p, nlat, nphi):
    """The shape-independent tables of the fused product at degree p on the geometry grid
    ``nlat × nphi`` (cached: a λ_c search prepares thousands of shapes at one degree)."""
    g = qd.sphere_grid(p, nlat, nphi)  # degree p and p + 1 on the geometry nodes
    gd = qd.sphere_grid(p + 1, nlat, nphi)
    tg = qd.sphere_grid(p)  # the target grid
    cs = op._cartesian_synthesis_grid(p)  # degree p + 1 on the target nodes
    n = nlat * nphi
    mat = op._velocity_cartesian_matrix(p)
    return dict(
        tabs_z=_c(np.stack([g.P, g.dP, g.Ps])), Et_z=_c(qd._dft(p, nphi)[1]),
        e_t=_c(g.e_theta.reshape(n, 3)), e_p=_c(g.e_phi.reshape(n, 3)),
        w=_c(g.weights.reshape(n)), tabT_d=_c(gd.PT), E_d=_c(qd._dft(p + 1, nphi)[0]),
        tabs_c=_c(np.stack([gd.dP, gd.Ps])), Et_c=_c(qd._dft(p + 1, nphi)[1]),
        tabT_z=_c(g.PT), E_z=_c(qd._dft(p, nphi)[0]),
        par=_c(op._lon_signs(p + 1)), nlat=tg.nlat, nphi=tg.nphi, nphi_g=nphi,
        tab_cs=_c(cs.P), Et_cs=_c(qd._dft(cs.p, cs.nphi)[1]),
        points=_c(tg.points), te=_c(tg.e_theta), tp=_c(tg.e_phi), tw=_c(tg.weights),
        tabT_v=_c(np.stack([tg.PT, tg.dPT, tg.PsT])), E_v=_c(qd._dft(p, tg.nphi)[0]),
        inv_sqrtL=_c(qd._inv_sqrtL(p)[:, 0]),
        indptr=mat.indptr.astype(np.int64), indices=mat.indices.astype(np.int64),
        data=_c(mat.data))


def fused_product(P):
    """The kernel data of the fused product for the preparation P (cached on it), or None
    when it does not apply."""
    if P._fused is not None:
        return P._fused or None
    ops = P.ops
    ok = FUSED_PRODUCT and not P.shortcut and ops.S_hi is None
    if not ok:
        P._fused = False
        return None
    sg, g = P.sg, P.grid
    a_t, a_p = _constraint_weights(P)
    double = ops.D_fun is not None
    P._fused = SimpleNamespace(
        **_tables(P.degree, g.nlat, g.nphi),
        H=_c(sg.H), N=_c(sg.N), u=_c(sg.u), a_t=_c(a_t), a_p=_c(a_p),
        S=ops.S_fun.reshape(-1, 6, ops.S_fun.shape[-1]),
        D=ops.D_fun.reshape(-1, 6, ops.D_fun.shape[-1]) if double else None,
        sym=bool(ops.sym), local=_c(ops.local) if double else None)
    return P._fused


def applies(fp, P, x):
    """Whether the fused kernels take x: a fused preparation and x of the shape's kind (real
    or complex; the kernels allocate in the dtype of the geometry)."""
    return fp is not None and np.iscomplexobj(x) == P.is_complex


def single_fused(fp, P, F):
    """VSH coefficients (3, ncoef) of the single layer of the force F (n, 3) on the
    geometry grid: :func:`bim.saddle._single` by the fused kernels."""
    dens = tk.cart_analysis(_c(F), fp.w, fp.tabT_d, fp.E_d, fp.nphi_g).reshape(-1)
    vals = np.empty((fp.nlat, fp.nphi, 3), dtype=dens.dtype)
    _layer(fp, P, fp.S, dens, 1.0, vals, False)
    return tk.vsh_analysis(vals, fp.points, fp.te, fp.tp, fp.tw, fp.tabT_v, fp.E_v,
                           fp.inv_sqrtL)


def _layer(fp, P, F, x, scale, out, accumulate):
    """``out (+)= scale · (layer functionals F applied to x)`` on the target grid, the
    stored targets split over :func:`bim.workers.product_threads` threads."""
    T = F.shape[0]
    if np.iscomplexobj(F):  # real arithmetic on the real view (tk.sym6_grid_c)
        kernel, F = tk.sym6_grid_c, F.view(np.float64)
    else:
        kernel = tk.sym6_grid
    nthreads = wk.product_threads(P.degree, fp.nphi)
    if nthreads == 1:
        kernel(F, x, fp.par, fp.nlat, fp.nphi, fp.sym, scale, out, accumulate, 0, T)
        return
    cuts = np.linspace(0, T, nthreads + 1).astype(int)
    list(wk._product_pool(nthreads).map(
        lambda t0, t1: kernel(F, x, fp.par, fp.nlat, fp.nphi, fp.sym, scale, out, accumulate,
                              t0, t1), cuts[:-1], cuts[1:]))


def apply_fused(fp, P, x, free):
    """The saddle-point product ``A x`` of :func:`bim.saddle._full_ops` (x (4·ncoef,), of
    the shape's kind) by the fused kernels."""
    p, lam = P.degree, P.lam
    ncoef = (p + 1) ** 2
    nv = 3 * ncoef
    v = x[:nv].reshape(3, ncoef).copy()
    z = np.ascontiguousarray(x[nv:])
    v[1:, 0] = 0.0
    cart = tk.csr_matvec(fp.indptr, fp.indices, fp.data, v.reshape(-1))
    dens = tk.tension_density(z, fp.tabs_z, fp.Et_z, fp.H, fp.N, fp.u, fp.e_t, fp.e_p, fp.w,
                              fp.tabT_d, fp.E_d).reshape(-1)
    vals = np.empty((fp.nlat, fp.nphi, 3), dtype=dens.dtype)
    _layer(fp, P, fp.S, dens, 2.0, vals, False)
    if lam != 1.0:
        s = 2.0 * (1.0 - lam)
        _layer(fp, P, fp.D, cart, s, vals, True)
        tk.add_local(cart, s, fp.tab_cs, fp.Et_cs, fp.local, vals)
    rv = (1.0 + lam) * v - tk.vsh_analysis(vals, fp.points, fp.te, fp.tp, fp.tw, fp.tabT_v,
                                           fp.E_v, fp.inv_sqrtL)
    if lam != 1.0:
        rv = rv + (1.0 - lam) * P.c_N * np.sum(P.phi_N * v)
    rv[1:, 0] = x[ncoef], x[2 * ncoef]
    rz = tk.constraint(cart, fp.tabs_c, fp.Et_c, fp.a_t, fp.a_p, fp.w, fp.tabT_z, fp.E_z)
    if not free:
        rz[0] = z[0]
    return np.concatenate([rv.reshape(-1), rz])
