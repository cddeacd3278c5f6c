"""Dense Galerkin single- and double-layer operators of a radial-graph surface.

Surface ``R(x) = x ρ(x)``, ``ρ = 1 + f``, f of degree p. Exact pointwise geometry from the
coefficients of f: ``N dA = ρ(ρ x − ∇_S ρ) d²x`` and ``J = dA/d²x = ρ sqrt(ρ² + |∇_S ρ|²)``
(∇_S the tangential gradient on the unit sphere; no conjugation, so complex f works).

Operators (MATH.md §5, r = R(x) − R(x')):

* ``S[σ](x) = ∫ G(r)·σ(x') dA'``, ``G_ij = (δ_ij/r + r_i r_j/r³)/(8π)``;
* ``D[v](x) = PV∫ K_ijk(r) v_j(x') N_k(x') dA'``, ``K_ijk = (3/4π) r_i r_j r_k/r⁵``, computed as
  ``∫ K_ijk (v_j(x') − v_j(x)) N_k dA' − ½ v_i(x)`` (``PV∫ K_ijk N_k dA' = −½ δ_ij`` on the
  surface).

Discretisation (Graham–Sloan). For every target grid point the sphere is rotated so that
the target is the north pole; the density (from its degree-p coefficients) and the exact
geometry are evaluated on a rotated Gauss grid of degree q ≥ p and integrated with the
singular weights of :func:`bim.quadrature.rotated_grid`. Each target's row is obtained with
the *adjoint* transforms (kernel weights → coefficient functional), so the dense matrices
cost O(p⁵) to build and are then reused for every right-hand side. The target side is
Galerkin-projected onto vector spherical harmonics (VSH, see :mod:`bim.quadrature`):

* ``S_fun`` (nphi, nlat, 6, ncoef_d): for every target (latitude j, longitude k) the six
  distinct components ``G_ic`` (xx, yy, zz, xy, xz, yz; G is symmetric) of the single-layer
  functional on the SH coefficients of a density *rotated by Rz(φ_k)* (the target's
  longitude); the area element J is inside. The density's Cartesian components have
  degree ≤ p + 1 (``ncoef_d = (p + 2)²``): a force of VSH degree p — the top degree of
  the velocity and the tension — has Cartesian components of degrees p − 1 and p + 1, so
  a degree-p truncation of the density would keep only one combination of its radial and
  Ψ parts, and the degree-p shape modes would not move (issue 7). The rotated grid
  therefore has degree q ≥ p + 1;
* ``D_fun`` (nphi, nlat, 3, 3·ncoef): the integral part ``∫ K (v(x') ...) N dA'`` at the
  targets from the VSH coefficients of v rotated by Rz(φ_k), and ``local`` (nlat, nphi, 3,
  3), the pointwise matrix ``−Σ_q K N J W − ½ I`` that multiplies v(x) (applied on the fly);
* the Galerkin projection onto VSH over the targets is applied after each product.

The Rz(φ_k) rotation of the *input* (cheap: nphi rotated copies of one coefficient vector
per product) replaces the rotation of every stored functional (an O(p⁵) step of the
assembly), and storing the 6 distinct components of the symmetric G instead of 9 cuts the
single layer's memory and its memory traffic per product by a third.
"""

import time
from dataclasses import dataclass, field

import numpy as np

from . import quadrature as qd
from ._kernels import layer_weights_t, layer_weights_t_serial
from .sh import degree_order

__all__ = ["LayerOperators", "assemble_layers", "is_centro_symmetric", "CENTRO_SYMMETRY_TOL",
           "radial_geometry", "sphere_blocks",
           "cart_analysis", "cart_synthesis", "vsh_analysis", "vsh_synthesis"]


def _real_apply(fn, x, *args):
    """Apply a real-linear transform along the last (batch) axis to real or complex x."""
    if np.iscomplexobj(x):
        B = x.shape[-1]
        out = fn(*args, np.concatenate([x.real, x.imag], axis=-1))
        return out[..., :B] + 1j * out[..., B:]
    return fn(*args, np.asarray(x, dtype=float))


def _synth(grid, table, a):
    return _real_apply(lambda g, t, y: qd.synth(g, t, y), a, grid, table)


