"""Dense Galerkin matrices of the solver's linear systems and their LU factorisation.

The matrix-free operators of :mod:`bim.saddle` applied to all unit vectors at once, with
the batch axis last: every map here equals the corresponding one-vector map of the solver
column by column (tested by ``A @ x == apply_A(x)``). Unknowns ``x = [v, z]``: v the VSH
coefficients (3·ncoef, radial/Ψ/Φ component-major, :mod:`bim.quadrature`), z the SH
coefficients of the tension (ncoef), z[0] carrying the uniform part.

:func:`system_matrix` assembles the whole Galerkin matrix of a preparation (the saddle-point
matrix on ``[v, z]``, or the λ = 1 tension Schur complement); ``_factor`` LU-factorises it
once per tension mode (cached on the preparation, with the mean-tension column scaled as in
:mod:`bim.solver`), and ``_lu_solve`` applies the factors.
"""

import time
import warnings
from functools import lru_cache

import numpy as np
import scipy.linalg

from . import fields as fl
from . import operators as op
from . import quadrature as qd
from .constraint import _Y00, _rows
from .sh import get_grid

__all__ = ["tension_force_batch", "density_batch", "single_batch", "double_batch",
           "constraint_batch", "COLUMN_CHUNK", "TABLE_MAX_DEGREE", "tension_force_matrix",
           "double_matrix", "constraint_matrix", "system_matrix", "SINGULAR_PIVOT_RATIO"]


#: columns processed at once (bounds the memory of the fine-grid batches).
COLUMN_CHUNK = 256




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
    c = fl._proj(grid, grid.PT, g)  # (ncoef, 3B)
    return np.transpose(c.reshape(-1, 3, B), (1, 0, 2)).reshape(-1, B)


def single_batch(ops, dens):
    """VSH coefficients (3·ncoef, B) of S[σ] from density coefficients (3·ncoef, B)."""
    grid = ops.grid
    vals = ops.single_values(dens)
    return fl._vsh_proj(grid, vals * grid.weights[:, :, None, None]).reshape(
        -1, dens.shape[1])


def double_batch(ops, V):
    """VSH coefficients (3·ncoef, B) of D[v] for VSH coefficient columns V (3·ncoef, B)."""
    grid = ops.grid
    vals = ops.double_values(V)
    return fl._vsh_proj(grid, vals * grid.weights[:, :, None, None]).reshape(-1, V.shape[1])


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
        vg = fl._vsh_synth(vgrid, Vs.reshape(3, -1, c)).reshape(n, 3 * c)
        flat, restore = g1._split_columns(g1.analysis(vg), g1.ncoef)
        acos, asin = g1._coeffs_to_fourier(flat, dtab)
        g_t = restore(g1._fourier_to_grid(acos, asin)).reshape(n, 3, c)
        bcos, bsin = g1._coeffs_to_fourier(flat, stab)
        g_p = restore(g1._fourier_to_grid(m * bsin, -m * bcos)).reshape(n, 3, c)
        div = np.einsum("ni,nic->nc", a_t, g_t) + np.einsum("ni,nic->nc", a_p, g_p)
        out.append(sg.grid.analysis(div))
    return np.concatenate(out, axis=1)


# ------------------------------------------------------------------ whole matrices
# The dense system matrix applies the batched maps above to identity matrices. Their
# shape-independent first steps (the synthesis of every unit coefficient vector on the
# grids, its Cartesian coefficients, the derivatives of the Cartesian components) give
# the same tables for every shape of a degree: they are cached here, and only the shape's
# own steps run per matrix. Same operations column by column as the batched maps, so the
# matrices agree with them to rounding (tests/test_bim_speed_dense.py).


#: largest degree whose unit-vector tables are cached (p = 12: 38 MB for the three kinds;
#: the tables grow as p⁴); above it the matrices are built by the batched maps
TABLE_MAX_DEGREE = 12


def _readonly(*arrays):
    for a in arrays:
        a.setflags(write=False)
    return arrays


@lru_cache(maxsize=4)
def _tension_tables(p, q):
    """The non-uniform unit tensions ``Y_k`` (k ≥ 1; column 0 zero) on the degree-q surface
    grid (n, ncoef) and their unit-sphere gradients ``∇_S Y_k`` (n, 3, ncoef), as
    :meth:`bim.surface.Surface.surface_gradient` forms them (analysis on the grid's degree
    q, then the gradient)."""
    grid = get_grid(p, q + 1, 2 * q + 2)
    dgrid = grid if q == p else get_grid(q, q + 1, 2 * q + 2)
    eye = np.eye((p + 1) ** 2)
    eye[0, 0] = 0.0
    Z = grid.synthesis(eye)
    return _readonly(Z, dgrid.gradient(dgrid.analysis(Z)))


