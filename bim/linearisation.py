"""Linearisation of the full dynamics about a shape: manifold, symmetry blocks, spectrum.

The shape coefficients c (degree p) evolve by ``∂t c = F(c)``, F the SH coefficients of
∂t f (:func:`bim.dfdt_coeffs`). The free-tension dynamics conserves the volume and the area,
so the states of one problem lie on the manifold ``V = 4π/3``, ``A = 4π + Δ``
(docs/conventions.md §11): :func:`to_manifold` puts a shape on it, :func:`manifold_gradients`
gives its normals (the first variations of V and A).

Symmetry. Linear flows are odd under the inversion x -> −x, and a flow in the (x, y) plane
is even under the reflection z -> −z; a tank-treading state inherits both. The real SH of
degree l and order m have parity (−1)^l under inversion and (−1)^(l+m) under the reflection
(:func:`symmetry_classes`), so the Jacobian of F at such a state splits into four
independent blocks, each computed column by column by complex steps
(:func:`complex_step_block`, :func:`block_jacobians`):

* class 0 (even, even): the TT block. The Jacobian maps into the tangent space of the
  manifold and its two normal directions carry no dynamics: the spectrum on the manifold is
  that of ``Tᵀ J T``, T an orthonormal basis of the complement of the gradients of V and A.
* classes 2 and 3 (odd under inversion) hold the rigid translations ``δf = e·n``
  (n = x − ∇_S f/(1+f), the kinematic normal; :func:`translation_modes`): x and y in
  class 2 (in shear a displacement along y drifts along x: a Jordan pair), z in class 3.
  They span an invariant subspace of neutral modes; the spectrum reported is that of the
  quotient ``Wᵀ J W``, W an orthonormal basis of their complement, and the neutral part is
  reported separately.

:func:`spectrum` gives the eigenvalues of the full linearised dynamics on the manifold,
translations excluded, with the block each came from.
"""

import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from .complex_step import solve_complex_steps
from .sh import degree_order
from .solver import ConvergenceWarning
from .surface import Surface

__all__ = ["symmetry_classes", "manifold_gradients", "to_manifold", "complex_step_block",
           "translation_modes", "block_jacobians", "Spectrum", "spectrum", "BLOCK_NAMES",
           "COMPLEX_STEP", "AREA_UPSAMPLE"]

#: imaginary step of the complex-step Jacobian columns
COMPLEX_STEP = 1e-20


#: grid degree of the area and volume quadratures, as a multiple of p
AREA_UPSAMPLE = 3


BLOCK_NAMES = {0: "inversion-even, z-even (TT)", 1: "inversion-even, z-odd",
               2: "inversion-odd, z-even", 3: "inversion-odd, z-odd"}


def symmetry_classes(p, planar=True):
    """Symmetry class of every real SH coefficient (ncoef,): ``2·(l mod 2) + ((l+m) mod 2)``
    (0: even under inversion and under z -> −z, the TT class); with ``planar=False`` only
    the inversion parity (0 or 2)."""
    l_of, m_of = degree_order(p)
    refl = (l_of + m_of) % 2 if planar else 0 * l_of
    return 2 * (l_of % 2) + refl


def _is_planar(G):
    return bool(np.all(G[2, :] == 0) and np.all(G[:, 2] == 0))


def manifold_gradients(surf):
    """Coefficients (ncoef,) of the first variations of V and A: ``(1+f)²`` and
    ``−2H(1+f)²``, projected on the surface's grid."""
    u2 = surf.u * surf.u
    return surf.grid.analysis(u2), surf.grid.analysis(-2.0 * surf.H * u2)


def _shape(c, p):
    return Surface(c, p, upsample=AREA_UPSAMPLE * p)


def to_manifold(coeffs, p, excess_area, maxiter=30, tol=1e-14):
    """Rescale the non-constant part of f and shift its mean so that ``V = 4π/3`` and
    ``A = 4π + Δ`` (2-D Newton). Returns the new coefficients.

    Raises
    ------
    ValueError
        The shape cannot be brought onto the manifold (no non-constant part, or no
        convergence: the excess area is beyond what this shape can hold).
    """
    c = np.array(coeffs, dtype=float)
    shape = c.copy()
    shape[0] = 0.0
    if not np.any(shape):
        raise ValueError("a sphere has no excess area: give a non-spherical shape")
    V0, A0 = 4.0 * np.pi / 3.0, 4.0 * np.pi + excess_area
    a, b = 1.0, c[0]
    for _ in range(maxiter):
        x = a * shape
        x[0] = b
        try:
            s = _shape(x, p)
        except ValueError as err:
            raise ValueError(f"cannot reach excess area {excess_area}: {err}") from None
        gV, gA = manifold_gradients(s)
        r = np.array([s.volume() - V0, s.area() - A0])
        if np.all(np.abs(r) < tol * np.array([V0, A0])):
            return x
        # d/da = ⟨g, shape⟩, d/db = g_0 (the Y00 coefficient)
        M = np.array([[gV @ shape, gV[0]], [gA @ shape, gA[0]]])
        da, db = np.linalg.solve(M, -r)
        a, b = a + da, b + db
    raise ValueError(f"cannot bring the shape onto excess area {excess_area} "
                     f"(volume/area residual {r})")