def _proj(grid, tableT, g):
    return _real_apply(lambda gr, t, y: qd.proj(gr, t, y), g, grid, tableT)


def _proj_layers_t(grid, wt, ns, nv):
    """:func:`bim.quadrature.proj_layers_t` for real or complex weights."""
    if np.iscomplexobj(wt):
        a, b = qd.proj_layers_t(grid, np.ascontiguousarray(wt.real), ns, nv)
        c, d = qd.proj_layers_t(grid, np.ascontiguousarray(wt.imag), ns, nv)
        return a + 1j * c, (None if b is None else b + 1j * d)
    return qd.proj_layers_t(grid, wt, ns, nv)


def _vsh_synth(grid, c):
    """c: (3, ncoef, B) real or complex -> (nlat, nphi, 3, B)."""
    if np.iscomplexobj(c):
        return _vsh_synth(grid, c.real) + 1j * _vsh_synth(grid, c.imag)
    return qd.vsh_synth(grid, c[0], c[1], c[2])


def _vsh_proj(grid, g):
    """g: (nlat, nphi, 3, B) -> (3, ncoef, B)."""
    if np.iscomplexobj(g):
        B = g.shape[-1]
        out = qd.vsh_proj(grid, np.concatenate([g.real, g.imag], axis=-1))
        return out[..., :B] + 1j * out[..., B:]
    return qd.vsh_proj(grid, np.asarray(g, dtype=float))


# ---------------------------------------------------------------- public helpers (grid values)
def cart_analysis(grid, values):
    """Cartesian components (n, 3) on ``grid`` -> SH coefficients (3, ncoef)."""
    v = np.asarray(values).reshape(grid.nlat, grid.nphi, 3) * grid.weights[:, :, None]
    return _proj(grid, grid.PT, v).T


def cart_synthesis(grid, coeffs):
    """(3, ncoef) -> (n, 3)."""
    return _synth(grid, grid.P, np.asarray(coeffs).T).reshape(-1, 3)


def vsh_analysis(grid, values):
    """Vector field (n, 3) -> VSH coefficients (3, ncoef) (orthogonal projection)."""
    v = np.asarray(values).reshape(grid.nlat, grid.nphi, 3, 1) * grid.weights[:, :, None, None]
    return _vsh_proj(grid, v)[..., 0]


def vsh_synthesis(grid, coeffs):
    """VSH coefficients (3, ncoef) -> vector field (n, 3)."""
    return _vsh_synth(grid, np.asarray(coeffs)[..., None])[..., 0].reshape(-1, 3)


def radial_geometry(grid, a_f):
    """Exact geometry of ``R = x(1 + f)`` on a grid from the coefficients of f.

    Parameters
    ----------
    grid : SphereGrid
    a_f : (ncoef, B) coefficients (B surfaces or rotated copies), real or complex.

    Returns
    -------
    rho (nlat, nphi, B), R, NJ, grad_f (nlat, nphi, 3, B), J (nlat, nphi, B)
    """
    rho = 1.0 + _synth(grid, grid.P, a_f)
    l_of = degree_order(grid.p)[0]
    sL = np.sqrt(l_of * (l_of + 1.0))
    zero = np.zeros_like(a_f)
    grad = _vsh_synth(grid, np.stack([zero, sL[:, None] * a_f, zero]))
    x = grid.points[..., None]
    R = x * rho[:, :, None, :]
    NJ = rho[:, :, None, :] * (R - grad)
    J = rho * np.sqrt(rho * rho + np.sum(grad * grad, axis=2))
    return rho, R, NJ, grad, J


