"""Rotated-grid machinery for the Graham–Sloan singular quadrature on the unit sphere.

Conventions (shared with :mod:`bim.sh`): real orthonormal spherical harmonics without the
Condon–Shortley phase, coefficient index ``k = l*l + l + m``; Gauss–Legendre latitudes
(θ increasing) times ``nphi`` uniform longitudes ``φ_j = 2πj/nphi``. Internally the
transforms here keep the *batch axis last*: grid arrays are ``(nlat, nphi, B)`` and
coefficient arrays ``(ncoef, B)``; all arrays are real (complex data is split into real and
imaginary batch columns by the callers, the transforms being real-linear).

Vector spherical harmonics (VSH), orthonormal on the unit sphere, ``L = l(l+1)``:

* radial   ``Y_lm x``            (l >= 0)
* gradient ``Ψ_lm = ∇_S Y_lm / √L``     (l >= 1)
* curl     ``Φ_lm = x × ∇_S Y_lm / √L`` (l >= 1)

A VSH coefficient array is ``(3, ncoef, ...)`` in the order (radial, Ψ, Φ); the l = 0 entries
of Ψ and Φ are zero.

Rotations. ``Ry(θ)`` is the rotation by θ about the y axis with ``Ry(θ) e_z =
(sinθ, 0, cosθ)``; ``Rz(α)`` the rotation about z. For a target at ``(θ_t, φ_t)`` the
rotation ``Q = Rz(φ_t) Ry(θ_t)`` maps the north pole to the target, and a field with
coefficients ``a`` satisfies ``f(Q ŷ) = Σ c_k Y_k(ŷ)`` with ``c = D(θ_t)ᵀ Rz(φ_t) a``, where
``Y_l(Ry(θ) u) = D_l(θ) Y_l(u)`` defines the real Wigner matrices returned by
:func:`wigner_y` and :func:`rotate_z` applies ``Rz``.

Singular weights. On the degree-q rotated grid, ``∫ g(y)/|y − e_z| d²y = Σ_q W_q g_q``
exactly for g of degree ≤ q, with ``W = w_θ w_φ Σ_{n=0}^{q} P_n(cosθ)`` (because
``1/|y − e_z| = Σ_n P_n(cosθ)`` and higher degrees are orthogonal to g). The layer
integrals are written ``∫ [kernel·density·J |y − e_z|] / |y − e_z|``; :func:`rotated_grid`
returns the weights with the factor ``|y − e_z| = 2 sin(θ/2)`` already folded in.
"""

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .sh import _dtheta_table, degree_order, gauss_legendre, legendre_table

__all__ = ["SphereGrid", "sphere_grid", "rotated_grid", "wigner_y", "grid_wigner",
           "apply_wigner", "rotate_z", "synth", "synth_grad", "proj", "proj_layers_t",
           "vsh_synth", "vsh_proj", "partner_index"]


@dataclass(frozen=True)
class SphereGrid:
    """Gauss–Legendre × uniform grid with degree-p transform tables (batch-last layout).

    Attributes
    ----------
    p : band limit of the coefficient side; nlat, nphi : grid size (degree q = nlat − 1)
    cost, sint, theta, wlat : latitude nodes and Gauss weights (in cosθ)
    phi : longitudes; points, e_theta, e_phi : (nlat, nphi, 3) unit vectors and frame
    weights : (nlat, nphi) product weights (sum 4π)
    P, dP, Ps : (p+1, nlat, p+1) tables ``P[m, i, l] = N_lm P_l^m``, its θ-derivative and
        ``P/sinθ``; PT, dPT, PsT their (m, l, i) transposes
    """

    p: int
    nlat: int
    nphi: int
    cost: np.ndarray
    sint: np.ndarray
    theta: np.ndarray
    wlat: np.ndarray
    phi: np.ndarray
    points: np.ndarray
    e_theta: np.ndarray
    e_phi: np.ndarray
    weights: np.ndarray
    P: np.ndarray
    dP: np.ndarray
    Ps: np.ndarray
    PT: np.ndarray
    dPT: np.ndarray
    PsT: np.ndarray


@lru_cache(maxsize=16)
def sphere_grid(p, nlat=None, nphi=None):
    """The (cached) :class:`SphereGrid` with band limit p on an ``nlat × nphi`` grid.

    Defaults ``nlat = p+1``, ``nphi = 2p+2`` are the nodes of ``bim.sh.SHGrid(p)``.
    """
    nlat = p + 1 if nlat is None else int(nlat)
    nphi = 2 * p + 2 if nphi is None else int(nphi)
    if nlat < p + 1 or nphi < 2 * p + 1:
        raise ValueError(f"grid {nlat}x{nphi} too coarse for degree {p}")
    cost, wlat = gauss_legendre(nlat)
    sint = np.sqrt((1.0 - cost) * (1.0 + cost))
    phi = 2.0 * np.pi * np.arange(nphi) / nphi
    cp, sp = np.cos(phi)[None, :], np.sin(phi)[None, :]
    st, ct = sint[:, None], cost[:, None]
    one = np.ones((nlat, nphi))
    points = np.stack([st * cp, st * sp, ct * one], axis=-1)
    e_theta = np.stack([ct * cp, ct * sp, -st * one], axis=-1)
    e_phi = np.stack([-sp * one, cp * one, 0.0 * one], axis=-1)
    weights = wlat[:, None] * np.full(nphi, 2.0 * np.pi / nphi)[None, :]
    P = legendre_table(p, cost, sint)
    dP = _dtheta_table(P)
    Ps = P / sint[None, :, None]

    def tr(a):
        return np.ascontiguousarray(np.transpose(a, (0, 2, 1)))

    return SphereGrid(*_frozen(p, nlat, nphi, cost, sint, np.arccos(cost), wlat, phi, points,
                               e_theta, e_phi, weights, P, dP, Ps, tr(P), tr(dP), tr(Ps)))


