"""Tank-treading fixed point, its spectrum, and the critical viscosity contrast λ_c.

TT is a steady state of the (f2, f4) equations. It is found by Newton's method on
``[dc/dt = 0, N(c) = 1]`` (15 equations, 14 unknowns, consistent: the dynamics conserves N, so one
combination of dc/dt = 0 is redundant), solved in the least-squares sense. Its stability is read
from the Jacobian restricted to the tangent space of the constraint ``N = 1`` (13 dimensions; the
direction normal to it carries a trivial zero eigenvalue).

Loss of stability along a continuation in λ is classified as
* ``"hopf"``: a complex pair of eigenvalues crosses the imaginary axis,
* ``"fold"``: a real eigenvalue crosses zero (saddle-node; the TT branch turns back),
* ``"pitchfork"``: a real eigenvalue crosses zero while the branch continues (e.g. a
  symmetry-breaking bifurcation); reported, not followed.

λ_c is the first loss of stability of the TT branch continued from λ = 0 (in the shear plane:
the z -> −z symmetric state; ``mode_z_odd`` of the result says whether the critical mode breaks
that symmetry). In both limits of the paper's model the critical mode is in-plane (z-even).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import null_space

from ._checks import check_delta
from .basis import N2, N4
from .dynamics import integrate, tt_angle
from .flows import planar_flow
from .lot import big_lambda, lot_lambda_c
from .model import ReducedModel
from .units import eps_from_delta, kappa_bar_from_ca

__all__ = ["FixedPoint", "LambdaC", "tt_fixed_point", "tt_spectrum", "tt_state", "lot_guess",
           "tt_angle", "z_odd_fraction", "lambda_c_at_kappa", "lambda_c_ca", "RotationC",
           "critical_rotation", "KAPPA_BAR_CA0", "KAPPA_BAR_CAINF", "OMEGA_TOL"]

NEWTON_TOL = 1e-11  # residual of dc/dt (per unit of the largest rate)


@dataclass
class FixedPoint:
    """A steady state: ``c`` (14,), ``z0``, ``converged``, Newton ``iterations``, ``residual``."""

    c: np.ndarray
    z0: float
    converged: bool
    iterations: int
    residual: float


def lot_guess(lam, delta) -> np.ndarray:
    """Leading-order TT state (f2 in the shear plane, f4 = 0), normalised to ``∫f2² = ½``."""
    return _lot_state(big_lambda(lam, delta))


def _lot_state(big_lam) -> np.ndarray:
    """The leading-order TT state at Λ (Λ̃ in a planar flow, Λ̃ = (ω0/s0) Λ): inclination
    ψ = ½ arccos Λ (capped at Λ = 1), f4 = 0, ``∫f2² = ½``."""
    L = min(big_lam, 1.0)
    chi = math.acos(L)
    r = math.sqrt(0.5)
    c = np.zeros(N2 + N4)
    c[4] = r * math.cos(chi)  # x² − y²
    c[0] = r * math.sin(chi)  # xy
    return c


def _residual(model: ReducedModel, c):
    d, z0 = model.rhs_z0(c)
    return np.concatenate([d, [model.excess_area_norm(c) - 1.0]]), z0


def tt_fixed_point(model: ReducedModel, guess=None, max_iter: int = 40) -> FixedPoint:
    """Newton (least-squares) solution of the steady equations from ``guess`` (LOT by default)."""
    c = np.array(lot_guess(model.lam, model.delta) if guess is None else guess, dtype=float)
    c = model.normalize(c)
    res = math.inf
    z0 = math.nan
    scale = 1.0
    for it in range(1, max_iter + 1):
        try:
            r, z0 = _residual(model, c)
        except ValueError:
            return FixedPoint(c, math.nan, False, it, math.inf)
        res = float(np.abs(r).max())
        if not math.isfinite(res):
            return FixedPoint(c, z0, False, it, res)
        J = np.vstack([model.jacobian(c), model.excess_area_gradient(c)])
        scale = max(1.0, float(np.abs(J).max()))
        if res < NEWTON_TOL * scale:
            return FixedPoint(c, z0, True, it, res)
        dc = np.linalg.lstsq(J, -r, rcond=None)[0]
        # damp steps that would leave the basin (|f2| is O(1) on the constraint manifold)
        nrm = float(np.abs(dc).max())
        if nrm > 0.5:
            dc *= 0.5 / nrm
        c = c + dc
    return FixedPoint(c, z0, False, max_iter, res)


def tt_spectrum(model: ReducedModel, c) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues and eigenvectors of the Jacobian on the tangent space of ``N = 1``.

    Returns
    -------
    eigvals : (13,) complex ndarray, sorted by decreasing real part
    eigvecs : (14, 13) complex ndarray, in state coordinates
    """
    J = model.jacobian(c)
    Q = null_space(model.excess_area_gradient(c)[None, :])
    ev, vec = np.linalg.eig(Q.T @ J @ Q)
    order = np.argsort(-ev.real)
    return ev[order], Q @ vec[:, order]


