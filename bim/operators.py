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

* ``S_rows`` (3n × 3·ncoef): the velocity at the target grid points from the Cartesian SH
  coefficients (component-major) of the density σ (the area element J is inside);
* ``D_rows`` (3n × 3·ncoef): the integral part ``∫ K (v(x') ...) N dA'`` at the targets from
  the VSH coefficients of v, and ``local`` (nlat, nphi, 3, 3), the pointwise matrix
  ``−Σ_q K N J W − ½ I`` that multiplies v(x) (applied on the fly);
* the Galerkin projection onto VSH over the targets is applied after each product.
"""

import time
from dataclasses import dataclass, field

import numpy as np

from . import quadrature as qd
from ._kernels import layer_weights_t, layer_weights_t_serial
from .sh import degree_order

__all__ = ["LayerOperators", "assemble_layers", "radial_geometry", "sphere_blocks",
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


@dataclass
class LayerOperators:
    """Assembled layer operators (see module docstring) and assembly timings.

    ``S_rows`` (3n × 3·ncoef) gives the single layer at the n target grid points (rows
    ordered target-major, then Cartesian component) from the Cartesian SH coefficients of
    the density; ``D_rows`` (3n × 3·ncoef) the integral part of the double layer from the
    VSH coefficients of v. The Galerkin (VSH) projection over the targets is applied to the
    product, which is cheaper than storing the projected matrices.
    """

    p: int
    q: int
    grid: object
    S_rows: np.ndarray
    D_rows: object
    local: object
    NJ: np.ndarray
    J: np.ndarray
    timings: dict = field(default_factory=dict)

    def single_from_coeffs(self, density_coeffs):
        """VSH coefficients (3, ncoef) of ``S[σ]`` from σ's Cartesian coefficients (3·ncoef,)."""
        vals = (self.S_rows @ np.asarray(density_coeffs).reshape(-1)).reshape(-1, 3)
        return vsh_analysis(self.grid, vals)

    def single(self, sigma):
        """VSH coefficients (3, ncoef) of ``S[σ]`` for a density σ (n, 3) on the grid."""
        return self.single_from_coeffs(cart_analysis(self.grid, sigma))

    def double(self, v_vsh):
        """VSH coefficients (3, ncoef) of ``D[v]`` for v given by VSH coefficients."""
        if self.D_rows is None:
            raise ValueError("double layer was not assembled")
        vals = (self.D_rows @ np.asarray(v_vsh).reshape(-1)).reshape(self.grid.nlat,
                                                                      self.grid.nphi, 3)
        v = vsh_synthesis(self.grid, v_vsh).reshape(self.grid.nlat, self.grid.nphi, 3)
        vals = vals + np.einsum("ijab,ijb->ija", self.local, v)
        return vsh_analysis(self.grid, vals.reshape(-1, 3))

    def galerkin_single(self):
        """The dense Galerkin matrix (3·ncoef × 3·ncoef) of the single layer."""
        rows = self.S_rows.reshape(self.grid.nlat, self.grid.nphi, 3, -1)
        return _vsh_proj(self.grid, rows * self.grid.weights[:, :, None, None]).reshape(
            3 * (self.p + 1) ** 2, -1)


def assemble_layers(f_coeffs, p, q=None, double=True):
    """Assemble the Galerkin layer operators of the surface ``R = x(1 + f)``.

    Parameters
    ----------
    f_coeffs : (ncoef,) real or complex SH coefficients of f (degree p, bim.sh convention).
    p : int, band limit of shape, densities and velocity.
    q : int, optional, degree of the rotated quadrature grid (default p).
    double : bool, also assemble the double layer.

    Returns
    -------
    LayerOperators
    """
    q = p if q is None else int(q)
    a_f = np.asarray(f_coeffs)
    ncoef = (p + 1) ** 2
    if a_f.shape != (ncoef,):
        raise ValueError(f"f_coeffs must have shape ({ncoef},), got {a_f.shape}")
    dtype = complex if np.iscomplexobj(a_f) else float
    t0 = time.perf_counter()
    base = qd.sphere_grid(p)
    rg, W = qd.rotated_grid(q, p)
    nlat, nphi = base.nlat, base.nphi
    nq = rg.nlat * rg.nphi
    Wq = np.repeat(W, rg.nphi)
    wig = qd.grid_wigner(p)
    partner, m_of = qd.partner_index(p)
    cz = np.cos(-m_of[:, None] * base.phi[None, :])  # Rz(−φ_k) on coefficients (ncoef, nphi)
    sz = np.sin(-m_of[:, None] * base.phi[None, :])
    l_of, _ = degree_order(p)
    rho_b, _, NJ_b, _, J_b = radial_geometry(base, a_f[:, None])
    Srow = np.empty((nlat, nphi, 3, 3 * ncoef), dtype=dtype)
    Drow = np.empty((nlat, nphi, 3, 3 * ncoef), dtype=dtype) if double else None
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
    for j in range(nlat):
        t1 = time.perf_counter()
        blocks = wig[j]
        Q = np.ascontiguousarray(Qz @ _ry(base.theta[j]))  # (nphi, 3, 3): e_z -> targets
        c = qd.apply_wigner(blocks, qd.rotate_z(np.broadcast_to(a_f[:, None], (ncoef, nphi)),
                                                alpha[None, :]), transpose=True)
        rho = 1.0 + _synth(rg, rg.P, c).reshape(nq, nphi)
        g_t = _synth(rg, rg.dP, c).reshape(nq, nphi)
        g_p = _synth(rg, rg.Ps, m_of[:, None] * c[partner]).reshape(nq, nphi)  # (1/sinθ)∂φ
        rho_t = np.ascontiguousarray(rho_b[j, :, 0])
        t2 = time.perf_counter()
        kernel(rho_t, rho, g_t, g_p, Wd, Q.astype(dtype), frame, rg.nphi, double, WT, KS)
        t3 = time.perf_counter()
        # adjoint transforms on the rotated grid (one shared Fourier step for S and D)
        h, hv = _proj_layers_t(rg, WT, 6 * nphi, 3 * nphi if double else 0)
        # single layer: functional on the original-frame density coefficients
        h = qd.apply_wigner(blocks, h, transpose=False).reshape(ncoef, 6, nphi)
        h = cz[:, None, :] * h + sz[:, None, :] * h[partner]  # Rz(−φ_k) per target k
        Srow[j] = np.transpose(h[:, _SYM9, :], (2, 1, 0)).reshape(nphi, 3, -1)
        if double:
            hv = qd.apply_wigner(blocks, np.moveaxis(hv, 1, 0).reshape(ncoef, 9 * nphi),
                                 transpose=False).reshape(ncoef, 3, 3, nphi)  # (·, vsh, i, k)
            hv = cz[:, None, None, :] * hv + sz[:, None, None, :] * hv[partner]
            Drow[j] = np.transpose(hv, (3, 2, 1, 0)).reshape(nphi, 3, -1)
            Ks = np.moveaxis(KS.sum(axis=0)[_SYM9], 0, 1).reshape(nphi, 3, 3)
            local[j] = -np.einsum("kia,kab,kcb->kic", Q, Ks, Q) - 0.5 * np.eye(3)
        t4 = time.perf_counter()
        tim["geometry"] += t2 - t1
        tim["kernel"] += t3 - t2
        tim["adjoint"] += t4 - t3
    tim["total"] = time.perf_counter() - t0
    S_rows = Srow.reshape(3 * nlat * nphi, 3 * ncoef)
    D_rows = Drow.reshape(3 * nlat * nphi, 3 * ncoef) if double else None
    return LayerOperators(p, q, base, S_rows, D_rows, local, NJ_b[..., 0].reshape(-1, 3),
                          J_b[..., 0].reshape(-1), tim)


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
