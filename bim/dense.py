"""Dense Galerkin matrices of the solver's linear systems (for direct LU solves).

The matrix-free operators of :mod:`bim.solver` applied to all unit vectors at once, with
the batch axis last: every map here equals the corresponding one-vector map of the solver
column by column (tested by ``A @ x == apply_A(x)``). Unknowns ``x = [v, z]``: v the VSH
coefficients (3·ncoef, radial/Ψ/Φ component-major, :mod:`bim.quadrature`), z the SH
coefficients of the tension (ncoef), z[0] carrying the uniform part.
"""

import numpy as np

from . import operators as op
from .sh import get_grid

__all__ = ["tension_force_batch", "density_batch", "single_batch", "double_batch",
           "constraint_batch", "COLUMN_CHUNK"]

#: columns processed at once (bounds the memory of the fine-grid batches).
COLUMN_CHUNK = 256

_Y00 = 1.0 / np.sqrt(4.0 * np.pi)


def tension_force_batch(sg, zc):
    """Tension force (n_g, 3, B) on ``sg.grid`` of the tension coefficients zc (ncoef, B).

    Same split as :func:`bim.force.tension_force` with the uniform-tension trick: the
    uniform part ``zc[0]·Y00`` enters as ``2 Z̄ (H + 1) N``.
    """
    zc = np.array(zc, copy=True)
    zbar = zc[0] * _Y00
    zc[0] = 0.0
    Z = sg.grid.synthesis(zc)  # (n_g, B)
    normal = 2.0 * Z * sg.H[:, None] + 2.0 * zbar[None, :] * (sg.H + 1.0)[:, None]
    return normal[:, None, :] * sg.N[:, :, None] + sg.surface_gradient(Z)


def density_batch(grid, F):
    """Cartesian SH coefficients (3·ncoef, B) (component-major) of forces F (n, 3, B), to
    the band limit of ``grid`` (the solver passes its density grid, degree p + 1)."""
    B = F.shape[2]
    g = np.asarray(F).reshape(grid.nlat, grid.nphi, 3 * B) * grid.weights[:, :, None]
    c = op._proj(grid, grid.PT, g)  # (ncoef, 3B)
    return np.transpose(c.reshape(-1, 3, B), (1, 0, 2)).reshape(-1, B)


def single_batch(ops, dens):
    """VSH coefficients (3·ncoef, B) of S[σ] from density coefficients (3·ncoef, B)."""
    grid = ops.grid
    vals = ops.single_values(dens)
    return op._vsh_proj(grid, vals * grid.weights[:, :, None, None]).reshape(
        -1, dens.shape[1])


def double_batch(ops, V):
    """VSH coefficients (3·ncoef, B) of D[v] for VSH coefficient columns V (3·ncoef, B)."""
    grid = ops.grid
    vals = ops.double_values(V)
    return op._vsh_proj(grid, vals * grid.weights[:, :, None, None]).reshape(-1, V.shape[1])


def constraint_batch(sg, vgrid, V):
    """Galerkin inextensibility ``∫ Y_k J div_Σ v d²x`` (ncoef, B) for V (3·ncoef, B).

    ``vgrid`` is the :class:`bim.quadrature.SphereGrid` at the nodes of ``sg.grid``. Same
    numbers as ``sg.surface_divergence`` (to rounding) at a third of the memory traffic:
    ``J div_Σ v = Σ_i a_i · ∇_S v_i`` with ``a_i = (J/u)(e_i − N N_i)``, so only the
    ê_θ and ê_φ derivatives of the Cartesian components are formed; the components have
    degree ≤ p + 1, and are analysed and differentiated exactly at that band limit.
    """
    B = V.shape[1]
    g1 = get_grid(vgrid.p + 1, sg.grid.nlat, sg.grid.nphi)
    n = sg.grid.n
    Pw = (sg.J / sg.u)[:, None, None] * (np.eye(3)[None] - sg.N[:, :, None] * sg.N[:, None, :])
    a_t = np.einsum("nij,nj->ni", Pw, g1._e_theta)
    a_p = np.einsum("nij,nj->ni", Pw, g1._e_phi)
    dtab, stab = g1._gradient_tables()
    m = np.arange(g1.degree + 1, dtype=float)[:, None, None]
    out = []
    for s in range(0, B, COLUMN_CHUNK):
        Vs = V[:, s:s + COLUMN_CHUNK]
        c = Vs.shape[1]
        vg = op._vsh_synth(vgrid, Vs.reshape(3, -1, c)).reshape(n, 3 * c)
        flat, restore = g1._split_columns(g1.analysis(vg), g1.ncoef)
        acos, asin = g1._coeffs_to_fourier(flat, dtab)
        g_t = restore(g1._fourier_to_grid(acos, asin)).reshape(n, 3, c)
        bcos, bsin = g1._coeffs_to_fourier(flat, stab)
        g_p = restore(g1._fourier_to_grid(m * bsin, -m * bcos)).reshape(n, 3, c)
        div = np.einsum("ni,nic->nc", a_t, g_t) + np.einsum("ni,nic->nc", a_p, g_p)
        out.append(sg.grid.analysis(div))
    return np.concatenate(out, axis=1)
