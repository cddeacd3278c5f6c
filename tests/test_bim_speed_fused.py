"""The fused few-column transforms of the GMRES products against the separate transforms
they replace (bim.quadrature.synth_grad, the fused paths of vsh_synth and vsh_proj), the
saddle-point product with one VSH analysis for both layers against its pieces, the
cached thread decision, the kernels' complex square roots against numpy's, the double
layer's grid values from the Cartesian coefficients, the assembly's fused geometry
synthesis in reused buffers, the sparse VSH-to-Cartesian map against the transforms, and
GMRES with Givens rotations against the least-squares GMRES it replaced."""

import numpy as np
import pytest

import bim
from bim import constraint as cn
from bim import fields as fl
from bim import operators as op
from bim import quadrature as qd
from bim import saddle as sd
from bim import workers as wk
from bim.krylov import gmres
from bim.sh import degree_order

# the same sums in another order (the φ derivative on the Fourier amplitudes, stacked
# tables): measured <= 8.5e-16 relative to the largest value
FUSED_TOL = 1e-14
# the saddle-point product against its separate pieces (one VSH analysis of the summed
# layer values instead of two): measured <= 1.2e-16 relative to the largest value
PRODUCT_TOL = 1e-13


def _rel(x, y):
    return np.abs(x - y).max() / np.abs(y).max()


@pytest.mark.parametrize("p,nlat,nphi", [(6, 7, 14), (16, 17, 34), (17, 33, 66),
                                         (16, 18, 36), (32, 33, 66)])
@pytest.mark.parametrize("B", [1, 2, 4])
def test_fused_transforms_match_separate(p, nlat, nphi, B, monkeypatch):
    g = qd.sphere_grid(p, nlat, nphi)
    rng = np.random.default_rng(p + B)
    vr, vp, vf = rng.standard_normal((3, (p + 1) ** 2, B))
    vp[0] = vf[0] = 0.0
    G = rng.standard_normal((nlat, nphi, 3, B))
    got_s, got_p = qd.vsh_synth(g, vr, vp, vf), qd.vsh_proj(g, G)
    monkeypatch.setattr(qd, "FUSED_COLUMNS", 0)  # the separate transforms
    assert _rel(got_s, qd.vsh_synth(g, vr, vp, vf)) < FUSED_TOL
    assert _rel(got_p, qd.vsh_proj(g, G)) < FUSED_TOL
    partner, m_of = qd.partner_index(p)
    f, dt, dp = qd.synth_grad(g, vr)
    assert _rel(f, qd.synth(g, g.P, vr)) < FUSED_TOL
    assert _rel(dt, qd.synth(g, g.dP, vr)) < FUSED_TOL
    assert _rel(dp, qd.synth(g, g.Ps, m_of[:, None] * vr[partner])) < FUSED_TOL
    none, dt2, dp2 = qd.synth_grad(g, vr, value=False)
    assert none is None and _rel(dt2, dt) < FUSED_TOL and _rel(dp2, dp) < FUSED_TOL


@pytest.mark.parametrize("lam", [0.0, 1.0, 4.0])
@pytest.mark.parametrize("cplx", [False, True])
def test_saddle_product_matches_pieces(lam, cplx):
    p = 7
    rng = np.random.default_rng(3)
    l_of = degree_order(p)[0]
    a = 0.05 * rng.standard_normal((p + 1) ** 2) / (1.0 + l_of) ** 2
    surf = bim.Surface(a * np.exp(0.3j) if cplx else a, p)
    P = bim.prepare(surf, lam, method="gmres", lam1_shortcut=False)
    ncoef = (p + 1) ** 2
    A, _ = sd._full_ops(P, True)
    x = rng.standard_normal(4 * ncoef)
    got = A(x)
    v, z = x[:3 * ncoef].reshape(3, ncoef).copy(), x[3 * ncoef:]
    v[1:, 0] = 0.0
    rv = (1.0 + lam) * v - 2.0 * sd._single(P, cn._tforce(P, z))
    if lam != 1.0:
        rv = rv - 2.0 * (1.0 - lam) * P.ops.double(v.reshape(-1))
        rv = rv + (1.0 - lam) * P.c_N * np.sum(P.phi_N * v)
    rv[1:, 0] = x[ncoef], x[2 * ncoef]
    want = np.concatenate([rv.reshape(-1), cn._constraint(P, v)])
    assert _rel(got, want) < PRODUCT_TOL


