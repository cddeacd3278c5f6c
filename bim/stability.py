"""Where a tank-treading state loses stability: the critical viscosity contrast λ_c and the
critical rotation ratio ω0/s0 of a planar linear flow.

Stability is judged from the spectrum of the linearised full dynamics on the manifold
(:func:`bim.linearisation.spectrum`: four symmetry blocks, translations excluded).

One algorithm serves both, written once for a continuation parameter x > 0 that sets the
problem (:class:`_Path`): x = λ at fixed (Δ, κ, flow) for :func:`critical_lambda`, and
x = ω0/s0 of the planar flow ``u = ((1 + x) y, (1 − x) x, 0)`` (s0 = 1) at fixed (Δ, κ, λ)
for :func:`critical_rotation`. The TT branch is followed by continuation in x on a coarse
degree (bracketing: geometric steps until the leading eigenvalue changes sign or no state
is found, the step halved down to :data:`MIN_LOG_STEP` before either is accepted), then at
the requested degree the crossing is located by a safeguarded secant method on
``g(x) = Re σ`` for a complex leading pair (Hopf) or ``g = σ|σ|`` for a real one (near a fold
σ ∝ −√(x_f − x), so σ|σ| is linear in x). An x with no TT state counts as beyond the fold.
"""

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ._branch import jump_ratio, refusal
from ._checks import check_choice, check_integer, check_nonnegative, check_positive
from .errors import NoSteadyState
from .flows import planar_flow
from .linearisation import spectrum
from .steady import BRANCH_JUMP, direct_lambda, tank_treading

__all__ = ["Critical", "critical_lambda", "CriticalRotation", "critical_rotation",
           "lot_omega_ratio", "critical_lambda_limit", "KAPPA_BAR_CA0", "KAPPA_BAR_CAINF",
           "HOPF_IMAG_TOL", "LAMBDA_RTOL", "OMEGA_RTOL", "OMEGA_START", "MIN_LOG_STEP",
           "FINE_BRACKET", "FINE_WIDEN", "FOLLOW_RATIO", "CHECK_MARGIN"]

#: |Im σ| relative to |σ| above which the critical eigenvalue counts as a complex pair
HOPF_IMAG_TOL = 1e-6
#: relative accuracy to which :func:`critical_lambda` locates λ_c
LAMBDA_RTOL = 1e-4
#: relative accuracy to which :func:`critical_rotation` locates the critical ω0/s0
OMEGA_RTOL = 1e-4
#: default start of :func:`critical_rotation`'s march, as a fraction of the leading-order
#: border :func:`lot_omega_ratio` (where Λ̃ = 1/4: the TT state is near the extensional axis,
#: ψ = π/4 − 0.13, from which Newton starts)
OMEGA_START = 0.25
#: smallest continuation step in log x; a corrector that lands off the predictor is refused
#: down to this step. At small κ̄ the TT inclination collapses to ≈ 0 within 0.4 % of λ
#: (Δ = 0.01, κ̄ = 5e-4: ψ from 0.018 to 1e-4 between λ = 35.07 and 35.22, p = 6); with a
#: floor of 0.01 the march accepted a jump there and reported a spurious λ_c (Δ = 0.02:
#: 25.46 at three κ̄, where the branch followed in steps down to 1e-3 has Re σ < 0 until 36.5)
MIN_LOG_STEP = 1e-3
#: relative half-width of the bracket placed around the coarse degree's crossing at the
#: final degree, widened by FINE_WIDEN on a side that does not bracket. The coarse degree's
#: crossing is typically 3e-4 off (Δ = 0.05, κ = 1: 22.5477 at p = 6, 22.5550 at p = 12),
#: and a wide bracket costs regula-falsi steps (1%: four evaluations at p = 12, where 0.2%
#: takes three); at Δ = 0.2, κ̄ ≥ 50 it is 10% off (a fold), bracketed after three widenings
FINE_BRACKET = 0.002
FINE_WIDEN = 4.0
#: at the final degree a class is not rechecked when its leading Re σ at the coarse degree's
#: last stable state is below −CHECK_MARGIN: between p = 6 and 10 the leading eigenvalue of
#: each class moves by at most 1.1e-3 (measured at Δ = 0.05, κ = 1, λ = 22.3 and Δ = 0.43,
#: κ = 0.1 and 0.01, λ = 9 and 8.2), 45 times less
CHECK_MARGIN = 0.05
#: a corrector refused for landing off the predictor is accepted at the halved step when its
#: distance from the last state shrank at least to this fraction (it follows the step, as a
#: state on the branch does; one on another branch stays at that branch's distance) and its
#: jump ratio did not grow. The secant through the last two states misses the tangent by a
#: fixed fraction of its own span, however short the new step: at Δ = 0.05, κ = 1, p = 6 the
#: ratio stayed at 0.95–1.17 while the step was halved from 0.168 to 6.6e-4 in log λ, 27 of
#: the 48 evaluations of the march
FOLLOW_RATIO = 0.6


