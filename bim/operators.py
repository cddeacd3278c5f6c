"""Dense Galerkin single- and double-layer operators of a radial-graph surface.

Surface ``R(x) = x ρ(x)``, ``ρ = 1 + f``, f of degree p. Exact pointwise geometry from the
coefficients of f: ``N dA = ρ(ρ x − ∇_S ρ) d²x`` and ``J = dA/d²x = ρ sqrt(ρ² + |∇_S ρ|²)``
(∇_S the tangential gradient on the unit sphere; no conjugation, so complex f works).

Operators (docs/conventions.md §5, r = R(x) − R(x')):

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
* ``D_fun`` (nphi, nlat, 6, ncoef_d): the integral part ``∫ K (v(x') ...) N dA'`` at the
  targets, the six distinct components of the symmetric ``(K N)_ic = k r_i r_c`` on the
  Cartesian coefficients of v (degree p + 1, exact for a degree-p VSH field) rotated by
  Rz(φ_k), the same layout as ``S_fun``; and ``local`` (nlat, nphi, 3, 3), the pointwise
  matrix ``−Σ_q K N J W − ½ I`` that multiplies v(x) (applied on the fly);
* the Galerkin projection onto VSH over the targets is applied after each product.

The Rz(φ_k) rotation of the *input* (cheap: nphi rotated copies of one coefficient vector
per product) replaces the rotation of every stored functional (an O(p⁵) step of the
assembly), and storing the 6 distinct components of the symmetric kernels instead of 9 cuts
the memory and the memory traffic per product by a third. Both layers share one kernel
pass, one adjoint transform (scalar: 12 columns per target) and one Wigner rotation per
target latitude; the latitudes are split over :data:`bim.workers.THREADS` worker threads.
"""

import time
from collections import deque
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from functools import lru_cache
from types import SimpleNamespace

import numpy as np
import scipy.sparse

from . import quadrature as qd
from ._kernels import layer_weights_t_serial, store_rotated, sym6_apply
from .fields import (  # noqa: F401 - cart_synthesis, vsh_synthesis: bim.operators API
    _proj,
    _proj_layers_t,
    _proj_wigner_t,
    _real_view,
    _synth,
    _synth_grad,
    _vsh_proj,
    _vsh_synth,
    cart_analysis,
    cart_synthesis,
    radial_geometry,
    vsh_analysis,
    vsh_synthesis,
)
from .sh import degree_order, legendre_table
from .workers import (  # noqa: F401 - set_threads: its old home
    _product_pool,
    assembly_threads,
    product_threads,
    set_threads,
)

__all__ = ["LayerOperators", "assemble_layers", "is_centro_symmetric", "CENTRO_SYMMETRY_TOL",
           "radial_geometry", "sphere_blocks",
           "cart_analysis", "cart_synthesis", "vsh_analysis", "vsh_synthesis"]


