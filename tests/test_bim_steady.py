"""Tank-treading states of the full equations (bim.tank_treading) and their linearisation
(bim.spectrum): Newton's convergence, the manifold, the symmetry blocks, the small-Δ limit
of the inclination, and loud failures."""

import numpy as np
import pytest

import bim
from bim.linearisation import block_jacobians, symmetry_classes, translation_modes

DELTA, LAM, KAPPA = 0.05, 3.0, 1.0

# Newton with the exact Jacobian: the convergence order from the last three residuals above
# the rounding floor NEWTON_FLOOR (measured 2.09: 8.9e-3, 8.2e-5, 4.6e-9, then 4.7e-14 at
# the floor, p = 6)
NEWTON_ORDER_MIN = 1.8
NEWTON_FLOOR = 1e-12
# volume and area on the manifold: relative, Newton's tolerance (1e-10) reached: measured
# ≤ 1e-14
MANIFOLD_TOL = 1e-12
# couplings between symmetry classes in the unsplit Jacobian at a TT state, relative to the
# largest entry: measured ≤ 3e-15 (p = 4)
CLASS_COUPLING_TOL = 1e-12
# the translation subspace: its eigenvalues relative to the largest rate: measured 3e-4
# (the Jordan pair splits into ±√(discretisation error)) and the z-translation 1e-7
NEUTRAL_TOL = 1e-2


P = 5


@pytest.fixture(scope="module")
def tt6():
    return bim.tank_treading(DELTA, LAM, KAPPA, P, method="newton")


def test_newton_converges_quadratically(tt6):
    h = tt6.history
    assert h[-1] < bim.steady.NEWTON_TOL
    above = [r for r in h if r > NEWTON_FLOOR]
    order = np.log(above[-1] / above[-2]) / np.log(above[-2] / above[-3])
    assert order > NEWTON_ORDER_MIN, h


def test_state_on_manifold_and_symmetric(tt6):
    s = bim.Surface(tt6.surface.coeffs, P, upsample=3 * P)
    assert abs(s.volume() - 4 * np.pi / 3) < MANIFOLD_TOL * 4 * np.pi / 3
    assert abs(s.area() - (4 * np.pi + DELTA)) < MANIFOLD_TOL * 4 * np.pi
    cls = symmetry_classes(P)
    assert np.all(tt6.surface.coeffs[cls != 0] == 0)
    assert 0 < tt6.inclination < np.pi / 4


def test_broyden_equals_newton(tt6):
    """The default (one Jacobian, Broyden updates, multilevel in p) lands on the same state,
    with fewer complex solves."""
    tb = bim.tank_treading(DELTA, LAM, KAPPA, P)
    assert np.abs(tb.surface.coeffs - tt6.surface.coeffs).max() < 1e-9
    assert tb.timings["complex_solves"] < tt6.timings["complex_solves"]


def test_blocks_recombine_to_unsplit_linearisation():
    """The four class blocks are the unsplit complex-step Jacobian (p = 4), and the classes
    do not couple."""
    p = 4
    tt = bim.tank_treading(DELTA, LAM, KAPPA, p, method="newton")
    c = tt.surface.coeffs
    full = block_jacobians(c, p, LAM, KAPPA, bim.SHEAR, classes=[0, 1, 2, 3], planar=False)
    # planar=False: classes are inversion parity only, {0, 2}; compute the whole matrix
    n = (p + 1) ** 2
    J = np.zeros((n, n))
    for idx, Jb in full.values():
        J[np.ix_(idx, idx)] = Jb
    blocks = block_jacobians(c, p, LAM, KAPPA, bim.SHEAR)
    cls = symmetry_classes(p)
    scale = np.abs(J).max()
    for b, (idx, Jb) in blocks.items():
        assert np.abs(J[np.ix_(idx, idx)] - Jb).max() < CLASS_COUPLING_TOL * scale
        other = np.flatnonzero(cls != b)
        assert np.abs(J[np.ix_(other, idx)]).max() < CLASS_COUPLING_TOL * scale


