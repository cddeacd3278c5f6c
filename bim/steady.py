"""Steady tank-treading (TT) states of the full equations, by Newton's method.

Problem (docs/conventions.md §11). Find the shape coefficients c (degree p) with ``∂t f = 0``
on the manifold ``V = 4π/3``, ``A = 4π + Δ``. The free-tension dynamics conserves V and A, so the
Jacobian of ∂t f has two (near) null directions, along the family of steady states of other
(V, A); the equations solved are therefore the residual projected onto the tangent space of
the manifold plus the two constraints, a square system::

    Tᵀ F(c) = 0,   V(c) = 4π/3,   A(c) = 4π + Δ,

with F the SH coefficients of ∂t f (:func:`bim.dfdt_coeffs`), T an orthonormal basis of the
complement of the gradients ``g_V = ∫ (1+f)² Y_k`` and ``g_A = ∫ −2H (1+f)² Y_k`` (the first
variations δV = ∫(1+f)²δf, δA = ∫ −2H x·N dA δf, ``x·N dA = (1+f)² d²x``). The part of F
along g_V and g_A is the discrete violation of the conservation laws (spectrally small):
``residual`` reports the whole ∂t f, ``tangent_residual`` what Newton drives to zero.

Symmetry. A TT state is even under the inversion x -> −x and, in a planar flow, under the
reflection z -> −z (:mod:`bim.linearisation`, :func:`bim.linearisation.symmetry_classes`),
so its unknowns are the class-0 coefficients (l and l + m even) only.

Jacobian. Columns by complex steps ``Im F(c + i h e_j)/h`` (h = 1e-20,
:func:`bim.linearisation.complex_step_block`): exact to rounding, one complex solve each.
The first Newton solves run at a lower degree, where the Jacobian is cheap; the degree-p
iterations start from it (Broyden updates), the higher-degree unknowns being preconditioned
by the unit-sphere relaxation rates (:func:`bim.sphere_rates`).

Branch. Several steady states coexist (docs/conventions.md §11); Newton starts from the
leading-order shape only in its range (λ ≤ :func:`direct_lambda`, κ ≤ :data:`KAPPA_DIRECT`)
and otherwise follows the TT branch from there by continuation (in κ, then in λ); where
Newton from the leading-order shape is not trusted (Δ above :data:`DELTA_ENTRY`), the branch
is entered by continuation in Δ from DELTA_ENTRY. Each continuation step is guarded
(:mod:`bim._branch`, the guards of :func:`bim.stability.critical_lambda`'s march): the
corrector must land near the linear predictor, and the inclination may neither jump by more
than :data:`MAX_ANGLE_STEP` nor change sign where the predictor did not foresee it, else the
step is halved; beyond the inclination collapse at large Ca a long step lands on another,
unstable steady state (measured at Δ = 0.43, κ = 0.01, p = 10, λ = 10: inclination −0.0073
and a pair +0.0129 ± 0.313i, where the branch has −0.00034 and −6.2e-5 ± 0.293i).
:class:`NoSteadyState` says where the branch ended. Every state says how it was reached
(``path``, ``steps``) and whether it is linearly stable (``stable``, from its spectrum).
"""

import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from ._branch import BRANCH_JUMP, MAX_ANGLE_STEP, Leg, follow
from ._checks import check_choice, check_flow, check_integer, check_nonnegative, check_positive
from .diagnostics import inclination
from .errors import NoSteadyState
from .flows import SHEAR
from .linearisation import (
    _is_planar,
    _shape,
    complex_step_block,
    manifold_gradients,
    spectrum,
    symmetry_classes,
    to_manifold,
)
from .rates import dfdt_coeffs, sphere_rates
from .sh import get_grid, resample
from .surface import Surface