@dataclass
class Critical:
    """Result of :func:`critical_lambda`.

    Attributes
    ----------
    lambda_c : the λ at which the TT branch loses stability or ceases to exist
    kind : "fold" (a real eigenvalue crosses 0, the branch turns) or "hopf" (a complex pair)
    eigenvalue : the critical eigenvalue at the last stable λ evaluated; block : its class
    bracket : (λ_lo, λ_hi) last stable λ and first unstable (or state-less) λ
    error_estimate : half the final bracket (or the last secant step) in λ
    history : list of (λ, g, degree) evaluated; state : the TT state nearest below λ_c
    timings : seconds per phase
    check : how the classes left out at the final degree were checked (None when the
        coarse degree is the final one): the final degree monitors the coarse crossing's
        classes, then checks the others just below its crossing, except those far from it
        at the coarse degree (Re σ < −CHECK_MARGIN)
    """

    lambda_c: float
    kind: str
    eigenvalue: complex
    block: int
    bracket: tuple
    error_estimate: float
    history: list
    state: object = None
    timings: dict = field(default_factory=dict)
    check: str | None = None


def _g(sig):
    """Root function of the crossing: Re σ for a complex pair, σ|σ| for a real σ."""
    if abs(sig.imag) > HOPF_IMAG_TOL * max(abs(sig), 1e-300):
        return float(sig.real), "hopf"
    return float(sig.real * abs(sig.real)), "fold"




@dataclass
class CriticalRotation:
    """Result of :func:`critical_rotation`.

    Attributes
    ----------
    omega_ratio : the ω0/s0 at which the TT branch loses stability or ceases to exist
    kind : "fold" (a real eigenvalue crosses 0, the branch turns) or "hopf" (a complex pair)
    eigenvalue : the critical eigenvalue at the last stable ratio evaluated; block : its class
    bracket : (x_lo, x_hi) last stable ratio and first unstable (or state-less) one
    error_estimate : half the final bracket (or the last secant step) in ω0/s0
    history : list of (ω0/s0, g, degree) evaluated; state : the TT state nearest below
    timings : seconds per phase
    check : as :attr:`Critical.check`
    excess_area, kappa, lam : the problem (s0 = 1, κ = 1/Ca with Ca built on s0)
    lambda_tilde : the paper's Λ̃ = 4ω0/(√(30π) s0)·(1 + 23λ/32)·√Δ at ``omega_ratio``
        (1 at the leading-order border, :func:`lot_omega_ratio`)
    """

    omega_ratio: float
    kind: str
    eigenvalue: complex
    block: int
    bracket: tuple
    error_estimate: float
    history: list
    state: object = None
    timings: dict = field(default_factory=dict)
    check: str | None = None
    excess_area: float = math.nan
    kappa: float = math.nan
    lam: float = math.nan

    @property
    def lambda_tilde(self):
        return self.omega_ratio / lot_omega_ratio(self.excess_area, self.lam)


def lot_omega_ratio(excess_area, lam):
    """The leading-order border of TT in a planar flow: the ω0/s0 at which
    ``Λ̃ = 4ω0/(√(30π) s0)·(1 + 23λ/32)·√Δ = 1``, i.e. ``√(30π) / (4 (1 + 23λ/32) √Δ)``
    (docs/conventions.md §15; in simple shear, ω0/s0 = 1, Λ̃ is Λ)."""
    excess_area = check_positive("excess_area", excess_area)
    lam = check_nonnegative("lam", lam)
    return math.sqrt(30.0 * math.pi) / (4.0 * (1.0 + 23.0 * lam / 32.0)
                                        * math.sqrt(excess_area))