#: state components odd under z -> −z (out of the shear plane): Y2 yz, xz; Y4 m = −3, −1, 1, 3.
Z_ODD = (1, 3, 6, 8, 10, 12)


def z_odd_fraction(v) -> float:
    """Norm fraction of a state / eigenvector in the components odd under z -> −z."""
    v = np.asarray(v)
    n = float(np.linalg.norm(v))
    return float(np.linalg.norm(v[list(Z_ODD)])) / n if n > 0 else 0.0


@dataclass
class LambdaC:
    """Result of :func:`lambda_c_at_kappa` / :func:`lambda_c_ca`.

    ``kind``: "fold", "hopf" or "pitchfork"; ``frequency``: ``|Im σ|`` of the critical eigenvalue;
    ``mode_z_odd``: z-odd fraction of the critical eigenvector (0: in-plane mode, 1: out of the
    shear plane); ``tilt``: z-odd fraction of the TT state itself (0: branch in the shear plane).
    """

    lambda_c: float
    kind: str
    delta: float
    kappa_bar: float
    z0: float = math.nan
    frequency: float = math.nan
    history: list = field(default_factory=list)
    mode_z_odd: float = math.nan
    tilt: float = math.nan


#: κ̄ values for the limit Ca → 0 (κ̄ → ∞): λ_c(κ̄) − λ_c(∞) ∝ 1/κ̄² (measured: the differences
#: 1e3 -> 1e4 -> 1e5 drop by ~100), so the two values are extrapolated in 1/κ̄².
KAPPA_BAR_CA0 = (1.0e3, 1.0e4)
#: κ̄ values for the limit Ca → ∞ (κ̄ → 0⁺): λ_c(κ̄) − λ_c(0⁺) ∝ κ̄² (differences drop by ~4 per
#: halving), extrapolated by the quadratic through the three values.
KAPPA_BAR_CAINF = (2.0e-3, 1.0e-3, 5.0e-4)
#: bisection / root tolerance on λ_c.
LAMBDA_TOL = 1.0e-6
#: bisection / root tolerance on the critical ω0/s0 of :func:`critical_rotation`.
OMEGA_TOL = 1.0e-6
#: a critical eigenvalue with |Im| above this (in units of the shear rate) is a complex pair.
HOPF_IMAG_TOL = 1.0e-4
#: largest change of the state (max norm) accepted in one continuation step.
MAX_JUMP = 0.05
#: time (units of 1/shear rate) of the relaxation used when Newton from the LOT state fails.
RELAX_TIME = 200.0
#: smallest continuation step in λ before the branch is declared ended (fold).
MIN_STEP = 1.0e-4


def _coeff_factory(coeffs):
    from .coefficients import CoefficientSet

    if coeffs is None:
        return CoefficientSet.paper
    if isinstance(coeffs, CoefficientSet):
        raise ValueError("coeffs must be a callable lam -> CoefficientSet (λ varies here)")
    if not callable(coeffs):
        raise ValueError("coeffs must be None or a callable lam -> CoefficientSet")
    return coeffs


