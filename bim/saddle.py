"""The saddle-point system of a solve on the unknowns ``x = [v, z]``, and its linear solve.

Equation (docs/conventions.md §5-6): with v the VSH coefficients of the membrane velocity
and z the SH coefficients of the tension (:mod:`bim.constraint`),

    (1+λ) v − 2 S[T z] − 2(1−λ) D[v] + (1−λ) N ⟨v·N⟩ = 2 u∞ + 2 S[κ f_b + Z̄ T 1],
    C v = 0,

T the tension force, C the inextensibility constraint, ⟨·⟩ the area mean (the Wielandt term
of :mod:`bim.solver`). Here: the operators ``A x`` (:func:`_full_ops`, by the fused kernels
of :mod:`bim._product` where they apply; λ = 1: the tension Schur complement ``C S T``,
:func:`_schur_ops`) with the unit-sphere preconditioner (:func:`_tension_blocks`) and its
mean-tension correction (:func:`_zbar_coupling`), the right-hand side
(:func:`_right_hand_side`), and the solve by dense LU (:mod:`bim.dense`) or GMRES
(:mod:`bim.krylov`), :func:`_linear_solve`. ``P`` is a :class:`bim.solver.Prepared`.
"""

import time
from functools import lru_cache

import numpy as np

from . import _product
from . import dense as dn
from . import fields as fl
from . import operators as op
from .constraint import _Y00, _area_row, _constraint, _rows, _tforce
from .force import bending_force, tension_force
from .krylov import gmres
from .sh import degree_order

__all__ = ["ZBAR_SCHUR_MIN"]


@lru_cache(maxsize=64)
def _tension_blocks(lam, p):
    """Unit-sphere inverse blocks for (v_r, v_Ψ, z) per degree, and the Φ scalars (cached,
    read-only: a λ_c search prepares thousands of shapes at a few (λ, p))."""
    out = _tension_blocks_uncached(lam, p)
    for a in out:
        a.setflags(write=False)
    return out


def _tension_blocks_uncached(lam, p):
    inv3 = np.zeros((p + 1, 3, 3))
    tor = np.zeros(p + 1)
    schur = np.zeros(p + 1)
    for l in range(p + 1):
        S2, s_phi, D2, d_phi = op.sphere_blocks(l)
        if l == 0:
            inv3[0] = np.diag([1.0 / (1.0 + lam), 1.0, 1.0])
            tor[0] = 1.0
            schur[0] = 1.0
            continue
        sL = np.sqrt(l * (l + 1.0))
        A = (1.0 + lam) * np.eye(2) - 2.0 * (1.0 - lam) * D2
        t = np.array([-2.0, sL])  # tension force of Z = Y_lm on the unit sphere
        c = np.array([2.0, -sL])  # div_S on the unit sphere
        M = np.zeros((3, 3))
        M[:2, :2] = A
        M[:2, 2] = -2.0 * S2 @ t
        M[2, :2] = c
        inv3[l] = np.linalg.inv(M)
        tor[l] = 1.0 / ((1.0 + lam) - 2.0 * (1.0 - lam) * d_phi)
        schur[l] = 1.0 / (c @ S2 @ t)  # λ = 1: C S T on the unit sphere
    return inv3, tor, schur


def _single(P, F):
    """VSH coefficients (3, ncoef) of S[F] for a force F (n_g, 3) on the geometry grid."""
    fused = _product.fused_product(P)
    if _product.applies(fused, P, F):
        return _product.single_fused(fused, P, F)
    return P.ops.single_from_coeffs(fl.cart_analysis(P.dgrid, F).reshape(-1))


def _v_bend(P):
    """Single layer of the κ = 1 bending force (computed once, on first use)."""
    if P._v_bend is None:
        t = time.perf_counter()
        P._v_bend = _single(P, bending_force(P.sg))
        P.timings["forces"] += time.perf_counter() - t
    return P._v_bend