def _evaluate(excess_area, lam, kappa, p, flow, guess, classes, coarse_degree, jac0=None):
    """(g, kind, σ, block, state, TT-block Jacobian, {class: leading Re σ}) at λ, or None
    when no TT state is found. With ``jac0`` (a Jacobian at a nearby state of degree p) the
    Newton solve is a single level at p started from it."""
    try:
        tt = tank_treading(excess_area, lam, kappa, p, flow=flow, guess=guess,
                           coarse_degree=p if jac0 is not None else coarse_degree,
                           jac0=jac0)
    except NoSteadyState:
        return None
    sp = spectrum(tt, classes)
    sig = sp.leading
    g, kind = _g(sig)
    J = sp.jacobians[0][1] if 0 in sp.jacobians else None
    lead = {int(b): float(np.max(sp.eigenvalues.real[sp.blocks == b]))
            for b in np.unique(sp.blocks)}
    return g, kind, sig, sp.leading_block, tt, J, lead


@dataclass
class _Path:
    """A one-parameter family of TT problems: the continuation parameter x > 0 gives
    (λ, flow) by ``problem(x)``; (Δ, κ, the classes monitored, the coarse degree) are fixed.
    ``name`` (the parameter's symbol) and ``start`` (the argument that sets the start) go
    into the messages."""

    name: str
    start: str
    excess_area: float
    kappa: float
    problem: object
    classes: object
    coarse_degree: int

    def at(self, x, p, guess=None, jac0=None, classes=None):
        """:func:`_evaluate` at x (looked up when called, so that tests can replace it);
        ``classes`` narrows the classes monitored (default: the path's)."""
        lam, flow = self.problem(x)
        return _evaluate(self.excess_area, lam, self.kappa, p, flow, guess,
                         self.classes if classes is None else classes, self.coarse_degree,
                         jac0)

    def crossing_classes(self, r):
        """The classes the final degree monitors after the coarse degree's evaluation ``r``
        below the crossing: its leading block, and class 0 (whose Jacobian starts each
        Newton solve), of those the path monitors."""
        want = {0, int(r[3])}
        return sorted(want if self.classes is None else want & set(self.classes))


def critical_lambda(excess_area, kappa, degree, flow=None, lam_start=None, growth=1.4,
                    lam_max=1e3, coarse_degree=6, rtol=LAMBDA_RTOL, classes=None,
                    maxiter=30, progress=None):
    """The λ at which the TT state at (Δ, κ) loses stability or ceases to exist.

    Parameters
    ----------
    excess_area : float, Δ
    kappa : float, bending rigidity 1/Ca
    degree : int, SH degree p of the final location
    flow : optional flow (default simple shear); any planar linear flow (z-free)
    lam_start : λ where the march starts (must be stable); default
        :func:`bim.steady.direct_lambda` (the largest λ entered from the leading-order
        shape), or 1 if that is below 1
    growth : ratio of the geometric continuation steps of the bracketing march
    lam_max : give up above this λ (ValueError)
    coarse_degree : degree of the bracketing march (min(p, coarse_degree))
    rtol : relative accuracy in λ (default :data:`LAMBDA_RTOL`)
    classes : symmetry classes monitored (default all four)
    progress : callable(message) or None

    Returns
    -------
    Critical
    """
    path = _Path("lam", "lam_start", excess_area, kappa, lambda x: (x, flow), classes,
                 coarse_degree)
    x0 = float(max(1.0, direct_lambda(excess_area)) if lam_start is None else lam_start)
    r = _critical(path, degree, x0, growth, lam_max, rtol, maxiter, progress)
    return Critical(lambda_c=r["x_c"], kind=r["kind"], eigenvalue=r["eigenvalue"],
                    block=r["block"], bracket=r["bracket"], error_estimate=r["error"],
                    history=r["history"], state=r["state"], timings=r["timings"],
                    check=r["verified"])


