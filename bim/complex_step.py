"""Complex-step solves: the solutions of the shapes ``c + i·h·d_j`` through one real solve.

:func:`solve_complex_steps` gives the complex-step derivatives of a solve along shape
directions d_j (the Jacobian columns of :mod:`bim.linearisation`) by linearising the complex
solves about the real solve at c: one preparation and one factorisation serve every direction.
"""

import time
import warnings

import numpy as np

from . import fields as fl
from ._threads import limit_blas_threads
from .constraint import _Y00
from .force import bending_force, tension_force
from .saddle import _linear_solve, _right_hand_side, _saddle_finish, _single, _system
from .solver import (
    DIRECT_MAX_DEGREE,
    GMRES_TOL,
    ConvergenceWarning,
    Solution,
    _check_inputs,
    _check_method,
    _outputs,
    _solver_messages,
    prepare,
)
from .surface import Surface

__all__ = ["solve_complex_steps", "COMPLEX_STEP_MAX"]


#: largest ``step · max|direction|`` of :func:`solve_complex_steps`: the linearised solve
#: drops terms of relative size (step · |direction|)², below rounding up to this
COMPLEX_STEP_MAX = 1e-8


@limit_blas_threads
def solve_complex_steps(surf, lam, kappa, flow, directions, step, tension_mean=None,
                        tol=GMRES_TOL, maxiter=300, method="auto", symmetry="auto"):
    """The solutions of the complex-step shapes ``c + i·step·d_j`` (complex-step
    derivatives), through one real preparation of the base shape.

    Equal to rounding to ``[solve(Surface(c + 1j*step*d, p), lam, kappa, flow,
    tension_mean) for d in directions]`` for a step small enough that its square is below
    rounding (``step·max|d| <=`` :data:`COMPLEX_STEP_MAX`; ``Im`` of the result divided by
    the step is then the derivative along d, exact to rounding). With ``A = A0 + i h A1``,
    ``b = b0 + i h b1`` the system of the shape c + i h d and ``A0 x0 = b0`` the real solve
    at c, the solution is ``x0 + i h x1`` with ``A0 x1 = b1 − A1 x0`` up to O(h²): the
    operator of the complex shape is applied (matrix-free) to the real x0 only, and every
    direction reuses the base shape's linear solver (one dense LU for ``method="direct"``,
    else real GMRES with the base preconditioner). The base solve is not repeated per
    direction and no complex matrix is built.

    Parameters
    ----------
    surf : Surface, real: the base shape c (degree p)
    lam, kappa, flow, tension_mean, tol, maxiter, symmetry : as in :func:`solve` (κ and the
        mean tension real)
    directions : (K, ncoef) real coefficient directions d_j
    step : float, h > 0
    method : {"auto", "direct", "gmres"}; "auto": dense LU for ``p <=``
        :data:`DIRECT_MAX_DEGREE` (one factorisation serves all K directions)

    Returns
    -------
    (base, steps): the :class:`Solution` of the base shape and a list of K complex
    :class:`Solution` (``residual`` and ``residual_history`` are those of the base solve;
    the resolution warnings are not issued for the complex-step solutions, whose real
    and imaginary parts differ by the scale of the step).
    """
    lam, G = _check_inputs(surf, lam, kappa, flow, tension_mean)
    _check_method(method)
    if surf.is_complex or np.iscomplexobj(kappa) or np.iscomplexobj(tension_mean):
        raise ValueError("solve_complex_steps needs a real base shape, kappa and tension_mean")
    p = surf.degree
    ncoef = (p + 1) ** 2
    D = np.asarray(directions)
    if D.ndim != 2 or D.shape[1] != ncoef or np.iscomplexobj(D) \
            or not np.all(np.isfinite(D)):
        raise ValueError(f"directions must be real and finite, of shape (K, {ncoef})")
    step = float(step)
    if not (step > 0.0 and step * np.abs(D).max(initial=0.0) <= COMPLEX_STEP_MAX):
        raise ValueError(f"step must be > 0 with step * max|direction| <= "
                         f"{COMPLEX_STEP_MAX:g} (the linearisation drops O(step²)), got "
                         f"{step!r}")
    if method == "auto":
        method = "direct" if p <= DIRECT_MAX_DEGREE else "gmres"
    t0 = time.perf_counter()
    P0 = prepare(surf, lam, method=method, symmetry=symmetry)
    free = tension_mean is None
    v_rhs, z_fixed = _right_hand_side(P0, G, kappa, tension_mean, float, True)
    A0, M0, b0, finish0 = _system(P0, free, v_rhs, z_fixed, float)
    x0, hist, used, Ax0 = _linear_solve(P0, free, A0, M0, b0, tol, maxiter)
    if used == "direct":
        res = hist[0]
    else:
        nb = np.linalg.norm(b0)
        res = np.linalg.norm(Ax0 - b0) / nb if nb > 0 else 0.0
    for msg in _solver_messages(used, hist, tol, res):
        warnings.warn(msg, ConvergenceWarning, stacklevel=2)
    v0, z0 = finish0(x0)
    vel, dfdt, vol_defect, tail, Z = _outputs(P0, surf, v0, z0)
    base_terms = None if P0.shortcut else _saddle_base_terms(P0, x0)
    t1 = time.perf_counter()
    common = dict(residual=float(res), iterations=0 if used == "direct" else len(hist),
                  residual_history=hist, degree=p, quad_degree=P0.quad_degree, lam=lam)
    base = Solution(points=surf.grid.points.copy(), weights=surf.grid.weights.copy(),
                    dfdt=dfdt, velocity=vel, tension=Z, tension_coeffs=z0,
                    velocity_vsh=v0, tension_mean=z0[0] * _Y00, volume_defect=vol_defect,
                    spectral_tail=tail, timings=dict(total=t1 - t0, method=used), **common)
    out = []
    for d in D:
        t2 = time.perf_counter()
        s = Surface(surf.coeffs + 1j * step * d, p, upsample=surf.upsample)
        P = prepare(s, lam, P0.quad_degree, P0.geometry_degree, "gmres",
                    symmetry=symmetry)  # operators of the complex shape; no matrix
        if P.shortcut:
            v_rhs, z_fixed = _right_hand_side(P, G, kappa, tension_mean, complex, True)
            A, _, b, finish = _system(P, free, v_rhs, z_fixed, complex)
            r = b - A(x0)  # Re r = b0 − A0 x0 (rounding), Im r = h (b1 − A1 x0)
        else:
            r, finish = _saddle_step_residual(P, free, G, kappa, tension_mean, x0, base_terms)
        x1 = _linear_solve(P0, free, A0, M0, np.ascontiguousarray(r.imag), tol,
                           maxiter, residual=False)[0]
        v, z = finish(x0 + 1j * x1)
        vel, dfdt, vol_defect, tail, Z = _outputs(P, s, v, z)
        out.append(Solution(points=base.points, weights=base.weights, dfdt=dfdt,
                            velocity=vel, tension=Z, tension_coeffs=z, velocity_vsh=v,
                            tension_mean=z[0] * _Y00, volume_defect=vol_defect,
                            spectral_tail=tail,
                            timings=dict(total=time.perf_counter() - t2, method=used),
                            **common))
    return base, out


