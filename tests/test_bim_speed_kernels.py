"""The issue-12 fast paths of the GMRES products and the assembly give the reference
operations' numbers: the stored functionals (rotated at assembly to act on the unrotated
input) and their one-pass product (bim._kernels.sym6_apply) against the input rotated per
longitude, the folded DFT and the fused Wigner step of the adjoint transforms against the
plain ones, the solver's tension force and constraint against bim.force and
bim.surface, and the residual GMRES reports against a fresh product."""

import numpy as np
import pytest
from _shapes import speed_shape

import bim
from bim import constraint as cn
from bim import fields as fl
from bim import operators as op
from bim import quadrature as qd
from bim import saddle as sd
from bim.force import tension_force
from bim.krylov import gmres
from bim.sh import SHGrid
from bim.solver import GMRES_TOL

# one product or transform against the same one in another summation order (rounding of
# sums of a few thousand terms): measured <= 3.2e-15
KERNEL_TOL = 1e-13
# entries of the real Wigner matrices about y between cos and sin parts (exactly zero):
# rounding of their construction, measured <= 9.8e-15 up to l = 65
WIGNER_OFF_BLOCK_TOL = 3e-14
# the solver's constraint and tension force against the surface's analysis-then-gradient
# on the finer geometry grid (the same band-limited fields, other transforms): measured
# <= 8.4e-15 relative (max over the grid, relative to the largest value)
PATH_TOL = 1e-13
# GMRES's A x from its own products against a fresh apply_A(x), relative to |b|: the
# rounding of the linear combination, measured 4.2e-16
RESIDUAL_TOL = 1e-13


def _shape(p, seed, odd=True, cplx=False):
    return speed_shape(p, seed, odd, cplx)


def _rel(x, y):
    return np.abs(x - y).max() / np.abs(y).max()


@pytest.mark.parametrize("odd,cplx", [(True, False), (False, False), (True, True),
                                      (False, True)])
def test_products_match_rotated_input(odd, cplx):
    """The stored functionals act on the unrotated input: the products equal the nine
    component products of the expanded functionals, and ``F'_k a = F_k Rz(φ_k) a`` with
    ``F_k`` recovered from ``F'_k`` by the inverse (transposed) per-pair rotation, for a
    symmetric and a general, real and complex shape."""
    p = 6
    ops = op.assemble_layers(_shape(p, 1, odd, cplx), p)
    assert ops.sym == (not odd)
    rng = np.random.default_rng(2)
    ncd = (p + 2) ** 2
    dens = rng.standard_normal((3 * ncd, 2))
    got = ops.single_values(dens)
    S, _ = ops.full_functionals()  # (nphi, nlat, 6, ncd), on the unrotated input
    a = dens.reshape(3, ncd, 2)
    want = np.empty_like(got)
    for k in range(ops.grid.nphi):
        g9 = S[k][:, op._SYM9].reshape(ops.grid.nlat, 3, 3, ncd)
        want[:, k] = np.einsum("jicn,cnb->jib", g9, a)
    assert _rel(got, want) < KERNEL_TOL
    # rotating back gives functionals that act on the rotated input (the stored form of the
    # code before): F_k[n] = F'_k[n] c_k[n] + F'_k[partner(n)] s_k[n]
    partner, _ = qd.partner_index(p + 1)
    rot = ops._rotated(a[:, :, :1]).reshape(ops.grid.nphi, 3, ncd)
    for k in (0, 3):
        Fk = S[k] * ops.rot_c[k] + S[k][..., partner] * ops.rot_s[k]
        g9 = Fk[:, op._SYM9].reshape(ops.grid.nlat, 3, 3, ncd)
        assert _rel(np.einsum("jicn,cn->ji", g9, rot[k]), want[:, k, :, 0]) < KERNEL_TOL


def test_sym6_kernel_matches_einsum():
    """:func:`bim._kernels.sym6_apply` against the nine component products."""
    from bim._kernels import sym6_apply

    rng = np.random.default_rng(3)
    T, K = 7, 30
    for dt in (float, complex):
        F = rng.standard_normal((T, 6, K)).astype(dt)
        X = rng.standard_normal((2, 3, 2, K)).astype(dt)
        if dt is complex:
            F = F + 1j * rng.standard_normal(F.shape)
        out = np.zeros((T, 2, 3, 2), dtype=dt)
        sym6_apply(F, X, 0, T, out, False)
        sym6_apply(F, X, 0, T, out, True)  # accumulated a second time
        sym = op._SYM9.reshape(3, 3)
        want = sum(np.einsum("tn,rbn->trb", F[:, sym[i, c]], X[:, c])[:, :, None]
                   * np.eye(3)[i][None, None, :, None] for i in range(3) for c in range(3))
        assert _rel(out, 2 * want) < KERNEL_TOL


@pytest.mark.parametrize("p", [5, 12])
def test_folded_and_fused_adjoint_transforms(p):
    """The DFT of input folded over half a turn and the Wigner step fused into the
    Legendre step equal proj_layers_t + apply_wigner of the unfolded input."""
    rg, _ = qd.rotated_grid(p + 1, p + 1)
    rng = np.random.default_rng(4)
    out = rng.standard_normal((rg.nphi, rg.nlat, 24))
    h = rg.nphi // 2
    folded = np.concatenate([out[:h] + out[h:], out[:h] - out[h:]])
    blocks = [b[0] for b in qd.wigner_y(p + 1, np.array([0.9]))]
    ref = qd.proj_layers_t(rg, out, 24, 0)[0]
    assert _rel(qd.proj_layers_t(rg, folded, 24, 0, folded=True)[0], ref) < KERNEL_TOL
    want = qd.apply_wigner(blocks, ref, transpose=False)
    assert _rel(qd.proj_wigner_t(rg, out, blocks), want) < KERNEL_TOL
    assert _rel(qd.proj_wigner_t(rg, folded, blocks, {}, folded=True), want) < KERNEL_TOL


