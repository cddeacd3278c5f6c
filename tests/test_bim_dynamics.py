"""The steady states and the spectrum against the time evolution (bim.evolve): a TT state
does not move beyond its discretisation residual, and a small perturbation along an
eigenvector grows or decays at its eigenvalue."""

import numpy as np
import pytest

import bim
from bim.linearisation import translation_modes

DELTA, LAM, KAPPA = 0.05, 3.0, 1.0

# drift speed of a TT state under evolve, relative to the speed its residual ∂t f implies
# (the part of ∂t f along the manifold normals, the discrete conservation defect, moves the
# state along the family of steady states); measured 1.015 at p = 5 and 8
DRIFT_OVER_RESIDUAL_MAX = 1.1
# the residual falls spectrally with p: measured 1.04e-4 (p = 5) -> 8.0e-7 (p = 8)
DRIFT_DROP_5_TO_8 = 1e-2
# perturbation δ = 1e-4 along the leading TT-block eigenvector, evolved over t = 0.3, minus
# the unperturbed evolution: its deviation from δ·Re(v e^{σt}), relative to it (nonlinear
# O(δ) terms, the integrator at rtol 1e-8); measured 1.5e-3 (class 0), 1.9e-4 (class 2)
LINEAR_GROWTH_TOL = 5e-3


def test_tt_state_is_a_fixed_point_of_evolve():
    rates = {}
    for p in (5, 8):
        tt = bim.tank_treading(DELTA, LAM, KAPPA, p)
        traj = bim.evolve(tt.surface, LAM, KAPPA, bim.SHEAR, 0.5, rtol=1e-7, n_out=1)
        c0, c1 = traj.coeffs[0], traj.coeffs[-1]
        F, _ = bim.dfdt_coeffs(c0, p, LAM, KAPPA, bim.SHEAR)
        rates[p] = np.linalg.norm(c1 - c0) / 0.5 / np.linalg.norm(c0[1:])
        assert rates[p] < DRIFT_OVER_RESIDUAL_MAX * np.linalg.norm(F) / np.linalg.norm(c0[1:])
    assert rates[8] < DRIFT_DROP_5_TO_8 * rates[5]


@pytest.mark.parametrize("block", [0, 2])
def test_spectrum_matches_evolution_of_a_perturbation(block):
    """Class 0 (the TT block) and class 2 (inversion-odd, z-even: the in-plane
    translations are deflated, the next mode is a genuine decay)."""
    p = 5
    tt = bim.tank_treading(DELTA, LAM, KAPPA, p)
    sp = tt.spectrum()
    idx, ev, vec = sp.modes[block]
    k = int(np.argmax(ev.real))
    sig, v = ev[k], vec[:, k]
    v = v / np.linalg.norm(v)
    delta, t = 1e-4, 0.3
    c = tt.surface.coeffs.copy()
    c[idx] += delta * v.real
    kw = dict(rtol=1e-8, n_out=1)
    pert = bim.evolve(bim.Surface(c, p), LAM, KAPPA, bim.SHEAR, t, **kw).coeffs[-1]
    base = bim.evolve(tt.surface, LAM, KAPPA, bim.SHEAR, t, **kw).coeffs[-1]
    got = (pert - base)[idx]
    want = delta * (v * np.exp(sig * t)).real
    # the spectrum is that of the quotient by the translations: compare modulo them (the
    # perturbation also excites its translation component, which does not decay)
    t_modes = translation_modes(tt.surface)[:, idx]
    t_modes = t_modes[np.linalg.norm(t_modes, axis=1) > 0]
    if t_modes.size:
        U, _ = np.linalg.qr(t_modes.T)
        got, want = got - U @ (U.T @ got), want - U @ (U.T @ want)
    err = np.linalg.norm(got - want) / np.linalg.norm(want)
    assert err < LINEAR_GROWTH_TOL, (sig, err)