__all__ = ["TankTreading", "tank_treading", "leading_order_shape", "direct_lambda",
           "NEWTON_TOL", "COARSE_DEGREE", "KAPPA_DIRECT", "DELTA_ENTRY", "BRANCH_JUMP",
           "MAX_ANGLE_STEP", "MAX_EXCESS_AREA"]

#: relative residual of the projected equations at which Newton stops (with the
#: constraints met to the same relative accuracy)
NEWTON_TOL = 1e-10
#: degree of the first Newton level (cheap exact Jacobian), when p is larger
COARSE_DEGREE = 6
#: bending rigidity above which :func:`tank_treading` without a guess follows the branch in
#: κ from this value (geometric steps of KAPPA_STEP) instead of starting from the
#: leading-order shape: measured at Δ = 0.05, λ = 3, p = 6, Newton from the leading-order
#: shape at κ = 300 lands on a spurious state (∂t f 5e-4 of the velocity along the manifold
#: normals, eigenvalue +31) while the branch from κ = 30 gives a stable one
KAPPA_DIRECT = 30.0
KAPPA_STEP = 10.0
#: smallest inclination of the leading-order shape from which Newton starts directly
#: (:func:`direct_lambda`); larger λ follow the branch in λ
DIRECT_ANGLE = np.pi / 8
#: continuation in λ: first step, largest step and smallest step (relative to max(1, λ))
LAM_STEP = 2.0
LAM_STEP_MAX = 0.25
MIN_LAM_STEP = 1e-3
#: a λ step shorter than this fraction of the last secant's span starts from the last state
SHORT_STEP = 0.25
#: continuation in Δ, the entry of the branch above DELTA_ENTRY: Newton from the
#: leading-order shape fails there (measured at Δ = 0.1, λ = 7, κ = 30 and at Δ = 0.43 for
#: λ ≤ 2.7, κ = 3 and 30, p = 6) or lands on another steady state (Δ = 0.43, λ = 1, κ = 10);
#: geometric steps of DELTA_STEP in Δ (square-rooted on failure, down to MIN_DELTA_STEP)
DELTA_ENTRY = 0.05
DELTA_STEP = 1.6
MIN_DELTA_STEP = 1.01
#: continuation: a step's Broyden starts from the last state's Jacobian (no fresh complex
#: solves) when that state took at most this many iterations, else from a fresh one
JAC_REUSE_ITERATIONS = 10
#: excess area above which the radial graph is not attempted (a 2:1 spheroid has Δ ≈ 0.9)
MAX_EXCESS_AREA = 3.0


def leading_order_shape(excess_area, lam, p, flow=None):
    """The leading-order TT shape: f2 in the shear plane, ``f2 ∝ (x·e)² − (x·e⊥)²`` with the
    long axis e at the small-deformation angle ``ψ = π/4 − √Δ (23λ+32)/(16√(30π))``
    (docs/conventions.md §11; for another planar flow, the extensional axis of its strain),
    brought onto the manifold by :func:`bim.linearisation.to_manifold`. Returns the
    coefficients (ncoef,)."""
    G = SHEAR if flow is None else np.asarray(flow, dtype=float)
    S = 0.5 * (G + G.T)
    w, V = np.linalg.eigh(S[:2, :2])
    e_ext = V[:, np.argmax(w)]
    psi = float(np.arctan2(e_ext[1], e_ext[0]))
    if flow is None or np.array_equal(G, SHEAR):
        psi = np.pi / 4 - np.sqrt(excess_area) * (23 * lam + 32) / (16 * np.sqrt(30 * np.pi))
    e = np.array([np.cos(psi), np.sin(psi), 0.0])
    en = np.array([-np.sin(psi), np.cos(psi), 0.0])
    grid = get_grid(max(p, 2))
    x = grid.points
    f2 = (x @ e) ** 2 - (x @ en) ** 2
    f2 = f2 / np.sqrt(2.0 * np.sum(grid.weights * f2**2))  # 2∫f2² = 1
    c = resample(grid.analysis(np.sqrt(excess_area) * f2), p)
    return to_manifold(c, p, excess_area)


