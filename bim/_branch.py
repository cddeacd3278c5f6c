"""Guarded continuation of a steady branch in one parameter (used by :mod:`bim.steady`).

A leg follows states from ``start`` to ``target``: each step predicts the next state by linear
extrapolation of the last two (in a variable of the parameter in which the branch is nearly
linear), corrects it by Newton, and accepts the corrected state only if it passes the guards
:func:`refusal` applies; otherwise the step is halved. The guards are those
:func:`bim.stability.critical_lambda`'s march needed, in one place:

- the corrector must land within :data:`BRANCH_JUMP` steps of the predictor (the jump ratio
  ``|c − c_pred| / |c − c_last|``);
- the inclination may change by at most :data:`MAX_ANGLE_STEP` in one step (the TT
  inclination collapses to ≈ 0 within a fraction of λ, and a long step across the collapse
  lands on other steady states);
- the inclination may change sign only where the predictor foresaw it, to within
  :data:`SIGN_TRUST` of the inclination (a sign change the predictor did not foresee is a
  landing on the mirror state of the opposite inclination).

At the smallest step (the leg's floor) a state refused by the inclination guards is accepted
(the branch does turn that fast there); one refused by the jump ratio, like a Newton failure,
is tried once more from the last state (just past a kink the secant points the wrong way:
Δ = 0.01, κ = 0.005, p = 6, λ = 35.10), then ends the leg (:class:`bim.errors.NoSteadyState`).
The step grows by the leg's factor after a step whose jump ratio and angle change are both
below half their bounds, up to its largest step.
"""

from dataclasses import dataclass, field

import numpy as np

from .errors import NoSteadyState

__all__ = ["BRANCH_JUMP", "MAX_ANGLE_STEP", "SIGN_TRUST", "Leg", "follow", "jump_ratio", "refusal"]

#: continuation: largest distance of the corrected state from the linear predictor,
#: relative to the step between states, accepted (else the step is halved)
BRANCH_JUMP = 0.8
#: largest change of the inclination (radians) accepted in one continuation step. Measured at
#: Δ = 0.43, κ = 0.01, p = 6: a step in λ from 5.82 (inclination 0.209) to 7.27 passed the
#: jump test (0.64) and landed on a state of inclination −0.012 with an unstable pair
#: (+0.0138 ± 0.314i at λ = 10), where the branch followed in steps of 0.05 collapses to
#: +0.0013 at 7.25 and stays stable (−5.9e-5 ± 0.46i at 9.5)
MAX_ANGLE_STEP = 0.1
#: a change of the inclination's sign is accepted only where the predictor foresaw it, to
#: within this fraction of the larger |inclination| of the two states (an overshooting
#: predictor "foresees" a landing on the mirror state: a synthetic collapse, from +0.014
#: predicted −0.022, landed on −0.010, tests/test_bim_steady.py)
SIGN_TRUST = 0.5


@dataclass
class Leg:
    """One continuation leg: parameter ``name`` from ``start`` to ``target``; ``steps`` the
    accepted states as (value, inclination, jump ratio or None where no predictor tested
    it), ``refused`` the refused tries as (value, reason)."""

    name: str
    start: float
    target: float
    steps: list = field(default_factory=list)
    refused: list = field(default_factory=list)

    def summary(self):
        return (f"{self.name} from {self.start:.6g} to {self.target:.6g} in "
                f"{len(self.steps)} steps ({len(self.refused)} refused)")


def jump_ratio(c, guess, last):
    """``|c − guess| / |c − last|``: how far the corrector landed from the predictor, in
    units of the step it took."""
    n = min(c.size, guess.size, last.size)
    return float(np.linalg.norm(c[:n] - guess[:n])
                 / max(np.linalg.norm(c[:n] - last[:n]), 1e-300))


def refusal(psi, psi_last, psi_pred, jump):
    """Why a corrected state (inclination ``psi``) is refused after a state of inclination
    ``psi_last``, with the predictor's inclination ``psi_pred`` and jump ratio ``jump`` (None:
    no predictor to test): ("jump" | "angle" | "sign", message), or None when accepted."""
    if jump is not None and jump > BRANCH_JUMP:
        return "jump", f"corrector {jump:.2f} steps from the predictor"
    if abs(psi - psi_last) > MAX_ANGLE_STEP:
        return "angle", (f"inclination {psi_last:+.4g} -> {psi:+.4g}, more than "
                         f"{MAX_ANGLE_STEP:g} in one step")
    if psi * psi_last < 0 and (psi * psi_pred <= 0 or abs(psi - psi_pred)
                               > SIGN_TRUST * max(abs(psi), abs(psi_last))):
        return "sign", (f"inclination {psi_last:+.4g} -> {psi:+.4g}, a sign change the "
                        f"predictor ({psi_pred:+.4g}) did not foresee")
    return None


