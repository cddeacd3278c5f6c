"""Spectral Galerkin boundary-integral solver for a vesicle in a linear Stokes flow.

Equation (docs/conventions.md §5), for the membrane velocity v on ``R(x) = x(1 + f(x))``:

    (1+λ) v = 2 u∞(R) + 2 S[F] + 2(1−λ) D[v],   u∞(X) = G X,
    F = κ·bending_force + tension_force(Z),

with local inextensibility ``∫ Y_kl J div_Σ v d²x = 0`` (docs/conventions.md §6) and the
kinematics ``∂t f = v·n``, ``n = x − ∇_S f/(1+f)`` (docs/conventions.md §7).

Discretisation: v in vector spherical harmonics of degree ≤ p (:mod:`bim.quadrature`), Z in
scalar harmonics of degree ≤ p, Galerkin tests of the same spaces; layer operators from
:func:`bim.operators.assemble_layers`. For λ ≠ 1 the λ = 0 null space of ``I − 2D`` is
removed by the Wielandt term ``(1−λ) N ⟨v·N⟩`` (⟨·⟩ the area mean), which vanishes on the
true solution (``∫ v·N dA = 0``, volume conservation), so it changes nothing but the
conditioning. Linear solves (:mod:`bim.saddle`): right-preconditioned GMRES
(:mod:`bim.krylov`), the preconditioner being the exact inverse of the same problem on the
unit sphere (block diagonal in (l, m), from :func:`bim.operators.sphere_blocks`; with free
tension corrected for the mean-tension unknown, on which the sphere's uniform tension exerts
no force: ``bim.saddle._zbar_coupling``), or a dense LU of the same Galerkin matrix
(:func:`bim.dense.system_matrix`). λ = 1: the double layer is not computed and only the
tension is solved for (Schur complement, ``C S T z = −C v0``). Complex-step derivatives of a
solve along shape directions: :func:`bim.complex_step.solve_complex_steps`.

Reuse. At fixed (surface, λ) the solve is linear in (κ, Z̄, G): :func:`prepare` holds the
assembled operators, the geometry grid surface, the single layers of the κ = 1 bending
force and of a unit uniform tension, and (method "direct") one LU per tension mode, each
built on first use; ``solve(..., prepared=P)`` then only forms the right-hand side and solves.

Mean-tension scaling. The uniform tension acts through ``2 Z̄ (H + 1) N`` (bim.force), which
is O(δ) on a near-sphere of deformation δ while Z̄ = O(1/δ) (the free tension keeps the area
exactly); its unknown is scaled by ``s = rms(H + 1)`` in both solvers (a column scaling of
the matrix, part of GMRES's right preconditioner); without it GMRES stalled for
1e-10 ≤ δ ≤ 1e-6 and converged silently to the sphere's answer (Z̄ ≈ 0, wrong at O(1)) for
δ ≤ 1e-12. Below ``rms(H + 1) = 1e-8`` the result is
warned about (H + 1 is computed from 1 + f to ~1e-16 absolute).

A-posteriori checks (ConvergenceWarning): GMRES not converged, LU residual above 1e-10,
λ > 1e3 (condition ∝ λ²), the top two degrees holding > 10% of ∂t f, volume defect > 1e-3.
"""

import os
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from . import operators as op
from . import quadrature as qd
from . import workers as wk
from ._checks import (
    FLOW_TRACE_TOL,
    check_choice,
    check_flow,
    check_nonnegative,
    check_scalar,
    check_surface,
)
from ._threads import limit_blas_threads
from .constraint import _Y00
from .saddle import _right_hand_side, _solve_system, _tension_blocks, _v_zbar
from .surface import Surface

