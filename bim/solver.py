"""Spectral Galerkin boundary-integral solver for a vesicle in a linear Stokes flow.

Equation (MATH.md §5), for the membrane velocity v on ``R(x) = x(1 + f(x))``:

    (1+λ) v = 2 u∞(R) + 2 S[F] + 2(1−λ) D[v],   u∞(X) = G X,
    F = κ·bending_force + tension_force(Z),

with local inextensibility ``∫ Y_kl J div_Σ v d²x = 0`` (MATH.md §6) and the kinematics
``∂t f = v·n``, ``n = x − ∇_S f/(1+f)`` (MATH.md §7).

Discretisation: v in vector spherical harmonics of degree ≤ p (:mod:`bim.quadrature`), Z in
scalar harmonics of degree ≤ p, Galerkin tests of the same spaces; layer operators from
:func:`bim.operators.assemble_layers`. For λ ≠ 1 the λ = 0 null space of ``I − 2D`` is
removed by the Wielandt term ``(1−λ) N ⟨v·N⟩`` (⟨·⟩ the area mean), which vanishes on the
true solution (``∫ v·N dA = 0``, volume conservation), so it changes nothing but the
conditioning. Linear solves: right-preconditioned GMRES, the preconditioner being the exact
inverse of the same problem on the unit sphere (block diagonal in (l, m), from
:func:`bim.operators.sphere_blocks`). λ = 1: the double layer is not computed and only the
tension is solved for (Schur complement, ``C S T z = −C v0``).
"""

import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from . import operators as op
from . import quadrature as qd
from .force import bending_force, tension_force
from .sh import degree_order
from .surface import Surface

__all__ = ["solve", "Solution", "ConvergenceWarning", "FLOW_TRACE_TOL", "GMRES_TOL"]

#: |tr G| allowed relative to the Frobenius norm of the velocity gradient.
FLOW_TRACE_TOL = 1e-12
#: default relative residual at which GMRES stops.
GMRES_TOL = 1e-13


class ConvergenceWarning(RuntimeWarning):
    """An iterative solve stopped before reaching its tolerance."""


@dataclass
class Solution:
    """Result of :func:`solve`; grid arrays live on ``surf.grid``.

    Attributes
    ----------
    points : (n, 3) unit vectors x of the grid; weights : (n,) unit-sphere weights (sum 4π)
    dfdt : (n,) ∂t f; velocity : (n, 3) membrane velocity; tension : (n,) tension Z
    tension_coeffs : (ncoef,) SH coefficients of Z (the uniform part included)
    velocity_vsh : (3, ncoef) VSH coefficients of v (radial, Ψ, Φ; see bim.quadrature)
    tension_mean : Z̄ = (1/4π)∫ Z d²x
    residual : relative residual of the final linear system; iterations : GMRES iterations
    residual_history : relative residuals per iteration; timings : seconds per stage
    """

    points: np.ndarray
    weights: np.ndarray
    dfdt: np.ndarray
    velocity: np.ndarray
    tension: np.ndarray
    tension_coeffs: np.ndarray
    velocity_vsh: np.ndarray
    tension_mean: complex
    residual: float
    iterations: int
    residual_history: list = field(default_factory=list)
    degree: int = 0
    quad_degree: int = 0
    lam: float = 1.0
    timings: dict = field(default_factory=dict)


# ------------------------------------------------------------------ input validation
def _check_inputs(surf, lam, kappa, flow, tension_mean):
    if not isinstance(surf, Surface):
        raise ValueError(f"surf must be a bim.Surface, got {type(surf).__name__}")
    if np.ndim(lam) != 0 or np.iscomplexobj(lam) or not np.isfinite(lam) or lam < 0:
        raise ValueError(f"lam must be a finite real number >= 0, got {lam!r}")
    if np.ndim(kappa) != 0 or not np.isfinite(kappa):
        raise ValueError(f"kappa must be a finite scalar, got {kappa!r}")
    if not np.iscomplexobj(kappa) and kappa < 0:
        raise ValueError(f"kappa must be >= 0, got {kappa!r}")
    G = np.zeros((3, 3)) if flow is None else np.asarray(flow)
    if G.shape != (3, 3):
        raise ValueError(f"flow must be a 3x3 velocity gradient, got shape {G.shape}")
    if not np.issubdtype(G.dtype, np.number) or not np.all(np.isfinite(G)):
        raise ValueError("flow must contain finite numbers")
    if abs(np.trace(G)) > FLOW_TRACE_TOL * np.sqrt(np.sum(np.abs(G) ** 2)):
        raise ValueError(f"flow must be traceless (incompressible): tr G = {np.trace(G)!r}")
    if tension_mean is not None and (np.ndim(tension_mean) != 0
                                     or not np.isfinite(tension_mean)):
        raise ValueError(f"tension_mean must be None or a finite scalar, got {tension_mean!r}")
    return float(lam), G