@dataclass
class TankTreading:
    """A steady TT state of the full equations (:func:`tank_treading`).

    Attributes
    ----------
    surface : bim.Surface, the steady shape (V = 4π/3, A = 4π + Δ)
    inclination : radians, long axis from x towards y in the shear plane
        (:func:`bim.diagnostics.inclination`)
    tension_mean : Z̄ of the steady state
    residual : ``rms(∂t f) / rms(|v|)``, the relative size of ∂t f at the returned shape
    tangent_residual : the same for the projected residual Newton solves (see module)
    history : relative projected residual per Newton iteration, all levels in order
    levels : degrees of the Newton levels; iterations : Newton iterations in all
    excess_area, lam, kappa, degree, flow : the problem
    timings : seconds per phase (solves, jacobian, total) and the counts of real and
        complex solves
    eigenvalues : the spectrum of the linearisation on the manifold (computed on first
        access, :func:`bim.linearisation.spectrum`)
    stable : whether the state is linearly stable: every eigenvalue of the spectrum
        (translations excluded) has a negative real part. Computed on first access from the
        spectrum (all four symmetry blocks: (p+1)² complex solves, e.g. about 1 s at
        p = 10), then cached with it
    path : how the state was reached: "direct" (Newton from the leading-order shape),
        "guess" (from the caller's guess) or "continuation: ..." (the legs followed, in Δ,
        κ and λ, with their numbers of steps and refused tries, and the final degree lift)
    steps : the continuation's accepted states in order, as dicts (param, value,
        inclination, jump: the jump ratio, None where no predictor tested it); [] unless
        the path is a continuation
    """

    surface: Surface
    inclination: float
    tension_mean: float
    residual: float
    tangent_residual: float
    history: list
    levels: list
    iterations: int
    excess_area: float
    lam: float
    kappa: float
    degree: int
    flow: np.ndarray
    timings: dict = field(default_factory=dict)
    path: str = "direct"
    steps: list = field(default_factory=list)
    _spectrum: object = None
    #: the last exact class-0 block Jacobian of a single-level solve (near the state; the
    #: next continuation step's Broyden starts from it), else None
    _jacobian: object = field(default=None, repr=False, compare=False)

    @property
    def coeffs(self):
        return self.surface.coeffs

    @property
    def eigenvalues(self):
        """Spectrum on the manifold, translations excluded, largest real part first."""
        return self.spectrum().eigenvalues

    @property
    def stable(self):
        """Linearly stable: the leading eigenvalue's real part is negative (computes the
        spectrum on first access, see the class docstring)."""
        return bool(self.spectrum().leading.real < 0)

    def spectrum(self):
        """:class:`bim.linearisation.Spectrum` of the state (cached)."""
        if self._spectrum is None:
            self._spectrum = spectrum(self)
        return self._spectrum


def _check(excess_area, lam, kappa, degree, flow):
    """The arguments of :func:`tank_treading`, checked (ValueError): (Δ, λ, κ, p, G)."""
    excess_area = check_positive("excess_area", excess_area)
    if excess_area > MAX_EXCESS_AREA:
        raise ValueError(f"excess_area = {excess_area} > {MAX_EXCESS_AREA}: beyond what a "
                         f"resolved radial graph of the leading-order shape can hold")
    lam = check_nonnegative("lam", lam)
    kappa = check_nonnegative("kappa", kappa)
    degree = check_integer("degree", degree, 2)
    G = SHEAR if flow is None else check_flow(flow, real=True)
    if not np.any(G):
        raise ValueError("flow must not vanish: at rest the steady shapes are not isolated")
    return excess_area, lam, kappa, degree, np.array(G, float)