def critical_rotation(excess_area, kappa, degree, lam=1.0, omega_start=None, growth=1.4,
                      omega_max=1e3, coarse_degree=6, rtol=OMEGA_RTOL, classes=None,
                      maxiter=30, progress=None):
    """The rotation ratio ω0/s0 of the planar flow ``u = ((s0 + ω0) y, (s0 − ω0) x, 0)``
    (:func:`bim.flows.planar_flow`, s0 = 1) at which the TT state at (Δ, κ, λ) loses
    stability or ceases to exist (docs/conventions.md §15).

    In pure strain (ω0 = 0) the TT state lies along the extensional axis and is stable; the
    rotation turns it towards the flow direction until, at the leading order, Λ̃ = 1
    (:func:`lot_omega_ratio`), it is lost: at a fold (TT → tumbling) or a Hopf bifurcation
    (→ vacillating-breathing). κ = 1/Ca with Ca built on s0. The branch is followed in
    ω0/s0 from ``omega_start`` as :func:`critical_lambda` follows it in λ (one algorithm).
    At ω0/s0 = 1 the flow is simple shear of rate 2: the state at (Δ, λ, κ) is the shear
    state at (Δ, λ, κ/2) (time rescaled by 2), so ``critical_rotation(Δ, κ, p, lam=λ1)`` is 1
    where ``critical_lambda(Δ, κ/2, p)`` is λ1.

    Parameters
    ----------
    excess_area : float, Δ > 0
    kappa : float, bending rigidity 1/Ca >= 0
    degree : int, SH degree p >= 2 of the final location
    lam : float, viscosity contrast >= 0 (default 1)
    omega_start : ω0/s0 > 0 where the march starts (must be stable); default
        :data:`OMEGA_START` times :func:`lot_omega_ratio`
    growth : ratio (> 1) of the geometric continuation steps of the bracketing march
    omega_max : give up above this ratio (ValueError)
    coarse_degree : degree of the bracketing march (min(p, coarse_degree))
    rtol : relative accuracy in ω0/s0 (default :data:`OMEGA_RTOL`)
    classes : symmetry classes monitored (default all four)
    progress : callable(message) or None

    Returns
    -------
    CriticalRotation

    Raises
    ------
    ValueError
        Invalid input, the TT state at ``omega_start`` not stable, or no loss of stability
        below ``omega_max``.
    """
    excess_area = check_positive("excess_area", excess_area)
    kappa = check_nonnegative("kappa", kappa)
    degree = check_integer("degree", degree, 2)
    lam = check_nonnegative("lam", lam)
    x0 = (OMEGA_START * lot_omega_ratio(excess_area, lam) if omega_start is None
          else check_positive("omega_start", omega_start))
    growth = check_positive("growth", growth)
    if not growth > 1.0:
        raise ValueError(f"growth must be > 1, got {growth}")
    omega_max = check_positive("omega_max", omega_max)
    rtol = check_positive("rtol", rtol)
    coarse_degree = check_integer("coarse_degree", coarse_degree, 2)
    path = _Path("omega_ratio", "omega_start", excess_area, kappa,
                 lambda x: (lam, planar_flow(1.0, x)), classes, coarse_degree)
    r = _critical(path, degree, x0, growth, omega_max, rtol, maxiter, progress)
    return CriticalRotation(omega_ratio=r["x_c"], kind=r["kind"], eigenvalue=r["eigenvalue"],
                            block=r["block"], bracket=r["bracket"], error_estimate=r["error"],
                            history=r["history"], state=r["state"], timings=r["timings"],
                            check=r["verified"],
                            excess_area=excess_area, kappa=kappa, lam=lam)


def _critical(path, degree, x0, growth, x_max, rtol, maxiter, progress):
    """The crossing along ``path`` from a stable x0: bracket on the coarse degree, locate at
    each level (coarse, then p from the coarse estimate). A dict of the result's fields."""
    t0 = time.perf_counter()
    say = progress or (lambda msg: None)
    pc = min(degree, path.coarse_degree)
    hist = []
    lo, hi, states = _march(path, pc, x0, growth, x_max, hist, say)
    t_bracket = time.perf_counter() - t0
    levels = [pc] if degree == pc else [pc, degree]
    result, verified = None, None
    for q in levels:
        if q == pc:
            result = _locate(path, q, lo, hi, states, rtol, maxiter, hist, say)
        else:
            result, verified = _locate_fine(path, q, lo, hi, states, rtol, maxiter, hist, say)
        lo, hi, states = result["lo"], result["hi"], result["states"]
    return dict(x_c=result["x_c"], kind=result["kind"], eigenvalue=lo[1][2], block=lo[1][3],
                bracket=(lo[0], hi[0]), error=result["error"], history=hist, state=lo[1][4],
                timings=dict(bracket=t_bracket, total=time.perf_counter() - t0),
                verified=verified)