__all__ = ["solve", "prepare", "Prepared", "Solution", "ConvergenceWarning", "memory_estimate",
           "FLOW_TRACE_TOL", "GMRES_TOL", "DIRECT_MAX_DEGREE", "DIRECT_MAX_DEGREE_SINGLE",
           "DIRECT_RESIDUAL_TOL", "VOLUME_DEFECT_WARN", "SPECTRAL_TAIL_WARN",
           "LAM_ACCURACY_LIMIT", "NEAR_SPHERE_WARN"]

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
        (0 for a dense LU solve)
    residual_history : relative residuals per iteration; timings : seconds per stage and
        the linear solver used ("method")
    volume_defect : ``|∫(1+f)²∂t f d²x| / ∫|(1+f)²∂t f| d²x``, zero for the exact solution
        (an a-posteriori resolution indicator; a ConvergenceWarning above
        :data:`VOLUME_DEFECT_WARN`)
    spectral_tail : L2 fraction of ∂t f in the degrees p−1 and p (0 for p < 4), close to the
        truncation error (ε = 0.2: 1.0e-4 vs 1.3e-4 at p = 16; ε = 0.5: 4.9e-2 vs 1.0e-1); a
        ConvergenceWarning above :data:`SPECTRAL_TAIL_WARN` (real solves only)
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
    volume_defect: float = 0.0
    spectral_tail: float = 0.0


def _check_inputs(surf, lam, kappa, flow, tension_mean):
    """The arguments of a solve, checked (ValueError): returns (λ as a float, G)."""
    check_surface(surf)
    lam = check_nonnegative("lam", lam)
    check_scalar("kappa", kappa, nonnegative=True)
    G = check_flow(flow)
    if tension_mean is not None:
        check_scalar("tension_mean", tension_mean)
    return lam, G


#: largest degree at which :func:`prepare` with ``method="auto"`` uses dense LU: with 4
#: right-hand sides (the extraction pipeline) LU wins up to p = 12 (0.24 s vs 0.30 s at
#: p = 12, 0.52 s vs 0.43 s at p = 14; data/bim_solvers.json, docs/bim.md).
DIRECT_MAX_DEGREE = 12


#: the same for a single solve (``solve`` without ``prepared``): one LU costs about one
#: GMRES solve at p = 8 and twice as much at p = 10.
DIRECT_MAX_DEGREE_SINGLE = 8


#: relative residual above which a dense LU solve warns (measured ≤ 1e-15 for λ ≤ 10,
#: 2e-13 at λ = 1e3, 2e-12 at 1e4, 1.7e-10 at 1e6).
DIRECT_RESIDUAL_TOL = 1e-10


#: volume defect above which a solve warns that the shape is under-resolved (ordinary
#: low-degree solves, ε ≤ 0.25 at p = 4..10, give 2e-6..7e-5 with ∂t f errors of 1e-3..1e-1:
#: the defect is a weak, one-sided indicator, so only gross failures warn).
VOLUME_DEFECT_WARN = 1e-3


#: spectral tail of ∂t f above which a solve warns that it is under-resolved: 10%
#: (errors of order one; the ε = 0.75 and 1.0 shapes of docs/bim.md at p ≤ 24). Smaller
#: tails are normal in low-degree exploratory solves and are only reported.
SPECTRAL_TAIL_WARN = 0.1


#: viscosity contrast above which :func:`prepare` warns: the condition number grows as λ²
#: (5e7 at λ = 1e3, 5e9 at 1e4, 5e13 at 1e6 on an ε = 0.3 shape, p = 12), and the sphere's
#: exact ∂t f = b1 E2 is met to 5e-12 (λ = 1e3), 5e-10 (1e4), 5e-6 (1e6).
LAM_ACCURACY_LIMIT = 1e3


#: rms(H + 1) below which a free-tension solve warns (Z̄ is then fixed by an O(δ) force
#: computed from 1 + f, i.e. to ~1e-16/δ relative: 1e-8 keeps 8 digits).
NEAR_SPHERE_WARN = 1e-8