def _frozen(*items):
    """The arguments, with every ndarray made read-only (the cached tables are shared)."""
    for a in items:
        if isinstance(a, np.ndarray):
            a.setflags(write=False)
    return items


def _freeze(fn):
    """lru_cache'd ``fn`` whose returned arrays (also inside tuples and lists) are read-only."""

    def walk(x):
        if isinstance(x, np.ndarray):
            x.setflags(write=False)
        elif isinstance(x, (tuple, list)):
            for y in x:
                walk(y)
        return x

    def wrapper(*args):
        return walk(fn(*args))

    wrapper.__wrapped__ = fn
    wrapper.__doc__ = fn.__doc__
    wrapper.__name__ = fn.__name__
    return wrapper


@lru_cache(maxsize=16)
@_freeze
def _index(p):
    """Padded (m, l) layout: cos/sin coefficient indices, validity masks and √2 scale."""
    mm, ll = np.meshgrid(np.arange(p + 1), np.arange(p + 1), indexing="ij")
    vcos = ll >= mm
    vsin = vcos & (mm >= 1)
    kcos = np.where(vcos, ll * ll + ll + mm, 0)
    ksin = np.where(vsin, ll * ll + ll - mm, 0)
    scale = np.where(mm == 0, 1.0, np.sqrt(2.0))
    return kcos, ksin, vcos, vsin, scale


@lru_cache(maxsize=16)
@_freeze
def partner_index(p):
    """Index of ``(l, −m)`` for every coefficient index ``(l, m)``, and the orders m."""
    l_of, m_of = degree_order(p)
    return l_of * l_of + l_of - m_of, m_of.astype(float)


@lru_cache(maxsize=32)
@_freeze
def _dft(p, nphi):
    """Real DFT matrices: forward (2(p+1), nphi) rows ``s_m cos mφ_k`` then ``s_m sin mφ_k``
    (``s_0 = 1``, ``s_m = √2``), and its transpose for the synthesis.

    Small dense matrix products are used instead of FFTs: for the sizes here (nphi ≤ ~130,
    many columns) they are faster than strided FFTs along a middle axis.
    """
    m = np.arange(p + 1)[:, None]
    ph = 2.0 * np.pi * np.arange(nphi)[None, :] / nphi
    sc = np.where(m == 0, 1.0, np.sqrt(2.0))
    E = np.concatenate([sc * np.cos(m * ph), sc * np.sin(m * ph)], axis=0)
    return E, np.ascontiguousarray(E.T)


@lru_cache(maxsize=32)
@_freeze
def _dft_folded(p, nphi):
    """The forward DFT of :func:`_dft` on input folded over half a turn (even nphi; rows
    ``j < nphi/2``: ``g_j + g_{j + nphi/2}``, the others the differences): rows of even m
    act on the sums, those of odd m on the differences (``cos m(φ + π) = (−1)^m cos mφ``,
    the same for sin). Returns ``(Ee, Eo, pos)``: Ee (ne, nphi/2), Eo (no, nphi/2) and
    pos (2(p+1),) the row of each forward-DFT row in ``concat(Ee @ sums, Eo @ diffs)``."""
    E = _dft(p, nphi)[0]
    h = nphi // 2
    m = np.concatenate([np.arange(p + 1), np.arange(p + 1)])
    ev = np.flatnonzero(m % 2 == 0)
    od = np.flatnonzero(m % 2 == 1)
    pos = np.empty(2 * (p + 1), dtype=int)
    pos[ev] = np.arange(ev.size)
    pos[od] = ev.size + np.arange(od.size)
    return np.ascontiguousarray(E[ev, :h]), np.ascontiguousarray(E[od, :h]), pos


def _forward_dft(grid, out, folded, ws=None):
    """Forward DFT rows (2(p+1), nlat·B) of ``out`` (nphi, nlat, B) (``folded``: as
    :func:`_dft_folded` takes it): an array and the row of each DFT row in it."""
    p = grid.p
    X = out.reshape(grid.nphi, -1)
    if not folded:
        E = _dft(p, grid.nphi)[0]
        F = _workspace(ws, "dft", (2 * (p + 1), X.shape[1]))
        np.matmul(E, X, out=F)
        return F, np.arange(2 * (p + 1))
    Ee, Eo, pos = _dft_folded(p, grid.nphi)
    h = grid.nphi // 2
    F = _workspace(ws, "dft", (2 * (p + 1), X.shape[1]))
    np.matmul(Ee, X[:h], out=F[:Ee.shape[0]])
    np.matmul(Eo, X[h:], out=F[Ee.shape[0]:])
    return F, pos