def test_spectrum_stable_tt_and_neutral_translations(tt6):
    sp = tt6.spectrum()
    n = (P + 1) ** 2
    # the manifold's two normal directions and the three translations are removed
    assert sp.eigenvalues.size == n - 2 - 3
    assert sp.neutral.size == 3
    scale = np.abs(sp.eigenvalues).max()
    assert np.abs(sp.neutral).max() < NEUTRAL_TOL * np.abs(sp.eigenvalues).min()
    assert sp.leading.real < 0  # λ = 3, Ca = 1: a stable TT state
    assert np.all(np.diff(sp.eigenvalues.real) <= 0)
    assert scale > 0
    # translations: δf = e·n lies in the inversion-odd classes
    t = translation_modes(tt6.surface)
    cls = symmetry_classes(P)
    assert np.abs(t[:2][:, cls != 2]).max() < 1e-14
    assert np.abs(t[2][cls != 3]).max() < 1e-14


def test_inclination_small_excess_area_limit():
    """(π/4 − ψ)/√Δ → (23λ + 32)/(16√(30π)) (docs/conventions.md §11). The deviation is O(Δ), not
    O(√Δ): ψ has only odd powers of ε = √Δ (f2 -> −f2 with ε -> −ε); measured ratio 4.04
    when Δ is quadrupled (p = 4, λ = 3, Ca = 1)."""
    limit = (23 * LAM + 32) / (16 * np.sqrt(30 * np.pi))
    dev = []
    deltas = (0.002, 0.008)
    for d in deltas:
        tt = bim.tank_treading(d, LAM, KAPPA, 4)
        dev.append((np.pi / 4 - tt.inclination) / np.sqrt(d) - limit)
    ratio = dev[1] / dev[0]
    assert abs(ratio - 4.0) < 0.4, dev
    assert abs(dev[0]) < 0.05 * limit


@pytest.mark.parametrize("kwargs, match", [
    (dict(excess_area=-0.1), "excess_area"),
    (dict(excess_area=np.nan), "excess_area"),
    (dict(excess_area=5.0), "radial graph"),
    (dict(lam=-1.0), "lam"),
    (dict(kappa=np.inf), "kappa"),
    (dict(degree=1), "degree"),
    (dict(flow=np.eye(3)), "traceless"),
    (dict(flow=np.zeros((3, 3))), "vanish"),
])
def test_invalid_input(kwargs, match):
    args = dict(excess_area=DELTA, lam=LAM, kappa=KAPPA, degree=4)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        bim.tank_treading(**args)


def test_no_state_beyond_the_fold():
    """Ca → 0 (stiff membrane, κ = 100): the TT branch followed from small λ ends at a fold
    (near λ = 18.93 at p = 6; the reduced model's fold is at 19.00); at λ = 30 there is no
    TT state, and the error says where the branch ended and how close Newton came. (Other
    steady states exist there: an out-of-plane-unstable one with inclination 0.52 is found
    by Newton from poor guesses; the branch is what is followed, docs/conventions.md §11.)"""
    with pytest.raises(bim.NoSteadyState, match="ends near lam") as err:
        bim.tank_treading(DELTA, 30.0, 100.0, 4)
    assert err.value.residual > bim.steady.NEWTON_TOL
    assert len(err.value.history) > 1


def test_branch_is_followed_beyond_the_direct_range():
    """λ = 16, Ca = 1 is beyond the leading-order start (bim.steady.direct_lambda): the
    state is found by continuation, on the stable TT branch (docs/conventions.md §11)."""
    assert bim.steady.direct_lambda(DELTA) < 16.0
    tt = bim.tank_treading(DELTA, 16.0, KAPPA, 4)
    assert "branch" in tt.timings
    assert 0 < tt.inclination < np.pi / 4
    assert bim.spectrum(tt, [0]).leading.real < 0