@dataclass(eq=False)
class Prepared:
    """Everything of a solve that depends only on (surface, λ): see :func:`prepare`.

    Attributes
    ----------
    degree, quad_degree, geometry_degree : p, q and the geometry grid degree
    lam : viscosity contrast; method : "direct" or "gmres"; shortcut : λ = 1 Schur path
    coeffs, upsample : the surface's SH coefficients and grid degree (identity check)
    ops : :class:`bim.operators.LayerOperators`; sg : Surface on the geometry grid
    zbar_scale : scale s = min(1, rms(H + 1)) of the mean-tension unknown (module docstring)
    near_sphere : 0 < rms(H + 1) < NEAR_SPHERE_WARN (free-tension solves warn)
    timings : seconds spent preparing (assembly, forces, factorisation)
    """

    degree: int
    quad_degree: int
    geometry_degree: int
    lam: float
    method: str
    shortcut: bool
    coeffs: np.ndarray
    upsample: int
    is_complex: bool
    ops: object
    sg: object
    grid: object
    dgrid: object
    out_grid: object
    inv3: np.ndarray
    tor: np.ndarray
    schur: np.ndarray
    c_N: object = None
    phi_N: object = None
    _v_zbar: object = None
    _v_bend: object = None
    zbar_scale: float = 1.0
    near_sphere: bool = False
    _pw: object = None
    _zbar_coupling: object = None
    _fused: object = None
    _lu: dict = field(default_factory=dict)
    _matrix: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)

    @property
    def v_zbar(self):
        """VSH coefficients (3, ncoef) of the single layer of the uniform unit tension."""
        return _v_zbar(self)

    def matches(self, surf, lam):
        """True when this preparation belongs to ``surf`` and ``lam``."""
        return (isinstance(surf, Surface) and surf.degree == self.degree
                and surf.upsample == self.upsample and surf.is_complex == self.is_complex
                and float(lam) == self.lam and np.array_equal(surf.coeffs, self.coeffs))