@pytest.mark.parametrize("cplx", [False, True])
def test_solver_tension_force_and_constraint(cplx):
    """The solver's tension force and constraint (degree-p and p + 1 transforms on the
    geometry nodes) equal bim.force.tension_force and J div_Σ of bim.surface (analysis on
    the geometry grid's full band limit)."""
    p = 7
    surf = bim.Surface(_shape(p, 5, True, cplx), p)
    P = bim.prepare(surf, 3.0, method="gmres")
    rng = np.random.default_rng(6)
    ncoef = (p + 1) ** 2
    z = rng.standard_normal(ncoef)
    zc = z.copy()
    zc[0] = 0.0
    want = tension_force(P.sg, P.sg.grid.synthesis(zc), tension_mean=z[0] * cn._Y00)
    assert _rel(cn._tforce(P, z), want) < PATH_TOL
    v = rng.standard_normal((3, ncoef))
    v[1:, 0] = 0.0
    vg = fl.vsh_synthesis(P.grid, v)
    want = P.sg.grid.analysis(P.sg.J * P.sg.surface_divergence(vg))
    assert _rel(cn._constraint(P, v), want) < PATH_TOL


def test_gmres_residual_from_its_products():
    """The A x that GMRES returns equals a fresh product of the solution."""
    p = 8
    surf = bim.Surface(_shape(p, 7), p)
    P = bim.prepare(surf, 4.0, method="gmres")
    v_rhs, z_fixed = sd._right_hand_side(P, bim.SHEAR, 1.0, None, float, True)
    A, M, b, _ = sd._system(P, True, v_rhs, z_fixed, float)
    x, hist, Ax = gmres(A, M, b, GMRES_TOL, 100)
    assert hist[-1] < GMRES_TOL
    assert np.abs(Ax - A(x)).max() < RESIDUAL_TOL * np.linalg.norm(b)


@pytest.mark.parametrize("odd", [False, True])
def test_assembly_geometry_per_block(odd, monkeypatch):
    """From GEOMETRY_BLOCKS_MIN_DEGREE the shape is synthesised on the rotated grids per
    block of targets (the kernel's buffer), not per target latitude: the same functionals
    (forced here at p = 10, with a buffer of 7 targets so that each latitude of 22 takes
    several blocks, the last one short)."""
    p = 10
    a = speed_shape(p, 6, odd=odd)
    monkeypatch.setattr(op, "ASSEMBLY_CHUNK_BYTES", 7 * 12 * 8 * 12 * 24 + 1)
    ref = op.assemble_layers(a, p)
    monkeypatch.setattr(op, "GEOMETRY_BLOCKS_MIN_DEGREE", 0)
    got = op.assemble_layers(a, p)
    for x, y in ((got.S_fun, ref.S_fun), (got.D_fun, ref.D_fun), (got.local, ref.local)):
        assert _rel(x, y) < KERNEL_TOL


def test_wigner_about_y_keeps_cos_and_sin_apart():
    """A rotation about y commutes with the reflection y -> −y (cos mφ even, sin mφ odd):
    the real Wigner matrices are block diagonal. The products that build them leave
    rounding in the off blocks (measured <= 9.8e-15 up to l = 65), which wigner_y sets to
    zero; the rotations stay orthogonal, Y_l(Ry(θ)u) = D_l Y_l(u) holds at random points,
    and the two blocks of split_wigner rebuild the rotation."""
    angles = np.array([0.3, 1.2, 2.9])
    blocks = qd.wigner_y(65, angles)
    for l, D in enumerate(blocks):
        w, A, C = qd._wigner_factors(l)
        raw = np.real(A[None] * np.exp(1j * angles[:, None, None] * w[None, None, :]) @ C)
        if l:
            assert np.abs(raw[:, :l, l:]).max() < WIGNER_OFF_BLOCK_TOL
            assert np.abs(raw[:, l:, :l]).max() < WIGNER_OFF_BLOCK_TOL
            assert not D[:, :l, l:].any() and not D[:, l:, :l].any()
        assert np.abs(np.einsum("aij,akj->aik", D, D) - np.eye(2 * l + 1)).max() < KERNEL_TOL
    grid = SHGrid(12)
    u = np.random.default_rng(3).standard_normal((7, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    c, s = np.cos(1.2), np.sin(1.2)
    Ry = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    Yu, Yr = grid.basis(u), grid.basis(u @ Ry.T)  # (7, ncoef)
    for l in range(13):
        k = slice(l * l, (l + 1) * (l + 1))
        assert np.abs(Yr[:, k] - Yu[:, k] @ blocks[l][1].T).max() < KERNEL_TOL
    j = 1
    split = qd.split_wigner([b[j] for b in blocks[:13]])
    a = np.random.default_rng(8).standard_normal((13 ** 2, 5))
    want = qd.apply_wigner([b[j] for b in blocks[:13]], a, transpose=False)
    # apply_wigner acts on coefficients in the order m = −l..l; the sin block's columns
    # are |m| = 1..l, i.e. the reversed sin coefficients
    got = np.empty_like(a)
    for l, (Dss, Dcc) in enumerate(split):
        k = l * l
        got[k:k + l] = Dss @ a[k:k + l][::-1]
        got[k + l:k + 2 * l + 1] = Dcc @ a[k + l:k + 2 * l + 1]
    assert _rel(got, want) < KERNEL_TOL