class _Problem:
    """F, the projected residual and its Jacobian at one degree (counts the solves)."""

    def __init__(self, p, lam, kappa, G, excess_area):
        self.p, self.lam, self.kappa, self.G = p, lam, kappa, G
        self.V0, self.A0 = 4.0 * np.pi / 3.0, 4.0 * np.pi + excess_area
        self.cls = symmetry_classes(p, _is_planar(G))
        self.idx = np.flatnonzero(self.cls == 0)
        self.n_real = self.n_complex = 0
        self.t_solve = self.t_jac = 0.0

    def evaluate(self, c, frame=None):
        """Residual vector, its parts and the geometry at c.

        ``frame`` = (T, vscale), the tangent basis and the velocity scale of the projected
        residual; default those of c itself. Within one Newton iteration the frame of the
        current iterate is kept for the trial points, so that the residual compared by the
        line search has the derivative the linear system used.
        """
        t = time.perf_counter()
        F, sol = dfdt_coeffs(c, self.p, self.lam, self.kappa, self.G)
        self.n_real += 1
        self.t_solve += time.perf_counter() - t
        s = _shape(c, self.p)
        gV, gA = manifold_gradients(s)
        vscale = np.sqrt(np.sum(sol.weights * np.sum(sol.velocity**2, axis=1)) / (4 * np.pi))
        Q, _ = np.linalg.qr(np.stack([gV[self.idx], gA[self.idx]], axis=1), mode="complete")
        own = (Q[:, 2:], vscale)  # tangent basis of the TT block, velocity scale
        ev = dict(F=F, sol=sol, gV=gV, gA=gA, own=own,
                  cons=np.array([(s.volume() - self.V0) / self.V0,
                                 (s.area() - self.A0) / self.A0]),
                  full=float(np.linalg.norm(F) / vscale * np.sqrt(1.0 / (4 * np.pi))))
        return self.reframe(ev, own if frame is None else frame)

    def reframe(self, ev, frame=None):
        """The residual of ``ev`` in ``frame`` (default its own); no new solve."""
        T, vscale = ev["own"] if frame is None else frame
        ev = dict(ev, frame=(T, vscale), T=T, vscale=vscale)
        ev["res"] = np.concatenate([T.T @ ev["F"][self.idx] / vscale, ev["cons"]])
        return ev

    def jacobian(self, c):
        """TT-block Jacobian of F (nb, nb) by complex steps."""
        t = time.perf_counter()
        J = complex_step_block(c, self.p, self.lam, self.kappa, self.G, self.idx)
        self.n_complex += self.idx.size
        self.t_jac += time.perf_counter() - t
        return J

    def system(self, ev, J):
        """Jacobian of the residual vector from the TT-block Jacobian of F."""
        return np.vstack([ev["T"].T @ J / ev["vscale"], ev["gV"][self.idx] / self.V0,
                          ev["gA"][self.idx] / self.A0])


def _approx_jacobian(prob, J_coarse, idx_coarse_p, zbar):
    """Chord Jacobian at degree p: the coarse exact block, the unit-sphere rates elsewhere."""
    p = prob.p
    rates = sphere_rates(p, prob.lam, prob.kappa, zbar)[prob.idx]
    J = np.diag(rates)
    if J_coarse is not None:
        pos = np.searchsorted(prob.idx, idx_coarse_p)
        J[np.ix_(pos, pos)] = J_coarse
    return J