def _stored_bytes(p, lam, is_complex, symmetric):
    """Bytes of the stored layer functionals (:class:`bim.operators.LayerOperators`): 6
    symmetric kernel components per target on the (p + 2)² Cartesian coefficients (degree
    p + 1), for the single layer and (λ ≠ 1) the double layer; a centro-symmetric shape
    stores only the northern (nlat + 1) // 2 target latitudes; from
    :data:`bim.operators.MIXED_MIN_DEGREE` the columns of degree above p // 2 are single
    precision."""
    item = 16 if is_complex else 8
    nlat, nphi = p + 1, 2 * p + 2
    rows = (nlat + 1) // 2 if symmetric else nlat
    nlo = op.mixed_split(p)  # double-precision columns; the others in single precision
    per_layer = 6 * rows * nphi * (nlo * item + ((p + 2) ** 2 - nlo) * item // 2)
    return per_layer * (1 if lam == 1.0 else 2)


#: bytes of the interpreter, numpy, scipy, numba and the compiled kernels before a solve
#: (measured resident size of a fresh process after ``import bim``: 0.17-0.19 GB)
BASELINE_BYTES = 190e6


def memory_estimate(p, lam=0.0, is_complex=False, method="gmres", lam1_shortcut=True,
                    symmetric=False):
    """Peak bytes of a degree-p preparation and solve (the memory guard of :func:`prepare`).

    The stored layer functionals (single layer and, λ ≠ 1, double layer: 6 symmetric
    kernel components per target on (p + 2)² Cartesian coefficients; half the target
    latitudes for a centro-symmetric shape, ``symmetric=True``), the assembly's per-thread
    buffers (:data:`bim.operators.ASSEMBLY_CHUNK_BYTES`, twice for a complex shape, about 3
    of them live per thread),
    the geometry and transform tables, and for ``method="direct"`` the system matrix and
    its LU factors, plus :data:`BASELINE_BYTES`. Measured peak resident size against this
    estimate: docs/bim.md "Speed" (p = 64 bench shape). The stored part grows as p⁴:
    p = 64, real, λ ≠ 1: 3.6 GB (1.8 GB symmetric)."""
    item = 16 if is_complex else 8
    ncoef = (p + 1) ** 2
    total = _stored_bytes(p, lam, is_complex, symmetric)
    # assembly threads, at most (bim.workers.auto_threads may use fewer on a busy machine)
    threads = 1 if p < wk.PARALLEL_MIN_DEGREE else (wk._cores() if wk.THREADS is None
                                                    else wk.THREADS)
    q = p + 1
    nq = (q + 1) * (2 * q + 2)
    chunk = min(3 * op.ASSEMBLY_CHUNK_BYTES * item // 8, 3 * 12 * nq * (2 * p + 2) * item)
    total += threads * chunk
    # geometry grid (2p) surface and fields, rotated-grid and Wigner tables: ~ 170 p³
    # doubles (fitted to the measured peaks at p = 48 and 64, docs/bim.md "Speed")
    total += 170 * (p + 2) ** 3 * 8
    if method == "direct":
        nsys = ncoef if (lam == 1.0 and lam1_shortcut) else 4 * ncoef
        total += 2 * nsys * nsys * item
    return int(total + BASELINE_BYTES)


def _stores_half(surf, symmetry):
    """Whether the assembly will store only half the targets (inversion symmetry)."""
    return symmetry == "auto" and op.is_centro_symmetric(surf.coeffs, surf.degree)


def _physical_memory():
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return None


def _check_method(method):
    check_choice("method", method, ("auto", "direct", "gmres"))


@limit_blas_threads
def prepare(surf, lam, quad_degree=None, geometry_degree=None, method="auto",
            lam1_shortcut=True, memory_limit=None, symmetry="auto"):
    """Assemble everything of :func:`solve` that depends only on the shape and on λ.

    The solve is linear in (κ, Z̄, G) at fixed (surface, λ): pass the result to
    ``solve(surf, lam, kappa, flow, tension_mean, prepared=P)`` for any number of
    right-hand sides; only the right-hand side and the linear solve are then repeated.

    Parameters
    ----------
    surf : Surface
    lam : float, viscosity contrast >= 0
    quad_degree, geometry_degree : as in :func:`solve`
    method : {"auto", "direct", "gmres"}
        Linear solver. "direct": dense Galerkin matrix, LU-factorised once per tension
        mode (lazily, on the first solve needing it) and reused; "gmres": the
        right-preconditioned matrix-free GMRES; "auto": direct for ``p <=``
        :data:`DIRECT_MAX_DEGREE`, GMRES above.
    lam1_shortcut : bool, λ = 1: solve the tension Schur complement only
    memory_limit : int, optional
        Bytes the preparation may hold (:func:`memory_estimate`); default 80% of the
        physical memory. A larger estimate raises ValueError before anything is allocated.
    symmetry : {"auto", "none"}
        "auto": a centro-symmetric shape (no odd-degree part above
        :data:`bim.operators.CENTRO_SYMMETRY_TOL`) assembles only the northern target
        latitudes and the southern ones by inversion (:func:`bim.operators.assemble_layers`;
        equal to "none" to rounding, about half the assembly time); "none": all latitudes.

    Returns
    -------
    Prepared
    """
    check_surface(surf)
    lam = check_nonnegative("lam", lam)
    _check_method(method)
    check_choice("symmetry", symmetry, ("auto", "none"))
    if lam > LAM_ACCURACY_LIMIT:
        warnings.warn(f"lam = {lam:g} > {LAM_ACCURACY_LIMIT:g}: the system's condition number "
                      f"grows as lam² and the result loses about 2·log10(lam/1e3) digits "
                      f"from 1e-12", ConvergenceWarning, stacklevel=2)
    t0 = time.perf_counter()
    p = surf.degree
    q = p + 1 if quad_degree is None else int(quad_degree)
    qg = max(surf.upsample, 2 * p) if geometry_degree is None else int(geometry_degree)
    if qg < p + 1:
        raise ValueError(f"geometry_degree {qg} below p + 1 = {p + 1} (forces of degree "
                         f"p + 1 are analysed on it)")
    if q < p + 1:
        raise ValueError(f"quad_degree {q} below p + 1 = {p + 1} (the rotated grid must "
                         f"resolve the force densities, whose degree is p + 1)")
    if method == "auto":
        method = "direct" if p <= DIRECT_MAX_DEGREE else "gmres"
    need = memory_estimate(p, lam, surf.is_complex, method, lam1_shortcut,
                           symmetric=_stores_half(surf, symmetry))
    if memory_limit is None:
        phys = _physical_memory()
        memory_limit = None if phys is None else 0.8 * phys
    if memory_limit is not None and need > memory_limit:
        raise ValueError(f"degree p = {p} needs about {need / 1e9:.2f} GB for the dense layer "
                         f"operators (limit {memory_limit / 1e9:.2f} GB): lower the degree")
    sg = surf if qg == surf.upsample else Surface(surf.coeffs, p, upsample=qg)
    grid = qd.sphere_grid(p, sg.grid.nlat, sg.grid.nphi)  # nodes of sg.grid
    dgrid = qd.sphere_grid(p + 1, sg.grid.nlat, sg.grid.nphi)  # force densities, degree p+1
    out_grid = qd.sphere_grid(p, surf.grid.nlat, surf.grid.nphi)
    shortcut = lam1_shortcut and lam == 1.0
    ops = op.assemble_layers(surf.coeffs, p, q, double=not shortcut and lam != 1.0,
                              symmetry=symmetry)
    t1 = time.perf_counter()
    inv3, tor, schur = _tension_blocks(lam, p)
    P = Prepared(p, q, qg, lam, method, shortcut, surf.coeffs.copy(), surf.upsample,
                 surf.is_complex, ops, sg, grid, dgrid, out_grid, inv3, tor, schur)
    if not shortcut:
        NJw = (sg.N * (sg.J * sg.grid.weights)[:, None]).reshape(grid.nlat, grid.nphi, 3, 1)
        P.phi_N = op._vsh_proj(grid, NJw)[..., 0] / sg.area()
        P.c_N = op.vsh_analysis(grid, sg.N)
    # the mean tension acts through 2 Z̄ (H + 1) N = O(δ) on a near-sphere, where Z̄ ~ 1/δ:
    # its unknown is scaled by s = rms(H + 1) so that the column is O(1) (s = 0: exact sphere)
    rms = float(np.sqrt(np.sum(sg.grid.weights * np.abs(sg.H + 1.0) ** 2) / (4 * np.pi)))
    P.zbar_scale = min(1.0, rms) if rms > 0 else 1.0
    P.near_sphere = 0.0 < rms < NEAR_SPHERE_WARN
    P.timings = dict(assembly=t1 - t0, forces=time.perf_counter() - t1, factor=0.0,
                     assembly_detail=ops.timings)
    return P


@limit_blas_threads
def solve(surf, lam=1.0, kappa=1.0, flow=None, tension_mean=None, quad_degree=None,
          geometry_degree=None, tol=GMRES_TOL, maxiter=300, lam1_shortcut=True,
          prepared=None, method="auto", skip_zero_terms=True, symmetry="auto"):
    """Velocity, tension and ∂t f of a vesicle in the linear flow ``u∞ = G X``.

    Parameters
    ----------
    surf : Surface
        Membrane shape; its degree p is the band limit of v and Z.
    lam : float
        Viscosity contrast λ >= 0.
    kappa : float or complex
        Bending rigidity (1/Ca), >= 0 when real. κ = 0 skips the bending force.
    flow : (3, 3) array or None
        Traceless velocity gradient G (None: no imposed flow).
    tension_mean : None or scalar
        None: free tension (Z̄ unknown, all Galerkin inextensibility equations imposed);
        a number: prescribed ``Z̄ = (1/4π)∫ Z d²x``, the degree-0 equation dropped.
    quad_degree : int, optional
        Degree q >= p + 1 of the rotated singular-quadrature grids (default p + 1, the
        degree of the force densities; measured on ε = 0.2 shapes, a larger q does not
        change ∂t f beyond the Galerkin truncation error).
    geometry_degree : int, optional
        Grid degree on which forces and the inextensibility constraint are evaluated and
        projected (default ``max(surf.upsample, 2p)``).
    tol, maxiter : GMRES relative tolerance and iteration cap (a ConvergenceWarning is
        issued when the tolerance is not reached).
    lam1_shortcut : bool
        For λ = 1 solve the tension Schur complement only (no double layer).
    prepared : Prepared, optional
        From :func:`prepare` for this very surface and λ (ValueError otherwise); the
        assembly is then skipped and ``quad_degree``, ``geometry_degree``,
        ``lam1_shortcut`` and ``method`` are those of the preparation (a conflicting
        ``quad_degree``, ``geometry_degree`` or ``method`` raises ValueError).
    method : {"auto", "direct", "gmres"}
        Linear solver when ``prepared`` is None (see :func:`prepare`); "auto" is dense LU
        for ``p <=`` :data:`DIRECT_MAX_DEGREE_SINGLE` (one right-hand side), else GMRES.
    skip_zero_terms : bool
        Skip the right-hand-side pieces that vanish (κ = 0: no bending force; G = 0: no
        imposed flow; Z̄ = 0: no uniform-tension load). False computes them all (same
        answer, tested).
    symmetry : {"auto", "none"}
        Inversion shortcut of the assembly for centro-symmetric shapes (see
        :func:`prepare`); ignored when ``prepared`` is given.

    Returns
    -------
    Solution
    """
    lam, G = _check_inputs(surf, lam, kappa, flow, tension_mean)
    _check_method(method)
    t0 = time.perf_counter()
    P = _preparation(surf, lam, prepared, quad_degree, geometry_degree, method, lam1_shortcut,
                     symmetry)
    t1 = time.perf_counter()
    free = tension_mean is None
    if free and P.near_sphere:
        warnings.warn(_near_sphere_message(P), ConvergenceWarning, stacklevel=2)
    cplx = surf.is_complex or np.iscomplexobj(kappa) or np.iscomplexobj(tension_mean)
    dtype = complex if cplx else float
    v_rhs, z_fixed = _right_hand_side(P, G, kappa, tension_mean, dtype, bool(skip_zero_terms))
    t2 = time.perf_counter()
    v, z, hist, used, res = _solve_system(P, free, v_rhs, z_fixed, dtype, tol, maxiter)
    t3 = time.perf_counter()
    for msg in _solver_messages(used, hist, tol, res):
        warnings.warn(msg, ConvergenceWarning, stacklevel=2)
    vel, dfdt, vol_defect, tail, Z = _outputs(P, surf, v, z)
    for msg in _resolution_messages(P.degree, tail, vol_defect):
        warnings.warn(msg, ConvergenceWarning, stacklevel=2)
    t4 = time.perf_counter()
    timings = dict(assembly=t1 - t0, rhs=t2 - t1, gmres=t3 - t2, solve=t3 - t2,
                   output=t4 - t3, total=t4 - t0, assembly_detail=P.ops.timings,
                   method=used)
    return Solution(points=surf.grid.points.copy(), weights=surf.grid.weights.copy(),
                    dfdt=dfdt, velocity=vel, tension=Z, tension_coeffs=z, velocity_vsh=v,
                    tension_mean=z[0] * _Y00, residual=float(res),
                    iterations=0 if used == "direct" else len(hist),
                    residual_history=hist, degree=P.degree, quad_degree=P.quad_degree, lam=lam,
                    timings=timings, volume_defect=vol_defect, spectral_tail=tail)


def _preparation(surf, lam, prepared, quad_degree, geometry_degree, method, lam1_shortcut,
                 symmetry):
    """The :class:`Prepared` of a solve: a new one, or ``prepared`` checked against the
    surface, λ and the options given (ValueError on a mismatch)."""
    if prepared is None:
        if method == "auto":
            method = "direct" if surf.degree <= DIRECT_MAX_DEGREE_SINGLE else "gmres"
        return prepare(surf, lam, quad_degree, geometry_degree, method, lam1_shortcut,
                       symmetry=symmetry)
    P = prepared
    if not isinstance(P, Prepared):
        raise ValueError(f"prepared must come from bim.prepare, got {type(P).__name__}")
    if not P.matches(surf, lam):
        raise ValueError("prepared was built for another surface or viscosity contrast "
                         f"(prepared: p = {P.degree}, lam = {P.lam}; "
                         f"given: p = {surf.degree}, lam = {lam})")
    for name, given, have in (("quad_degree", quad_degree, P.quad_degree),
                              ("geometry_degree", geometry_degree, P.geometry_degree)):
        if given is not None and int(given) != have:
            raise ValueError(f"{name} = {given} conflicts with the preparation's {have}")
    if method != "auto" and method != P.method:
        raise ValueError(f"method = {method!r} conflicts with the preparation's "
                         f"{P.method!r}")
    return P


def _near_sphere_message(P):
    return (f"free tension on a near-sphere (rms(H+1) = {P.zbar_scale:.1e} < "
            f"{NEAR_SPHERE_WARN:.0e}): Z̄ ~ 1/deformation acts through H + 1, which "
            f"is known only to ~{1e-16 / P.zbar_scale:.0e} relative; prescribe "
            f"tension_mean instead")


def _solver_messages(used, hist, tol, res):
    """Warnings of the linear solve: GMRES short of its tolerance, a large LU residual."""
    out = []
    if used == "gmres" and hist and hist[-1] >= tol:
        out.append(f"GMRES stopped after {len(hist)} iterations at relative residual "
                   f"{hist[-1]:.2e} > tol = {tol:.1e}")
    if used == "direct" and not res < DIRECT_RESIDUAL_TOL:
        out.append(f"dense LU solve left relative residual {res:.2e} > "
                   f"{DIRECT_RESIDUAL_TOL:.0e} (ill-conditioned system)")
    return out


def _outputs(P, surf, v, z):
    """Velocity, ∂t f, volume defect and spectral tail, tension on the output grid
    (ValueError when ∂t f is not finite)."""
    p = P.degree
    ncoef = (p + 1) ** 2
    vel = op.vsh_synthesis(P.out_grid, v)
    dfdt = np.sum(vel * surf.n_raw, axis=1)
    # a-posteriori check (docs/conventions.md §7): the exact solution conserves the volume
    w = surf.grid.weights * surf.u**2
    scale = np.sum(np.abs(w * dfdt))
    vol_defect = float(abs(np.sum(w * dfdt)) / scale) if scale > 0 else 0.0
    if not np.all(np.isfinite(dfdt)):
        raise ValueError("the solve produced non-finite values (degenerate surface or "
                         "parameters)")
    cf = surf.grid.analysis(dfdt)
    top = (p - 1) ** 2 if p >= 4 else ncoef  # degrees p−1 and p

    def tail_of(c):
        norm = np.sqrt(np.sum(c**2))
        return float(np.sqrt(np.sum(c[top:] ** 2)) / norm) if norm > 0 else 0.0

    # complex solves: the smaller tail of the real and imaginary parts, since one part may be
    # pure rounding noise (a complex step i·h: Re ∂t f ~ 1e-16 spread over every degree)
    parts = [c for c in ((cf.real, cf.imag) if np.iscomplexobj(cf) else (cf,)) if np.any(c)]
    tail = min((tail_of(c) for c in parts), default=0.0)
    return vel, dfdt, vol_defect, tail, surf.grid.synthesis(z)


def _resolution_messages(p, tail, vol_defect):
    """Warnings of an under-resolved solve: spectral tail, volume defect."""
    out = []
    if tail > SPECTRAL_TAIL_WARN:  # real and complex solves alike
        out.append(f"under-resolved: the degrees p−1, p = {p} hold a fraction {tail:.1e} > "
                   f"{SPECTRAL_TAIL_WARN:.0e} of ∂t f (expect errors of that order; raise "
                   f"the degree)")
    if vol_defect > VOLUME_DEFECT_WARN:
        out.append(f"volume is not conserved: |∫(1+f)²∂t f| / ∫|(1+f)²∂t f| = "
                   f"{vol_defect:.1e} > {VOLUME_DEFECT_WARN:.0e}: the shape is under-"
                   f"resolved at p = {p} (raise the degree)")
    return out