def _locate_fine(path, q, lo, hi, states, rtol, maxiter, hist, say):
    """:func:`_locate` at the final degree q monitoring only the classes of the coarse
    crossing (:meth:`_Path.crossing_classes`; each spectrum then costs the solves of those
    blocks only), then the spectrum of the classes left out at x_c (1 − rtol), except those
    with Re σ < −CHECK_MARGIN at the coarse degree: if one is unstable there, it crosses
    first at this degree and the location is redone with every class. Returns the result
    and a sentence saying what was checked (:attr:`Critical.check`)."""
    narrow = path.crossing_classes(lo[1])
    result = _locate(path, q, lo, hi, states, rtol, maxiter, hist, say, classes=narrow)
    # the check: the classes left out, at x_c (1 − rtol), within the location's accuracy below
    # the crossing (the bracket's lower end may lie well below it); those whose leading Re σ
    # at the coarse degree's last stable state is below −CHECK_MARGIN are not rechecked
    lead = lo[1][6] if len(lo[1]) > 6 else None  # per class, from the coarse spectrum
    every = (sorted(lead) if lead is not None
             else range(4) if path.classes is None else path.classes)
    rest = [b for b in every if b not in narrow]
    far = [b for b in rest if lead is not None and lead.get(b, 0.0) < -CHECK_MARGIN]
    check = [b for b in rest if b not in far]
    skipped = f"; classes {far} not rechecked (Re σ < -{CHECK_MARGIN:g})" if far else ""
    if not check:
        return result, f"classes {narrow} located{skipped}"
    (x_lo, r_lo), x_hi = result["lo"], result["hi"][0]
    x = max(x_lo, min(result["x_c"] * (1.0 - rtol), x_hi))
    full = path.at(x, q, _interpolate(result["states"], x), r_lo[5], check)
    hist.append((x, None if full is None else full[0], q))
    if full is not None and full[0] < 0:
        return result, (f"classes {narrow} located; classes {check} stable at {path.name} = "
                        f"{x:.6g}{skipped}")
    which = "no state" if full is None else f"class {full[3]} unstable"
    say(f"locate p={q}: {which} at {path.name} = {x:.6g} below the crossing of classes "
        f"{narrow}: located again with every class")
    return (_locate(path, q, lo, hi, states, rtol, maxiter, hist, say),
            f"{which} below the crossing of classes {narrow}: located with every class")


def _march(path, pc, x, growth, x_max, hist, say):
    """Bracket the crossing on degree pc by continuation from x: (lo, hi, states), lo the
    last stable point and hi the first unstable or state-less one, each (x, evaluation).

    An unstable state is accepted as hi only within MIN_LOG_STEP of lo. The first one found
    further up is kept (``above``) and the march aims at the linear root of g between lo and
    it (:func:`_crossing_step`) instead of halving blindly: at Δ = 0.05, κ = 1, p = 6 the
    halving took 20 of the march's 48 evaluations (each grown by 1.5 after a good predictor
    and halved after the unstable landing). A remembered state is never the answer: the step
    onto it is taken again from the lo it is within MIN_LOG_STEP of. A stable corrector refused
    against the old secant is kept too (``later``) and reused once the secant through the newer
    states admits it (:func:`_take_later`), and a step onto it that this secant refuses is not
    solved again."""
    r = path.at(x, pc)
    if r is None or r[0] >= 0:
        raise ValueError(f"the TT state at {path.start} = {x} is not stable at degree {pc} "
                         f"(leading eigenvalue {None if r is None else r[2]}): lower "
                         f"{path.start}")
    lo, hi = (x, r), None
    states = [(x, r[4].surface.coeffs)]
    hist.append((x, r[0], pc))
    step = np.log(growth)
    refused = None  # (jump ratio, distance from the last state) of a corrector refused
    above = None  # (x, g): the nearest unstable state found above lo, not yet accepted
    later = None  # (x, evaluation): a stable corrector refused against the old predictor
    while hi is None:
        if above is not None:
            step = min(step, _crossing_step(lo, above))
        x_new = lo[0] * np.exp(step)
        if x_new > x_max:
            raise ValueError(f"no loss of stability below {path.name} = {x_max}")
        guess = _extrapolate(states, x_new)
        if (later is not None and len(states) >= 2 and step > MIN_LOG_STEP
                and math.isclose(x_new, later[0], rel_tol=1e-12)):
            # the corrector found there before, against this secant: refused again without
            # solving (Newton from either predictor lands on that same state)
            c = later[1][4].surface.coeffs
            jump = jump_ratio(c, guess, states[-1][1])
            if jump > BRANCH_JUMP:
                refused = (jump, float(np.linalg.norm(c - states[-1][1])))
                step *= 0.5
                say(f"  {path.name}={x_new:.4g} known, predictor off by {jump:.2f}: halving")
                continue
        r = path.at(x_new, pc, guess, lo[1][5])
        say(f"bracket p={pc}: {path.name}={x_new:.4g} "
            f"g={'none' if r is None else f'{r[0]:.3e}'}")
        # step control: the corrector must stay close to the predictor, else the step may
        # have jumped to another branch (docs/conventions.md §11: several steady states near
        # the crossing); after a refusal, a corrector that follows the halved step is taken
        # (FOLLOW_RATIO) if the inclination guards of bim._branch pass
        good_predictor = False
        if r is not None and len(states) >= 2:
            c = r[4].surface.coeffs
            jump = jump_ratio(c, guess, states[-1][1])
            dist = float(np.linalg.norm(c - states[-1][1]))
            follows = (refused is not None and dist <= FOLLOW_RATIO * refused[1]
                       and jump <= refused[0]
                       and refusal(float(r[4].inclination), float(lo[1][4].inclination),
                                   float(lo[1][4].inclination), None) is None)
            if jump > BRANCH_JUMP and step > MIN_LOG_STEP and not follows:
                refused = (jump, dist)
                if r[0] < 0 and (later is None or x_new < later[0]):
                    later = (x_new, r)
                step *= 0.5
                say(f"  predictor off by {jump:.2f} of the step: halving")
                continue
            if follows and jump > BRANCH_JUMP:
                say(f"  predictor off by {jump:.2f}, the corrector follows the step: taken")
            refused = None
            good_predictor = jump < 0.5 * BRANCH_JUMP
        if (r is None or r[0] >= 0) and step > MIN_LOG_STEP:
            # no state, or an unstable one: refine before calling it a fold or a crossing.
            # A long step across the inclination collapse at small κ lands, within the
            # corrector test, on an unstable mirror state (Δ = 0.01, κ̄ = 2e-3, p = 6: from
            # λ = 34.57 to 35.2 inclination −0.004 and Re σ = +7.7e-3, where the branch,
            # followed in short steps, has 0.0005 and is stable; the crossing is at 50.5)
            if r is not None and (above is None or x_new < above[0]):
                above = (x_new, r[0])
            step *= 0.5
            say(f"  {'no state' if r is None else 'unstable'}: "
                f"{'halving the step' if above is None else 'towards the crossing'}")
            continue
        hist.append((x_new, None if r is None else r[0], pc))
        if r is None or r[0] >= 0:
            hi = (x_new, r)
        else:
            lo = (x_new, r)
            states.append((x_new, r[4].surface.coeffs))
            if above is not None and above[0] <= x_new:
                above = None  # stable where it was not: that landing was off the branch
            if good_predictor and above is None:
                step = min(step * 1.5, np.log(growth))
            taken, later = _take_later(later, states, lo, above, hist, pc, say)
            if taken is not None:
                lo = taken
                states.append((lo[0], lo[1][4].surface.coeffs))
    return lo, hi, states