@lru_cache(maxsize=16)
@_freeze
def _gather(p):
    """Flattened (m, l) positions of the coefficient indices: cos part and sin part."""
    kcos, ksin, vcos, vsin, _ = _index(p)
    flat = np.arange((p + 1) ** 2).reshape(p + 1, p + 1)
    return flat[vcos], kcos[vcos], flat[vsin], ksin[vsin]


#: largest number of columns for which the transforms below take each of their two steps
#: as one (batched) matrix product: the Legendre step over all (m, l), the zero rows l < m
#: included, and the Fourier step over all latitudes at once. For few columns (the GMRES
#: products, the geometry of one shape) this halves the per-call cost (p = 6..32, 3-56
#: columns: 2x faster); for many columns the loops below, which skip the zero rows and
#: stay in cache, are faster. Same numbers to rounding (tests/test_bim_speed_steps.py).
FEW_COLUMNS = 64


def synth(grid, table, a, few=None):
    """Sum ``Σ_k a_k T_k(θ) trig_k(φ)`` on the grid, T one of grid.P/dP/Ps.

    ``a`` is (ncoef, B) real; returns (nlat, nphi, B). ``few``: take the one-product steps
    (True) or the loops (False); default ``B <=`` :data:`FEW_COLUMNS` (a caller that
    batches blocks of columns passes the choice of one block, so that the batch gives the
    same numbers as the blocks one by one).
    """
    p = grid.p
    rc, kc, rs, ks = _gather(p)
    B = a.shape[1]
    both = np.zeros(((p + 1) * (p + 1), 2 * B))
    both[rc, :B] = a[kc]
    both[rs, B:] = a[ks]
    both = both.reshape(p + 1, p + 1, 2 * B)
    if (B <= FEW_COLUMNS) if few is None else few:  # the tables vanish for l < m: one
        # product over all (m, l)
        res = np.matmul(table, both)  # (m, nlat, 2B)
        four = np.concatenate([res[:, :, :B], res[:, :, B:]], axis=0).reshape(2 * (p + 1), -1)
        out = (_dft(p, grid.nphi)[1] @ four).reshape(grid.nphi, grid.nlat, B)
        return np.ascontiguousarray(np.swapaxes(out, 0, 1))
    res = np.empty((p + 1, grid.nlat, 2 * B))
    for m in range(p + 1):  # coefficients with l < m are zero
        np.matmul(table[m, :, m:], both[m, m:], out=res[m])
    four = np.empty((grid.nlat, 2 * (p + 1), B))
    four[:, : p + 1] = np.transpose(res[:, :, :B], (1, 0, 2))
    four[:, p + 1:] = np.transpose(res[:, :, B:], (1, 0, 2))
    Et = _dft(p, grid.nphi)[1]
    out = np.empty((grid.nlat, grid.nphi, B))
    for i in range(grid.nlat):  # explicit loop: matmul broadcasting a 2-D operand is slow
        np.matmul(Et, four[i], out=out[i])
    return out


#: largest number of columns for which :func:`vsh_synth`, :func:`vsh_proj` and
#: :func:`synth_grad` take the fused path: one Legendre product with the stacked P, dP and
#: P/sinθ tables for all columns and one DFT for all outputs, the φ derivative taken on the
#: Fourier amplitudes (d/dφ of ``A cos mφ + B sin mφ`` is ``mB cos mφ − mA sin mφ``). The
#: GMRES products (one or two columns) are dominated by the calls of the separate
#: transforms; the batches of the dense matrices keep the separate ones.
FUSED_COLUMNS = 4


@lru_cache(maxsize=32)
@_freeze
def _stacked_synthesis(p, nlat, nphi, value):
    """``[P;] dP; Ps`` of ``sphere_grid(p, nlat, nphi)`` stacked along the latitude axis:
    (p+1, k·nlat, p+1), k = 3 or 2 (cached on its own: :func:`_stacked_analysis` is used by
    other callers)."""
    g = sphere_grid(p, nlat, nphi)
    return np.ascontiguousarray(np.concatenate(([g.P] if value else []) + [g.dP, g.Ps], axis=1))


@lru_cache(maxsize=32)
@_freeze
def _stacked_analysis(p, nlat, nphi):
    """``PT; dPT; PsT`` of ``sphere_grid(p, nlat, nphi)`` stacked along the degree axis:
    (p+1, 3(p+1), nlat)."""
    g = sphere_grid(p, nlat, nphi)
    return np.ascontiguousarray(np.concatenate([g.PT, g.dPT, g.PsT], axis=1))


def _both(p, a, ws=None):
    """Coefficients (ncoef, B) in the padded (m, l) layout (p+1, p+1, 2B): cos parts, then
    sin parts (as :func:`synth` builds them); in the buffers ``ws`` when given."""
    rc, kc, rs, ks = _gather(p)
    B = a.shape[1]
    if ws is None:
        both = np.zeros(((p + 1) * (p + 1), 2 * B))
    else:
        both = _workspace(ws, "sg_both", ((p + 1) * (p + 1), 2 * B))
        both.fill(0.0)
    both[rc, :B] = a[kc]
    both[rs, B:] = a[ks]
    return both.reshape(p + 1, p + 1, 2 * B)


