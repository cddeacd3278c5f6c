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
        tt = SimpleNamespace(surface=SimpleNamespace(coeffs=np.array([c])), degree=p)
        sig = complex(g, 0.5)
        return g, "hopf", sig, 0 if g < 0 else 1, tt, None

    monkeypatch.setattr(stab, "_evaluate", fake_evaluate)
    cr = stab.critical_lambda(0.01, 0.02, 6, lam_start=30.0, rtol=1e-6)
    assert cr.kind == "hopf" and cr.block == 0
    assert abs(cr.lambda_c - lam_cross) < 2e-6 * lam_cross  # twice the location's rtol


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
