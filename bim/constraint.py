"""The local inextensibility constraint and the tension force of the tension unknowns.

The tension z (SH coefficients, degree p; z[0] carries the uniform part Z̄) is the Lagrange
multiplier of the Galerkin inextensibility ``∫ Y_k J div_Σ v d²x = 0``
(docs/conventions.md §6). Both of its maps in the saddle-point system of :mod:`bim.saddle`
are here, on the geometry grid of a :class:`bim.solver.Prepared` ``P``: the constraint
applied to a velocity (:func:`_constraint`, its weights :func:`_constraint_weights`, its
degree-0 row :func:`_area_row`, the tension rows solved for :func:`_rows`) and the force of
a tension (:func:`_tforce`). :mod:`bim._product` fuses both into its kernels.
"""

import numpy as np

from . import fields as fl
from . import quadrature as qd

__all__ = []


_Y00 = 1.0 / np.sqrt(4.0 * np.pi)


def _rows(P, free):
    """The tension unknowns solved for: all (free tension), or all but the mean (prescribed)."""
    ncoef = (P.degree + 1) ** 2
    return np.arange(ncoef) if free else np.arange(1, ncoef)


def _geometry_tables(P, degree):
    """The degree-``degree`` transforms (:class:`bim.quadrature.SphereGrid`) on the geometry
    grid's nodes."""
    g = P.sg.grid
    return qd.sphere_grid(degree, g.nlat, g.nphi)


def _constraint_weights(P):
    """``a_θ = Pw ê_θ`` and ``a_φ = Pw ê_φ`` (n_g, 3), ``Pw = (J/u)(I − N Nᵀ)`` on the
    geometry grid (computed once per preparation)."""
    if P._pw is None:
        sg = P.sg
        g1 = _geometry_tables(P, P.degree + 1)
        n = sg.grid.n
        Pw = (sg.J / sg.u)[:, None, None] * (np.eye(3)[None]
                                             - sg.N[:, :, None] * sg.N[:, None, :])
        P._pw = (np.einsum("nij,nj->ni", Pw, g1.e_theta.reshape(n, 3)),
                 np.einsum("nij,nj->ni", Pw, g1.e_phi.reshape(n, 3)))
    return P._pw


def _constraint(P, v, cart=None):
    """Galerkin inextensibility ``∫ Y_k J div_Σ v d²x`` (ncoef,) of the VSH coefficients v
    (3, ncoef): ``J div_Σ v = Σ_i a_i · ∇_S v_i`` with ``a_i = (J/u)(e_i − N N_i)``
    (:meth:`bim.surface.Surface.surface_divergence`; as :func:`bim.dense.constraint_batch`),
    the ê_θ and ê_φ derivatives of the Cartesian components from their exact
    degree-(p + 1) coefficients ``cart`` (:meth:`bim.operators.LayerOperators.
    velocity_cartesian`, computed when not given)."""
    ncd = (P.degree + 2) ** 2
    if cart is None:
        cart = P.ops.velocity_cartesian(np.asarray(v).reshape(-1, 1))
    g1 = _geometry_tables(P, P.degree + 1)
    a_t, a_p = _constraint_weights(P)
    c = cart.reshape(3, ncd).T  # (ncd, 3)
    _, g_t, g_p = fl._synth_grad(g1, c, value=False)  # ∂θ and (1/sinθ)∂φ, (n, 3)
    return P.sg.grid.analysis(np.sum(a_t * g_t, axis=1) + np.sum(a_p * g_p, axis=1))


def _area_row(P):
    """The degree-0 row of :func:`_constraint` (the total area rate ``Y00 ∫ J div_Σ v
    d²x``) as a functional on v's VSH coefficients (3, ncoef): the adjoint of its
    transforms (synthesis and projection swap), the l = 0 Ψ and Φ entries zero."""
    p = P.degree
    g1 = _geometry_tables(P, p + 1)
    a_t, a_p = _constraint_weights(P)
    u = (_Y00 * P.sg.grid.weights)[:, None]  # coefficient 0 of the analysis
    shape = (g1.nlat, g1.nphi, 3)
    partner, m_of = qd.partner_index(p + 1)
    ct = fl._proj(g1, g1.dPT, (u * a_t).reshape(shape))  # (ncd, 3)
    cp = fl._proj(g1, g1.PsT, (u * a_p).reshape(shape))
    cbar = ct - m_of[:, None] * cp[partner]  # adjoint of c -> m c[partner]
    # adjoint of velocity_cartesian: projection (with weights) after a VSH synthesis
    dg = qd.sphere_grid(p + 1)
    g = fl._synth(dg, dg.P, cbar).reshape(dg.nlat, dg.nphi, 3) * dg.weights[:, :, None]
    row = fl._vsh_proj(qd.sphere_grid(p, p + 2, 2 * p + 4), g[..., None])[..., 0]
    row[1:, 0] = 0.0
    return row


def _tforce(P, z):
    """Tension force (n_g, 3) on the geometry grid of the tension coefficients z:
    :func:`bim.force.tension_force` of ``Z = Σ_{k≥1} z_k Y_k`` with ``Z̄ = z_0 Y00``, the
    unit-sphere gradient of Z taken from its coefficients at degree p (Z has degree p, so
    this equals the surface's analysis-then-gradient on its finer grid to rounding, at a
    fraction of the transforms)."""
    zc = np.asarray(z).copy()
    zbar = zc[0] * _Y00
    zc[0] = 0.0
    sg = P.sg
    gz = _geometry_tables(P, P.degree)
    Z, grad = _value_and_gradient(gz, zc)
    normal = 2.0 * Z * sg.H + 2.0 * zbar * (sg.H + 1.0)
    return normal[:, None] * sg.N + sg._project_tangent(grad)


def _value_and_gradient(grid, a):
    """Values (n,) and unit-sphere gradient (n, 3) on ``grid`` (a
    :class:`bim.quadrature.SphereGrid`) of the scalar with coefficients a (ncoef,)."""
    n = grid.nlat * grid.nphi
    Z, g_t, g_p = fl._synth_grad(grid, np.asarray(a)[:, None])
    return Z.reshape(n), (grid.e_theta.reshape(n, 3) * g_t + grid.e_phi.reshape(n, 3) * g_p)