def follow(leg, state, solve, advance, step, step_min, step_max, grow, var=None,
           first_guess=None, short_step=None, incl=None):
    """Follow the branch along ``leg`` from ``state`` (at ``leg.start``); returns the state at
    ``leg.target``.

    ``solve(x, guess, last)`` returns the state at x (``.surface.coeffs``, ``.inclination``)
    or raises NoSteadyState (``last``: the last accepted state); ``advance(x, step)`` the
    next parameter value (not beyond the target: the leg clips it); ``step_min(x)``,
    ``step_max(x)`` bound the step; ``grow`` its growth factor. The predictor is linear in
    ``var(x)`` (default x); ``first_guess(x_new, x, c)`` the guess of the first step
    (default the last state; that step has no jump test).
    ``short_step``: a step shorter than this fraction of the last secant's span starts from
    the last state, without the jump test (a secant over a long curved span misses the local
    tangent by a fixed fraction however short the step). ``incl(c)``: the inclination of a
    guess (for the sign guard; default: the predictor's inclination is extrapolated linearly
    from the last two states').
    """
    var = var or (lambda x: x)
    x, target = leg.start, leg.target
    pts = [(x, state.surface.coeffs, float(state.inclination))]
    from_last = False  # the secant failed at the floor: a last try from the last state
    while x != target:
        x_new = advance(x, step)
        if (x_new - target) * (x_new - x) >= -0.25 * (x_new - x) ** 2:
            x_new = target  # at or beyond it, or short of it by a sliver: to the target
        last = pts[-1]
        linear = len(pts) >= 2 and not from_last
        if linear and short_step is not None:
            linear = abs(x_new - x) >= short_step * abs(pts[-1][0] - pts[-2][0])
        if linear:
            (x1, c1, p1), (x2, c2, p2) = pts[-2], pts[-1]
            t = (var(x_new) - var(x2)) / (var(x2) - var(x1))
            guess = c2 + t * (c2 - c1)
            psi_pred = incl(guess) if incl is not None else p2 + t * (p2 - p1)
        else:
            guess = (first_guess(x_new, x, last[1]) if first_guess is not None
                     and len(pts) == 1 else last[1])
            psi_pred = last[2]
        at_floor = 0.5 * step < step_min(x)  # no halving left
        if abs(psi_pred - last[2]) > 0.5 * MAX_ANGLE_STEP and not at_floor:
            step *= 0.5  # the predictor itself turns too fast: shorter, before any solve
            continue
        try:
            st = solve(x_new, guess, state)
        except NoSteadyState as err:
            if at_floor and linear:
                leg.refused.append((x_new, f"no state from the secant: {str(err)[:80]}"))
                from_last = True
                continue
            if at_floor:
                raise NoSteadyState(f"{leg.name} = {x:.6g} ({err})", residual=err.residual,
                                    history=err.history) from None
            leg.refused.append((x_new, f"no state: {str(err)[:80]}"))
            step *= 0.5
            continue
        c = st.surface.coeffs
        jump = jump_ratio(c, guess, last[1]) if linear else None
        why = refusal(float(st.inclination), last[2], psi_pred, jump)
        if why is not None and not (at_floor and why[0] != "jump"):
            if at_floor and linear:
                leg.refused.append((x_new, why[1]))
                from_last = True
                continue
            if at_floor:
                raise NoSteadyState(f"{leg.name} = {x:.6g} ({why[1]} at the smallest step)")
            leg.refused.append((x_new, why[1]))
            step *= 0.5
            continue
        pts.append((x_new, c, float(st.inclination)))
        leg.steps.append((float(x_new), float(st.inclination), jump))
        state, x, from_last = st, x_new, False
        if (jump is None or jump < 0.5 * BRANCH_JUMP) and \
                abs(st.inclination - last[2]) < 0.5 * MAX_ANGLE_STEP:
            step *= grow
        step = min(step, step_max(x))
    return state