def _ry(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rz(phi):
    c, s = np.cos(phi), np.sin(phi)
    out = np.zeros(phi.shape + (3, 3))
    out[..., 0, 0], out[..., 0, 1], out[..., 1, 0], out[..., 1, 1] = c, -s, s, c
    out[..., 2, 2] = 1.0
    return out


#: source-target pairs per latitude above which the kernel runs in parallel; below, thread
#: start-up dominates (p = 16 on the shared 2-core machine: 5 ms parallel vs 0.4 ms serial
#: per call; p = 32: 2.57 s vs 2.65 s per solve, serial, at load 4). Serial up to p ≈ 50.
PARALLEL_MIN_PAIRS = 10**6

_SYM9 = np.array([0, 3, 4, 3, 1, 5, 4, 5, 2])  # G6 index of G_ic, flattened (i, c)


#: columns from which the layer products rotate the stored functionals per longitude
#: instead of the input (dense matrices; GMRES applies one or two columns)
MANY_COLUMNS = 16

#: (i, c) -> index of ``G_ic`` among the six stored components, as a (3, 3) table
_SYM33 = _SYM9.reshape(3, 3)


@dataclass
class LayerOperators:
    """Assembled layer operators (see module docstring) and assembly timings.

    ``S_fun`` (nphi, nlat, 6, (p + 2)²: G_xx, G_yy, G_zz, G_xy, G_xz, G_yz) gives the single
    layer at the n target grid points from the Cartesian SH coefficients of the density
    (degree ≤ p + 1), ``D_fun`` (nphi, nlat, 3, 3·ncoef)
    the integral part of the double layer from the VSH coefficients of v, both acting on
    the coefficients rotated by ``Rz(φ_k)`` for the target longitude k (:meth:`_rotated`).
    The Galerkin (VSH) projection over the targets is applied to the product, which is
    cheaper than storing the projected matrices.
    """

    p: int
    q: int
    grid: object
    S_fun: np.ndarray
    D_fun: object
    local: object
    NJ: np.ndarray
    J: np.ndarray
    rot_c: np.ndarray
    rot_s: np.ndarray
    timings: dict = field(default_factory=dict)

    @property
    def density_degree(self):
        """Band limit p + 1 of the Cartesian density coefficients of the single layer."""
        return self.p + 1

    @property
    def density_grid(self):
        """Default grid of :meth:`single`: ``sphere_grid(p + 1)``."""
        return qd.sphere_grid(self.p + 1)

    def _rotated(self, a):
        """Coefficients (nc, ncoef, B) -> (nphi, nc·ncoef, B): ``Rz(φ_k)`` applied per target
        longitude k (the functional of target k acts on ``a_k[n] = cos(m_n φ_k) a[n] +
        sin(m_n φ_k) a[partner(n)]``, partner(n) the index of (l, −m): the coefficients
        of ``u -> a(Rz(φ_k) u)``, as :func:`bim.quadrature.rotate_z`). Any degree up to
        the density degree p + 1."""
        nc, ncoef, B = a.shape
        partner, _ = qd.partner_index(int(round(np.sqrt(ncoef))) - 1)
        c, s = self.rot_c[:, :ncoef], self.rot_s[:, :ncoef]
        out = (c[:, None, :, None] * a[None]
               + s[:, None, :, None] * a[None][:, :, partner])
        return out.reshape(self.grid.nphi, nc * ncoef, B)

    def _product(self, mat, a):
        """Batched per-longitude product ``mat[k] @ _rotated(a)[k]``; a (nc, ncoef, B) real
        or complex (a real matrix is applied to real and imaginary parts separately)."""
        if np.iscomplexobj(a) and not np.iscomplexobj(mat):
            B = a.shape[2]
            out = self._product(mat, np.concatenate([a.real, a.imag], axis=2))
            return out[..., :B] + 1j * out[..., B:]
        nphi = self.grid.nphi
        return np.matmul(mat.reshape(nphi, -1, mat.shape[-1]), self._rotated(a))

    def _product_many(self, mat, nc, a):
        """``mat[k] @ _rotated(a)[k]`` for many columns, a (nc·ncoef, Bc): the stored
        functionals of each longitude are rotated instead of the nphi-times larger input
        (``Σ_n G[n] a_k[n] = Σ_n (c_n G[n] + s_partner(n) G[partner(n)]) a[n]``)."""
        partner, _ = qd.partner_index(self.p)
        nphi = self.grid.nphi
        ncoef = (self.p + 1) ** 2
        fun = mat.reshape(nphi, -1, nc, ncoef)
        out = np.empty((nphi, fun.shape[1], a.shape[1]), dtype=np.result_type(mat, a))
        for k in range(nphi):
            g = fun[k]
            gk = self.rot_c[k, :ncoef] * g + self.rot_s[k, partner] * g[..., partner]
            np.matmul(gk.reshape(fun.shape[1], nc * ncoef), a, out=out[k])
        return out

    def single_values(self, dens):
        """Grid values (nlat, nphi, 3, B) of ``S[σ]`` from density coefficients (3·ncoef_d, B)
        (Cartesian, component-major, degree ≤ p + 1: ncoef_d = (p + 2)²)."""
        dens = np.asarray(dens)
        if np.iscomplexobj(dens) and not np.iscomplexobj(self.S_fun):
            B = dens.shape[1]
            out = self.single_values(np.concatenate([dens.real, dens.imag], axis=1))
            return out[..., :B] + 1j * out[..., B:]
        nphi, nlat = self.grid.nphi, self.grid.nlat
        ncoef = (self.p + 2) ** 2
        if dens.shape[0] != 3 * ncoef:
            raise ValueError(f"density coefficients must have {3 * ncoef} rows (degree "
                             f"p + 1 = {self.p + 1}), got {dens.shape[0]}")
        B = dens.shape[1]
        partner, _ = qd.partner_index(self.p + 1)
        if B >= MANY_COLUMNS:  # dense matrices: rotate the functionals, not the input
            vals = np.empty((nlat, nphi, 3, B), dtype=np.result_type(self.S_fun, dens))
            for k in range(nphi):
                g = self.S_fun[k]
                g = self.rot_c[k] * g + self.rot_s[k, partner] * g[..., partner]
                # all 9 G_ic (rows (j, i), columns (c, n)): the flops of the full matrix
                g9 = g[:, _SYM9].reshape(nlat * 3, 3 * ncoef)
                vals[:, k] = (g9 @ dens).reshape(nlat, 3, B)
            return vals
        aT = np.transpose(dens.reshape(3, ncoef, B), (2, 0, 1)).reshape(3 * B, ncoef)
        rot = self.rot_c[:, None, :] * aT[None] + self.rot_s[:, None, :] * aT[:, partner][None]
        # (nphi, 3B, nlat·6): the product as aᵀ Gᵀ, measured 15-25% faster than G a for
        # the three columns per target
        u = np.matmul(rot, np.swapaxes(self.S_fun.reshape(nphi, nlat * 6, ncoef), 1, 2))
        u = u.reshape(nphi, B, 3, nlat, 6)  # G_s · a_c per (k, b, c, j, s)
        vals = (u[:, :, 0][..., _SYM33[:, 0]] + u[:, :, 1][..., _SYM33[:, 1]]
                + u[:, :, 2][..., _SYM33[:, 2]])  # (k, b, j, i): Σ_c G_ic a_c
        return np.transpose(vals, (2, 0, 3, 1))

    def double_values(self, V):
        """Grid values (nlat, nphi, 3, B) of ``D[v]`` (local part included) from VSH
        coefficient columns V (3·ncoef, B)."""
        if self.D_fun is None:
            raise ValueError("double layer was not assembled")
        V = np.asarray(V)
        B = V.shape[1]
        ncoef = (self.p + 1) ** 2
        if B >= MANY_COLUMNS and not (np.iscomplexobj(V) and not np.iscomplexobj(self.D_fun)):
            u = self._product_many(self.D_fun, 3, V)
        else:
            u = self._product(self.D_fun, V.reshape(3, ncoef, B))  # (nphi, nlat·3, B)
        vals = np.swapaxes(u.reshape(self.grid.nphi, self.grid.nlat, 3, B), 0, 1)
        v = _vsh_synth(self.grid, V.reshape(3, ncoef, B))
        return vals + np.einsum("ijab,ijbk->ijak", self.local, v)

    def single_from_coeffs(self, density_coeffs):
        """VSH coefficients (3, ncoef) of ``S[σ]`` from σ's Cartesian coefficients
        (3·(p + 2)²,), degree ≤ p + 1."""
        vals = self.single_values(np.asarray(density_coeffs).reshape(-1, 1))
        return vsh_analysis(self.grid, vals.reshape(-1, 3))

    def single(self, sigma, grid=None):
        """VSH coefficients (3, ncoef) of ``S[σ]`` for a density σ (n, 3) given at the nodes
        of ``grid`` (a :class:`bim.quadrature.SphereGrid` resolving degree p + 1; default
        :attr:`density_grid`)."""
        grid = self.density_grid if grid is None else grid
        dgrid = qd.sphere_grid(self.p + 1, grid.nlat, grid.nphi)
        return self.single_from_coeffs(cart_analysis(dgrid, sigma))

    def double(self, v_vsh):
        """VSH coefficients (3, ncoef) of ``D[v]`` for v given by VSH coefficients."""
        vals = self.double_values(np.asarray(v_vsh).reshape(-1, 1))
        return vsh_analysis(self.grid, vals.reshape(-1, 3))

    def galerkin_single(self):
        """The dense Galerkin matrix (3·ncoef × 3·(p + 2)²) of the single layer, from the
        Cartesian density coefficients (degree ≤ p + 1) to the VSH of S[σ] (degree ≤ p)."""
        vals = self.single_values(np.eye(3 * (self.p + 2) ** 2))
        out = _vsh_proj(self.grid, vals * self.grid.weights[:, :, None, None])
        return out.reshape(3 * (self.p + 1) ** 2, -1)


#: largest odd-degree coefficient of f, relative to the largest coefficient, for which a
#: shape counts as centro-symmetric (``f(−x) = f(x)``): rounding of an even function's
#: analysis; a genuine odd part, however small, above it disables the shortcut. The real
#: and imaginary parts are judged separately, each against its own scale.
CENTRO_SYMMETRY_TOL = 1e-15


def is_centro_symmetric(f_coeffs, p):
    """True when f has no odd-degree part above :data:`CENTRO_SYMMETRY_TOL`.

    Complex f: the real and imaginary parts must each be centro-symmetric relative to
    their own largest coefficient. A complex step ``f + i h Y_lm`` (h ~ 1e-20) along an odd
    Y_lm from an even base has an odd part far below the tolerance relative to |f|, yet it
    carries the whole derivative: it must take the general path.
    """
    a = np.asarray(f_coeffs)
    odd = degree_order(p)[0] % 2 == 1
    parts = (a.real, a.imag) if np.iscomplexobj(a) else (a,)
    for part in parts:
        mag = np.abs(part)
        scale = mag.max() if mag.size else 0.0
        if scale > 0.0 and mag[odd].max(initial=0.0) > CENTRO_SYMMETRY_TOL * scale:
            return False
    return True


def _inversion_signs(p):
    """Parities ``(−1)^(l+|m|)`` of the real SH under ``θ -> π−θ`` and the VSH signs of the
    southern functionals (see :func:`assemble_layers`): (ncoef,), (3, ncoef)."""
    l_of, m_of = degree_order(p)
    par = np.where((l_of + np.abs(m_of)) % 2 == 0, 1.0, -1.0)
    return par, np.stack([-par, -par, par])


def assemble_layers(f_coeffs, p, q=None, double=True, symmetry="auto"):
    """Assemble the Galerkin layer operators of the surface ``R = x(1 + f)``.

    Parameters
    ----------
    f_coeffs : (ncoef,) real or complex SH coefficients of f (degree p, bim.sh convention).
    p : int, band limit of the shape and the velocity (the density has degree p + 1).
    q : int, optional, degree of the rotated quadrature grid, >= p + 1 (default p + 1).
    double : bool, also assemble the double layer.
    symmetry : {"auto", "none"}
        "auto": for a centro-symmetric f (:func:`is_centro_symmetric`) compute only the
        northern target latitudes and obtain the southern ones by inversion; "none":
        compute every latitude.

    Notes
    -----
    Inversion shortcut. Target (j', k') = (nlat−1−j, k + nphi/2) is ``−x_jk``; with
    Z = diag(1, 1, −1), ``Rz(φ_k + π) = −Rz(φ_k) Z`` and ``Rz(π) Ry(π−θ) = Ry(θ) Rx(π)``
    the substitution ``u -> Z u`` maps its rotated quadrature nodes onto those of (j, k)
    with the same weights (node by node: the rotated grid is invariant under
    ``φ -> π−φ`` for its even nphi, and the weights depend on latitude only).
    For even f, ``R(−x) = −R(x)``, J even, NJ odd, and
    G(−r) = G(r), K(−r) = −K(r) give ``S_fun[k', j'][g] = S_fun[k, j][g∘Z]`` and
    ``D_fun[k', j'][w] = D_fun[k, j][−Z w(Z·)]``; on coefficients ``g∘Z`` multiplies
    (l, m) by ``(−1)^(l+|m|)``, and ``w -> Z w(Z·)`` multiplies the radial and Ψ
    coefficients by it and Φ by its negative (Z is improper). ``local`` is even.

    Returns
    -------
    LayerOperators
    """
    pd = p + 1  # density degree: a degree-p VSH has Cartesian components of degree p ± 1
    q = pd if q is None else int(q)
    a_f = np.asarray(f_coeffs)
    ncoef = (p + 1) ** 2
    ncoef_d = (pd + 1) ** 2
    if a_f.shape != (ncoef,):
        raise ValueError(f"f_coeffs must have shape ({ncoef},), got {a_f.shape}")
    if q < pd:
        raise ValueError(f"quadrature degree q = {q} below the density degree p + 1 = {pd}")
    if symmetry not in ("auto", "none"):
        raise ValueError(f"symmetry must be 'auto' or 'none', got {symmetry!r}")
    dtype = complex if np.iscomplexobj(a_f) else float
    t0 = time.perf_counter()
    base = qd.sphere_grid(p)
    rg, W = qd.rotated_grid(q, pd)  # tables to the density degree
    rg_f = qd.sphere_grid(p, rg.nlat, rg.nphi)  # the same nodes, tables to the shape degree
    nlat, nphi = base.nlat, base.nphi
    nq = rg.nlat * rg.nphi
    Wq = np.repeat(W, rg.nphi)
    wig = qd.grid_wigner(pd, p)
    partner, m_of = qd.partner_index(p)
    rho_b, _, NJ_b, _, J_b = radial_geometry(base, a_f[:, None])
    Sfun = np.empty((nphi, nlat, 6, ncoef_d), dtype=dtype)
    Dfun = np.empty((nphi, nlat, 3, 3 * ncoef), dtype=dtype) if double else None
    D5 = Dfun.reshape(nphi, nlat, 3, 3, ncoef) if double else None  # a view: (k, j, i, s, ·)
    local = np.empty((nlat, nphi, 3, 3), dtype=dtype) if double else None
    tim = dict(geometry=0.0, kernel=0.0, adjoint=0.0)
    frame = np.ascontiguousarray(np.stack([rg.points, rg.e_theta, rg.e_phi], axis=2)
                                 .reshape(nq, 3, 3))
    WT = np.empty((rg.nphi, rg.nlat, (15 if double else 6) * nphi), dtype=dtype)
    KS = np.empty((nq, 6, nphi) if double else (1, 6, 1), dtype=dtype)
    Wd = Wq.astype(dtype)
    alpha = base.phi
    Qz = _rz(alpha)
    kernel = layer_weights_t if nq * nphi >= PARALLEL_MIN_PAIRS else layer_weights_t_serial
    a_z = qd.rotate_z(np.broadcast_to(a_f[:, None], (ncoef, nphi)), alpha[None, :])
    use_sym = symmetry == "auto" and nphi % 2 == 0 and is_centro_symmetric(a_f, p)
    for j in range((nlat + 1) // 2 if use_sym else nlat):
        t1 = time.perf_counter()
        blocks = wig[j]
        Q = np.ascontiguousarray(Qz @ _ry(base.theta[j]))  # (nphi, 3, 3): e_z -> targets
        c = qd.apply_wigner(blocks[:p + 1], a_z, transpose=True)  # shape rotated to targets
        rho = 1.0 + _synth(rg_f, rg_f.P, c).reshape(nq, nphi)
        g_t = _synth(rg_f, rg_f.dP, c).reshape(nq, nphi)
        g_p = _synth(rg_f, rg_f.Ps, m_of[:, None] * c[partner]).reshape(nq, nphi)  # ∂φ/sinθ
        rho_t = np.ascontiguousarray(rho_b[j, :, 0])
        t2 = time.perf_counter()
        kernel(rho_t, rho, g_t, g_p, Wd, Q.astype(dtype), frame, rg.nphi, double, WT, KS)
        t3 = time.perf_counter()
        # adjoint transforms on the rotated grid (one shared Fourier step for S and D)
        h, hv = _proj_layers_t(rg, WT, 6 * nphi, 3 * nphi if double else 0)
        # single layer: functional on the original-frame density coefficients
        h = qd.apply_wigner(blocks, h, transpose=False).reshape(ncoef_d, 6, nphi)
        Sfun[:, j] = np.transpose(h, (2, 1, 0))  # Rz(φ_k) is applied to the input instead
        if double:  # v has degree p: the functionals of degree p + 1 are dropped
            hv = qd.apply_wigner(blocks[:p + 1], hv[:ncoef].reshape(ncoef, 9 * nphi),
                                 transpose=False).reshape(ncoef, 3, 3, nphi)  # (·, vsh, i, k)
            D5[:, j] = np.transpose(hv, (3, 2, 1, 0))  # one strided copy, no temporary
            Ks = np.moveaxis(KS.sum(axis=0)[_SYM9], 0, 1).reshape(nphi, 3, 3)
            local[j] = -np.einsum("kia,kab,kcb->kic", Q, Ks, Q) - 0.5 * np.eye(3)
        t4 = time.perf_counter()
        tim["geometry"] += t2 - t1
        tim["kernel"] += t3 - t2
        tim["adjoint"] += t4 - t3
    if use_sym:  # southern latitudes by inversion (see Notes)
        par = _inversion_signs(pd)[0]
        vsign = _inversion_signs(p)[1]
        half = nlat // 2
        south = np.arange(nlat - 1, nlat - 1 - half, -1)  # j' = nlat−1−j for j < half
        kk = (np.arange(nphi) + nphi // 2) % nphi  # k' for k
        Sfun[kk[:, None], south[None, :]] = Sfun[:, :half] * par
        if double:
            D5[kk[:, None], south[None, :]] = D5[:, :half] * vsign
            local[south[:, None], kk[None, :]] = local[:half]
    tim["symmetry"] = bool(use_sym)
    tim["total"] = time.perf_counter() - t0
    # input rotation Rz(φ_k) (see LayerOperators._rotated, bim.quadrature.rotate_z), to the
    # density degree; velocities use the leading (p + 1)² columns
    m_d = qd.partner_index(pd)[1]
    rot_c = np.ascontiguousarray(np.cos(m_d[None, :] * alpha[:, None]))
    rot_s = np.ascontiguousarray(np.sin(m_d[None, :] * alpha[:, None]))
    return LayerOperators(p, q, base, Sfun, Dfun, local, NJ_b[..., 0].reshape(-1, 3),
                          J_b[..., 0].reshape(-1), rot_c, rot_s, tim)


def sphere_blocks(l):
    """Unit-sphere layer operators on the VSH of degree l (derived by Lamb's solution).

    Returns ``(S2, s_phi, D2, d_phi)``: 2×2 blocks acting on (radial, Ψ) coefficients and
    the scalars for Φ, for the operators S and D of the module docstring. With
    ``den = (2l−1)(2l+1)(2l+3)`` and ``L = l(l+1)``::

        S2 = [[2L, 3√L], [3√L, 2L+3]] / den,        s_phi = 1/(2l+1)
        D2 = [[−3/2, −3√L], [−3√L, −9/2]] / den,    d_phi = −3/(2(2l+1))

    (l = 0: only the radial entry, S = 0 and D = ½.) Derivation: interior/exterior Lamb
    modes ``u = A(r) Y r̂ + B(r) ∇_S Y`` matched with the traction jump ``−F`` for S, and
    ``D[u] = S[t_in] − u/2`` (interior representation) for D; checked against the uniform
    density (S e = (2/3) e) and rigid motions (D = −½).
    """
    L = l * (l + 1.0)
    den = (2 * l - 1.0) * (2 * l + 1.0) * (2 * l + 3.0)
    sL = np.sqrt(L)
    S2 = np.array([[2 * L, 3 * sL], [3 * sL, 2 * L + 3]]) / den
    D2 = np.array([[-1.5, -3 * sL], [-3 * sL, -4.5]]) / den
    return S2, 1.0 / (2 * l + 1.0), D2, -3.0 / (2 * (2 * l + 1.0))
