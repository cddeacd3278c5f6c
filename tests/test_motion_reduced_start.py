"""The reduced model's attractor, mapped into the full shape (validation.studies.motion), evolved
by the full equations (bim.motion): at small Δ the motion keeps its kind, and its period agrees
to the reduced model's order, O(ε) relative."""

import math

import pytest

import bim
from reduced.units import kappa_from_ca
from validation.studies.motion import reduced_motion_point, reduced_start, reduced_to_full


@pytest.mark.slow
def test_reduced_tumbling_stays_tumbling_with_its_period():
    """Δ = 0.05, Ca = 1, λ = 30 (the reduced λ_c is 22.43, a Hopf): the reduced model tumbles
    with period 16.68; from its attractor the full equations (p = 6) tumble with a period
    within ε = 0.22 of it (measured 16.66: 0.14%)."""
    delta, ca, lam = 0.05, 1.0, 30.0
    red = reduced_motion_point(delta, ca, lam)
    assert red["kind"] == "TB"
    start = reduced_start(delta, ca, lam)
    assert start["start"] == "attractor"
    surf = bim.Surface(reduced_to_full(delta, start["c0"], 6), 6)
    m = bim.motion(delta, lam, kappa_from_ca(ca), 6, start=surf, t_max=300.0)
    assert m.kind == "TB" and m.converged
    assert m.period == pytest.approx(red["period"], rel=math.sqrt(delta))
