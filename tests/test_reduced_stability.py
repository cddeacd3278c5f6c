"""TT fixed point, λ_c and the kind of the bifurcation in the two limits."""

import math

import numpy as np
import pytest

from reduced.dynamics import integrate
from reduced.model import ReducedModel
from reduced.stability import (
    lambda_c_at_kappa,
    lambda_c_ca,
    tt_fixed_point,
    tt_spectrum,
)
from reduced.tables import lambda_c

# extrapolated λ_c0 vs the run at κ̄ = 1e5 (Δ = 0.2): each fold is located by bisection to
# reduced.stability.LAMBDA_TOL = 1e-6, so two locations differ by up to 2e-6 plus the
# extrapolation's own error (measured 2e-8 on one machine, 1.5e-6 on another: the bisection
# ends on a different side)
CA0_CONVERGENCE_TOL = 3e-6
# extrapolated λ_c∞ vs the run at κ̄ = 1.25e-4 (Δ = 0.2), which itself lies ~2e-6 above the limit
CAINF_EXTRAP_TOL = 5e-6
FIXED_POINT_TOL = 1e-6  # time integration (rtol 1e-10) settles on the Newton fixed point


def test_fixed_point_is_the_attractor():
    m = ReducedModel(0.2, lam=2.0, ca=5.0)
    fp = tt_fixed_point(m)
    assert fp.converged
    assert np.abs(m.rhs(0, fp.c)).max() < 1e-9
    assert tt_spectrum(m, fp.c)[0][0].real < 0
    c0 = m.normalize(np.array([0.6, 0, 0, 0.05, 0.3] + [0.0] * 9))
    tr = integrate(m, c0, 200.0, t_eval=[200.0], rtol=1e-10, atol=1e-12)
    assert np.abs(tr.c[-1] - fp.c).max() < FIXED_POINT_TOL


def test_ca_zero_limit_is_fold_and_converged():
    r = lambda_c_ca(0.2, 0.0)
    far = lambda_c_at_kappa(0.2, 1e5)
    assert r.kind == "fold" and far.kind == "fold"
    assert abs(r.lambda_c - far.lambda_c) < CA0_CONVERGENCE_TOL


def test_ca_inf_limit_is_hopf():
    r = lambda_c_ca(0.2, math.inf)
    assert r.kind == "hopf" and r.frequency > 0.01
    near = lambda_c_at_kappa(0.2, 1.25e-4)
    assert near.kind == "hopf"
    assert abs(r.lambda_c - near.lambda_c) < CAINF_EXTRAP_TOL


def test_lambda_c_entry_point():
    out = lambda_c(0.2, 0)
    assert out["kind"] == "fold" and out["lambda_c"] > out["lot"]
    with pytest.raises(ValueError):
        lambda_c(-0.2, 1.0)
    with pytest.raises(ValueError):
        lambda_c(0.2, -1.0)
    with pytest.raises(ValueError):
        lambda_c(0.2, math.nan)