def _take_later(later, states, lo, above, hist, pc, say):
    """A stable corrector refused at x against the old secant (kept in ``later``), tested
    again against the secant through the two newest states, as a new step to x would be.
    Returns (taken, later): taken is ``later`` itself when it now lands within BRANCH_JUMP of
    that secant (its evaluation is reused: one TT solve and spectrum saved), else None; later
    is what is still kept (None once taken or once lo has passed it). Never beyond an
    unstable landing still ahead (``above``): the march must close on that first."""
    if later is None or later[0] <= lo[0]:
        return None, None
    x, r = later
    if len(states) < 2 or (above is not None and x >= above[0]):
        return None, later
    jump = jump_ratio(r[4].surface.coeffs, _extrapolate(states, x), states[-1][1])
    if jump > BRANCH_JUMP:
        return None, later
    hist.append((x, r[0], pc))
    say(f"  the corrector refused at {x:.4g} follows the new secant ({jump:.2f}): taken")
    return later, None


def _crossing_step(lo, above):
    """The log-step from lo towards the crossing below ``above`` = (x, g > 0): just short of
    the linear root of g between them, and onto ``above``'s x itself once it lies within
    MIN_LOG_STEP (an unstable state is accepted only at that distance)."""
    x_lo, g_lo = lo[0], lo[1][0]
    x_u, g_u = above
    span = float(np.log(x_u / x_lo))
    if span <= MIN_LOG_STEP:
        return span
    root = x_lo - g_lo * (x_u - x_lo) / (g_u - g_lo)
    return float(min(max(np.log(root / x_lo) - 0.5 * MIN_LOG_STEP, 0.5 * MIN_LOG_STEP),
                     span - 0.5 * MIN_LOG_STEP))