@pytest.mark.slow
def test_large_excess_area_enters_the_branch_by_continuation_in_delta():
    """Δ = 0.43 (Fig. 1), λ = 1, Ca = 0.1, p = 6: Newton from the leading-order shape lands on
    another steady state (inclination 0.641, a real eigenvalue +2.46 in the TT block, measured);
    without a guess, the branch is entered by continuation in Δ from DELTA_ENTRY and gives
    the stable TT state (inclination 0.598, leading eigenvalue −2.76), on the manifold."""
    d, lam, kappa, p = 0.43, 1.0, 10.0, 6
    other = bim.tank_treading(d, lam, kappa, p,
                              guess=bim.steady.leading_order_shape(d, lam, p))
    assert bim.spectrum(other, [0]).leading.real > 0
    tt = bim.tank_treading(d, lam, kappa, p)
    assert "branch" in tt.timings
    assert bim.spectrum(tt, [0]).leading.real < 0
    assert 0 < tt.inclination < other.inclination
    s = bim.Surface(tt.surface.coeffs, p, upsample=3 * p)
    assert abs(s.volume() - 4 * np.pi / 3) < MANIFOLD_TOL * 4 * np.pi / 3
    assert abs(s.area() - (4 * np.pi + d)) < MANIFOLD_TOL * 4 * np.pi


def test_branch_refined_steps_start_from_the_last_state(monkeypatch):
    """λ-continuation on a synthetic branch whose curvature makes the first long secant miss
    the local tangent by more than BRANCH_JUMP of the step however short the step (as at
    Δ = 0.2, κ = 224, p = 6 from λ = 4.54 to 6.54): refined steps start from the last state,
    and the branch is followed to its end instead of ending in NoSteadyState."""
    from types import SimpleNamespace

    import bim.steady as steady

    d, kappa, p = 0.01, 20.0, 6
    lam0, target = steady.direct_lambda(d), steady.direct_lambda(d) + 6.0
    n = (p + 1) ** 2

    def state(lam):
        c = np.zeros(n)
        c[0] = (lam - lam0) ** 6  # secant over [λ0, λ0 + 2] a sixth of the slope at its end
        return c

    def fake_tank_treading(excess_area, lam, kappa, degree, flow=None, guess=None, **kw):
        return SimpleNamespace(surface=SimpleNamespace(coeffs=state(lam)), history=[],
                               inclination=0.5, iterations=1,
                               timings=dict(real_solves=0, complex_solves=0, solve=0.0,
                                            jacobian=0.0))

    monkeypatch.setattr(steady, "tank_treading", fake_tank_treading)
    st = steady._branch(d, target, kappa, p, None, lam0, kappa)
    np.testing.assert_array_equal(st.surface.coeffs, state(target))


def test_path_and_stability_fields(tt6):
    """Each state says how it was reached and whether it is linearly stable (from its
    spectrum: the leading eigenvalue's real part)."""
    assert tt6.path == "direct" and tt6.steps == []
    assert tt6.stable == (tt6.spectrum().leading.real < 0)
    assert tt6.stable  # λ = 3, Ca = 1: the stable TT state
    again = bim.tank_treading(DELTA, LAM, KAPPA, P, guess=tt6.surface)
    assert again.path == "guess"


def test_refusal_guards():
    """The continuation's guards (bim._branch.refusal): the corrector far from the predictor,
    the inclination jumping by more than MAX_ANGLE_STEP, or changing sign where the predictor
    did not foresee it (to SIGN_TRUST of the inclination); a foreseen sign change, and no
    predictor to test, pass."""
    from bim._branch import BRANCH_JUMP, MAX_ANGLE_STEP, refusal

    small = 0.25 * MAX_ANGLE_STEP
    assert refusal(0.2, 0.2 + small, 0.2, 0.5 * BRANCH_JUMP) is None
    assert refusal(0.2, 0.2 + small, 0.2, None) is None
    assert refusal(0.2, 0.2 + small, 0.2, 1.5 * BRANCH_JUMP)[0] == "jump"
    assert refusal(0.2, 0.2 + 1.5 * MAX_ANGLE_STEP, 0.2, 0.1)[0] == "angle"
    # the measured landing (Δ = 0.43, κ = 0.01, p = 6): from +0.076 with a predictor +0.03
    # onto the mirror state −0.011
    assert refusal(-0.011, 0.076, 0.03, 0.5)[0] == "sign"
    assert refusal(-1e-5, 2e-5, -1.2e-5, 0.2) is None  # the branch's own, foreseen crossing
    # an overshooting predictor "foresees" the landing on the mirror state (synthetic, below)
    assert refusal(-0.01, 0.0144, -0.022, 0.49)[0] == "sign"