def synth_grad(grid, a, value=True, ws=None):
    """Values and unit-sphere derivatives on the grid of the scalars with coefficients a
    (ncoef, B) real: ``(f, ∂θ f, (1/sinθ) ∂φ f)``, each (nlat, nphi, B) (``value=False``:
    f is None). Equal to :func:`synth` with grid.P, grid.dP and with grid.Ps of
    ``m a[partner]`` to rounding; one Legendre product and one DFT for all three. ``ws``:
    reusable buffers (:func:`_workspace`; the results live in them until the next call
    with them): many columns then stay clear of the page faults of fresh arrays."""
    p, nlat, nphi = grid.p, grid.nlat, grid.nphi
    B = a.shape[1]
    T = _stacked_synthesis(p, nlat, nphi, value)
    k = T.shape[1] // nlat
    res = np.matmul(T, _both(p, a, ws),
                    out=_workspace(ws, "sg_res", (p + 1, k * nlat, 2 * B)))  # (m, k·nlat, 2B)
    j = (k - 1) * nlat  # the Ps rows: their φ derivative
    four = _workspace(ws, "sg_four", (2, p + 1, k * nlat, B))
    four[0, :, :j] = res[:, :j, :B]
    four[1, :, :j] = res[:, :j, B:]
    m = np.arange(p + 1.0)[:, None, None]
    np.multiply(m, res[:, j:, B:], out=four[0, :, j:])
    np.multiply(-m, res[:, j:, :B], out=four[1, :, j:])
    out = np.matmul(_dft(p, nphi)[1], four.reshape(2 * (p + 1), -1),
                    out=_workspace(ws, "sg_dft", (nphi, k * nlat * B)))
    fin = _workspace(ws, "sg_out", (k, nlat, nphi, B))
    np.copyto(fin, np.transpose(out.reshape(nphi, k, nlat, B), (1, 2, 0, 3)))
    return (fin[0] if value else None,) + tuple(fin[k - 2:])


def _vsh_synth_fused(grid, vr, b, c):
    """:func:`vsh_synth` for few columns (:data:`FUSED_COLUMNS`), b and c the Ψ and Φ
    coefficients already divided by √L: the radial, θ and φ components from one Legendre
    product and one DFT."""
    p, nlat, nphi = grid.p, grid.nlat, grid.nphi
    B = vr.shape[1]
    T = _stacked_synthesis(p, nlat, nphi, True)
    res = np.matmul(T, _both(p, np.concatenate([vr, b, c], axis=1)))  # (m, 3nlat, 6B)
    B3 = 3 * B
    P_, D_, S_ = res[:, :nlat], res[:, nlat:2 * nlat], res[:, 2 * nlat:]
    m = np.arange(p + 1.0)[:, None, None]
    cb, cc = slice(B, 2 * B), slice(2 * B, B3)  # cos amplitudes of b and c
    sb, sc = slice(B3 + B, B3 + 2 * B), slice(B3 + 2 * B, 2 * B3)  # sin amplitudes
    four = np.empty((2, p + 1, 3, nlat, B))
    four[0, :, 0] = P_[:, :, :B]
    four[1, :, 0] = P_[:, :, B3:B3 + B]
    # v_θ = ∂θ b − (1/sinθ)∂φ c, v_φ = (1/sinθ)∂φ b + ∂θ c
    four[0, :, 1] = D_[:, :, cb] - m * S_[:, :, sc]
    four[1, :, 1] = D_[:, :, sb] + m * S_[:, :, cc]
    four[0, :, 2] = m * S_[:, :, sb] + D_[:, :, cc]
    four[1, :, 2] = D_[:, :, sc] - m * S_[:, :, cb]
    out = (_dft(p, nphi)[1] @ four.reshape(2 * (p + 1), -1)).reshape(nphi, 3, nlat, B)
    rad, vt, vp = np.transpose(out, (1, 2, 0, 3))
    return (grid.points[..., None] * rad[:, :, None, :]
            + grid.e_theta[..., None] * vt[:, :, None, :]
            + grid.e_phi[..., None] * vp[:, :, None, :])