def _newton(prob, c, tol, maxiter, J=None, exact=True, history=None, max_backtrack=6,
            max_restarts=4):
    """Damped Newton (exact Jacobian each iteration) or, with ``exact=False``, Broyden's
    method from the system matrix of the block Jacobian J (rank-one updates, no further
    Jacobian evaluations while the residual decreases). Both backtrack on the residual of
    the current iterate's frame; when Broyden's step fails to decrease it, the exact
    Jacobian is recomputed at the current point (at most ``max_restarts`` times)."""
    history = [] if history is None else history
    ev = prob.evaluate(c)
    norm = np.linalg.norm(ev["res"])
    history.append(float(norm))
    it = restarts = 0
    B = None
    fresh = False  # B was built from an exact Jacobian at this very point
    while norm > tol and it < maxiter:
        if exact or J is None:
            J = prob.jacobian(c)
            B, fresh = prob.system(ev, J), True
        elif B is None:
            B, fresh = prob.system(ev, J), False
        dx = np.linalg.solve(B, -ev["res"])
        step, ok = 1.0, False
        for _ in range(max_backtrack):
            trial = c.copy()
            trial[prob.idx] += step * dx
            try:
                ev_t = prob.evaluate(trial, frame=ev["frame"])
            except ValueError:  # not a radial graph any more
                step *= 0.5
                continue
            norm_t = np.linalg.norm(ev_t["res"])
            if norm_t < norm:
                ok = True
                break
            step *= 0.5
        if not ok:
            if exact or fresh or restarts >= max_restarts:
                break
            J = prob.jacobian(c)  # Broyden lost its way: a fresh Jacobian here
            B, fresh = prob.system(ev, J), True
            restarts += 1
            continue
        if not exact:  # good Broyden: B s = Δr along the step taken (one frame)
            s_vec = step * dx
            B = B + np.outer(ev_t["res"] - ev["res"] - B @ s_vec, s_vec) / (s_vec @ s_vec)
            fresh = False
        c, ev = trial, prob.reframe(ev_t)
        norm = np.linalg.norm(ev["res"])
        history.append(float(norm))
        it += 1
    return c, ev, J, it


def direct_lambda(excess_area):
    """Largest λ at which Newton starts from the leading-order shape: where its angle
    ``π/4 − √Δ (23λ+32)/(16√(30π))`` is still :data:`DIRECT_ANGLE` (above it the
    leading-order shape is far from the TT state and Newton may land on another steady
    state, docs/conventions.md §11)."""
    room = (np.pi / 4 - DIRECT_ANGLE) * 16 * np.sqrt(30 * np.pi) / np.sqrt(excess_area)
    return max(0.0, (room - 32.0) / 23.0)


def _inclination_of(c):
    """Inclination of the shape with coefficients c (the sign guard's predictor)."""
    try:
        return inclination(Surface(c, int(round(np.sqrt(c.size))) - 1))
    except ValueError:  # not a radial graph: no foresight claimed
        return 0.0


def _entry(excess_area, lam0, kappa0, pc, flow, solve, legs, kw):
    """TT state at (Δ, λ0, κ0), degree pc: Newton from the leading-order shape up to
    :data:`DELTA_ENTRY`; above it, continuation in Δ from DELTA_ENTRY at the same (λ0, κ0)
    (λ0 ≤ direct_lambda(Δ) is in the direct range at every smaller Δ), guarded by
    :func:`bim._branch.follow`. The predictor is linear in ε = √Δ (the deformation is
    O(ε)); the first step scales the entry state by the ratio of ε; geometric steps of
    DELTA_STEP at most, down to MIN_DELTA_STEP."""
    if excess_area <= DELTA_ENTRY:
        return solve(excess_area, lam0, kappa0, pc,
                     leading_order_shape(excess_area, lam0, pc, flow))
    state = tank_treading(DELTA_ENTRY, lam0, kappa0, pc, flow=flow, **kw)
    leg = Leg("Δ", DELTA_ENTRY, excess_area)
    legs.append(leg)
    return follow(leg, state, lambda d, g, last: solve(d, lam0, kappa0, pc, g, last),
                  advance=lambda d, s: float(np.exp(np.log(d) + s)),
                  step=np.log(DELTA_STEP), step_min=lambda d: np.log(MIN_DELTA_STEP),
                  step_max=lambda d: np.log(DELTA_STEP), grow=2.0, var=np.sqrt,
                  first_guess=lambda d_new, d, c: c * np.sqrt(d_new / d),
                  incl=_inclination_of)


