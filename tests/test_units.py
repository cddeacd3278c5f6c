"""reduced.units: ε = √Δ, κ = 1/Ca, κ̄ = ε/Ca = εκ, their inverses and the limits Ca = 0, ∞."""

import math

import numpy as np
import pytest

from reduced import units as u

DELTAS = (1e-4, 0.0025, 0.05, 0.43, 3.0)
CAS = (1e-3, 0.1, 1.0, 10.0, 1e4)


@pytest.mark.parametrize("delta", DELTAS)
def test_eps_round_trip_and_the_operation(delta):
    eps = u.eps_from_delta(delta)
    assert eps == math.sqrt(delta) and isinstance(eps, float)
    assert u.delta_from_eps(eps) == pytest.approx(delta, rel=4e-16)


def test_eps_of_an_array_is_elementwise_and_the_same_values():
    e = u.eps_from_delta(np.array(DELTAS))
    assert e.shape == (len(DELTAS),)
    assert [float(x) for x in e] == [u.eps_from_delta(d) for d in DELTAS]


@pytest.mark.parametrize("delta", DELTAS)
@pytest.mark.parametrize("ca", CAS)
def test_round_trips(delta, ca):
    eps = u.eps_from_delta(delta)
    kappa, kb = u.kappa_from_ca(ca), u.kappa_bar_from_ca(ca, eps)
    assert kappa == 1.0 / ca and kb == eps / ca  # the operations the stored keys were made by
    assert u.ca_from_kappa(kappa) == pytest.approx(ca, rel=4e-16)
    assert u.ca_from_kappa_bar(kb, eps) == pytest.approx(ca, rel=4e-16)
    assert u.kappa_from_kappa_bar(kb, eps) == pytest.approx(kappa, rel=4e-16)
    assert u.kappa_bar_from_kappa(kappa, eps) == pytest.approx(kb, rel=4e-16)


def test_limits_are_values():
    eps = 0.3
    assert u.kappa_from_ca(0.0) == math.inf and u.kappa_from_ca(math.inf) == 0.0
    assert u.ca_from_kappa(0.0) == math.inf and u.ca_from_kappa(math.inf) == 0.0
    assert u.kappa_bar_from_ca(0.0, eps) == math.inf and u.kappa_bar_from_ca(math.inf, eps) == 0.0
    assert u.ca_from_kappa_bar(0.0, eps) == math.inf
    assert u.ca_from_kappa_bar(math.inf, eps) == 0.0
    assert u.kappa_from_kappa_bar(math.inf, eps) == math.inf
    assert u.kappa_bar_from_kappa(0.0, eps) == 0.0
    assert u.eps_from_delta(0.0) == 0.0


@pytest.mark.parametrize("call", [
    lambda: u.eps_from_delta(-0.1), lambda: u.eps_from_delta(math.nan),
    lambda: u.eps_from_delta([0.1, -0.1]), lambda: u.kappa_from_ca(-1.0),
    lambda: u.kappa_from_ca(math.nan), lambda: u.ca_from_kappa(-2.0),
    lambda: u.kappa_bar_from_ca(-1.0, 0.1), lambda: u.kappa_bar_from_ca(1.0, -0.1),
    lambda: u.ca_from_kappa_bar(-1.0, 0.1), lambda: u.kappa_from_kappa_bar(1.0, 0.0),
    lambda: u.kappa_bar_from_kappa(-1.0, 0.1), lambda: u.delta_from_eps(-1.0),
])
def test_negative_or_nan_raises_a_value_error(call):
    with pytest.raises(ValueError):
        call()