def _v_zbar(P):
    """Single layer of the uniform unit tension Z̄ = 1, force 2(H + 1)N (uniform-tension
    trick, bim.force); computed once, on first use (prescribed-tension solves)."""
    if P._v_zbar is None:
        t = time.perf_counter()
        sg = P.sg
        P._v_zbar = _single(P, tension_force(sg, np.zeros(sg.grid.n), tension_mean=1.0))
        P.timings["forces"] += time.perf_counter() - t
    return P._v_zbar


def _schur_ops(P, free):
    """λ = 1 Schur complement ``C S T`` on the tension unknowns and its preconditioner."""
    ncoef = (P.degree + 1) ** 2
    rows = _rows(P, free)
    l_of, _ = degree_order(P.degree)

    def apply_A(zv):
        z = np.zeros(ncoef, dtype=zv.dtype)
        z[rows] = zv
        return _constraint(P, _single(P, _tforce(P, z)))[rows]

    def apply_M(r):
        out = P.schur[l_of[rows]] * r
        if free:
            out[0] = out[0] / P.zbar_scale
        return out

    return apply_A, apply_M


def _full_ops(P, free):
    """Saddle-point operator on x = [v (3·ncoef), z (ncoef)] and its preconditioner."""
    ncoef = (P.degree + 1) ** 2
    nv = 3 * ncoef
    lam = P.lam
    l_of, _ = degree_order(P.degree)

    fused = _product.fused_product(P)

    def apply_A(x):
        if _product.applies(fused, P, x):  # one kernel call per stage
            return _product.apply_fused(fused, P, x, free)
        v, z = x[:nv].reshape(3, ncoef).copy(), x[nv:]
        v[1:, 0] = 0.0
        cart = P.ops.velocity_cartesian(v.reshape(-1, 1))  # shared by D and the constraint
        # 2 S[T z] + 2(1 − λ) D[v] on the grid, then one VSH analysis for both layers
        dens = fl.cart_analysis(P.dgrid, _tforce(P, z)).reshape(-1, 1)
        vals = P.ops.single_values(2.0 * dens)
        if lam != 1.0:
            cd = 2.0 * (1.0 - lam) * cart
            vals = vals + P.ops.double_values(None, cart=cd,
                                              grid_values=P.ops.grid_values_of_cartesian(cd))
        rv = (1.0 + lam) * v - fl.vsh_analysis(P.ops.grid, vals.reshape(-1, 3))
        if lam != 1.0:
            rv = rv + (1.0 - lam) * P.c_N * np.sum(P.phi_N * v)
        rv[1:, 0] = x[ncoef], x[2 * ncoef]
        rz = _constraint(P, v, cart)
        if not free:
            rz[0] = z[0]
        return np.concatenate([rv.reshape(-1), rz])

    inv3 = np.ascontiguousarray(np.transpose(P.inv3[l_of], (1, 2, 0)))  # (3, 3, ncoef)
    tor = P.tor[l_of]

    def sphere_M(r):
        rv, rz = r[:nv].reshape(3, ncoef), r[nv:]
        sol = inv3[:, 0] * rv[0] + inv3[:, 1] * rv[1] + inv3[:, 2] * rz  # (3, ncoef)
        outv = np.stack([sol[0], sol[1], tor * rv[2]])
        outv[1:, 0] = rv[1:, 0]
        z = sol[2]
        if free:
            z[0] = z[0] / P.zbar_scale
        return np.concatenate([outv.reshape(-1), z])

    if not free:
        return apply_A, sphere_M

    def apply_M(r):
        coupling = _zbar_coupling(P)
        return sphere_M(r if coupling is None else _zbar_correct(coupling, r))

    return apply_A, apply_M


#: smallest ``|s|`` (the mean-tension Schur complement of :func:`_zbar_coupling`, an O(1)
#: quantity on the scaled unknown) for which the free-tension preconditioner corrects the
#: mean-tension unknown; below it (the exact sphere: s = 0, its Z̄ arbitrary) the
#: unit-sphere preconditioner is used alone.
ZBAR_SCHUR_MIN = 1e-10