def _branch(excess_area, lam, kappa, p, flow, lam0, kappa0, **kw):
    """TT state at (λ, κ) following the branch from (λ0, κ0): continuation in κ at λ0
    (geometric steps, predictor linear in 1/κ: the shape saturates), then in λ at κ (linear
    predictor; a step refined below SHORT_STEP of the last secant's span starts from the
    last state), each step guarded by :func:`bim._branch.follow` (corrector near the
    predictor, inclination neither jumping nor changing sign unforeseen, else the step is
    halved), at a degree of at most ``coarse_degree``; the final state at p from the last
    one. The returned state's ``path`` and ``steps`` say how it was reached."""
    t0 = time.perf_counter()
    pc = min(p, kw.get("coarse_degree", COARSE_DEGREE))
    history, legs = [], []
    solves = dict(real_solves=0, complex_solves=0, solve=0.0, jacobian=0.0)

    def solve(d, lm, kp, q, guess, last=None):
        # Broyden from the last accepted state's Jacobian, not a fresh one (single level),
        # while that state converged in at most JAC_REUSE_ITERATIONS
        jac = None
        if last is not None and q <= kw.get("coarse_degree", COARSE_DEGREE) and \
                last.iterations <= JAC_REUSE_ITERATIONS:
            jac = getattr(last, "_jacobian", None)
        st = tank_treading(d, lm, kp, q, flow=flow, guess=guess, jac0=jac, **kw)
        history.extend(st.history)
        for key in solves:
            solves[key] += st.timings[key]
        return st

    try:
        state = _entry(excess_area, lam0, kappa0, pc, flow, solve, legs, kw)
        if kappa != kappa0:
            leg = Leg("kappa", kappa0, kappa)
            legs.append(leg)
            state = follow(leg, state, lambda k, g, last: solve(excess_area, lam0, k, pc, g, last),
                           advance=lambda k, s: float(np.exp(np.log(k) + s)),
                           step=np.log(KAPPA_STEP), step_min=lambda k: np.log(1.05),
                           step_max=lambda k: np.log(KAPPA_STEP), grow=2.0,
                           var=lambda k: 1.0 / k, incl=_inclination_of)
        if lam != lam0:
            leg = Leg("lam", lam0, lam)
            legs.append(leg)
            # refined λ steps start from the last state: a secant over a long curved span
            # misses the local tangent by a fixed fraction however short the step, so its
            # corrector test fails at every step (measured: Δ = 0.2, κ = 224, p = 6, secant
            # from λ = 4.54 to 6.54, jump 1.23)
            state = follow(leg, state, lambda x, g, last: solve(excess_area, x, kappa, pc, g, last),
                           advance=lambda x, s: x + s, step=LAM_STEP,
                           step_min=lambda x: MIN_LAM_STEP * max(1.0, x),
                           step_max=lambda x: LAM_STEP_MAX * max(1.0, x), grow=1.5,
                           short_step=SHORT_STEP, incl=_inclination_of)
    except NoSteadyState as err:
        done = "; ".join(leg.summary() for leg in legs)
        raise NoSteadyState(
            f"the TT branch followed from λ = {lam0:g}, κ = {kappa0:g} (Δ = {excess_area:g}) "
            f"ends near {err} (a fold, or no convergence) before λ = {lam:g}, κ = {kappa:g}"
            f"{'; followed: ' + done if done else ''}", residual=err.residual,
            history=history) from None
    if pc != p:
        state = solve(excess_area, lam, kappa, p, state.surface)
    state.history = history
    state.path = ("continuation: " + "; ".join(leg.summary() for leg in legs)
                  + (f"; degree {pc} -> {p}" if pc != p else ""))
    state.steps = [dict(param=leg.name, value=v, inclination=psi, jump=j)
                   for leg in legs for v, psi, j in leg.steps]
    state.timings = dict(solves, total=time.perf_counter() - t0,
                         branch=dict(lam0=lam0, kappa0=kappa0,
                                     refused=sum(len(leg.refused) for leg in legs)))
    return state


