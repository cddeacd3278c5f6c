"""Integration, blow-up reporting and motion classification."""

import math

import numpy as np
import pytest

from reduced.dynamics import classify, initial_state, integrate
from reduced.model import ReducedModel


def test_blowup_at_large_excess_area_is_reported():
    # Δ = 1: the expansion breaks down (f4 and Z0 run away); the run must stop and say so
    m = ReducedModel(1.0, lam=10.0, ca=10.0)
    tr = integrate(m, initial_state(m), 200.0)
    assert tr.status == "blowup" and tr.message
    assert classify(m, t_transient=100, t_window=50)["kind"] == "blowup"


def test_budget_stops_a_run():
    m = ReducedModel(0.43, lam=9.0, ca=10.0)
    tr = integrate(m, initial_state(m), 1000.0, max_rhs_calls=200)
    assert tr.status == "budget"


@pytest.mark.parametrize("lam, kind", [(3.0, "TT"), (9.0, "VB"), (14.0, "TB")])
def test_classification_at_delta_043(lam, kind):
    m = ReducedModel(0.43, lam=lam, ca=10.0)
    r = classify(m, t_transient=300, t_window=150)
    assert r["kind"] == kind
    if kind == "TT":
        assert 0 < r["angle"] < math.pi / 4
    if kind == "VB":  # the long axis oscillates about the flow direction
        lo, hi = r["angle_range"]
        assert lo < 0 < hi and max(-lo, hi) < math.pi / 2


def test_integrate_rejects_bad_input():
    m = ReducedModel(0.3, lam=1.0, ca=1.0)
    with pytest.raises(ValueError):
        integrate(m, initial_state(m), -1.0)
    with pytest.raises(ValueError):
        integrate(m, initial_state(m), 1.0, method="Euler")
    with pytest.raises(ValueError):
        integrate(m, np.zeros(3), 1.0)