def test_follow_steps_across_a_collapse_without_landing_on_the_mirror(monkeypatch):
    """A synthetic branch whose inclination collapses near x = 7 to ≈ +1e-3, with a mirror
    state (inclination −0.01) that Newton reaches beyond the collapse from any guess whose
    angle is more than 0.02 off the branch's (as at Δ = 0.43, κ = 0.01, where a step from
    λ = 5.82 to 7.27 landed on it): the guarded leg ends on the branch, having refused the
    landings; with the jump test alone it accepts the mirror state on the way."""
    from types import SimpleNamespace

    import bim._branch as branch
    from bim._branch import Leg, follow

    def psi_branch(x):
        return 0.19 * np.sqrt(0.05 * np.logaddexp(0.0, (7.1 - x) / 0.05)) + 1e-3 / x

    def make(x, psi):
        c = np.array([np.cos(2 * psi), np.sin(2 * psi), 0.01 * x])  # an f2 of angle ψ
        return SimpleNamespace(surface=SimpleNamespace(coeffs=c), inclination=psi, x=x)

    def solve(x, guess, last):
        angle = 0.5 * np.arctan2(guess[1], guess[0])
        if x > 7.0 and abs(angle - psi_branch(x)) > 0.02:
            return make(x, -0.01)
        return make(x, psi_branch(x))

    def run():
        leg = Leg("lam", 2.0, 10.0)
        st = follow(leg, make(2.0, psi_branch(2.0)), solve, advance=lambda x, s: x + s,
                    step=2.0, step_min=lambda x: 1e-3 * x, step_max=lambda x: 0.25 * x,
                    grow=1.5, short_step=0.25)
        return st, leg

    st, leg = run()
    assert st.x == 10.0 and st.inclination == psi_branch(10.0)
    assert all(psi > 0 for _, psi, _ in leg.steps)
    assert any("inclination" in why for _, why in leg.refused)
    monkeypatch.setattr(branch, "MAX_ANGLE_STEP", np.inf)
    monkeypatch.setattr(branch, "refusal", lambda psi, last, pred, jump: (
        ("jump", "") if jump is not None and jump > branch.BRANCH_JUMP else None))
    _, leg = run()
    assert any(psi == -0.01 for _, psi, _ in leg.steps)


# Δ = 0.43, κ = 0.01 (Ca = 100), p = 6: the two steady states at λ = 8 differ by 0.19 in the
# largest coefficient (inclination −0.0106, unstable, against the branch's −0.0001); Newton's
# tolerance gives the same state to 1e-10 (measured 5.5e-12)
SAME_STATE_TOL = 1e-10


@pytest.mark.slow
def test_branch_across_the_inclination_collapse_agrees_with_stepwise_continuation():
    """Δ = 0.43, large Ca (κ = 0.01), λ = 8, p = 6: beyond the inclination collapse (near
    λ = 7.1) tank_treading without a guess returns the state of the branch followed from
    λ = 7 in steps of 0.25 (each state, linearly extrapolated, the guess of the next), a
    stable one, and says it was reached by continuation in Δ and λ. (Before the guards a
    step from λ = 5.82 to 7.27 landed on another steady state, inclination −0.0106 and an
    unstable pair +0.0177 ± 0.268i at λ = 8.)"""
    d, kappa, p = 0.43, 0.01, 6
    tt = bim.tank_treading(d, 8.0, kappa, p)
    ref = bim.tank_treading(d, 7.0, kappa, p)
    prev = None
    for lam in (7.25, 7.5, 7.75, 8.0):
        c = ref.surface.coeffs
        guess = c if prev is None else c + (lam - ref.lam) / (ref.lam - prev[0]) * (c - prev[1])
        prev = (ref.lam, c)
        ref = bim.tank_treading(d, lam, kappa, p, guess=guess)
    assert np.abs(tt.surface.coeffs - ref.surface.coeffs).max() < SAME_STATE_TOL
    assert ref.stable and tt.stable
    assert tt.path.startswith("continuation") and "Δ from" in tt.path and "lam from" in tt.path
    lam_steps = [s for s in tt.steps if s["param"] == "lam"]
    assert lam_steps[-1]["value"] == 8.0
    assert all(abs(b["inclination"] - a["inclination"]) <= bim.steady.MAX_ANGLE_STEP
               for a, b in zip(lam_steps, lam_steps[1:], strict=False))