def tank_treading(excess_area, lam, kappa, degree, flow=None, guess=None, tol=NEWTON_TOL,
                  maxiter=30, coarse_degree=COARSE_DEGREE, method="broyden",
                  chord_maxiter=25, jac0=None):
    """Steady tank-treading state of the full equations at (Δ, λ, κ), degree p.

    Parameters
    ----------
    excess_area : float, Δ = A − 4π > 0 (V = 4π/3)
    lam : float, viscosity contrast >= 0
    kappa : float, bending rigidity 1/Ca >= 0
    degree : int, SH degree p >= 2
    flow : (3, 3) array, optional; default simple shear u = (y, 0, 0)
    guess : array or Surface, optional
        Initial shape (coefficients of any degree, or a state of a nearby parameter, e.g. on
        a branch); default :func:`leading_order_shape`. Its class-0 part is used.
    tol : float, relative residual of the projected equations at which Newton stops
    maxiter : int, Newton iterations per level
    coarse_degree : int, degree of the first level (exact Newton, cheap Jacobian); the
        degree-p level then iterates with that Jacobian (a chord method, the new unknowns
        preconditioned by the unit-sphere rates), and falls back to exact Newton if the
        chord has not converged after ``chord_maxiter`` iterations. ``coarse_degree >= p``:
        a single level at p.
    method : {"broyden", "newton"}
        "newton": exact complex-step Jacobian at every iteration of the first level
        (quadratic convergence); "broyden": one exact Jacobian at the initial shape, then
        Broyden updates (a fraction of the complex solves; exact Newton if it stalls).
    jac0 : (nb, nb) array, optional
        Class-0 block Jacobian of ∂t f at a nearby state of the same degree (e.g.
        ``spectrum(previous).jacobians[0][1]`` on a branch): Broyden starts from it instead
        of a fresh one (single-level solves only).

    Returns
    -------
    TankTreading
        with ``path`` ("direct", "guess" or the continuation followed) and ``stable``
        (computed from the spectrum on first access: (p+1)² complex solves).

    Raises
    ------
    ValueError
        Invalid input.
    NoSteadyState
        Newton did not converge (beyond the fold, or a poor guess), saying how close it came;
        without a guess, where the branch followed ended.
    """
    excess_area, lam, kappa, p, G = _check(excess_area, lam, kappa, degree, flow)
    check_choice("method", method, ("broyden", "newton"))
    t0 = time.perf_counter()
    lam0 = min(lam, direct_lambda(excess_area))
    kappa0 = min(kappa, KAPPA_DIRECT)
    kw = dict(tol=tol, maxiter=maxiter, coarse_degree=coarse_degree, method=method,
              chord_maxiter=chord_maxiter)
    if guess is None and (lam0, kappa0) != (lam, kappa):
        # far from the leading-order regime the projected equations have other solutions
        # (docs/conventions.md §11; at large κ spurious ones with ∂t f along the manifold
        # normals and an eigenvalue ∝ κ): follow the TT branch from (λ0, κ0) instead
        return _branch(excess_area, lam, kappa, p, None if flow is None else G, lam0,
                       kappa0, **kw)
    if guess is None and excess_area > DELTA_ENTRY:
        # above DELTA_ENTRY Newton from the leading-order shape may land on another steady
        # state (measured at Δ = 0.43, λ = 1, κ = 10, p = 6: inclination 0.641, eigenvalue
        # +2.46, against the branch's stable 0.598): enter the branch by continuation in Δ
        return _branch(excess_area, lam, kappa, p, None if flow is None else G, lam, kappa,
                       **kw)
    if guess is None:
        c = leading_order_shape(excess_area, lam, p, None if flow is None else G)
    else:
        gc = guess.coeffs if isinstance(guess, Surface) else np.asarray(guess, dtype=float)
        gp = int(round(np.sqrt(gc.size))) - 1
        c = np.zeros((p + 1) ** 2)
        n = (min(p, gp) + 1) ** 2
        c[:n] = np.real(gc[:n])
    levels = [p] if p <= coarse_degree else [coarse_degree, p]
    history, its = [], 0
    J_coarse = idx_coarse = None
    stats = dict(real_solves=0, complex_solves=0, solve=0.0, jacobian=0.0)
    ev = prob = None
    with warnings.catch_warnings():
        for q in levels:
            prob = _Problem(q, lam, kappa, G, excess_area)
            cq = np.zeros((q + 1) ** 2)
            n = (min(q, int(round(np.sqrt(c.size))) - 1) + 1) ** 2
            cq[:n] = c[:n]
            cq[prob.cls != 0] = 0.0
            try:
                cq = to_manifold(cq, q, excess_area)
            except ValueError as err:
                raise NoSteadyState(f"the initial shape cannot be put on the manifold: {err}",
                                    history=history) from None
            try:
                if q == p and q != levels[0]:
                    ev0 = prob.evaluate(cq)
                    J0 = _approx_jacobian(prob, J_coarse, idx_coarse, ev0["sol"].tension_mean)
                    cq, ev, _, k1 = _newton(prob, cq, tol, chord_maxiter, J=J0, exact=False,
                                            history=history)
                    k2 = 0
                    if np.linalg.norm(ev["res"]) > tol:  # the chord stalled: exact Newton
                        cq, ev, _, k2 = _newton(prob, cq, tol, maxiter, exact=True,
                                                history=history)
                    its += k1 + k2
                else:  # one exact Jacobian at the guess, then Broyden (or exact Newton)
                    exact = method == "newton"
                    if exact:
                        J0 = None
                    elif jac0 is not None and np.shape(jac0) == (prob.idx.size,) * 2:
                        J0 = np.asarray(jac0, dtype=float)
                    else:
                        J0 = prob.jacobian(cq)
                    cq, ev, J_coarse, k = _newton(prob, cq, tol, maxiter if exact else
                                                  chord_maxiter, J=J0, exact=exact,
                                                  history=history)
                    if not exact and np.linalg.norm(ev["res"]) > tol:
                        cq, ev, J_coarse, k2 = _newton(prob, cq, tol, maxiter, exact=True,
                                                       history=history)
                        k += k2
                    its += k
            except ValueError as err:
                raise NoSteadyState(f"Newton left the radial graph at degree {q}: {err}",
                                    residual=min(history) if history else None,
                                    history=history) from None
            idx_coarse = prob.idx
            c = cq
            stats["real_solves"] += prob.n_real
            stats["complex_solves"] += prob.n_complex
            stats["solve"] += prob.t_solve
            stats["jacobian"] += prob.t_jac
            final = float(np.linalg.norm(ev["res"]))
            if not final <= tol:
                raise NoSteadyState(
                    f"Newton did not converge at degree {q} (Δ = {excess_area}, λ = {lam}, "
                    f"κ = {kappa}): smallest relative residual {min(history):.2e} > "
                    f"tol = {tol:.0e} after {len(history)} evaluations; beyond the fold, or "
                    f"give a guess from a nearby state", residual=min(history),
                    history=history)
    surf = Surface(c, p)
    stats["total"] = time.perf_counter() - t0
    return TankTreading(surface=surf, inclination=inclination(surf),
                        tension_mean=float(ev["sol"].tension_mean), residual=ev["full"],
                        tangent_residual=float(np.linalg.norm(ev["res"][:-2])),
                        history=history, levels=levels, iterations=its,
                        excess_area=excess_area, lam=lam, kappa=kappa, degree=p, flow=G,
                        timings=stats, path="direct" if guess is None else "guess",
                        _jacobian=J_coarse if levels == [p] else None)