def _interpolate(states, lam):
    """Guess at λ from the branch's states: linear between the two neighbours of λ (in λ
    order), or extrapolated from the two nearest beyond either end. Near a fold the last
    states crowd at its λ and the states change like √(λ_f − λ): extrapolating those two
    to a λ 1% below (the final degree's bracket) gave no state at any λ down to the start
    (Δ = 0.2, κ̄ = 25, p = 10). (λ stands for the continuation parameter.)"""
    pts = sorted(states, key=lambda s: s[0])
    if len(pts) == 1:
        return pts[0][1]
    j = int(np.clip(np.searchsorted([s[0] for s in pts], lam), 1, len(pts) - 1))
    (l1, c1), (l2, c2) = pts[j - 1], pts[j]
    n = min(c1.size, c2.size)
    return c1[:n] + (lam - l1) / (l2 - l1) * (c2[:n] - c1[:n])


def _extrapolate(states, lam):
    """Guess at λ from the branch: linear extrapolation in λ of the last two states."""
    if len(states) == 1:
        return states[-1][1]
    (l1, c1), (l2, c2) = states[-2], states[-1]
    n = min(c1.size, c2.size)
    return c2[:n] + (lam - l2) / (l2 - l1) * (c2[:n] - c1[:n])


def _locate(path, q, lo, hi, states, rtol, maxiter, hist, say, classes=None):
    """Safeguarded regula falsi (Illinois) on g at degree q inside the bracket [lo, hi];
    beyond a fold (no state at hi) the secant through the two largest stable points.
    ``classes``: those monitored (default the path's)."""
    def at(x, guess=None):
        jac = lo[1][5] if lo[1][4].degree == q else None
        guess = _extrapolate(states, x) if guess is None else guess
        r = path.at(x, q, guess, jac, classes)
        hist.append((x, None if r is None else r[0], q))
        say(f"locate p={q}: {path.name}={x:.6g} g={'none' if r is None else f'{r[0]:.3e}'}")
        return r

    if lo[1][4].degree != q:  # from the coarse degree: a new bracket around its estimate
        est0 = _estimate(lo, hi, [(lo[0], lo[1][0])])
        coarse = list(states)
        rel = FINE_BRACKET
        x_a = est0 * (1.0 - rel)
        r = at(x_a, _interpolate(coarse, x_a))
        while r is None or r[0] >= 0:
            if x_a <= coarse[0][0]:
                raise ValueError(f"no stable TT state below the coarse crossing {path.name} "
                                 f"≈ {est0:.6g} at degree {q}: lower {path.start} or raise "
                                 f"coarse_degree")
            rel *= FINE_WIDEN
            x_a = max(est0 * (1.0 - rel), coarse[0][0])  # at most down to the march's start
            r = at(x_a, _interpolate(coarse, x_a))
        lo = (x_a, r)
        states = [(x_a, r[4].surface.coeffs)]
        rel = FINE_BRACKET
        x_b = est0 * (1.0 + rel)
        rb = at(x_b, _interpolate(coarse, x_b))
        while rb is not None and rb[0] < 0:
            lo = (x_b, rb)
            states.append((x_b, rb[4].surface.coeffs))
            rel *= FINE_WIDEN
            x_b = est0 * (1.0 + rel)
            rb = at(x_b, _extrapolate(states, x_b))
        hi = (x_b, rb)
    pts = [(lo[0], lo[1][0])]  # stable points (x, g) at this degree
    g_lo, g_hi = lo[1][0], (None if hi[1] is None else hi[1][0])
    side, est, prev = 0, _estimate(lo, hi, pts), None
    for _ in range(maxiter):
        width = hi[0] - lo[0]
        if width < 2 * rtol * est:
            break
        if g_hi is not None:  # a state on both sides: regula falsi (Illinois)
            new = lo[0] - g_lo * width / (g_hi - g_lo)
            if prev is not None and abs(est - prev) < 0.1 * rtol * est:
                break
        elif len(pts) < 2:  # beyond a fold there is no state: bisect to a second point
            new = lo[0] + 0.5 * width
        else:  # then straddle the secant estimate (g = σ|σ| is linear near a fold)
            new = est + (0.4 if side == -1 else -0.4) * rtol * est
        if not lo[0] < new < hi[0]:
            new = lo[0] + 0.5 * width
        r = at(new)
        if r is not None and r[0] < 0:
            lo = (new, r)
            g_lo = r[0]
            pts.append((new, r[0]))
            states.append((new, r[4].surface.coeffs))
            if side == -1 and g_hi is not None:
                g_hi *= 0.5
            side = -1
        else:
            hi = (new, r)
            g_hi = None if r is None else r[0]
            if side == 1:
                g_lo *= 0.5
            side = 1
        prev, est = est, _estimate(lo, hi, pts)
    # the crossing lies in [lo, hi]; with a state on both sides the regula falsi's last
    # change is the sharper (and usual) measure of its error
    err = 0.5 * (hi[0] - lo[0])
    if hi[1] is not None and prev is not None:
        err = min(err, abs(est - prev))
    return dict(x_c=est, kind=lo[1][1], error=float(err), lo=lo, hi=hi, states=states)