def test_critical_lambda_refines_before_accepting_an_unstable_state(monkeypatch):
    """A synthetic branch with a corner (the inclination collapse of Ca -> inf) and an
    unstable mirror state just beyond it, which the linear predictor of a long step reaches
    within the corrector test (measured at Δ = 0.01, κ̄ = 2e-3, p = 6: a spurious Hopf of the
    z-odd block at λ = 35.30 where the branch crosses at 50.44): the march must refine its
    step and follow the branch to the true crossing, g = (λ − 50)/50."""
    from types import SimpleNamespace

    import bim.stability as stab

    lam_corner, mirror, lam_cross = 35.2, -0.04, 50.0

    def branch(lam):
        return max(0.0, (lam_corner - lam) / 2.0)

    def fake_evaluate(excess_area, lam, kappa, p, flow, guess, classes, coarse_degree,
                      jac0=None):
        c_true = branch(lam)
        g_guess = c_true if guess is None else float(np.ravel(guess)[0])
        cands = [(abs(g_guess - c_true), c_true, (lam - lam_cross) / lam_cross)]
        if lam > 35.0:
            cands.append((abs(g_guess - mirror), mirror, 1.0))
        dist, c, g = min(cands)
        if dist > 0.5:
            return None
        tt = SimpleNamespace(surface=SimpleNamespace(coeffs=np.array([c])), degree=p,
                             inclination=c)
        sig = complex(g, 0.5)
        return g, "hopf", sig, 0 if g < 0 else 1, tt, None

    monkeypatch.setattr(stab, "_evaluate", fake_evaluate)
    cr = stab.critical_lambda(0.01, 0.02, 6, lam_start=30.0, rtol=1e-6)
    assert cr.kind == "hopf" and cr.block == 0
    assert abs(cr.lambda_c - lam_cross) < 2e-6 * lam_cross  # twice the location's rtol


def test_march_takes_a_corrector_that_follows_the_halved_step(monkeypatch):
    """A branch curved on the scale of the march's steps (a circle in coefficient space,
    c = (cos kλ, sin kλ)): the secant through the last two states misses the tangent by a
    fixed fraction of its own span, so the jump ratio stays above BRANCH_JUMP however short
    the step. Taking a corrector that follows the halved step (FOLLOW_RATIO) saves the
    halvings down to MIN_LOG_STEP, and the crossing is the same."""
    from types import SimpleNamespace

    import bim.stability as stab

    k, lam_cross = 0.5, 50.0

    def run(follow_ratio):
        calls = []

        def fake_evaluate(excess_area, lam, kappa, p, flow, guess, classes, coarse_degree,
                          jac0=None):
            calls.append(lam)
            c = np.array([np.cos(k * lam), np.sin(k * lam)])
            tt = SimpleNamespace(surface=SimpleNamespace(coeffs=c), degree=p,
                                 inclination=0.3)
            g = (lam - lam_cross) / lam_cross
            return g, "hopf", complex(g, 0.5), 0, tt, None

        monkeypatch.setattr(stab, "_evaluate", fake_evaluate)
        monkeypatch.setattr(stab, "FOLLOW_RATIO", follow_ratio)
        cr = stab.critical_lambda(0.01, 0.02, 6, lam_start=20.0, rtol=1e-6)
        assert cr.kind == "hopf"
        assert abs(cr.lambda_c - lam_cross) < 2e-6 * lam_cross  # twice the rtol
        return len(calls)

    ratio = stab.FOLLOW_RATIO
    never, default = run(0.0), run(ratio)
    # measured: 57 evaluations without following, 43 with it
    assert default <= never - 10, (default, never)