# ------------------------------------------------------------------ GMRES
def _gmres(apply_A, apply_M, b, tol, maxiter):
    """Right-preconditioned full GMRES; returns (x, relative residuals per iteration)."""
    beta = np.linalg.norm(b)
    if beta == 0.0:
        return np.zeros_like(b), [0.0]
    dtype = np.result_type(b, complex) if np.iscomplexobj(b) else float
    V = np.zeros((maxiter + 1, b.size), dtype=dtype)
    H = np.zeros((maxiter + 1, maxiter), dtype=dtype)
    V[0] = b / beta
    hist = []
    y = np.zeros(0, dtype=dtype)
    k = 0
    for k in range(maxiter):
        w = apply_A(apply_M(V[k]))
        for _ in range(2):  # Gram–Schmidt twice: orthogonality to machine precision
            h = V[: k + 1].conj() @ w
            w = w - h @ V[: k + 1]
            H[: k + 1, k] += h
        H[k + 1, k] = np.linalg.norm(w)
        if H[k + 1, k] != 0:
            V[k + 1] = w / H[k + 1, k]
        e1 = np.zeros(k + 2, dtype=dtype)
        e1[0] = beta
        y = np.linalg.lstsq(H[: k + 2, : k + 1], e1, rcond=None)[0]
        hist.append(float(np.linalg.norm(e1 - H[: k + 2, : k + 1] @ y) / beta))
        if hist[-1] < tol or H[k + 1, k] == 0:
            break
    x = apply_M(y @ V[: k + 1])
    return x, hist


# ------------------------------------------------------------------ solver
def _tension_blocks(lam, p):
    """Unit-sphere inverse blocks for (v_r, v_Ψ, z) per degree, and the Φ scalars."""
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