def _zbar_coupling(P):
    """The mean-tension column b and row c of ``B = A M`` (M the unit-sphere
    preconditioner, A the free-tension saddle-point operator) and the Schur complement
    ``s = B_zz − c_r·b_r`` (r: every unknown but Z̄), cached on ``P``; None when
    ``|s| <`` :data:`ZBAR_SCHUR_MIN`.

    On the unit sphere the uniform tension exerts no force (2 Z̄ (H + 1) N = 0), so the
    sphere preconditioner cannot invert the Z̄ unknown; on a deformed shape ``A M`` then has
    one eigenvalue far from the cluster around 1 (ε = 0.2 bench shape, λ = 5: −0.013, the
    others within 0.16 of 1), which cost GMRES about three slow iterations. The correction
    :func:`_zbar_correct` is the exact inverse of ``[[I, b_r], [c_r, B_zz]]``, i.e. of B
    with its block off the Z̄ row and column replaced by the identity: that eigenvalue moves
    into the cluster, the others stay. b is one single layer (the force of a unit Z̄), c
    the area-constraint row (the adjoint of its transforms, :func:`_area_row`) through Mᵀ.
    """
    if P._zbar_coupling is None:
        ncoef = (P.degree + 1) ** 2
        nz = 3 * ncoef
        # b = A M e_z: the velocity rows of the scaled uniform tension's force; the area
        # constraint does not see z, so b_z = 0
        zbar = _Y00 / P.zbar_scale
        F = (2.0 * zbar * (P.sg.H + 1.0))[:, None] * P.sg.N
        bv = -2.0 * _single(P, F)
        bv[1:, 0] = 0.0
        b = np.concatenate([bv.reshape(-1), np.zeros(ncoef, dtype=bv.dtype)])
        row = np.concatenate([_area_row(P).reshape(-1), np.zeros(ncoef)])
        c = _sphere_MT(P, row)
        s = c[nz] - (c @ b - c[nz] * b[nz])
        P._zbar_coupling = (b, c, s, nz) if abs(s) >= ZBAR_SCHUR_MIN else False
    return P._zbar_coupling or None


def _zbar_correct(coupling, r):
    """``K r`` for the mean-tension correction of :func:`_zbar_coupling`: ``y_z = (r_z −
    c_r·r_r)/s``, ``y_r = r_r − b_r y_z``."""
    b, c, s, nz = coupling
    yz = (r[nz] - (c @ r - c[nz] * r[nz])) / s
    y = r - b * yz
    y[nz] = yz
    return y


def _sphere_MT(P, a):
    """The transpose of the unit-sphere preconditioner of the free-tension saddle-point
    system (the ``sphere_M`` of :func:`_full_ops`) applied to a (4·ncoef,)."""
    ncoef = (P.degree + 1) ** 2
    nv = 3 * ncoef
    l_of, _ = degree_order(P.degree)
    av, az = a[:nv].reshape(3, ncoef), a[nv:].copy()
    az[0] = az[0] / P.zbar_scale  # M's z[0] scaling, seen from its input side
    blk = np.stack([av[0], av[1], az])
    sol = np.einsum("kji,jk->ik", P.inv3[l_of], blk)  # l = 0: inv3[0] is diagonal
    outv = np.stack([sol[0], sol[1], P.tor[l_of] * av[2]])
    outv[1:, 0] = av[1:, 0]
    return np.concatenate([outv.reshape(-1), sol[2]])


def _right_hand_side(P, G, kappa, tension_mean, dtype, skip):
    """Velocity load (3, ncoef) of the known forces and flow, and the prescribed tension
    coefficients (ncoef,): linear in (G, κ, Z̄); with ``skip`` the vanishing pieces are
    not computed."""
    ncoef = (P.degree + 1) ** 2
    v_rhs = np.zeros((3, ncoef), dtype=dtype)
    if not skip or np.any(G != 0):
        v_rhs = v_rhs + fl.vsh_analysis(P.grid, P.sg.R @ G.T)
    if not skip or kappa != 0:
        v_rhs = v_rhs + kappa * _v_bend(P)
    z_fixed = np.zeros(ncoef, dtype=dtype)
    if tension_mean is not None:
        z_fixed[0] = tension_mean / _Y00
        if not skip or tension_mean != 0:
            v_rhs = v_rhs + tension_mean * _v_zbar(P)
    return v_rhs, z_fixed