def _ry(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rz(phi):
    c, s = np.cos(phi), np.sin(phi)
    out = np.zeros(phi.shape + (3, 3))
    out[..., 0, 0], out[..., 0, 1], out[..., 1, 0], out[..., 1, 1] = c, -s, s, c
    out[..., 2, 2] = 1.0
    return out


#: bytes of the kernel-weight buffer of one assembly thread for a real shape (twice that
#: for a complex one; half of it from MIXED_MIN_DEGREE): the target longitudes of a
#: latitude are processed in blocks that fit it (p = 32: 66 of 66 per block, p = 64: 9 of
#: 130)
ASSEMBLY_CHUNK_BYTES = 16e6

#: most target latitudes one serial assembly step takes at once (``None``: as many as fit
#: :data:`ASSEMBLY_CHUNK_BYTES`; 1: one at a time). Default 1: a single latitude's adjoint
#: transform takes the Wigner rotation inside its Legendre step
#: (:func:`bim.quadrature.proj_wigner_t`), which made one latitude at a time the faster
#: choice at every degree measured (serial CPU per assembly, side by side at load 8:
#: p = 8, 12, 16, 24: 16.7, 53, 101, 398 ms grouped against 14.9, 40, 75, 335 ms)
ASSEMBLY_GROUP = 1

#: the assembly's shape synthesis on the rotated grids by one fused transform in the
#: worker's reusable buffers (:func:`bim.quadrature.synth_grad`) instead of three
#: separate syntheses, for at most :data:`bim.quadrature.FEW_COLUMNS` targets per call
#: (serial CPU side by side, load 1.5: geometry p = 12 4.5-4.9 -> 3.5-3.6 ms, p = 16
#: 10.5-14.2 -> 8.9-10.2 ms, p = 24 40.5-48.9 -> 40.4-41.1 ms; at p = 32, 66 targets, the
#: separate loops were 4-7% faster)
ASSEMBLY_FUSED_GEOMETRY = True

#: degree from which the assembly synthesises the shape on the rotated grids per block of
#: targets (the kernel's buffer, :data:`ASSEMBLY_CHUNK_BYTES`) instead of for a whole target
#: latitude at once: p = 64, 130 targets of 9: the three (8712, 130) arrays are 27 MB per
#: worker; the peak resident size of a p = 64 prepare fell from 1.99 to 1.83 GB
GEOMETRY_BLOCKS_MIN_DEGREE = 48


#: degree from which the layer functionals store their columns of degree above 5p/8 in
#: single precision (mixed storage, 31% less memory at p = 64). Rounding those columns
#: (relative 6e-8) moves the answer by about 6e-8 times the share of the high degrees in
#: the densities: measured at p = 64 on the bench shape, split at p/2 moved ∂t f by
#: 2.3e-13 (too much), split at 5p/8 by the figure in docs/bim.md "Speed".
MIXED_MIN_DEGREE = 48


def mixed_split(p):
    """Number of coefficient columns (of (p + 2)²) stored in double precision: the degrees
    ≤ 5p/8 (p ≥ :data:`MIXED_MIN_DEGREE`), all of them below."""
    if p < MIXED_MIN_DEGREE:
        return (p + 2) ** 2
    return ((5 * p) // 8 + 1) ** 2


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
    (degree ≤ p + 1), ``D_fun`` (nphi, nlat, 6, (p + 2)², same components)
    the integral part of the double layer from the Cartesian coefficients of v, both acting on
    the coefficients rotated by ``Rz(φ_k)`` for the target longitude k (:meth:`_rotated`).
    The Galerkin (VSH) projection over the targets is applied to the product, which is
    cheaper than storing the projected matrices.

    ``sym`` (centro-symmetric shape, :func:`assemble_layers`): only the northern
    ``(nlat + 1) // 2`` target latitudes are stored (the second axis of S_fun and D_fun);
    the products apply them also to the sign-flipped input of the inverted targets, which
    halves the memory and the memory traffic per product (:meth:`full_functionals`
    expands them).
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
    sym: bool = False
    S_hi: object = None
    D_hi: object = None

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

    # ---------------------------------------------------------------- inversion symmetry
    @property
    def n_stored(self):
        """Target latitudes stored: all, or the northern ``(nlat + 1) // 2`` (:attr:`sym`)."""
        return self.S_fun.shape[1]

    def _partner_lon(self):
        """k' = k + nphi/2 (mod nphi): the longitude of the inverted target."""
        nphi = self.grid.nphi
        return (np.arange(nphi) + nphi // 2) % nphi

    def _full_lon(self, fun, k, signs):
        """Functionals of every target latitude at longitude k (nlat, ...) from the stored
        ones: the southern latitude nlat−1−j is the northern j at longitude k + nphi/2 with
        the coefficient signs applied."""
        if not self.sym:
            return fun[k]
        nlat = self.grid.nlat
        half = nlat // 2
        out = np.empty((nlat,) + fun.shape[2:], dtype=fun.dtype)
        out[:self.n_stored] = fun[k]
        out[nlat - 1:nlat - 1 - half:-1] = fun[self._partner_lon()[k], :half] * signs
        return out

    @staticmethod
    def _joined(lo, hi):
        """All coefficient columns of a layer: the double-precision low degrees and (mixed
        storage) the single-precision high degrees, in the double precision dtype."""
        if lo is None or hi is None:
            return lo
        return np.concatenate([lo, hi.astype(lo.dtype)], axis=-1)

    def full_functionals(self):
        """``(S_fun, D_fun)`` with every target latitude and every coefficient column
        (expanded from the stored northern half for a centro-symmetric shape, joined with
        the single-precision high degrees of mixed storage)."""
        S = self._joined(self.S_fun, self.S_hi)
        D = self._joined(self.D_fun, self.D_hi)
        if not self.sym:
            return S, D
        par = _lon_signs(self.p + 1)
        S, D = [None if F is None else
                np.stack([self._full_lon(F, k, par) for k in range(self.grid.nphi)])
                for F in (S, D)]
        return S, D

    def _scatter(self, u, B):
        """Grid values (nlat, nphi, 3, B) from per-longitude products u (nphi, nst, 3, R·B):
        columns [:B] at the stored latitudes, and (symmetric storage) columns [B:2B] at the
        inverted targets (nlat−1−j, k + nphi/2) of the first nlat // 2 stored latitudes."""
        nlat, nphi = self.grid.nlat, self.grid.nphi
        out = np.empty((nlat, nphi, 3, B), dtype=u.dtype)
        out[:self.n_stored] = np.swapaxes(u[..., :B], 0, 1)
        if self.sym:
            half = nlat // 2
            south = np.arange(nlat - 1, nlat - 1 - half, -1)
            out[south[:, None], self._partner_lon()[None, :]] = np.swapaxes(
                u[:, :half, :, B:], 0, 1)
        return out

    def _products(self, fun, X, hi=None):
        """``Σ_c F_ic X_c`` at the stored targets: (nphi·nst, R, 3, B) from the stored
        functionals ``fun`` (nphi, nst, 6, nlo) (``hi``: the single-precision high-degree
        columns of mixed storage) and R input sets X (R, 3, B, K) of Cartesian
        coefficients, by :func:`bim._kernels.sym6_apply` (one pass over the functionals;
        the targets split over :func:`product_threads` threads)."""
        nt = fun.shape[0] * fun.shape[1]
        R, _, B, _ = X.shape
        F = fun.reshape(nt, 6, fun.shape[-1])
        out = np.empty((nt, R, 3, B), dtype=np.result_type(fun, X))
        nlo = fun.shape[-1]
        Xlo = np.ascontiguousarray(X[..., :nlo])
        Xhi = None if hi is None else np.ascontiguousarray(X[..., nlo:])
        Fhi = None if hi is None else hi.reshape(nt, 6, hi.shape[-1])

        def part(t0, t1):
            sym6_apply(F, Xlo, t0, t1, out, False)
            if Fhi is not None:
                sym6_apply(Fhi, Xhi, t0, t1, out, True)

        nthreads = product_threads(self.p, fun.shape[0])
        if nthreads == 1:
            part(0, nt)
            return out
        cuts = np.linspace(0, nt, nthreads + 1).astype(int)
        list(_product_pool(nthreads).map(part, cuts[:-1], cuts[1:]))
        return out

    # ---------------------------------------------------------------- products
    def _sym6_values(self, fun, dens, hi=None):
        """Grid values (nlat, nphi, 3, B) of ``Σ_c F_ic a_c`` for stored symmetric kernels
        ``fun`` (S_fun or D_fun; ``hi`` their single-precision high-degree columns, mixed
        storage) and Cartesian coefficient columns (3·ncoef_d, B)."""
        dens = np.asarray(dens)
        if np.iscomplexobj(dens) and not np.iscomplexobj(fun):
            B = dens.shape[1]
            out = self._sym6_values(fun, np.concatenate([dens.real, dens.imag], axis=1), hi)
            return out[..., :B] + 1j * out[..., B:]
        nphi, nlat, nst = self.grid.nphi, self.grid.nlat, self.n_stored
        ncoef = (self.p + 2) ** 2
        if dens.shape[0] != 3 * ncoef:
            raise ValueError(f"density coefficients must have {3 * ncoef} rows (degree "
                             f"p + 1 = {self.p + 1}), got {dens.shape[0]}")
        B = dens.shape[1]
        par = _lon_signs(self.p + 1)
        if B >= MANY_COLUMNS:  # dense matrices: one product per longitude
            fun = self._joined(fun, hi)
            vals = np.empty((nlat, nphi, 3, B), dtype=np.result_type(fun, dens))
            for k in range(nphi):
                g = self._full_lon(fun, k, par)
                # all 9 F_ic (rows (j, i), columns (c, n)): the flops of the full matrix
                g9 = g[:, _SYM9].reshape(nlat * 3, 3 * ncoef)
                vals[:, k] = (g9 @ dens).reshape(nlat, 3, B)
            return vals
        dt = np.result_type(fun, dens)
        X = np.transpose(dens.reshape(3, ncoef, B), (0, 2, 1)).astype(dt)  # (3, B, K)
        # symmetric storage: the inverted targets see the parity-signed input (Notes of
        # assemble_layers)
        X = np.stack([X, X * par]) if self.sym else X[None]
        u = self._products(fun, X, hi)  # (nphi·nst, R, 3, B)
        R = X.shape[0]
        u = np.moveaxis(u.reshape(nphi, nst, R, 3, B), 2, 3).reshape(nphi, nst, 3, R * B)
        return self._scatter(u, B)

    def single_values(self, dens):
        """Grid values (nlat, nphi, 3, B) of ``S[σ]`` from density coefficients (3·ncoef_d, B)
        (Cartesian, component-major, degree ≤ p + 1: ncoef_d = (p + 2)²)."""
        return self._sym6_values(self.S_fun, dens, self.S_hi)

    def velocity_cartesian(self, V):
        """Cartesian coefficients (3·(p + 2)², B) (component-major, degree ≤ p + 1, exact)
        of the vector fields with VSH coefficient columns V (3·ncoef, B)."""
        return self.velocity_cartesian_of(self.p, V)

    @staticmethod
    def velocity_cartesian_of(p, V):
        """:meth:`velocity_cartesian` at degree p (shape independent). Up to
        :data:`bim.quadrature.FUSED_COLUMNS` columns by the sparse matrix of the map
        (:func:`_velocity_cartesian_matrix`), more by the transforms."""
        V = np.asarray(V)
        B = V.shape[1]
        if B <= qd.FUSED_COLUMNS:
            return _velocity_cartesian_matrix(p) @ V
        return LayerOperators._velocity_cartesian_transforms(p, V)

    @staticmethod
    def _velocity_cartesian_transforms(p, V):
        """:meth:`velocity_cartesian_of` by a VSH synthesis on the degree-(p + 1) grid and
        its analysis."""
        B = V.shape[1]
        vals = _vsh_synth(qd.sphere_grid(p, p + 2, 2 * p + 4), V.reshape(3, -1, B))
        dg = qd.sphere_grid(p + 1)
        g = vals.reshape(dg.nlat, dg.nphi, 3 * B) * dg.weights[:, :, None]
        c = _proj(dg, dg.PT, g)  # (ncoef_d, 3B)
        return np.transpose(c.reshape(-1, 3, B), (1, 0, 2)).reshape(-1, B)

    def grid_values_of_cartesian(self, cart):
        """Values (nlat, nphi, 3, B) on :attr:`grid` of the vector fields with Cartesian
        coefficient columns ``cart`` (3·(p + 2)², B) (degree p + 1; one synthesis of the
        three components, for a degree-p VSH field the same values as its VSH synthesis to
        rounding)."""
        cart = np.asarray(cart)
        B = cart.shape[1]
        g = _cartesian_synthesis_grid(self.p)
        c = np.moveaxis(cart.reshape(3, -1, B), 0, 1).reshape(-1, 3 * B)
        return _synth(g, g.P, c).reshape(g.nlat, g.nphi, 3, B)

    def double_values(self, V, cart=None, grid_values=None):
        """Grid values (nlat, nphi, 3, B) of ``D[v]`` (local part included) from VSH
        coefficient columns V (3·ncoef, B): the stored kernels act on the Cartesian
        coefficients of v (degree p + 1, :meth:`velocity_cartesian`). ``cart`` and
        ``grid_values``: those coefficients and v on :attr:`grid`, when the caller has them
        (then V may be None)."""
        if self.D_fun is None:
            raise ValueError("double layer was not assembled")
        if cart is None:
            cart = self.velocity_cartesian(V)
        if grid_values is None:
            V = np.asarray(V)
            grid_values = _vsh_synth(self.grid, V.reshape(3, (self.p + 1) ** 2, V.shape[1]))
        vals = self._sym6_values(self.D_fun, cart, self.D_hi)
        return vals + np.einsum("ijab,ijbk->ijak", self.local, grid_values)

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


#: entries of the VSH-to-Cartesian map below this fraction of its largest are rounding of
#: exact zeros (measured: the map's entries are >= 1.1e-2 of the largest or <= 5.2e-15,
#: p = 16 and 32)
SPARSE_DROP = 1e-12


@lru_cache(maxsize=8)
def _velocity_cartesian_matrix(p):
    """The sparse matrix (3·(p + 2)², 3·(p + 1)²) of :meth:`LayerOperators.velocity_cartesian_of`
    (VSH coefficients to the exact degree-(p + 1) Cartesian ones; about 7 entries per
    row). The VSH of degree l and order m has Cartesian components of degrees l − 1..l + 1
    and orders |m| − 1..|m| + 1, so the columns of one class (component, l mod 3, |m| mod
    3, sign of m) have disjoint supports: 54 probe columns through the transforms give the
    whole map (the entries below :data:`SPARSE_DROP` of the largest, rounding of exact
    zeros, dropped)."""
    l_of, m_of = degree_order(p)
    ld, md = degree_order(p + 1)
    ncoef, ncd = (p + 1) ** 2, (p + 2) ** 2
    comp = np.repeat(np.arange(3), ncoef)
    l3, m3 = np.tile(l_of, 3), np.tile(m_of, 3)
    cls = ((comp * 3 + l3 % 3) * 3 + np.abs(m3) % 3) * 2 + (m3 < 0)  # the probe of each column
    keep = ~((comp > 0) & (l3 == 0))  # the l = 0 Ψ and Φ entries are not unknowns
    probes = np.zeros((3 * ncoef, 54))
    probes[np.flatnonzero(keep), cls[keep]] = 1.0
    out = LayerOperators._velocity_cartesian_transforms(p, probes)  # (3·ncd, 54)
    # each nonzero (row, probe) belongs to the one column of that class whose support
    # holds the row: its degree and |m| are the ones of the row's neighbours congruent to
    # the class's residues
    scale = np.abs(out).max()
    r, k = np.nonzero(np.abs(out) > SPARSE_DROP * scale)
    sign, rest = k % 2, k // 2
    mres, rest = rest % 3, rest // 3
    lres, c = rest % 3, rest // 3
    lr, mr = np.tile(ld, 3)[r], np.tile(np.abs(md), 3)[r]
    lj = lr - 1 + (lres - (lr - 1)) % 3
    ma = mr - 1 + (mres - (mr - 1)) % 3  # |m| of the column (-1: none)
    mj = np.where(sign == 1, -ma, ma)
    ok = (lj >= 0) & (lj <= p) & (ma >= 0) & (ma <= lj) & ~((sign == 1) & (ma == 0))
    j = c * ncoef + lj * lj + lj + mj
    ok &= ~((c > 0) & (lj == 0))
    mat = scipy.sparse.csr_matrix((out[r[ok], k[ok]], (r[ok], j[ok])),
                                  shape=(3 * ncd, 3 * ncoef))
    return mat


@lru_cache(maxsize=16)
def _cartesian_synthesis_grid(p):
    """Degree-(p + 1) synthesis tables on the nodes of ``sphere_grid(p)`` (a grid too coarse
    to analyse that degree, exact for synthesis): an object with ``p, nlat, nphi, P`` as
    :func:`bim.quadrature.synth` reads them."""
    g = qd.sphere_grid(p)
    P = legendre_table(p + 1, g.cost, g.sint)
    P.setflags(write=False)
    return SimpleNamespace(p=p + 1, nlat=g.nlat, nphi=g.nphi, P=P)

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


@lru_cache(maxsize=32)
def _lon_signs(p):
    """Parities ``(−1)^l`` (ncoef,): the coefficient signs under which the stored functional
    of a northern target gives the inverted (southern) one (see :func:`assemble_layers`,
    the stored functionals acting on the unrotated input)."""
    out = np.where(degree_order(p)[0] % 2 == 0, 1.0, -1.0)
    out.setflags(write=False)
    return out


def _inversion_signs(p):
    """Parities ``(−1)^(l+|m|)`` (ncoef,) of the real SH under ``θ -> π−θ``: the coefficient
    signs of the southern functionals (see :func:`assemble_layers`)."""
    l_of, m_of = degree_order(p)
    return (np.where((l_of + np.abs(m_of)) % 2 == 0, 1.0, -1.0),)


def _wigner_lats(blocks, a, transpose):
    """Per-latitude Wigner rotations of a batch: ``blocks`` a list over m latitudes of
    per-degree matrices (:func:`bim.quadrature.apply_wigner`). ``a`` (ncoef, B): every
    latitude's blocks applied to all of a, result (ncoef, m·B) (latitude-major columns);
    ``a`` (ncoef, ..., m, B'): latitude i's blocks applied to ``a[..., i, :]``, same shape.
    One stacked product per degree for all latitudes."""
    m = len(blocks)
    if a.ndim == 2 and m == 1:
        return qd.apply_wigner(blocks[0], a, transpose)
    if np.iscomplexobj(a):  # real blocks on the real view (real and imaginary columns)
        ac = np.ascontiguousarray(a)
        out = _wigner_lats(blocks, ac.view(float), transpose)
        return np.ascontiguousarray(out).view(ac.dtype)
    shared = a.ndim == 2
    if shared:
        a = a.reshape(a.shape[0], 1, a.shape[1])
    n0 = a.shape[0]
    lead = a.shape[1:-2] if not shared else ()
    B = a.shape[-1]
    # (m, ncoef, rest·B): latitude-major stacks for the batched products
    x = a.reshape(n0, 1, B) if shared else np.moveaxis(
        a.reshape(n0, -1, m, B), 2, 0).reshape(m, n0, -1)
    out = np.empty((m, n0, x.shape[-1]))
    for l in range(len(blocks[0])):
        s = slice(l * l, (l + 1) * (l + 1))
        D = np.stack([b[l] for b in blocks])
        if transpose:
            D = np.swapaxes(D, 1, 2)
        np.matmul(D, x[:, s] if not shared else x[s, 0][None], out=out[:, s])
    if shared:  # (m, ncoef, B) -> (ncoef, m·B)
        return np.ascontiguousarray(np.moveaxis(out, 0, 1)).reshape(n0, m * B)
    out = out.reshape((m, n0) + lead + (B,))
    return np.moveaxis(out, 0, -2)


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
    G(−r) = G(r), K(−r) = −K(r) give ``S_fun[k', j'][g] = S_fun[k, j][g∘Z]`` and, on the
    Cartesian components of v, the same ``D_fun[k', j'][w] = D_fun[k, j][w∘Z]`` (K odd, N
    odd); on coefficients ``g∘Z`` multiplies (l, m) by ``(−1)^(l+|m|)``. ``local`` is
    even. The southern latitudes are not stored (``LayerOperators.sym``): the products
    apply the northern functionals to the sign-flipped input as well.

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
    partner, m_of = qd.partner_index(p)
    rho_b, _, NJ_b, _, J_b = radial_geometry(base, a_f[:, None])
    frame = np.ascontiguousarray(np.stack([rg.points, rg.e_theta, rg.e_phi], axis=2)
                                 .reshape(nq, 3, 3))
    alpha = base.phi
    Qz = _rz(alpha)
    a_z = qd.rotate_z(np.broadcast_to(a_f[:, None], (ncoef, nphi)), alpha[None, :])
    use_sym = symmetry == "auto" and nphi % 2 == 0 and is_centro_symmetric(a_f, p)
    nst = (nlat + 1) // 2 if use_sym else nlat  # stored latitudes (LayerOperators.sym)
    # Wigner tables: cached for the degrees of repeated solves; from MIXED_MIN_DEGREE built
    # per target latitude by its worker (100 MB less at p = 64, about 10 ms per latitude)
    big = p >= MIXED_MIN_DEGREE
    wig = None if big else qd.grid_wigner(pd, p, nst)
    wig_split = None if big else qd.grid_wigner_split(pd, p, nst)
    lats = list(range(nst))
    nlo = mixed_split(p)  # columns stored in double precision (the rest: single)
    low = np.complex64 if dtype is complex else np.float32
    Sfun = np.empty((nphi, nst, 6, nlo), dtype=dtype)
    Dfun = np.empty((nphi, nst, 6, nlo), dtype=dtype) if double else None
    Shi = np.empty((nphi, nst, 6, ncoef_d - nlo), dtype=low) if nlo < ncoef_d else None
    Dhi = None if Shi is None or not double else np.empty_like(Shi)
    local = np.empty((nlat, nphi, 3, 3), dtype=dtype) if double else None

    # input rotation Rz(φ_k) (see LayerOperators._rotated, bim.quadrature.rotate_z), to the
    # density degree (velocities use the leading (p + 1)² columns); folded into the stored
    # functionals (:func:`bim._kernels.store_rotated`)
    partner_d, m_d = qd.partner_index(pd)
    rot_c = np.ascontiguousarray(np.cos(m_d[None, :] * alpha[:, None]))
    rot_s = np.ascontiguousarray(np.sin(m_d[None, :] * alpha[:, None]))
    no_hi = np.empty((1, 1, 6, 0), dtype=low)
    ncols = 12 if double else 6  # kernel columns per target: S (and D) components
    budget = ASSEMBLY_CHUNK_BYTES / (2 if big else 1)
    # targets per buffer, counted in real numbers: a complex shape's buffer has twice the
    # bytes (one latitude per kernel call at p = 32: 10% less complex assembly time)
    fit = int(budget // (nq * ncols * 8))
    nthreads = assembly_threads(p, len(lats))
    # serial: consecutive latitudes grouped into batches of targets that fit the buffer;
    # threads: one latitude at a time (the workers balance themselves)
    group = max(1, min(len(lats), fit // nphi)) if nthreads == 1 else 1
    if ASSEMBLY_GROUP is not None:
        group = max(1, min(group, int(ASSEMBLY_GROUP)))
    chunk = max(1, min(group * nphi, fit))

    def work(queue):
        """Assemble groups of target latitudes taken from ``queue`` until it is empty (one
        worker: its own kernel buffers; a worker slowed by other processes simply takes
        fewer). A group of several (consecutive) latitudes is one batch of targets: one
        synthesis, one kernel call and one adjoint transform for all of them (small p,
        where the per-call costs dominate)."""
        tim = dict(geometry=0.0, kernel=0.0, adjoint=0.0)
        WT = np.empty((rg.nphi, rg.nlat, ncols * chunk), dtype=dtype)
        KS = np.empty((nq, 6, chunk) if double else (1, 6, 1), dtype=dtype)
        ws = {}  # the adjoint transforms' buffers, reused (bim.quadrature._workspace)
        while True:
            try:
                G = queue.popleft()  # atomic under the GIL
            except IndexError:
                break
            t1 = time.perf_counter()
            m = len(G)
            j0 = G[0]
            blocks = [([b[0] for b in qd.wigner_y(pd, base.theta[j])] if wig is None
                       else wig[j]) for j in G]
            # (m·nphi, 3, 3): e_z -> targets, target t = (j - j0)·nphi + k
            Q = np.ascontiguousarray(np.concatenate([Qz @ _ry(base.theta[j]) for j in G]))
            c = _wigner_lats([b[:p + 1] for b in blocks], a_z, transpose=True)  # shape at
            # the targets; the loop steps of the transforms whatever the group, so that
            # grouped, threaded and one-latitude assemblies give the same numbers

            def geometry(cols, c=c):
                """ρ, ∂θρ, (1/sinθ)∂φρ (nq, targets) of the targets ``cols``."""
                cc = c[:, cols]
                if ASSEMBLY_FUSED_GEOMETRY and cc.shape[1] <= qd.FEW_COLUMNS:  # one fused
                    # synthesis in the worker's buffers
                    f_q, g_t, g_p = _synth_grad(rg_f, cc, ws=ws)
                    return 1.0 + f_q, g_t, g_p
                few, nt = False, cc.shape[1]
                return (1.0 + _synth(rg_f, rg_f.P, cc, few).reshape(nq, nt),
                        _synth(rg_f, rg_f.dP, cc, few).reshape(nq, nt),
                        _synth(rg_f, rg_f.Ps, m_of[:, None] * cc[partner], few).reshape(nq, nt))

            whole = None if p >= GEOMETRY_BLOCKS_MIN_DEGREE else geometry(slice(0, m * nphi))
            rho_t = rho_b[j0:j0 + m, :, 0].reshape(-1)
            t2 = time.perf_counter()
            for k0 in range(0, m * nphi, chunk):  # blocks of targets (bounded buffers)
                ks = slice(k0, min(m * nphi, k0 + chunk))
                nb = ks.stop - ks.start
                wt = WT[..., :ncols * nb] if nb < chunk else WT
                ksb = KS[..., :nb] if double else KS
                if whole is None:
                    tg = time.perf_counter()
                    rho, g_t, g_p = geometry(ks)
                    tim["geometry"] += time.perf_counter() - tg
                    cols = slice(0, nb)
                else:
                    (rho, g_t, g_p), cols = whole, ks
                t3 = time.perf_counter()
                layer_weights_t_serial(
                    np.ascontiguousarray(rho_t[ks]), np.ascontiguousarray(rho[:, cols]),
                    np.ascontiguousarray(g_t[:, cols]), np.ascontiguousarray(g_p[:, cols]), Wq,
                    np.ascontiguousarray(Q[ks]), frame, rg.nphi, double, wt, ksb, True)
                t4 = time.perf_counter()
                # adjoint transform on the rotated grid (one for all columns), then the
                # rotation back to the original frame: functionals on the density (and
                # velocity) Cartesian coefficients, degree p + 1
                if m == 1:  # the Wigner rotation fused into the Legendre step
                    h = _proj_wigner_t(rg, wt, blocks[0] if wig_split is None
                                       else wig_split[j0], ws, folded=True)
                    # one 2-D transpose (rows (c, k)), then contiguous row copies: 10x
                    # faster than storing the 3-D transpose into the strided destination
                    hT = qd._workspace(ws, "hT", (2 if dtype is complex else 1)
                                       * h.size).view(dtype).reshape(h.shape[::-1])
                    np.copyto(hT, h.T)
                    hT = hT.reshape(ncols, 1, nb, ncoef_d)
                    rows, tk = slice(j0, j0 + 1), ks
                else:  # whole latitudes (chunk >= m·nphi): per-latitude Wigner blocks
                    h = _proj_layers_t(rg, wt, ncols * nb, 0, folded=True)[0]
                    h = _wigner_lats(blocks, h.reshape(ncoef_d, ncols, m, nphi), False)
                    hT = np.ascontiguousarray(h.reshape(ncoef_d, -1).T).reshape(
                        ncols, m, nphi, ncoef_d)
                    rows, tk = slice(j0, j0 + m), slice(0, nphi)
                # (c, j, k, n): stored rotated to act on the unrotated input (Rz(φ_k));
                # complex data on real views
                hv = _real_view(hT)
                for col0, lo_, hi_ in ((0, Sfun, Shi), (6, Dfun, Dhi))[:2 if double else 1]:
                    store_rotated(hv, col0, tk.start, rows.start, rot_c, rot_s, partner_d,
                                  _real_view(lo_), _real_view(no_hi if hi_ is None else hi_),
                                  2 if dtype is complex else 1)
                if double:
                    Ks = np.moveaxis(ksb.sum(axis=0)[_SYM9], 0, 1).reshape(nb, 3, 3)
                    loc = (-np.einsum("kia,kab,kcb->kic", Q[ks], Ks, Q[ks]) - 0.5 * np.eye(3))
                    if m == 1:
                        local[j0, ks] = loc
                    else:
                        local[j0:j0 + m] = loc.reshape(m, nphi, 3, 3)
                t5 = time.perf_counter()
                tim["kernel"] += t4 - t3
                tim["adjoint"] += t5 - t4
            tim["geometry"] += t2 - t1
        return tim

    queue = deque(tuple(lats[i:i + group]) for i in range(0, len(lats), group))
    if nthreads == 1:
        parts = [work(queue)]
    else:  # numpy and the kernel drop the GIL; latitudes handed out one at a time
        with ThreadPoolExecutor(nthreads) as ex:
            parts = list(ex.map(work, [queue] * nthreads))
    tim = {key: sum(t[key] for t in parts) for key in parts[0]}  # thread-seconds
    tim["threads"] = nthreads
    tim["groups"] = len(range(0, len(lats), group))
    if use_sym and double:  # the local part of the southern targets (see Notes)
        half = nlat // 2
        south = np.arange(nlat - 1, nlat - 1 - half, -1)
        kk = (np.arange(nphi) + nphi // 2) % nphi
        local[south[:, None], kk[None, :]] = local[:half]
    tim["symmetry"] = bool(use_sym)
    tim["total"] = time.perf_counter() - t0
    return LayerOperators(p, q, base, Sfun, Dfun, local, NJ_b[..., 0].reshape(-1, 3),
                          J_b[..., 0].reshape(-1), rot_c, rot_s, tim, sym=bool(use_sym),
                          S_hi=Shi, D_hi=Dhi)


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