@pytest.mark.parametrize("c2_fine, want, block", [(51.0, 50.0, 0), (49.0, 49.0, 2)])
def test_final_degree_monitors_the_coarse_crossing_then_checks_every_class(
        monkeypatch, c2_fine, want, block):
    """Four synthetic classes: class 0 crosses at λ = 50 at both degrees, class 2 at 52 on
    the coarse degree and at ``c2_fine`` on the final one. The final degree follows only the
    coarse crossing's classes, then checks the others just below its crossing (the fake gives
    no per-class eigenvalues, so none is skipped by CHECK_MARGIN): where class 2 crosses first
    at that degree (49), the location is redone with every class."""
    from types import SimpleNamespace

    import bim.stability as stab

    seen = []

    def fake_evaluate(excess_area, lam, kappa, p, flow, guess, classes, coarse_degree,
                      jac0=None):
        cls = [0, 1, 2, 3] if classes is None else list(classes)
        seen.append((p, tuple(cls)))
        cross = {0: 50.0, 1: 80.0, 2: 52.0 if p == 6 else c2_fine, 3: 90.0}
        g = {b: (lam - cross[b]) / 50.0 for b in cls}
        b = max(g, key=g.get)
        tt = SimpleNamespace(surface=SimpleNamespace(coeffs=np.array([lam, 0.0])), degree=p,
                             inclination=0.3)
        return g[b], "hopf", complex(g[b], 0.5), b, tt, None

    monkeypatch.setattr(stab, "_evaluate", fake_evaluate)
    cr = stab.critical_lambda(0.01, 0.02, 8, lam_start=20.0, rtol=1e-6, coarse_degree=6)
    assert abs(cr.lambda_c - want) < 2e-6 * want and cr.block == block
    fine = [cls for p, cls in seen if p == 8]
    assert fine[0] == (0,) and (1, 2, 3) in fine  # narrowed, then the others checked
    assert ((0, 1, 2, 3) in fine) == (block == 2)  # located again with every class
    assert ("stable at" in cr.check) == (block == 0), cr.check


def test_final_degree_bracket_guesses_interpolate_the_coarse_branch():
    """The final degree's bracket starts from the coarse states next to each λ, not from
    the last two (which crowd at a fold): exact on a branch linear between its states."""
    from bim.stability import _interpolate

    lams = [5.0, 8.0, 10.0, 10.2, 10.28]  # march order, crowding at a fold
    states = [(lam, np.array([lam, np.sqrt(10.3 - lam)])) for lam in lams]
    for lam, (j, k) in ((9.0, (1, 2)), (6.5, (0, 1)), (10.24, (3, 4))):
        (l1, c1), (l2, c2) = states[j], states[k]
        want = c1 + (lam - l1) / (l2 - l1) * (c2 - c1)
        np.testing.assert_allclose(_interpolate(states, lam), want, rtol=1e-15)
    # beyond the ends: the two nearest states
    np.testing.assert_allclose(_interpolate(states, 4.0)[0], 4.0, rtol=1e-15)
    np.testing.assert_array_equal(_interpolate(states[:1], 7.0), states[0][1])


def test_final_degree_skips_classes_far_from_the_crossing(monkeypatch):
    """Classes whose leading Re σ at the coarse degree is below −CHECK_MARGIN are not
    rechecked at the final degree (their eigenvalues move by ~1e-3 between degrees); one
    near it is."""
    from types import SimpleNamespace

    import bim.stability as stab

    seen = []
    near = -0.5 * stab.CHECK_MARGIN

    def fake_evaluate(excess_area, lam, kappa, p, flow, guess, classes, coarse_degree,
                      jac0=None):
        cls = [0, 1, 2, 3] if classes is None else list(classes)
        seen.append((p, tuple(cls)))
        lead = {0: (lam - 50.0) / 50.0, 1: near, 2: -0.3, 3: -0.4}
        lead = {b: lead[b] for b in cls}
        b = max(lead, key=lead.get)
        g = lead[b]
        tt = SimpleNamespace(surface=SimpleNamespace(coeffs=np.array([lam, 0.0])), degree=p,
                             inclination=0.3)
        return g, "hopf", complex(g, 0.5), b, tt, None, lead

    monkeypatch.setattr(stab, "_evaluate", fake_evaluate)
    cr = stab.critical_lambda(0.01, 0.02, 8, lam_start=20.0, rtol=1e-6, coarse_degree=6)
    assert abs(cr.lambda_c - 50.0) < 2e-6 * 50.0
    fine = {cls for p, cls in seen if p == 8}
    assert fine == {(0,), (1,)}, fine  # class 1 rechecked, 2 and 3 not
    assert "[2, 3] not rechecked" in cr.check, cr.check