def _system(P, free, v_rhs, z_fixed, dtype):
    """The linear system of one solve: ``(apply_A, apply_M, b, finish)``, ``finish(x)``
    giving (v, z) from its solution x. λ = 1 shortcut (``P.shortcut``): the tension Schur
    complement, then ``v = v_rhs + S[T z]``; otherwise the saddle-point system on [v, z]."""
    ncoef = (P.degree + 1) ** 2
    if P.shortcut:
        rows = _rows(P, free)
        apply_A, apply_M = _schur_ops(P, free)
        b = -_constraint(P, v_rhs)[rows]
        b = b.astype(np.result_type(b, dtype))

        def finish(zsol):
            z = z_fixed.astype(np.result_type(z_fixed, zsol))
            z[rows] += zsol
            dz = np.zeros(ncoef, dtype=zsol.dtype)
            dz[rows] = zsol
            return v_rhs + _single(P, _tforce(P, dz)), z

        return apply_A, apply_M, b, finish
    apply_A, apply_M = _full_ops(P, free)
    bv = 2.0 * v_rhs
    bv[1:, 0] = 0.0
    b = np.concatenate([bv.reshape(-1), np.zeros(ncoef)]).astype(np.result_type(bv, dtype))

    return apply_A, apply_M, b, _saddle_finish(ncoef, z_fixed, free)


def _saddle_finish(ncoef, z_fixed, free):
    """``finish(x)`` of the saddle-point system on [v, z]: (v, z) from its solution x, the
    rigid-translation rows of v zeroed and, with prescribed tension, its mean kept."""
    def finish(x):
        v = x[:3 * ncoef].reshape(3, ncoef).copy()
        v[1:, 0] = 0.0
        z = z_fixed + x[3 * ncoef:]
        if not free:
            z[0] = z_fixed[0]
        return v, z

    return finish


def _linear_solve(P, free, apply_A, apply_M, b, tol, maxiter, residual=True):
    """``(x, residual history, solver used, A x)``: dense LU (method "direct", A x None) or
    GMRES (A x from its products, :func:`bim.krylov.gmres`). ``residual=False``: the LU solve's
    residual is not measured (history empty)."""
    if P.method == "direct":
        lu = dn._factor(P, free)
        if lu is not None:
            x = dn._lu_solve(lu, b)
            if free:
                x[dn._zbar_index(P)] /= P.zbar_scale
            if not residual:
                return x, [], "direct", None
            # the residual with the dense matrix (equal to the matrix-free operator to
            # rounding, tests/test_bim_prepared.py), on the scaled unknowns it was built for
            xs = x.copy()
            if free:
                xs[dn._zbar_index(P)] *= P.zbar_scale
            nb = np.linalg.norm(b)
            res = np.linalg.norm(P._matrix[free] @ xs - b) / nb if nb > 0 else 0.0
            return x, [float(res)], "direct", None
    x, hist, Ax = gmres(apply_A, apply_M, b, tol, maxiter)
    return x, hist, "gmres", Ax


def _solve_system(P, free, v_rhs, z_fixed, dtype, tol, maxiter):
    """Solve the system of :func:`_system`; returns (v, z, residual history, solver used,
    final relative residual)."""
    apply_A, apply_M, b, finish = _system(P, free, v_rhs, z_fixed, dtype)
    x, hist, used, Ax = _linear_solve(P, free, apply_A, apply_M, b, tol, maxiter)
    if used == "direct":  # _linear_solve measured it, the same way
        res = hist[0]
    else:  # the true residual, A x from GMRES's own products (see bim.krylov.gmres)
        nb = np.linalg.norm(b)
        res = np.linalg.norm(Ax - b) / nb if nb > 0 else 0.0
    v, z = finish(x)
    return v, z, hist, used, res