def _model(delta, lam, kappa_bar, coeffs, opts, flow=None):
    # opts: ReducedModel keyword options ({"omega_in_f4": ..., "leading_order": ...})
    return ReducedModel(delta, coeffs=coeffs(lam), kappa_bar=kappa_bar, flow=flow, **opts)


def tt_state(delta, lam, kappa_bar, coeffs=None, omega_in_f4=True, flow=None, guess=None,
             leading_order=False, require_stable=False):
    """TT fixed point at (Δ, λ, κ̄): Newton from ``guess`` or the LOT state; failing that,
    Newton after a relaxation by time integration (:data:`RELAX_TIME`); failing that,
    continuation in κ̄ from κ̄ = ε (Ca = 1).

    ``require_stable``: a direct Newton solution that is unstable is not accepted (Newton from
    the LOT state can land on another steady state when κ̄ is large).

    Returns
    -------
    FixedPoint
    """
    coeffs = _coeff_factory(coeffs)
    omega_in_f4 = _options(omega_in_f4, leading_order)
    eps = eps_from_delta(delta)

    def accept(fp):
        if not fp.converged:
            return False
        if not require_stable:
            return True
        m = _model(delta, lam, kappa_bar, coeffs, omega_in_f4, flow)
        return tt_spectrum(m, fp.c)[0][0].real < 0

    if guess is not None:
        fp = tt_fixed_point(_model(delta, lam, kappa_bar, coeffs, omega_in_f4, flow), guess)
        if accept(fp):
            return fp
    fp = tt_fixed_point(_model(delta, lam, kappa_bar, coeffs, omega_in_f4, flow))
    if accept(fp):
        return fp
    # relax towards the attractor by time integration, then polish by Newton
    m = _model(delta, lam, kappa_bar, coeffs, omega_in_f4, flow)
    tr = integrate(m, lot_guess(lam, delta), RELAX_TIME, t_eval=[RELAX_TIME], rtol=1e-8,
                   atol=1e-10, max_rhs_calls=200_000)
    if tr.ok:
        fp = tt_fixed_point(m, tr.c[-1])
        if accept(fp):
            return fp
    # continuation in κ̄ (geometric; linear for the last step to κ̄ = 0) from κ̄ = ε (Ca = 1)
    kb = eps
    fp = tt_fixed_point(_model(delta, lam, kb, coeffs, omega_in_f4, flow))
    factor = 2.0
    while fp.converged and kb != kappa_bar:
        if kappa_bar > kb:
            kb_new = min(kb * factor, kappa_bar)
        else:
            kb_new = max(kb / factor, kappa_bar) if kb / factor > 1e-3 * eps else kappa_bar
        fp_new = tt_fixed_point(_model(delta, lam, kb_new, coeffs, omega_in_f4, flow), fp.c)
        if fp_new.converged:
            kb, fp = kb_new, fp_new
        elif factor > 1.05:
            factor = math.sqrt(factor)
        else:
            return fp_new
    return fp


def _options(omega_in_f4, leading_order) -> dict:
    if isinstance(omega_in_f4, dict):
        return omega_in_f4
    return {"omega_in_f4": bool(omega_in_f4), "leading_order": bool(leading_order)}


def _stable_at(model, guess, vectors=False):
    """(fixed point, spectrum) of ``model`` continued from ``guess``; stable means max Re < 0."""
    fp = tt_fixed_point(model, guess)
    if not fp.converged:
        return fp, None
    ev, vec = tt_spectrum(model, fp.c)
    return fp, ((ev, vec) if vectors else ev)