def complex_step_block(coeffs, p, lam, kappa, flow, idx):
    """Block ``∂F[idx]/∂c[idx]`` (n, n) of the Jacobian of the ∂t f coefficients, column by
    column by complex steps ``Im F(c + i h e_k)/h`` (h = :data:`COMPLEX_STEP`).

    The complex solves are linearised about the real solve at c
    (:func:`bim.complex_step.solve_complex_steps`: one real factorisation for all columns, the
    complex shape's operator applied to the real solution only); equal to the column-by-
    column complex solves ``dfdt_coeffs(c + i h e_k)`` to rounding (tests/test_bim_speed_steps.py).
    """
    base = np.asarray(coeffs, dtype=float)
    idx = np.asarray(idx)
    surf = Surface(base, p)
    E = np.zeros((idx.size, base.size))
    E[np.arange(idx.size), idx] = 1.0
    with warnings.catch_warnings():  # as dfdt_coeffs(quiet=True): the dynamics checks
        warnings.simplefilter("ignore", ConvergenceWarning)
        _, sols = solve_complex_steps(surf, lam, kappa, flow, E, COMPLEX_STEP)
    J = np.empty((idx.size, idx.size))
    for j, sol in enumerate(sols):
        J[:, j] = surf.grid.analysis(sol.dfdt.imag)[idx] / COMPLEX_STEP
    return J


def translation_modes(surf):
    """Coefficients (3, ncoef) of the rigid translations δf = e·n along x, y, z."""
    return np.stack([surf.grid.analysis(surf.n_raw[:, i]) for i in range(3)])


def block_jacobians(coeffs, p, lam, kappa, flow, classes=None, planar=True):
    """Complex-step Jacobians of F in the symmetry classes: dict class -> (idx, J)."""
    cls = symmetry_classes(p, planar)
    want = sorted(set(cls)) if classes is None else classes
    out = {}
    for b in want:
        idx = np.flatnonzero(cls == b)
        out[b] = (idx, complex_step_block(coeffs, p, lam, kappa, flow, idx))
    return out


def _complement(U, n):
    """Orthonormal basis (n, n − r) of the complement of the columns of U (n, r)."""
    Q, _ = np.linalg.qr(U, mode="complete")
    return Q[:, U.shape[1]:]


@dataclass
class Spectrum:
    """Spectrum of a TT state's linearisation on the manifold (:func:`spectrum`).

    Attributes
    ----------
    eigenvalues : complex, translations excluded, largest real part first
    blocks : class of each eigenvalue (0..3, :data:`BLOCK_NAMES`)
    neutral : eigenvalues of the translation subspace (≈ 0: a check)
    leading : the eigenvalue of largest real part; leading_block : its class
    jacobians : class -> (coefficient indices, block Jacobian of ∂t f)
    modes : class -> (indices, eigenvalues, eigenvectors (n_block, k) in the block's
        coefficients, tangent to the manifold / free of translations)
    timings : seconds and complex solves
    """

    eigenvalues: np.ndarray
    blocks: np.ndarray
    neutral: np.ndarray
    jacobians: dict = field(default_factory=dict)
    modes: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)

    @property
    def leading(self):
        return self.eigenvalues[0]

    @property
    def leading_block(self):
        return int(self.blocks[0])

    def by_block(self, b):
        return self.eigenvalues[self.blocks == b]


def spectrum(state, classes=None):
    """Spectrum of the linearised full dynamics at a :class:`bim.steady.TankTreading` state.

    Parameters
    ----------
    state : TankTreading (or a (coeffs, p, lam, kappa, flow) tuple)
    classes : list of symmetry classes to compute (default all four)

    Returns
    -------
    Spectrum
    """
    t0 = time.perf_counter()
    if hasattr(state, "surface"):  # a TankTreading
        c, p, lam, kappa, G = (state.surface.coeffs, state.degree, state.lam, state.kappa,
                               state.flow)
    else:
        c, p, lam, kappa, G = state
    planar = _is_planar(G)
    jacs = block_jacobians(c, p, lam, kappa, G, classes, planar)
    surf = Surface(c, p, upsample=3 * p)
    gV, gA = manifold_gradients(surf)
    trans = translation_modes(Surface(c, p))
    eig, blk, neutral, modes = [], [], [], {}
    for b, (idx, J) in jacs.items():
        if b == 0:
            U = np.stack([gV[idx], gA[idx]], axis=1)
            W = _complement(U, idx.size)
            M = W.T @ J @ W
        else:
            t = trans[:, idx]
            keep = np.linalg.norm(t, axis=1) > 1e-8 * np.linalg.norm(trans, axis=1)
            if np.any(keep):
                Uq, _ = np.linalg.qr(t[keep].T)
                neutral.extend(np.linalg.eigvals(Uq.T @ J @ Uq))
                W = _complement(Uq, idx.size)
            else:
                W = np.eye(idx.size)
            M = W.T @ J @ W
        ev, vec = np.linalg.eig(M)
        modes[b] = (idx, ev, W @ vec)
        eig.extend(ev)
        blk.extend([b] * ev.size)
    eig, blk = np.array(eig), np.array(blk)
    order = np.argsort(-eig.real, kind="stable")
    return Spectrum(eigenvalues=eig[order], blocks=blk[order], neutral=np.array(neutral),
                    jacobians=jacs, modes=modes,
                    timings=dict(seconds=time.perf_counter() - t0,
                                 complex_solves=int(sum(J.shape[1] for _, J in
                                                        jacs.values()))))