def _vsh_proj_fused(grid, g_r, tt, tp):
    """:func:`vsh_proj` for few columns from the radial, θ and φ components (nlat, nphi, B):
    one DFT and one Legendre product with the stacked transposed tables."""
    p, nlat, nphi = grid.p, grid.nlat, grid.nphi
    B = g_r.shape[2]
    X = np.empty((nphi, nlat, 3, B))
    X[:, :, 0] = np.swapaxes(g_r, 0, 1)
    X[:, :, 1] = np.swapaxes(tt, 0, 1)
    X[:, :, 2] = np.swapaxes(tp, 0, 1)
    E = _dft(p, nphi)[0]
    four = (E @ X.reshape(nphi, -1)).reshape(2, p + 1, nlat, 3 * B)
    both = np.concatenate([four[0], four[1]], axis=2)  # (m, nlat, 6B): cos, then sin
    T = _stacked_analysis(p, nlat, nphi)
    res = np.matmul(T, both)  # (m, 3(p+1), 6B)
    B3 = 3 * B
    q = p + 1
    P_, D_, S_ = res[:, :q], res[:, q:2 * q], res[:, 2 * q:]
    m = np.arange(p + 1.0)[:, None, None]
    ct, cp = slice(B, 2 * B), slice(2 * B, B3)  # cos parts of t_θ, t_φ
    st, sp = slice(B3 + B, B3 + 2 * B), slice(B3 + 2 * B, 2 * B3)
    lay = np.empty((2, 3, p + 1, p + 1, B))
    lay[0, 0] = P_[:, :, :B]
    lay[1, 0] = P_[:, :, B3:B3 + B]
    # adjoint of the ∂φ step: −m on the partner (sin) amplitudes of the cos rows, +m on the
    # cos amplitudes of the sin rows
    lay[0, 1] = D_[:, :, ct] - m * S_[:, :, sp]
    lay[1, 1] = D_[:, :, st] + m * S_[:, :, cp]
    lay[0, 2] = D_[:, :, cp] + m * S_[:, :, st]
    lay[1, 2] = D_[:, :, sp] - m * S_[:, :, ct]
    rc, kc, rs, ks = _gather(p)
    out = np.empty((3, (p + 1) ** 2, B))
    out[:, kc] = lay[0].reshape(3, -1, B)[:, rc]
    out[:, ks] = lay[1].reshape(3, -1, B)[:, rs]
    out[1:] *= _inv_sqrtL(p)
    return out


def _fourier(grid, g):
    """Latitude-wise real DFT: (nlat, nphi, B) -> (m, nlat, 2B), cos parts then sin parts
    (the √2 of m > 0 included)."""
    p = grid.p
    B = g.shape[2]
    E = _dft(p, grid.nphi)[0]
    if B <= FEW_COLUMNS:  # one product over all latitudes (see FEW_COLUMNS)
        gt = np.ascontiguousarray(np.swapaxes(g, 0, 1)).reshape(grid.nphi, -1)
        four = (E @ gt).reshape(2, p + 1, grid.nlat, B)
        return np.concatenate([four[0], four[1]], axis=2)
    four = np.empty((grid.nlat, 2 * (p + 1), B))
    for i in range(grid.nlat):  # explicit loop: matmul broadcasting a 2-D operand is slow
        np.matmul(E, g[i], out=four[i])
    both = np.empty((p + 1, grid.nlat, 2 * B))
    both[:, :, :B] = np.transpose(four[:, : p + 1], (1, 0, 2))
    both[:, :, B:] = np.transpose(four[:, p + 1:], (1, 0, 2))
    return both


def _legendre(grid, tableT, both):
    """Legendre step of :func:`proj` on :func:`_fourier` output (m, nlat, 2B) -> (ncoef, B)."""
    p = grid.p
    rc, kc, rs, ks = _gather(p)
    B = both.shape[2] // 2
    if B <= FEW_COLUMNS:  # one product over all (m, l) (see FEW_COLUMNS)
        res = np.matmul(tableT, both)
    else:
        res = np.empty((p + 1, p + 1, 2 * B))
        for m in range(p + 1):  # rows l < m of the tables vanish and are never gathered
            np.matmul(tableT[m, m:], both[m], out=res[m, m:])
    res = res.reshape((p + 1) * (p + 1), 2 * B)  # (m*l, 2B)
    out = np.empty(((p + 1) ** 2, B))
    out[kc] = res[rc, :B]
    out[ks] = res[rs, B:]
    return out


def _legendre_cs(grid, tableT, C, S):
    """Legendre step on separate cos/sin Fourier parts C, S (m, nlat, B) (views allowed)."""
    p = grid.p
    rc, kc, rs, ks = _gather(p)
    B = C.shape[2]
    rcos = np.empty((p + 1, p + 1, B))
    rsin = np.empty((p + 1, p + 1, B))
    for m in range(p + 1):  # rows l < m of the tables vanish and are never gathered
        np.matmul(tableT[m, m:], C[m], out=rcos[m, m:])
        np.matmul(tableT[m, m:], S[m], out=rsin[m, m:])
    out = np.empty(((p + 1) ** 2, B))
    out[kc] = rcos.reshape(-1, B)[rc]
    out[ks] = rsin.reshape(-1, B)[rs]
    return out


def proj_layers_t(grid, out, ns, nv, folded=False):
    """Adjoint transforms of the layer weights written lon-major by the kernel.

    ``out`` is (nphi, nlat, ns + 3·nv) real: ``ns`` scalar columns (projected with P), then
    the local components (r, θ, φ) of ``nv`` vector fields. One DFT (a single matrix
    product over the longitudes) serves all columns. Returns ``(hs (ncoef, ns),
    hv (ncoef, 3, nv))``: hs as :func:`proj` would, hv the VSH functionals (radial, Ψ, Φ)
    laid out coefficient-major, as the assembly stores them (no transposed copy).
    ``folded``: ``out`` folded over half a turn (:func:`_dft_folded`).
    """
    p = grid.p
    ntot = out.shape[2]
    F, pos = _forward_dft(grid, out, folded)
    F = F[pos].reshape(2 * (p + 1), grid.nlat, ntot) if folded else F.reshape(
        2 * (p + 1), grid.nlat, ntot)
    C, S = F[: p + 1], F[p + 1:]
    sr = _legendre_cs(grid, grid.PT, C[:, :, : ns + nv], S[:, :, : ns + nv])
    if nv == 0:
        return sr, None
    lo = ns + nv
    d = _legendre_cs(grid, grid.dPT, C[:, :, lo:], S[:, :, lo:])
    s = _legendre_cs(grid, grid.PsT, C[:, :, lo:], S[:, :, lo:])
    return sr[:, :ns], _vsh_combine(grid, sr[:, ns:], d, s, axis=1)