def lambda_c_at_kappa(delta, kappa_bar, coeffs=None, omega_in_f4=True, lam_start=0.0,
                      dlam=None, lam_max=None, tol=LAMBDA_TOL, leading_order=False) -> LambdaC:
    """Critical λ at which the TT fixed point loses stability, at fixed (Δ, κ̄).

    Adaptive continuation in λ from ``lam_start`` (where TT must be stable), with a secant
    predictor, steps of at most ``dlam`` (default max(0.5, λ_LOT/40)) halved whenever Newton
    fails or jumps (a step is accepted
    only if the state moves by less than :data:`MAX_JUMP`), until the fixed point becomes unstable
    (``hopf``/``pitchfork``: refined by Brent's method on max Re(eigenvalue)) or disappears
    (``fold``: refined by bisection on the existence of the stable branch), to ``tol`` in λ
    (:func:`_crossing`, which :func:`critical_rotation` shares).
    """
    coeffs = _coeff_factory(coeffs)
    omega_in_f4 = _options(omega_in_f4, leading_order)
    lot = max(lot_lambda_c(delta), 1.0)
    dlam = max(0.5, lot / 40.0) if dlam is None else float(dlam)
    lam_max = 5.0 * lot + 50.0 if lam_max is None else float(lam_max)
    fp = tt_state(delta, lam_start, kappa_bar, coeffs, omega_in_f4, require_stable=True)
    if not fp.converged:
        raise RuntimeError(f"no TT fixed point at lam={lam_start}, delta={delta}, "
                           f"kappa_bar={kappa_bar}")

    def model_at(lam):
        return _model(delta, lam, kappa_bar, coeffs, omega_in_f4)

    x, kind, z0, freq, history, mode, tilt = _crossing(model_at, lam_start, fp, dlam,
                                                       lam_max, tol, "lam")
    return LambdaC(x, kind, delta, kappa_bar, z0, freq, history, mode, tilt)


def _crossing(model_at, x0, fp0, dx, x_max, tol, name):
    """First loss of stability of the TT branch along a parameter x (``model_at(x)`` the
    ReducedModel at x) from the stable fixed point ``fp0`` at ``x0``: adaptive continuation with a
    secant predictor and steps of at most ``dx``, then Brent's method (Hopf/pitchfork) or
    bisection on the existence of the stable branch (fold), to ``tol`` in x.

    Returns
    -------
    (x_c, kind, z0, frequency, history, mode_z_odd, tilt)
    """
    from scipy.optimize import brentq

    ev = tt_spectrum(model_at(x0), fp0.c)[0]
    if ev[0].real >= 0:
        raise RuntimeError(f"TT unstable already at {name}={x0} (max Re = {ev[0].real:.3e})")
    lo, c_lo, z_lo = x0, fp0.c, fp0.z0
    slope = np.zeros_like(c_lo)
    history = [(lo, float(ev[0].real))]
    step = dx
    unstable_at = None
    while True:
        if lo >= x_max:
            raise RuntimeError(f"TT stable up to {name}_max={x_max}")
        x = lo + step
        f, e = _stable_at(model_at(x), c_lo + slope * step)
        ok = f.converged and float(np.abs(f.c - c_lo).max()) < MAX_JUMP
        if ok and e[0].real < 0:
            slope = (f.c - c_lo) / step
            lo, c_lo, z_lo = x, f.c, f.z0
            history.append((lo, float(e[0].real)))
            step = min(dx, 1.5 * step)
            continue
        if ok:  # continuous, converged, unstable: crossing inside (lo, x)
            unstable_at = x
            break
        if step <= MIN_STEP:  # the branch ends: fold inside (lo, lo + step)
            break
        step *= 0.5
    hi = lo + step
    if unstable_at is not None:
        def g(x):
            f, e = _stable_at(model_at(x), c_lo + slope * (x - lo))
            if not f.converged:
                raise _BranchLostError(x)
            return float(e[0].real)

        try:
            xc = brentq(g, lo, hi, xtol=tol, rtol=1e-14)
        except _BranchLostError:  # the branch ends inside the bracket: treat as a fold below
            xc = None
    if unstable_at is not None and xc is not None:
        f_c, (e_c, v_c) = _stable_at(model_at(xc), c_lo + slope * (xc - lo), vectors=True)
        crit = e_c[0]
        kind = "hopf" if abs(crit.imag) > HOPF_IMAG_TOL else "pitchfork"
        return (xc, kind, f_c.z0, abs(crit.imag), history, z_odd_fraction(v_c[:, 0]),
                z_odd_fraction(f_c.c[:N2 + N4]))
    e_c, v_c = tt_spectrum(model_at(lo), c_lo)
    while hi - lo > tol:  # fold: bisection on the existence of the stable branch
        mid = 0.5 * (lo + hi)
        f, ev = _stable_at(model_at(mid), c_lo, vectors=True)
        if (f.converged and ev[0][0].real < 0
                and float(np.abs(f.c - c_lo).max()) < MAX_JUMP):
            lo, c_lo, z_lo = mid, f.c, f.z0
            e_c, v_c = ev
        else:
            hi = mid
    crit = e_c[0]
    kind = "fold" if abs(crit.imag) <= HOPF_IMAG_TOL else "hopf"
    return (0.5 * (lo + hi), kind, z_lo, abs(crit.imag), history, z_odd_fraction(v_c[:, 0]),
            z_odd_fraction(c_lo))