def _saddle_base_terms(P0, x0):
    """The pieces of the saddle-point operator applied to the base solution x0 that do not
    depend on the shape (for :func:`_saddle_step_residual`): v0 and z0, v0's Cartesian
    coefficients and grid values, the unit-sphere derivatives of its Cartesian components,
    the non-uniform tension on the geometry grid and its unit-sphere gradient."""
    ncoef = (P0.degree + 1) ** 2
    v0 = x0[:3 * ncoef].reshape(3, ncoef).copy()
    v0[1:, 0] = 0.0
    z0 = x0[3 * ncoef:]
    sg = P0.sg
    dg = sg._dgrid
    vg = fl.vsh_synthesis(P0.grid, v0)
    d = np.swapaxes(dg.gradient(dg.analysis(vg)), 1, 2)  # (n, i, j), as surface_divergence
    zc = z0.copy()
    zc[0] = 0.0
    Z = sg.grid.synthesis(zc)
    return dict(v0=v0, z0=z0, cart=P0.ops.velocity_cartesian(v0.reshape(-1, 1)),
                vgrid=fl._vsh_synth(P0.ops.grid, v0.reshape(3, ncoef, 1)), d=d,
                tr=np.trace(d, axis1=1, axis2=2), Z=Z, gradZ=dg.gradient(dg.analysis(Z)),
                zbar=z0[0] * _Y00, dummy=(x0[ncoef], x0[2 * ncoef]))


def _saddle_step_residual(P, free, G, kappa, tension_mean, x0, base):
    """``b − A x0`` of the saddle-point system of the (complex-step) shape of ``P`` at the
    base solution x0, and the ``finish`` of :func:`_system`: the same terms as
    ``_system(P, ...)`` and its ``apply_A(x0)``, with the shape-independent pieces from
    :func:`_saddle_base_terms` and one single layer for the sum of the bending force, the
    tension force of z0 and the prescribed uniform tension (S is linear)."""
    ncoef = (P.degree + 1) ** 2
    lam = P.lam
    sg = P.sg
    v0 = base["v0"]
    # the forces whose single layer enters: κ f_b + T z0 (+ Z̄ 2(H + 1) N, prescribed)
    normal = 2.0 * base["Z"] * sg.H + 2.0 * base["zbar"] * (sg.H + 1.0)
    F = normal[:, None] * sg.N + sg._project_tangent(base["gradZ"])
    if kappa != 0:
        F = F + kappa * bending_force(sg)
    z_fixed = np.zeros(ncoef, dtype=complex)
    if tension_mean is not None:
        z_fixed[0] = tension_mean / _Y00
        if tension_mean != 0:
            F = F + tension_mean * tension_force(sg, np.zeros(sg.grid.n), tension_mean=1.0)
    rv = 2.0 * _single(P, F)
    if np.any(G != 0):
        rv = rv + 2.0 * fl.vsh_analysis(P.grid, sg.R @ G.T)
    rv = rv - (1.0 + lam) * v0
    if lam != 1.0:
        Dv = fl.vsh_analysis(P.ops.grid, P.ops.double_values(
            None, cart=base["cart"], grid_values=base["vgrid"]).reshape(-1, 3))
        rv = rv + 2.0 * (1.0 - lam) * Dv - (1.0 - lam) * P.c_N * np.sum(P.phi_N * v0)
    rv[1:, 0] = -base["dummy"][0], -base["dummy"][1]
    d, N = base["d"], sg.N
    div = (base["tr"] - np.einsum("ki,kij,kj->k", N, d, N)) / sg.u
    rz = -sg.grid.analysis(sg.J * div)
    if not free:
        rz[0] = -base["z0"][0]

    return np.concatenate([rv.reshape(-1), rz]), _saddle_finish(ncoef, z_fixed, free)