def _workspace(ws, name, shape):
    """A C-contiguous float array of ``shape`` from the reusable buffers ``ws`` (a dict;
    None: a fresh array). Reusing the buffers of a worker avoids the page faults of fresh
    large allocations, a sizeable part of the assembly's adjoint transforms at p = 32."""
    size = math.prod(shape) if isinstance(shape, tuple) else int(shape)
    if ws is None:
        return np.empty(shape)
    buf = ws.get(name)
    if buf is None or buf.size < size:
        buf = ws[name] = np.empty(size)
    return buf[:size].reshape(shape)


def proj_wigner_t(grid, out, blocks, ws=None, folded=False):
    """:func:`proj_layers_t` of scalar columns (``nv = 0``) followed by
    ``apply_wigner(blocks, ., transpose=False)``, without the coefficient-order gather:
    each degree's Wigner block is applied to its (m, l) rows of the Legendre step in place
    (strided views). ``out`` (nphi, nlat, B) real (``folded``: over half a turn, as
    :func:`_dft_folded` takes it); returns (ncoef, B), in the buffers ``ws`` when given
    (:func:`_workspace`: valid until the next call with them)."""
    p = grid.p
    B = out.shape[2]
    F, pos = _forward_dft(grid, out, folded, ws)
    F = F.reshape(2 * (p + 1), grid.nlat, B)
    tableT = grid.PT
    rcos = _workspace(ws, "cos", (p + 1, p + 1, B))
    rsin = _workspace(ws, "sin", (p + 1, p + 1, B))
    for m in range(p + 1):  # rows l < m of the tables vanish and are never read
        np.matmul(tableT[m, m:], F[pos[m]], out=rcos[m, m:])
        np.matmul(tableT[m, m:], F[pos[p + 1 + m]], out=rsin[m, m:])
    h = _workspace(ws, "h", ((p + 1) ** 2, B))
    split = blocks if isinstance(blocks[0], tuple) else split_wigner(blocks)
    for l, (Dss, Dcc) in enumerate(split):
        # rows m = −l..l: sin parts (|m| = l..1) from the sin block, then cos parts
        # (m = 0..l) from the cos block (a rotation about y keeps the two apart)
        k = l * l
        if l == 0:
            np.multiply(Dcc[0, 0], rcos[0, 0], out=h[0])
            continue
        np.matmul(Dss, rsin[1:l + 1, l], out=h[k:k + l])
        np.matmul(Dcc, rcos[:l + 1, l], out=h[k + l:k + 2 * l + 1])
    return h


def proj(grid, tableT, g):
    """Adjoint of :func:`synth`: ``out_k = Σ_grid g · T_k trig_k`` (no quadrature weights).

    ``g`` is (nlat, nphi, B) real, ``tableT`` one of grid.PT/dPT/PsT; returns (ncoef, B).
    """
    return _legendre(grid, tableT, _fourier(grid, g))


def _vsh_combine(grid, r, d, s, axis=0):
    """VSH functionals from the scalar projections r (P), d (dP of [g_θ, g_φ]) and s
    (P/sinθ of [g_θ, g_φ]), stacked along ``axis`` (0: (3, ncoef, B); 1: (ncoef, 3, B))."""
    inv = _inv_sqrtL(grid.p)
    partner, m_of = partner_index(grid.p)
    B = r.shape[1]
    s = -m_of[:, None] * s[partner]  # adjoint of the ∂φ step; s holds [g_θ, g_φ] parts
    out = np.empty((r.shape[0], 3, B) if axis == 1 else (3, r.shape[0], B))
    o = np.moveaxis(out, axis, 0)  # a view: written in place, no stacking copy
    o[0] = r
    np.add(d[:, :B], s[:, B:], out=o[1])
    np.subtract(d[:, B:], s[:, :B], out=o[2])
    o[1:] *= inv
    return out


def _sqrtL(p):
    l_of, _ = degree_order(p)
    return np.sqrt(l_of * (l_of + 1.0))


@lru_cache(maxsize=32)
@_freeze
def _inv_sqrtL(p):
    """``1/sqrt(l(l+1))`` (ncoef, 1), 0 at l = 0 (the VSH normalisation; cached)."""
    sL = _sqrtL(p)
    return np.where(sL > 0, 1.0 / np.where(sL > 0, sL, 1.0), 0.0)[:, None]