class _BranchLostError(Exception):
    pass


def lambda_c_ca(delta, ca, coeffs=None, omega_in_f4=True, leading_order=False) -> LambdaC:
    """λ_c at capillary number ``ca`` (> 0), or in the limits ``ca = 0`` and ``ca = inf``.

    * ``ca = 0``: λ_c at the two κ̄ of :data:`KAPPA_BAR_CA0`, extrapolated in 1/κ̄² to κ̄ = ∞.
    * ``ca = inf``: Ca = ∞ taken literally (κ̄ = 0) is degenerate (the TT branch reaches zero
      inclination with Z0 → 0 where the spectrum is purely imaginary), so the limit κ̄ → 0⁺ is
      taken: λ_c at the κ̄ of :data:`KAPPA_BAR_CAINF`, extrapolated quadratically to κ̄ = 0.
    """
    delta = check_delta(delta)
    ca = float(ca)
    if math.isnan(ca) or ca < 0:
        raise ValueError(f"capillary number must be >= 0 or inf, got {ca}")
    eps = eps_from_delta(delta)
    kw = dict(coeffs=coeffs, omega_in_f4=omega_in_f4, leading_order=leading_order)
    if ca == 0.0:
        runs = [lambda_c_at_kappa(delta, kb, **kw) for kb in KAPPA_BAR_CA0]
        (k1, k2), (l1, l2) = KAPPA_BAR_CA0, (runs[0].lambda_c, runs[1].lambda_c)
        # λ(κ̄) = λ∞ + A/κ̄²  through both points
        lc = (l2 * k2**2 - l1 * k1**2) / (k2**2 - k1**2)
        last = runs[-1]
        return LambdaC(float(lc), last.kind, delta, math.inf, last.z0, last.frequency,
                       [(k1, l1), (k2, l2)], last.mode_z_odd, last.tilt)
    if math.isinf(ca):
        runs = [lambda_c_at_kappa(delta, kb, **kw) for kb in KAPPA_BAR_CAINF]
        kb = np.array(KAPPA_BAR_CAINF)
        lc = np.array([r.lambda_c for r in runs])
        poly = np.polyfit(kb, lc, len(kb) - 1)
        last = runs[-1]
        return LambdaC(float(poly[-1]), last.kind, delta, 0.0, last.z0, last.frequency,
                       [(float(k), float(v)) for k, v in zip(kb, lc, strict=True)], last.mode_z_odd,
                       last.tilt)
    return lambda_c_at_kappa(delta, kappa_bar_from_ca(ca, eps), **kw)


@dataclass
class RotationC:
    """Result of :func:`critical_rotation`: the ω0/s0 at which TT is lost, with the fields
    of :class:`LambdaC` (``kind``, ``frequency``, ``mode_z_odd``, ``tilt``, ``history`` of
    (ω0/s0, max Re σ)) and ``lambda_tilde``, the paper's Λ̃ = (ω0/s0)·Λ there (1 at the
    leading-order border)."""

    omega_ratio: float
    kind: str
    delta: float
    kappa_bar: float
    lam: float
    z0: float = math.nan
    frequency: float = math.nan
    history: list = field(default_factory=list)
    mode_z_odd: float = math.nan
    tilt: float = math.nan

    @property
    def lambda_tilde(self) -> float:
        return self.omega_ratio * big_lambda(self.lam, self.delta)