def tension_force_matrix(sg):
    """:func:`tension_force_batch` of the identity (n_g, 3, ncoef): the tension forces of
    the unit tension coefficients on ``sg.grid``."""
    p, q = sg.degree, sg.upsample
    if p > TABLE_MAX_DEGREE:
        return tension_force_batch(sg, np.eye((p + 1) ** 2))
    Z, grad = _tension_tables(p, q)
    zbar = np.zeros((p + 1) ** 2)
    zbar[0] = _Y00
    normal = 2.0 * Z * sg.H[:, None] + 2.0 * zbar[None, :] * (sg.H + 1.0)[:, None]
    return normal[:, None, :] * sg.N[:, :, None] + sg._project_tangent(grad)


@lru_cache(maxsize=4)
def _velocity_tables(p):
    """Cartesian coefficients (3·(p + 2)², nv) and grid values on the degree-p grid
    (nlat, nphi, 3, nv) of the unit VSH coefficient vectors (nv = 3·(p + 1)²)."""
    nv = 3 * (p + 1) ** 2
    eye = np.eye(nv)
    cart = op.LayerOperators.velocity_cartesian_of(p, eye)
    vals = fl._vsh_synth(qd.sphere_grid(p), eye.reshape(3, -1, nv))
    return _readonly(cart, vals)


def double_matrix(ops):
    """:func:`double_batch` of the identity (3·ncoef, 3·ncoef): the Galerkin matrix of D."""
    p = ops.p
    nv = 3 * (p + 1) ** 2
    if p > TABLE_MAX_DEGREE:
        return double_batch(ops, np.eye(nv))
    cart, v = _velocity_tables(p)
    vals = ops.double_values(None, cart=cart, grid_values=v)
    grid = ops.grid
    return fl._vsh_proj(grid, vals * grid.weights[:, :, None, None]).reshape(-1, nv)


@lru_cache(maxsize=4)
def _constraint_tables(p, nlat, nphi):
    """ê_θ and ê_φ derivatives (n, 3, nv) of the Cartesian components of the unit VSH
    coefficient vectors on the ``nlat × nphi`` grid (as :func:`constraint_batch` forms
    them: degree p + 1, exact)."""
    nv = 3 * (p + 1) ** 2
    vgrid = qd.sphere_grid(p, nlat, nphi)
    g1 = get_grid(p + 1, nlat, nphi)
    n = nlat * nphi
    dtab, stab = g1._gradient_tables()
    m = np.arange(g1.degree + 1, dtype=float)[:, None, None]
    g_t = np.empty((n, 3, nv))
    g_p = np.empty((n, 3, nv))
    for s in range(0, nv, COLUMN_CHUNK):
        Vs = np.eye(nv)[:, s:s + COLUMN_CHUNK]
        c = Vs.shape[1]
        vg = fl._vsh_synth(vgrid, Vs.reshape(3, -1, c)).reshape(n, 3 * c)
        flat, restore = g1._split_columns(g1.analysis(vg), g1.ncoef)
        acos, asin = g1._coeffs_to_fourier(flat, dtab)
        g_t[:, :, s:s + c] = restore(g1._fourier_to_grid(acos, asin)).reshape(n, 3, c)
        bcos, bsin = g1._coeffs_to_fourier(flat, stab)
        g_p[:, :, s:s + c] = restore(g1._fourier_to_grid(m * bsin, -m * bcos)).reshape(n, 3, c)
    return _readonly(g_t, g_p)


def constraint_matrix(sg, vgrid):
    """:func:`constraint_batch` of the identity (ncoef, 3·ncoef)."""
    p = vgrid.p
    nv = 3 * (p + 1) ** 2
    if p > TABLE_MAX_DEGREE:
        return constraint_batch(sg, vgrid, np.eye(nv))
    g1 = get_grid(p + 1, sg.grid.nlat, sg.grid.nphi)
    Pw = (sg.J / sg.u)[:, None, None] * (np.eye(3)[None] - sg.N[:, :, None] * sg.N[:, None, :])
    a_t = np.einsum("nij,nj->ni", Pw, g1._e_theta)
    a_p = np.einsum("nij,nj->ni", Pw, g1._e_phi)
    g_t, g_p = _constraint_tables(p, sg.grid.nlat, sg.grid.nphi)
    div = np.einsum("ni,nic->nc", a_t, g_t) + np.einsum("ni,nic->nc", a_p, g_p)
    return sg.grid.analysis(div)