def _estimate(lo, hi, pts):
    """Crossing estimate: the linear root of g between the bracket ends, or (beyond a fold)
    the secant root through the two largest stable points, kept inside the bracket."""
    if hi[1] is not None:
        l0, g0, l1, g1 = lo[0], lo[1][0], hi[0], hi[1][0]
        return l0 - g0 * (l1 - l0) / (g1 - g0)
    if len(pts) >= 2 and pts[-1][1] != pts[-2][1]:
        (la, ga), (lb, gb) = pts[-2], pts[-1]
        return float(min(max(lb - gb * (lb - la) / (gb - ga), lo[0]), hi[0]))
    return 0.5 * (lo[0] + hi[0])


#: bending rigidities ``κ̄ = √Δ κ`` of the limit Ca → 0 (κ → ∞): λ_c − λ_c(∞) ∝ 1/κ̄², the
#: reduced model's sequence (reduced.stability.KAPPA_BAR_CA0), with a third point for the
#: error estimate
KAPPA_BAR_CA0 = (1.0e2, 1.0e3, 1.0e4)
#: the same for Ca → ∞ (κ → 0⁺): λ_c − λ_c(0⁺) ∝ κ̄², quadratic through the last three
KAPPA_BAR_CAINF = (4.0e-3, 2.0e-3, 1.0e-3, 5.0e-4)


def critical_lambda_limit(excess_area, degree, limit, kappa_bars=None, **kwargs):
    """λ_c in the limits Ca → 0 (``limit="ca0"``, κ → ∞) or Ca → ∞ (``"cainf"``, κ → 0⁺),
    taken as the reduced model takes them (docs/conventions.md §11), by extrapolation in κ.

    Ca → 0: λ_c(κ̄) = λ_∞ + A/κ̄² through the two largest κ̄ of ``kappa_bars`` (default
    :data:`KAPPA_BAR_CA0`); the error estimate is the change of the extrapolated value when
    the smallest κ̄ replaces the largest. Ca → ∞: the quadratic in κ̄ through the three
    smallest κ̄ (default :data:`KAPPA_BAR_CAINF`), error from the quadratic through the three
    largest. κ̄ = √Δ κ. Other keyword arguments go to :func:`critical_lambda`.

    Returns
    -------
    Critical with ``lambda_c`` the extrapolated value, ``error_estimate`` the
    extrapolation error (plus the largest location error), ``history`` the (κ̄, λ_c) pairs.
    """
    check_choice("limit", limit, ("ca0", "cainf"))
    eps = float(np.sqrt(excess_area))
    kb = np.array(kappa_bars if kappa_bars is not None else
                  (KAPPA_BAR_CA0 if limit == "ca0" else KAPPA_BAR_CAINF), dtype=float)
    if kb.size < 3:
        raise ValueError("the extrapolation needs at least three kappa_bars (one for its error)")
    runs = [critical_lambda(excess_area, k / eps, degree, **kwargs) for k in kb]
    lc = np.array([r.lambda_c for r in runs])
    loc_err = max(r.error_estimate for r in runs)
    if limit == "ca0":
        order = np.argsort(kb)

        def extrap(i, j):
            k1, k2, l1, l2 = kb[i], kb[j], lc[i], lc[j]
            return (l2 * k2**2 - l1 * k1**2) / (k2**2 - k1**2)

        best = extrap(order[-2], order[-1])
        other = extrap(order[-3], order[-2])
    else:
        order = np.argsort(kb)
        best = float(np.polyval(np.polyfit(kb[order[:3]], lc[order[:3]], 2), 0.0))
        other = float(np.polyval(np.polyfit(kb[order[-3:]], lc[order[-3:]], 2), 0.0))
    last = runs[int(order[-1] if limit == "ca0" else order[0])]
    return Critical(lambda_c=float(best), kind=last.kind, eigenvalue=last.eigenvalue,
                    block=last.block, bracket=last.bracket,
                    error_estimate=float(abs(best - other) + loc_err),
                    history=[(float(k), float(v)) for k, v in zip(kb, lc, strict=True)],
                    state=last.state,
                    timings=dict(total=sum(r.timings["total"] for r in runs)))