def vsh_synth(grid, vr, vpsi, vphi):
    """Cartesian vector field (nlat, nphi, 3, B) from VSH coefficients, each (ncoef, B)."""
    inv = _inv_sqrtL(grid.p)
    partner, m_of = partner_index(grid.p)
    b, c = vpsi * inv, vphi * inv
    B = vr.shape[1]
    if B <= FUSED_COLUMNS:
        return _vsh_synth_fused(grid, vr, b, c)
    bd, cd = m_of[:, None] * b[partner], m_of[:, None] * c[partner]  # ∂φ in coefficient space
    tab = np.concatenate
    # one synth call per table, columns: [b, c] with dP ; [bd, cd] with Ps ; vr with P
    t1 = synth(grid, grid.dP, tab([b, c], axis=1))
    t2 = synth(grid, grid.Ps, tab([bd, cd], axis=1))
    rad = synth(grid, grid.P, vr)
    v_theta = t1[..., :B] - t2[..., B:]
    v_phi = t2[..., :B] + t1[..., B:]
    return (grid.points[..., None] * rad[:, :, None, :]
            + grid.e_theta[..., None] * v_theta[:, :, None, :]
            + grid.e_phi[..., None] * v_phi[:, :, None, :])


def _dot3(e, g):
    """``Σ_c e[i, j, c] g[i, j, c, b]`` without einsum (which is slow for large b)."""
    return (e[:, :, 0, None] * g[:, :, 0] + e[:, :, 1, None] * g[:, :, 1]
            + e[:, :, 2, None] * g[:, :, 2])


def vsh_proj(grid, g):
    """Adjoint of :func:`vsh_synth`: ``(Σ g·(Y x), Σ g·Ψ, Σ g·Φ)`` over the grid.

    ``g`` is (nlat, nphi, 3, B); returns (3, ncoef, B). With g multiplied by the
    quadrature weights this is the VSH analysis (orthogonal projection).
    """
    inv = _inv_sqrtL(grid.p)
    partner, m_of = partner_index(grid.p)
    B = g.shape[3]
    g_r = _dot3(grid.points, g)
    if B <= FUSED_COLUMNS:
        return _vsh_proj_fused(grid, g_r, _dot3(grid.e_theta, g), _dot3(grid.e_phi, g))
    tp = np.empty(g.shape[:2] + (2 * B,))
    tp[:, :, :B] = _dot3(grid.e_theta, g)
    tp[:, :, B:] = _dot3(grid.e_phi, g)
    r = proj(grid, grid.PT, g_r)
    d = proj(grid, grid.dPT, tp)
    s = proj(grid, grid.PsT, np.concatenate([tp[:, :, B:], tp[:, :, :B]], axis=2))
    s = -m_of[:, None] * s[partner]  # adjoint of the ∂φ step
    bstar = d[:, :B] + s[:, :B]
    cstar = d[:, B:] - s[:, B:]
    return np.stack([r, bstar * inv, cstar * inv])


def rotate_z(a, alpha):
    """Coefficients of ``u -> f(Rz(α) u)`` for f with coefficients a (ncoef, ...).

    ``alpha`` may be an array broadcasting against the trailing batch axes.
    """
    p = int(round(np.sqrt(a.shape[0]))) - 1
    partner, m_of = partner_index(p)
    shape = (-1,) + (1,) * (a.ndim - 1)
    ang = m_of.reshape(shape) * np.asarray(alpha)
    return np.cos(ang) * a + np.sin(ang) * a[partner]


def _jy_eig(l):
    """Eigen-decomposition of J_y in the standard |l, m> basis (Condon–Shortley)."""
    m = np.arange(-l, l + 1, dtype=float)
    cplus = np.sqrt(l * (l + 1.0) - m[:-1] * (m[:-1] + 1.0))  # <m+1|J+|m>
    jp = np.diag(cplus, -1)  # row m+1, column m
    jy = (jp - jp.T) / 2j
    w, V = np.linalg.eigh(jy)
    return np.round(w), V


def _real_from_complex(l):
    """Unitary U with ``Y_real = U Y_complex(CS)`` for this module's real basis."""
    n = 2 * l + 1
    U = np.zeros((n, n), dtype=complex)
    s = 1.0 / np.sqrt(2.0)
    U[l, l] = 1.0
    for mu in range(1, l + 1):
        sign = (-1.0) ** mu
        U[l + mu, l + mu] = sign * s
        U[l + mu, l - mu] = s
        U[l - mu, l + mu] = sign * s / 1j
        U[l - mu, l - mu] = -s / 1j
    return U


@lru_cache(maxsize=256)
def _wigner_factors(l):
    """``(w, A, C)`` with ``D_l(θ) = Re(A diag(e^{iθw}) C)``: ``U dᵀ U†`` with
    ``d(−θ) = exp(+iθ J_y) = V diag(e^{iθw}) V†``, ``A = U conj(V)``, ``C = Vᵀ U†``."""
    w, V = _jy_eig(l)
    U = _real_from_complex(l)
    out = (w, U @ V.conj(), V.T @ U.conj().T)
    for a in out:
        a.setflags(write=False)
    return out