def solve(surf, lam=1.0, kappa=1.0, flow=None, tension_mean=None, quad_degree=None,
          geometry_degree=None, tol=GMRES_TOL, maxiter=300, lam1_shortcut=True):
    """Velocity, tension and ∂t f of a vesicle in the linear flow ``u∞ = G X``.

    Parameters
    ----------
    surf : Surface
        Membrane shape; its degree p is the band limit of v and Z.
    lam : float
        Viscosity contrast λ >= 0.
    kappa : float or complex
        Bending rigidity (1/Ca), >= 0 when real.
    flow : (3, 3) array or None
        Traceless velocity gradient G (None: no imposed flow).
    tension_mean : None or scalar
        None: free tension (Z̄ unknown, all Galerkin inextensibility equations imposed);
        a number: prescribed ``Z̄ = (1/4π)∫ Z d²x``, the degree-0 equation dropped.
    quad_degree : int, optional
        Degree q >= p of the rotated singular-quadrature grids (default p: measured on
        ε = 0.2 shapes, a larger q does not change ∂t f beyond the Galerkin truncation
        error, e.g. 3.5e-13 at p = 32 for both q = 32 and q = 36).
    geometry_degree : int, optional
        Grid degree on which forces and the inextensibility constraint are evaluated and
        projected (default ``max(surf.upsample, 2p)``).
    tol, maxiter : GMRES relative tolerance and iteration cap (a ConvergenceWarning is
        issued when the tolerance is not reached).
    lam1_shortcut : bool
        For λ = 1 solve the tension Schur complement only (no double layer).

    Returns
    -------
    Solution
    """
    lam, G = _check_inputs(surf, lam, kappa, flow, tension_mean)
    t0 = time.perf_counter()
    p = surf.degree
    ncoef = (p + 1) ** 2
    q = p if quad_degree is None else int(quad_degree)
    qg = max(surf.upsample, 2 * p) if geometry_degree is None else int(geometry_degree)
    if qg < p:
        raise ValueError(f"geometry_degree {qg} below the degree {p}")
    sg = surf if qg == surf.upsample else Surface(surf.coeffs, p, upsample=qg)
    grid = qd.sphere_grid(p, sg.grid.nlat, sg.grid.nphi)  # nodes of sg.grid
    out_grid = qd.sphere_grid(p, surf.grid.nlat, surf.grid.nphi)
    shortcut = lam1_shortcut and lam == 1.0
    ops = op.assemble_layers(surf.coeffs, p, q, double=not shortcut and lam != 1.0)
    t1 = time.perf_counter()
    l_of, _ = degree_order(p)
    y00 = 1.0 / np.sqrt(4.0 * np.pi)
    free = tension_mean is None
    cplx = surf.is_complex or np.iscomplexobj(kappa) or np.iscomplexobj(tension_mean)
    dtype = complex if cplx else float

    def density(F):  # Cartesian SH coefficients of a force density on sg.grid
        return op.cart_analysis(grid, F).reshape(-1)

    def single(F):
        return ops.single_from_coeffs(density(F))

    def tforce(z):
        zc = np.asarray(z).copy()
        zbar = zc[0] * y00
        zc[0] = 0.0
        return tension_force(sg, grid_synth(zc), tension_mean=zbar)

    def grid_synth(a):
        return sg.grid.synthesis(a)

    def constraint(v):
        vg = op.vsh_synthesis(grid, v)
        return sg.grid.analysis(sg.J * sg.surface_divergence(vg))

    # right-hand side pieces
    uinf = sg.R @ G.T
    v_inf = op.vsh_analysis(grid, uinf)
    Fb = bending_force(sg)
    v_b = single(kappa * Fb)
    z_fixed = np.zeros(ncoef, dtype=dtype)
    if not free:
        z_fixed[0] = tension_mean / y00
    inv3, tor, schur = _tension_blocks(lam, p)
    t2 = time.perf_counter()

    if shortcut:
        v0 = v_inf + v_b + single(tforce(z_fixed))
        rows = np.arange(ncoef) if free else np.arange(1, ncoef)

        def apply_A(zv):
            z = np.zeros(ncoef, dtype=np.result_type(zv, dtype))
            z[rows] = zv
            return constraint(single(tforce(z)))[rows]

        def apply_M(r):
            return schur[l_of[rows]] * r

        b = -constraint(v0)[rows]
        zsol, hist = _gmres(apply_A, apply_M, b.astype(np.result_type(b, dtype)), tol, maxiter)
        z = z_fixed.copy()
        z[rows] += zsol
        v = v0 + single(tforce(z - z_fixed))
        nb = np.linalg.norm(b)
        res = np.linalg.norm(apply_A(zsol) - b) / nb if nb > 0 else 0.0
    else:
        NJw = (sg.N * (sg.J * sg.grid.weights)[:, None]).reshape(grid.nlat, grid.nphi, 3, 1)
        phi_N = op._vsh_proj(grid, NJw)[..., 0] / sg.area()
        c_N = op.vsh_analysis(grid, sg.N)

        def A_v(v):
            out = (1.0 + lam) * v
            if lam != 1.0:
                out = out - 2.0 * (1.0 - lam) * ops.double(v)
                out = out + (1.0 - lam) * c_N * np.sum(phi_N * v)
            return out

        nv = 3 * ncoef

        def unpack(x):
            return x[:nv].reshape(3, ncoef), x[nv:]

        def apply_A(x):
            v, z = unpack(x)
            v = v.copy()
            v[1:, 0] = 0.0
            rv = A_v(v) - 2.0 * single(tforce(z))
            rv[1:, 0] = x[ncoef], x[2 * ncoef]
            rz = constraint(v)
            if not free:
                rz[0] = z[0]
            return np.concatenate([rv.reshape(-1), rz])

        def apply_M(r):
            rv, rz = unpack(r)
            rv = rv.reshape(3, ncoef)
            blk = np.stack([rv[0], rv[1], rz])  # (3, ncoef)
            sol = np.einsum("kij,jk->ik", inv3[l_of], blk)
            outv = np.stack([sol[0], sol[1], tor[l_of] * rv[2]])
            outv[1:, 0] = rv[1:, 0]
            return np.concatenate([outv.reshape(-1), sol[2]])

        bv = 2.0 * (v_inf + v_b + single(tforce(z_fixed)))
        bv[1:, 0] = 0.0
        b = np.concatenate([bv.reshape(-1), np.zeros(ncoef)]).astype(
            np.result_type(bv, dtype))
        x, hist = _gmres(apply_A, apply_M, b, tol, maxiter)
        res = np.linalg.norm(apply_A(x) - b) / np.linalg.norm(b) if np.any(b) else 0.0
        v, zsol = unpack(x)
        v = v.copy()
        v[1:, 0] = 0.0
        z = z_fixed + zsol
        if not free:
            z[0] = z_fixed[0]
    t3 = time.perf_counter()
    if hist and hist[-1] >= tol:
        warnings.warn(f"GMRES stopped after {len(hist)} iterations at relative residual "
                      f"{hist[-1]:.2e} > tol = {tol:.1e}", ConvergenceWarning, stacklevel=2)
    vel = op.vsh_synthesis(out_grid, v)
    dfdt = np.sum(vel * surf.n_raw, axis=1)
    Z = surf.grid.synthesis(z)
    t4 = time.perf_counter()
    timings = dict(assembly=t1 - t0, rhs=t2 - t1, gmres=t3 - t2, output=t4 - t3,
                   total=t4 - t0, assembly_detail=ops.timings)
    return Solution(points=surf.grid.points.copy(), weights=surf.grid.weights.copy(),
                    dfdt=dfdt, velocity=vel, tension=Z, tension_coeffs=z, velocity_vsh=v,
                    tension_mean=z[0] * y00, residual=float(res), iterations=len(hist),
                    residual_history=hist, degree=p, quad_degree=q, lam=lam, timings=timings)
