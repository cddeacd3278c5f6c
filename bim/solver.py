"""Spectral Galerkin boundary-integral solver for a vesicle in a linear Stokes flow.

Equation (docs/conventions.md §5), for the membrane velocity v on ``R(x) = x(1 + f(x))``:

    (1+λ) v = 2 u∞(R) + 2 S[F] + 2(1−λ) D[v],   u∞(X) = G X,
    F = κ·bending_force + tension_force(Z),

with local inextensibility ``∫ Y_kl J div_Σ v d²x = 0`` (docs/conventions.md §6) and the kinematics
``∂t f = v·n``, ``n = x − ∇_S f/(1+f)`` (docs/conventions.md §7).

Discretisation: v in vector spherical harmonics of degree ≤ p (:mod:`bim.quadrature`), Z in
scalar harmonics of degree ≤ p, Galerkin tests of the same spaces; layer operators from
:func:`bim.operators.assemble_layers`. For λ ≠ 1 the λ = 0 null space of ``I − 2D`` is
removed by the Wielandt term ``(1−λ) N ⟨v·N⟩`` (⟨·⟩ the area mean), which vanishes on the
true solution (``∫ v·N dA = 0``, volume conservation), so it changes nothing but the
conditioning. Linear solves: right-preconditioned GMRES, the preconditioner being the exact
inverse of the same problem on the unit sphere (block diagonal in (l, m), from
:func:`bim.operators.sphere_blocks`; with free tension corrected for the mean-tension
unknown, on which the sphere's uniform tension exerts no force: :func:`_zbar_coupling`),
or a dense LU of the same Galerkin matrix
(:func:`system_matrix`, built column-batched by :mod:`bim.dense`). λ = 1: the double layer
is not computed and only the tension is solved for (Schur complement, ``C S T z = −C v0``).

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
from functools import lru_cache

import numpy as np
import scipy.linalg

from . import _product
from . import dense as dn
from . import operators as op
from . import quadrature as qd
from ._threads import limit_blas_threads
from .force import bending_force, tension_force
from .sh import degree_order
from .surface import Surface

__all__ = ["solve", "solve_complex_steps", "prepare", "Prepared", "system_matrix", "Solution",
           "ConvergenceWarning",
           "FLOW_TRACE_TOL", "GMRES_TOL", "DIRECT_MAX_DEGREE",
           "DIRECT_MAX_DEGREE_SINGLE", "VOLUME_DEFECT_WARN",
           "SPECTRAL_TAIL_WARN", "LAM_ACCURACY_LIMIT", "memory_estimate",
           "COMPLEX_STEP_MAX"]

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
    """Right-preconditioned full GMRES; returns (x, relative residuals per iteration,
    ``A x``). ``A x`` is ``Σ y_k A M V_k`` from the products of the iterations (A and M
    are linear), so the true residual of x costs no further product. The small
    least-squares problem is kept in QR form by Givens rotations (its residual is the
    last rotated right-hand side), y from one triangular solve at the end."""
    beta = np.linalg.norm(b)
    if beta == 0.0:
        return np.zeros_like(b), [0.0], np.zeros_like(b)
    cplx = np.iscomplexobj(b)
    dtype = np.result_type(b, complex) if cplx else float
    V = np.zeros((maxiter + 1, b.size), dtype=dtype)
    W = np.zeros((maxiter, b.size), dtype=dtype)  # A M V_k
    R = np.zeros((maxiter + 1, maxiter), dtype=dtype)  # H, rotated to upper triangular
    cs = np.zeros(maxiter)
    sn = np.zeros(maxiter, dtype=dtype)
    g = np.zeros(maxiter + 1, dtype=dtype)
    g[0] = beta
    V[0] = b / beta
    hist = []
    k = 0
    for k in range(maxiter):
        w = apply_A(apply_M(V[k]))
        W[k] = w
        h = np.zeros(k + 2, dtype=dtype)
        Vk = V[: k + 1].conj() if cplx else V[: k + 1]
        for _ in range(2):  # Gram–Schmidt twice: orthogonality to machine precision
            hk = Vk @ w
            w = w - hk @ V[: k + 1]
            h[: k + 1] += hk
        h[k + 1] = np.linalg.norm(w)
        if h[k + 1] != 0:
            V[k + 1] = w / h[k + 1]
        for i in range(k):  # the earlier rotations
            a, c = h[i], h[i + 1]
            h[i] = cs[i] * a + sn[i] * c
            h[i + 1] = -np.conj(sn[i]) * a + cs[i] * c
        a, c = h[k], h[k + 1]
        r = np.hypot(abs(a), abs(c))
        if r == 0.0:
            cs[k], sn[k] = 1.0, 0.0
        elif a == 0:
            cs[k], sn[k], h[k] = 0.0, 1.0, c
        else:
            cs[k] = abs(a) / r
            sn[k] = (a / abs(a)) * np.conj(c) / r
            h[k] = (a / abs(a)) * r
        h[k + 1] = 0.0
        g[k + 1] = -np.conj(sn[k]) * g[k]
        g[k] = cs[k] * g[k]
        R[: k + 2, k] = h
        hist.append(float(abs(g[k + 1]) / beta))
        if hist[-1] < tol or r == 0.0 or h[k] == 0:
            break
    n = k + 1
    y = scipy.linalg.solve_triangular(R[:n, :n], g[:n], check_finite=False)
    x = apply_M(y @ V[:n])
    return x, hist, y @ W[:n]


# ------------------------------------------------------------------ solver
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
#: LU pivot ratio below which the system counts as singular (a few hundred ulps).
SINGULAR_PIVOT_RATIO = 1e-13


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
    # assembly threads, at most (bim.operators.auto_threads may use fewer on a busy machine)
    threads = 1 if p < op.PARALLEL_MIN_DEGREE else (op._cores() if op.THREADS is None
                                                    else op.THREADS)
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
    if method not in ("auto", "direct", "gmres"):
        raise ValueError(f"method must be 'auto', 'direct' or 'gmres', got {method!r}")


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
    if not isinstance(surf, Surface):
        raise ValueError(f"surf must be a bim.Surface, got {type(surf).__name__}")
    if np.ndim(lam) != 0 or np.iscomplexobj(lam) or not np.isfinite(lam) or lam < 0:
        raise ValueError(f"lam must be a finite real number >= 0, got {lam!r}")
    _check_method(method)
    if symmetry not in ("auto", "none"):
        raise ValueError(f"symmetry must be 'auto' or 'none', got {symmetry!r}")
    lam = float(lam)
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


# ------------------------------------------------------------------ operator pieces
def _single(P, F):
    """VSH coefficients (3, ncoef) of S[F] for a force F (n_g, 3) on the geometry grid."""
    fused = _product.fused_product(P)
    if _product.applies(fused, P, F):
        return _product.single_fused(fused, P, F)
    return P.ops.single_from_coeffs(op.cart_analysis(P.dgrid, F).reshape(-1))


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
    Z, g_t, g_p = op._synth_grad(grid, np.asarray(a)[:, None])
    return Z.reshape(n), (grid.e_theta.reshape(n, 3) * g_t + grid.e_phi.reshape(n, 3) * g_p)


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
    _, g_t, g_p = op._synth_grad(g1, c, value=False)  # ∂θ and (1/sinθ)∂φ, (n, 3)
    return P.sg.grid.analysis(np.sum(a_t * g_t, axis=1) + np.sum(a_p * g_p, axis=1))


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


_Y00 = 1.0 / np.sqrt(4.0 * np.pi)


def _rows(P, free):
    ncoef = (P.degree + 1) ** 2
    return np.arange(ncoef) if free else np.arange(1, ncoef)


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
        dens = op.cart_analysis(P.dgrid, _tforce(P, z)).reshape(-1, 1)
        vals = P.ops.single_values(2.0 * dens)
        if lam != 1.0:
            cd = 2.0 * (1.0 - lam) * cart
            vals = vals + P.ops.double_values(None, cart=cd,
                                              grid_values=P.ops.grid_values_of_cartesian(cd))
        rv = (1.0 + lam) * v - op.vsh_analysis(P.ops.grid, vals.reshape(-1, 3))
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
    ct = op._proj(g1, g1.dPT, (u * a_t).reshape(shape))  # (ncd, 3)
    cp = op._proj(g1, g1.PsT, (u * a_p).reshape(shape))
    cbar = ct - m_of[:, None] * cp[partner]  # adjoint of c -> m c[partner]
    # adjoint of velocity_cartesian: projection (with weights) after a VSH synthesis
    dg = qd.sphere_grid(p + 1)
    g = op._synth(dg, dg.P, cbar).reshape(dg.nlat, dg.nphi, 3) * dg.weights[:, :, None]
    row = op._vsh_proj(qd.sphere_grid(p, p + 2, 2 * p + 4), g[..., None])[..., 0]
    row[1:, 0] = 0.0
    return row


# ------------------------------------------------------------------ dense matrices
def _single_tension_matrix(P):
    """VSH coefficients (3·ncoef, ncoef) of S[T z] for the unit tension coefficients."""
    ncoef = (P.degree + 1) ** 2
    if P.degree <= dn.TABLE_MAX_DEGREE:  # the tension forces from cached tables
        return dn.single_batch(P.ops, dn.density_batch(P.dgrid, dn.tension_force_matrix(P.sg)))
    cols = []
    for s in range(0, ncoef, dn.COLUMN_CHUNK):
        eye = np.eye(ncoef)[:, s:s + dn.COLUMN_CHUNK]
        F = dn.tension_force_batch(P.sg, eye)
        cols.append(dn.single_batch(P.ops, dn.density_batch(P.dgrid, F)))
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
        return dn.constraint_batch(P.sg, P.grid, ST[:, rows])[rows]  # not the identity
    lam = P.lam
    Avv = (1.0 + lam) * np.eye(nv, dtype=ST.dtype)
    if lam != 1.0:
        Avv = Avv - 2.0 * (1.0 - lam) * dn.double_matrix(P.ops)
        Avv = Avv + (1.0 - lam) * np.outer(P.c_N.reshape(-1), P.phi_N.reshape(-1))
    A = np.zeros((nv + ncoef, nv + ncoef), dtype=np.result_type(Avv, ST))
    A[:nv, :nv] = Avv
    A[:nv, nv:] = -2.0 * ST
    A[nv:, :nv] = dn.constraint_matrix(P.sg, P.grid)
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
    if np.iscomplexobj(b) and not np.iscomplexobj(lu[0]):
        return (scipy.linalg.lu_solve(lu, b.real, check_finite=False)
                + 1j * scipy.linalg.lu_solve(lu, b.imag, check_finite=False))
    return scipy.linalg.lu_solve(lu, b, check_finite=False)


def _linear_solve(P, free, apply_A, apply_M, b, tol, maxiter, residual=True):
    """``(x, residual history, solver used, A x)``: dense LU (method "direct", A x None) or
    GMRES (A x from its products, :func:`_gmres`). ``residual=False``: the LU solve's
    residual is not measured (history empty)."""
    if P.method == "direct":
        lu = _factor(P, free)
        if lu is not None:
            x = _lu_solve(lu, b)
            if free:
                x[_zbar_index(P)] /= P.zbar_scale
            if not residual:
                return x, [], "direct", None
            # the residual with the dense matrix (equal to the matrix-free operator to
            # rounding, tests/test_bim_prepared.py), on the scaled unknowns it was built for
            xs = x.copy()
            if free:
                xs[_zbar_index(P)] *= P.zbar_scale
            nb = np.linalg.norm(b)
            res = np.linalg.norm(P._matrix[free] @ xs - b) / nb if nb > 0 else 0.0
            return x, [float(res)], "direct", None
    x, hist, Ax = _gmres(apply_A, apply_M, b, tol, maxiter)
    return x, hist, "gmres", Ax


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
    vg = op.vsh_synthesis(P0.grid, v0)
    d = np.swapaxes(dg.gradient(dg.analysis(vg)), 1, 2)  # (n, i, j), as surface_divergence
    zc = z0.copy()
    zc[0] = 0.0
    Z = sg.grid.synthesis(zc)
    return dict(v0=v0, z0=z0, cart=P0.ops.velocity_cartesian(v0.reshape(-1, 1)),
                vgrid=op._vsh_synth(P0.ops.grid, v0.reshape(3, ncoef, 1)), d=d,
                tr=np.trace(d, axis1=1, axis2=2), Z=Z, gradZ=dg.gradient(dg.analysis(Z)),
                zbar=z0[0] * _Y00, dummy=(x0[ncoef], x0[2 * ncoef]))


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
        rv = rv + 2.0 * op.vsh_analysis(P.grid, sg.R @ G.T)
    rv = rv - (1.0 + lam) * v0
    if lam != 1.0:
        Dv = op.vsh_analysis(P.ops.grid, P.ops.double_values(
            None, cart=base["cart"], grid_values=base["vgrid"]).reshape(-1, 3))
        rv = rv + 2.0 * (1.0 - lam) * Dv - (1.0 - lam) * P.c_N * np.sum(P.phi_N * v0)
    rv[1:, 0] = -base["dummy"][0], -base["dummy"][1]
    d, N = base["d"], sg.N
    div = (base["tr"] - np.einsum("ki,kij,kj->k", N, d, N)) / sg.u
    rz = -sg.grid.analysis(sg.J * div)
    if not free:
        rz[0] = -base["z0"][0]

    return np.concatenate([rv.reshape(-1), rz]), _saddle_finish(ncoef, z_fixed, free)


# ------------------------------------------------------------------ steps of solve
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


def _right_hand_side(P, G, kappa, tension_mean, dtype, skip):
    """Velocity load (3, ncoef) of the known forces and flow, and the prescribed tension
    coefficients (ncoef,): linear in (G, κ, Z̄); with ``skip`` the vanishing pieces are
    not computed."""
    ncoef = (P.degree + 1) ** 2
    v_rhs = np.zeros((3, ncoef), dtype=dtype)
    if not skip or np.any(G != 0):
        v_rhs = v_rhs + op.vsh_analysis(P.grid, P.sg.R @ G.T)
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


def _solve_system(P, free, v_rhs, z_fixed, dtype, tol, maxiter):
    """Solve the system of :func:`_system`; returns (v, z, residual history, solver used,
    final relative residual)."""
    apply_A, apply_M, b, finish = _system(P, free, v_rhs, z_fixed, dtype)
    x, hist, used, Ax = _linear_solve(P, free, apply_A, apply_M, b, tol, maxiter)
    if used == "direct":  # _linear_solve measured it, the same way
        res = hist[0]
    else:  # the true residual, A x from GMRES's own products (see _gmres)
        nb = np.linalg.norm(b)
        res = np.linalg.norm(Ax - b) / nb if nb > 0 else 0.0
    v, z = finish(x)
    return v, z, hist, used, res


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