def test_auto_threads_cached(monkeypatch):
    monkeypatch.setattr(wk, "_AUTO_THREADS", [])
    n = wk.auto_threads()
    calls = []
    monkeypatch.setattr(wk, "_own_load", lambda: calls.append(1) or 1.0)
    assert wk.auto_threads() == n and not calls  # within AUTO_THREADS_TTL: not asked again
    monkeypatch.setattr(wk, "AUTO_THREADS_TTL", 0.0)
    wk.auto_threads()
    assert calls


def test_kernel_complex_sqrt_matches_numpy():
    """The kernels' complex sqrt and 1/sqrt (bim._kernels._sqrt, _rsqrt) against numpy's
    principal branch, over both half-planes and imaginary parts down to a complex step's."""
    from numba import njit

    from bim._kernels import _rsqrt, _sqrt

    @njit
    def both(z):
        a = np.empty_like(z)
        b = np.empty_like(z)
        for i in range(z.size):
            a[i] = _sqrt(z[i])
            b[i] = _rsqrt(z[i])
        return a, b

    rng = np.random.default_rng(1)
    re = rng.uniform(-3.0, 3.0, 400)
    im = rng.uniform(-3.0, 3.0, 400) * 10.0 ** rng.integers(-22, 1, 400)
    z = re + 1j * im
    s, r = both(z)
    assert np.abs(s - np.sqrt(z)).max() / np.abs(np.sqrt(z)).max() < 1e-15
    assert np.all(np.abs(s - np.sqrt(z)) <= 4e-16 * np.abs(np.sqrt(z)))
    assert np.all(np.abs(r - 1.0 / np.sqrt(z)) <= 8e-16 * np.abs(1.0 / np.sqrt(z)))
    assert np.all(np.abs(s.imag - np.sqrt(z).imag) <= 4e-16 * np.abs(np.sqrt(z).imag))


def _gmres_lstsq(apply_A, apply_M, b, tol, maxiter):
    """The GMRES before the Givens rotations: the least-squares problem solved anew each
    iteration (numpy's lstsq); the reference of bim.krylov.gmres."""
    beta = np.linalg.norm(b)
    dtype = np.result_type(b, complex) if np.iscomplexobj(b) else float
    V = np.zeros((maxiter + 1, b.size), dtype=dtype)
    H = np.zeros((maxiter + 1, maxiter), dtype=dtype)
    V[0] = b / beta
    hist = []
    for k in range(maxiter):
        w = apply_A(apply_M(V[k]))
        for _ in range(2):
            h = V[: k + 1].conj() @ w
            w = w - h @ V[: k + 1]
            H[: k + 1, k] += h
        H[k + 1, k] = np.linalg.norm(w)
        if H[k + 1, k] != 0:
            V[k + 1] = w / H[k + 1, k]
        e1 = np.zeros(k + 2, dtype=dtype)
        e1[0] = beta
        y = np.linalg.lstsq(H[: k + 2, : k + 1], e1, rcond=None)[0]
        hist.append(float(np.linalg.norm(e1 - H[: k + 2, : k + 1] @ y) / beta))
        if hist[-1] < tol or H[k + 1, k] == 0:
            break
    return apply_M(y @ V[: k + 1]), hist


@pytest.mark.parametrize("cplx", [False, True])
def test_givens_gmres_matches_lstsq(cplx):
    rng = np.random.default_rng(5)
    n = 60
    A = np.eye(n) + 0.15 * rng.standard_normal((n, n)) / np.sqrt(n)
    if cplx:
        A = A + 0.1j * rng.standard_normal((n, n)) / np.sqrt(n)
    D = np.diag(rng.uniform(0.5, 2.0, n))
    b = rng.standard_normal(n) + (1j * rng.standard_normal(n) if cplx else 0.0)
    x, hist, Ax = gmres(lambda y: A @ y, lambda y: D @ y, b, 1e-13, 80)
    x0, hist0 = _gmres_lstsq(lambda y: A @ y, lambda y: D @ y, b, 1e-13, 80)
    assert len(hist) == len(hist0)
    assert np.allclose(hist, hist0, rtol=1e-6, atol=1e-15)
    assert _rel(x, x0) < 1e-13
    assert _rel(Ax, A @ x) < 1e-13
    # a happy breakdown: the identity is solved in one step
    x, hist, _ = gmres(lambda y: y, lambda y: y, b, 1e-13, 10)
    assert len(hist) == 1 and _rel(x, b) < 1e-15