def wigner_y(p, angles):
    """Real Wigner matrices for rotations about y: list over l of (nang, 2l+1, 2l+1).

    ``Y_l(Ry(θ) u) = D_l(θ) Y_l(u)`` with Y_l the vector of the 2l+1 real harmonics of
    degree l in the order m = −l..l. Built as ``U exp(iθJ_y)ᵀ U†`` from the spectral
    decomposition of the angular-momentum matrix J_y (exact integer eigenvalues), which is
    stable at every degree; per degree the factors are cached and the matrices at all
    angles come from two real products. The blocks between the sin (m < 0) and cos
    (m >= 0) parts are exactly zero (:func:`split_wigner`).
    """
    angles = np.atleast_1d(np.asarray(angles, dtype=float))
    out = []
    for l in range(p + 1):
        w, A, C = _wigner_factors(l)
        n = 2 * l + 1
        ph = np.exp(1j * angles[:, None] * w[None, :])  # (nang, n)
        Aph = A[None, :, :] * ph[:, None, :]
        D = Aph.real.reshape(-1, n) @ C.real - Aph.imag.reshape(-1, n) @ C.imag
        D = np.ascontiguousarray(D.reshape(angles.size, n, n))
        # the blocks between sin (rows/columns < l) and cos parts are zero (a rotation
        # about y commutes with y -> −y, :func:`split_wigner`): set, not left at the
        # rounding (<= 1e-14) of the products above
        D[:, :l, l:] = 0.0
        D[:, l:, :l] = 0.0
        out.append(D)
    return out


@lru_cache(maxsize=8)
@_freeze
def grid_wigner(p, lat_degree=None, count=None):
    """:func:`wigner_y` to degree p at the latitudes of ``sphere_grid(lat_degree)`` (default
    p), as per-latitude lists (the layer assembly rotates densities of degree p + 1 to the
    targets of the degree-p grid); ``count``: only the first ``count`` latitudes (a
    centro-symmetric assembly needs the northern half: 100 MB less at p = 64)."""
    lat = p if lat_degree is None else int(lat_degree)
    n = lat + 1 if count is None else min(lat + 1, int(count))
    blocks = wigner_y(p, sphere_grid(lat).theta[:n])
    return [[b[j] for b in blocks] for j in range(n)]


def split_wigner(blocks):
    """The two diagonal blocks of each real Wigner matrix about y (list over l of
    (2l+1, 2l+1), rows and columns m = −l..l): ``(D_ss, D_cc)``, D_ss (l, l) on the sin
    parts ordered |m| = 1..l (columns) and |m| = l..1 (rows, as in the coefficient order),
    D_cc (l+1, l+1) on the cos parts m = 0..l. A rotation about y commutes with the
    reflection y -> −y, under which cos mφ is even and sin mφ odd, so the blocks between
    them vanish (:func:`wigner_y` sets them to zero): dropping them halves the products
    (tests/test_bim_speed_kernels.py)."""
    out = []
    for l, D in enumerate(blocks):
        out.append((np.ascontiguousarray(D[:l, l - 1::-1]) if l else np.zeros((0, 0)),
                    np.ascontiguousarray(D[l:, l:])))
    return out


@lru_cache(maxsize=8)
@_freeze
def grid_wigner_split(p, lat_degree=None, count=None):
    """:func:`split_wigner` of each latitude's :func:`grid_wigner` blocks (cached)."""
    return [split_wigner(b) for b in grid_wigner(p, lat_degree, count)]


def apply_wigner(blocks, a, transpose):
    """Apply per-degree matrices (2l+1, 2l+1) or stacked (B, 2l+1, 2l+1) to coefficients.

    ``a`` has shape (ncoef, B). With ``transpose`` the matrices are applied transposed.
    Stacked blocks act column-wise (column b uses block b). Complex ``a`` with real 2-D
    blocks is processed as its real view (real and imaginary parts as twice the columns:
    half the flops of a complex product).
    """
    if (np.iscomplexobj(a) and a.ndim == 2 and all(D.ndim == 2 for D in blocks)
            and not any(np.iscomplexobj(D) for D in blocks)):
        ac = np.ascontiguousarray(a)
        return apply_wigner(blocks, ac.view(float), transpose).view(ac.dtype)
    out = np.empty_like(a)
    for l, D in enumerate(blocks):
        s = slice(l * l, (l + 1) * (l + 1))
        if D.ndim == 2:
            out[s] = (D.T if transpose else D) @ a[s]
        else:
            sub = "bji,jb->ib" if transpose else "bij,jb->ib"
            out[s] = np.einsum(sub, D, a[s])
    return out


@lru_cache(maxsize=16)
@_freeze
def rotated_grid(q, p):
    """Degree-q rotated quadrature grid (tables to degree p) and its singular weights.

    Returns ``(grid, W)`` with W (nlat,) such that ``Σ_ij W_i g_ij ≈ ∫ g d²y`` for
    ``g = h/|y − e_z|`` — i.e. W already contains ``|y − e_z|`` — exact when h has degree
    ≤ q (the target sits at the north pole e_z).
    """
    if q < p:
        raise ValueError(f"quadrature degree q = {q} below the band limit p = {p}")
    grid = sphere_grid(p, q + 1, 2 * q + 2)
    x = grid.cost
    pn_sum = np.zeros_like(x)
    p0, p1 = np.ones_like(x), x.copy()
    pn_sum += p0
    if q >= 1:
        pn_sum += p1
    for n in range(2, q + 1):
        p0, p1 = p1, ((2 * n - 1) * x * p1 - (n - 1) * p0) / n
        pn_sum += p1
    dist = np.sqrt(2.0) * grid.sint / np.sqrt(1.0 + x)  # |y − e_z| = 2 sin(θ/2)
    W = grid.wlat * (2.0 * np.pi / grid.nphi) * pn_sum * dist
    return grid, W