# ------------------------------------------------------------------ the system matrix
#: LU pivot ratio below which the system counts as singular (a few hundred ulps).
SINGULAR_PIVOT_RATIO = 1e-13


def _single_tension_matrix(P):
    """VSH coefficients (3·ncoef, ncoef) of S[T z] for the unit tension coefficients."""
    ncoef = (P.degree + 1) ** 2
    if P.degree <= TABLE_MAX_DEGREE:  # the tension forces from cached tables
        return single_batch(P.ops, density_batch(P.dgrid, tension_force_matrix(P.sg)))
    cols = []
    for s in range(0, ncoef, COLUMN_CHUNK):
        eye = np.eye(ncoef)[:, s:s + COLUMN_CHUNK]
        F = tension_force_batch(P.sg, eye)
        cols.append(single_batch(P.ops, density_batch(P.dgrid, F)))
    return np.concatenate(cols, axis=1)


def system_matrix(P, free):
    """Dense matrix of the linear system solved for ``P`` (free or prescribed tension).

    λ = 1 shortcut: the Schur complement on the tension rows; otherwise the full
    saddle-point matrix on ``[v, z]``. Equal column by column to the matrix-free operator.
    """
    ncoef = (P.degree + 1) ** 2
    nv = 3 * ncoef
    ST = _single_tension_matrix(P)
    if P.shortcut:
        rows = _rows(P, free)
        return constraint_batch(P.sg, P.grid, ST[:, rows])[rows]  # not the identity
    lam = P.lam
    Avv = (1.0 + lam) * np.eye(nv, dtype=ST.dtype)
    if lam != 1.0:
        Avv = Avv - 2.0 * (1.0 - lam) * double_matrix(P.ops)
        Avv = Avv + (1.0 - lam) * np.outer(P.c_N.reshape(-1), P.phi_N.reshape(-1))
    A = np.zeros((nv + ncoef, nv + ncoef), dtype=np.result_type(Avv, ST))
    A[:nv, :nv] = Avv
    A[:nv, nv:] = -2.0 * ST
    A[nv:, :nv] = constraint_matrix(P.sg, P.grid)
    dummy = [ncoef, 2 * ncoef]  # l = 0 entries of Ψ and Φ: identity rows, zero columns
    A[:, dummy] = 0.0
    A[dummy, :] = 0.0
    A[dummy, dummy] = 1.0
    if not free:
        A[nv] = 0.0
        A[nv, nv] = 1.0
    return A


def _zbar_index(P):
    """Position of the mean-tension unknown in the free-tension system."""
    return 0 if P.shortcut else 3 * (P.degree + 1) ** 2


def _factor(P, free):
    """LU factors of :func:`system_matrix` (mean-tension column scaled by ``P.zbar_scale``
    for free tension), built on first use and cached on P with the matrix; None when the
    system is singular (then GMRES solves it)."""
    if free not in P._lu:
        t = time.perf_counter()
        A = system_matrix(P, free)
        if free:  # the scaled mean-tension unknown (see prepare)
            A[:, _zbar_index(P)] /= P.zbar_scale
        if not np.all(np.isfinite(A)):
            raise ValueError("the system matrix has non-finite entries (degenerate surface?)")
        with warnings.catch_warnings():  # an exactly zero pivot is handled below
            warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)
            lu = scipy.linalg.lu_factor(A, check_finite=False)
        piv = np.abs(np.diag(lu[0]))
        # an exactly singular system (the sphere's free mean tension: any Z̄ solves it,
        # its column vanishes) is left to GMRES, which picks the Krylov solution
        P._lu[free] = None if piv.min() <= SINGULAR_PIVOT_RATIO * piv.max() else lu
        P._matrix[free] = A  # the residual of an LU solve, without a matrix-free product
        P.timings["factor"] += time.perf_counter() - t
    return P._lu[free]


def _lu_solve(lu, b):
    """Solve with the LU factors ``lu``; a complex b on real factors part by part."""
    if np.iscomplexobj(b) and not np.iscomplexobj(lu[0]):
        return (scipy.linalg.lu_solve(lu, b.real, check_finite=False)
                + 1j * scipy.linalg.lu_solve(lu, b.imag, check_finite=False))
    return scipy.linalg.lu_solve(lu, b, check_finite=False)