def critical_rotation(delta, ca, lam=1.0, coeffs=None, omega_in_f4=True, leading_order=False,
                      area_f4=False, omega_start=0.0, domega=None, omega_max=None,
                      tol=OMEGA_TOL) -> RotationC:
    """The rotation ratio ω0/s0 of the planar flow ``u = ((s0 + ω0) y, (s0 − ω0) x, 0)``
    (:func:`reduced.flows.planar_flow`, s0 = 1) at which the TT fixed point at (Δ, Ca, λ)
    loses stability, Ca built on s0 (κ̄ = ε/Ca).

    The branch is continued in ω0/s0 from ``omega_start`` (default 0, pure strain: the state
    along the extensional axis) with steps of at most ``domega`` (default 1/40 of the
    leading-order border 1/Λ, where Λ̃ = (ω0/s0) Λ = 1) as :func:`lambda_c_at_kappa` follows
    it in λ (:func:`_crossing`), to ``tol`` in ω0/s0; ``omega_max`` (default ten times the
    border) ends the search. At ω0/s0 = 1 the flow is simple shear of rate 2: the state at
    κ̄ is the shear state at κ̄/2.

    Parameters
    ----------
    delta : excess area Δ; ca : capillary number on s0 (> 0, ``inf`` allowed: κ̄ = 0)
    lam : viscosity contrast (default 1)
    coeffs : a CoefficientSet at ``lam`` or a callable lam -> CoefficientSet (default the
        paper's)
    omega_in_f4, leading_order, area_f4 : the :class:`~reduced.model.ReducedModel` options

    Raises
    ------
    ValueError
        Invalid input.
    RuntimeError
        No stable TT fixed point at ``omega_start``, or TT stable up to ``omega_max``.
    """
    from .coefficients import CoefficientSet

    delta = check_delta(delta)
    eps = eps_from_delta(delta)
    kappa_bar = kappa_bar_from_ca(ca, eps)
    big = big_lambda(lam, delta)
    lam = float(lam)
    if isinstance(coeffs, CoefficientSet):
        if abs(coeffs.lam - lam) > 1e-12 * max(1.0, lam):
            raise ValueError(f"coeffs.lam = {coeffs.lam} does not match lam = {lam}")
        fixed = coeffs
        coeffs = lambda _lam: fixed  # noqa: E731
    coeffs = _coeff_factory(coeffs)
    opts = {"omega_in_f4": bool(omega_in_f4), "leading_order": bool(leading_order),
            "area_f4": bool(area_f4)}
    x0 = float(omega_start)
    if not (math.isfinite(x0) and x0 >= 0.0):
        raise ValueError(f"omega_start must be finite and >= 0, got {omega_start}")
    dx = 1.0 / big / 40.0 if domega is None else float(domega)
    x_max = 10.0 / big if omega_max is None else float(omega_max)
    if not (math.isfinite(dx) and dx > 0.0):
        raise ValueError(f"domega must be finite and > 0, got {domega}")

    def model_at(x):
        return _model(delta, lam, kappa_bar, coeffs, opts, planar_flow(1.0, x))

    fp = tt_state(delta, lam, kappa_bar, coeffs, opts, flow=planar_flow(1.0, x0),
                  guess=_lot_state(x0 * big), require_stable=True)
    if not fp.converged:
        raise RuntimeError(f"no TT fixed point at omega_ratio={x0}, delta={delta}, "
                           f"kappa_bar={kappa_bar}, lam={lam}")
    x, kind, z0, freq, history, mode, tilt = _crossing(model_at, x0, fp, dx, x_max, tol,
                                                       "omega_ratio")
    return RotationC(x, kind, delta, kappa_bar, lam, z0, freq, history, mode, tilt)