@pytest.mark.parametrize("p", [6, 16])
def test_grid_values_from_cartesian(p):
    """v on the layer grid from its exact degree-(p + 1) Cartesian coefficients equals its
    VSH synthesis (rounding of the coefficient sums: measured <= 6.5e-15 at p = 16)."""
    ops = op.assemble_layers(np.zeros((p + 1) ** 2), p)
    V = np.random.default_rng(0).standard_normal((3 * (p + 1) ** 2, 2)) * (1 + 0.5j)
    V.reshape(3, -1, 2)[1:, 0] = 0.0
    got = ops.grid_values_of_cartesian(ops.velocity_cartesian(V))
    assert _rel(got, fl._vsh_synth(ops.grid, V.reshape(3, -1, 2))) < 1e-13


def test_synth_grad_in_reused_buffers():
    """synth_grad in a worker's reusable buffers (the assembly's geometry) equals the fresh
    one, also after a call with another column count (no stale padding), and the assembly
    with it equals the separate syntheses to rounding."""
    g = qd.sphere_grid(16, 18, 36)
    rng = np.random.default_rng(9)
    ws = {}
    for B in (34, 3, 34):
        a = rng.standard_normal((17 ** 2, B))
        got = [x.copy() for x in qd.synth_grad(g, a, ws=ws)]
        for x, y in zip(got, qd.synth_grad(g, a), strict=True):
            assert np.array_equal(x, y)
    f = 0.05 * rng.standard_normal(17 ** 2) / (1.0 + degree_order(16)[0]) ** 2
    fused = op.assemble_layers(f, 16)
    op.ASSEMBLY_FUSED_GEOMETRY = False
    try:
        sep = op.assemble_layers(f, 16)
    finally:
        op.ASSEMBLY_FUSED_GEOMETRY = True
    assert _rel(fused.S_fun, sep.S_fun) < FUSED_TOL
    assert _rel(fused.D_fun, sep.D_fun) < FUSED_TOL
    # local = −Σ K N J W − I/2 is the small remainder of terms of size 1/2: compared on
    # that scale (measured 2.2e-16; the solves then agree to 1e-15)
    half = 0.5 * np.eye(3)
    assert _rel(fused.local + half, sep.local + half) < FUSED_TOL


@pytest.mark.parametrize("p", [1, 2, 3, 6, 11, 16])
def test_sparse_velocity_cartesian(p):
    """The sparse VSH-to-Cartesian map (54 probe columns through the transforms) equals
    the transforms applied to the identity, entry by entry (measured <= 4.1e-15 of the
    largest entry at p = 16), with the same pattern, and applies to complex columns."""
    n = 3 * (p + 1) ** 2
    S = op._velocity_cartesian_matrix(p)
    M = op.LayerOperators._velocity_cartesian_transforms(p, np.eye(n))
    M[:, [(p + 1) ** 2, 2 * (p + 1) ** 2]] = 0.0  # the l = 0 Ψ and Φ entries: not unknowns
    assert np.abs(S.toarray() - M).max() < 1e-14 * np.abs(M).max()
    assert np.array_equal(S.toarray() != 0, np.abs(M) > op.SPARSE_DROP * np.abs(M).max())
    V = np.random.default_rng(p).standard_normal((n, 2)) * (1 + 0.3j)
    V.reshape(3, -1, 2)[1:, 0] = 0.0
    want = op.LayerOperators._velocity_cartesian_transforms(p, V)
    assert _rel(op.LayerOperators.velocity_cartesian_of(p, V), want) < 1e-14
