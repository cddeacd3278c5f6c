"""The safety nets are on where the headline numbers are made, and each one fires.

- the spectral-tail warning of ``bim.solve`` covers complex solves (the Cauchy extraction's);
- an extraction at too low a degree says that p is too small, and a fit that does not close gives
  "undetermined", never "REFUTED";
- an ill-conditioned fit is refused;
- pytest turns bim's ConvergenceWarnings into errors although they are raised with
  ``stacklevel=2`` (attributed to the caller), and the warnings name the caller's line.
"""

import warnings

import numpy as np
import pytest

import bim
import reduced
from reduced.coefficients import CoefficientSet
from validation.bridge.extraction import (
    FIT_CONDITION_MAX,
    MIN_EXTRACTION_DEGREE,
    ExtractionError,
    bim_sampler,
    compare,
    extract,
    reduced_sampler,
)
from validation.bridge.projection import ShapeState, full_projections, shape_function

EPS = 0.1 * np.exp(0.3j)  # a point of the extraction's Cauchy circle


def _complex_surface(p, eps=EPS):
    st = ShapeState.random(np.random.default_rng(0))
    return bim.Surface.from_function(shape_function(st, eps), p), eps


def test_spectral_tail_warns_for_complex_solves():
    surf, eps = _complex_surface(5)  # degrees 4, 5 hold ~70% of dt f
    with pytest.warns(bim.ConvergenceWarning, match="under-resolved"):
        bim.solve(surf, lam=1.0, kappa=1.0 / eps, flow=bim.SHEAR, tension_mean=1.0)


def test_spectral_tail_quiet_when_resolved_and_for_complex_steps():
    surf, eps = _complex_surface(8)  # the extraction's degree: tail 6e-3
    sol = bim.solve(surf, lam=1.0, kappa=1.0 / eps, flow=bim.SHEAR, tension_mean=1.0)
    assert sol.spectral_tail < bim.solver.SPECTRAL_TAIL_WARN
    # a complex step i*h on the sphere: Re dt f is rounding noise spread over all degrees,
    # Im dt f the signal; the check judges the resolved part
    g = bim.SHGrid(8)
    c = np.zeros((9) ** 2)
    c[3 * 3 + 3 + 1] = 1.0

    def f(x):
        return 1e-20j * g.evaluate(c, x)

    sol = bim.solve(bim.Surface.from_function(f, 8), lam=1.0, kappa=1.0, tension_mean=0.5)
    assert sol.spectral_tail < bim.solver.SPECTRAL_TAIL_WARN


def test_extraction_refuses_too_low_a_degree():
    with pytest.raises(ValueError, match="too small"):
        bim_sampler(1.0, MIN_EXTRACTION_DEGREE - 1)
    bim_sampler(1.0, MIN_EXTRACTION_DEGREE)  # accepted


@pytest.mark.filterwarnings("ignore:under-resolved:bim.ConvergenceWarning")
def test_under_resolved_extraction_is_undetermined_not_refuted():
    """At p = 4 (below the guard) the fits do not close: no coefficient may be 'REFUTED'."""
    lam = 1.0

    def sampler(state, eps, part, flow):  # bim_sampler without its degree guard
        kb, z0 = {"kappa": (1.0, 0.0), "z0": (0.0, 1.0), "flow": (0.0, 0.0)}[part]
        G = flow if part == "flow" else np.zeros((3, 3))
        r = full_projections(state, eps, lam, kb, z0, G, 4)
        return r["F2"], r["F4"]

    res = extract(sampler, n_states=1, n_flows=2, seed=0)
    cmp = compare(res, CoefficientSet.paper(lam), 1e-8)
    verdicts = {n: v["verdict"] for n, v in cmp.items()}
    assert "REFUTED" not in verdicts.values()
    assert sum(v == "undetermined" for v in verdicts.values()) >= 5
    # the same differences with the residual check off would have been called REFUTED
    loose = compare(res, CoefficientSet.paper(lam), 1e-8, residual_tol=np.inf)
    assert any(v["verdict"] == "REFUTED" for v in loose.values())


def test_ill_conditioned_fit_is_refused():
    """States without f4 make the f4 terms' columns vanish: the fit cannot separate them."""
    rng = np.random.default_rng(3)
    states = [ShapeState(ShapeState.random(rng).c2, np.zeros(9)) for _ in range(2)]
    with pytest.raises(ExtractionError, match="condition number"):
        extract(reduced_sampler(CoefficientSet.paper(1.0)), states=states, n_flows=2)
    # ordinary random states are far below the limit
    res = extract(reduced_sampler(CoefficientSet.paper(1.0)), n_states=2, n_flows=2)
    assert max(res.condition.values()) < 1e-2 * FIT_CONDITION_MAX


def test_convergence_warning_with_stacklevel_2_is_an_error_in_tests():
    """pyproject's filter matches bim.ConvergenceWarning by category: raised here, in a test
    module, it must still be an error (the module filter 'bim.*' alone misses it)."""
    surf = bim.Surface.from_function(lambda x: 0.1 * x[:, 0] * x[:, 1], 4)
    with pytest.raises(bim.ConvergenceWarning, match="condition number"):
        bim.prepare(surf, 2.0 * bim.solver.LAM_ACCURACY_LIMIT)


def test_convergence_warning_names_the_callers_line():
    surf = bim.Surface.from_function(lambda x: 0.1 * x[:, 0] * x[:, 1], 4)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        bim.prepare(surf, 2.0 * bim.solver.LAM_ACCURACY_LIMIT)
    w = [c for c in caught if issubclass(c.category, bim.ConvergenceWarning)]
    assert len(w) == 1 and w[0].filename == __file__


# ------------------------------------------------------------------ reduced input checks
@pytest.mark.parametrize("call, match", [
    (lambda: reduced.ReducedModel(-0.1, lam=1.0, ca=1.0), "delta must be > 0"),
    (lambda: reduced.ReducedModel("x", lam=1.0, ca=1.0),
     "excess area delta must be a real number, got 'x'"),
    (lambda: reduced.ReducedModel(0.1, lam=-2.0, ca=1.0),
     "viscosity contrast lam must be finite and >= 0, got -2.0"),
    (lambda: reduced.ReducedModel(0.1, lam=1.0, kappa_bar=np.nan),
     "kappa_bar must be finite and >= 0, got nan"),
    (lambda: CoefficientSet.paper(1j), "viscosity contrast lam must be a real number"),
    (lambda: reduced.decompose(np.eye(3)), r"traceless .*: tr G = "),
    (lambda: reduced.decompose(np.eye(2)), "must be 3x3"),
])
def test_reduced_input_checks_name_the_parameter_and_value(call, match):
    """The reduced model's checks live in reduced._checks; each refusal is a ValueError that
    names the parameter and the value given."""
    with pytest.raises(ValueError, match=match):
        call()


def test_reduced_checks_have_one_home():
    import reduced._checks as rc

    assert reduced.model.check_delta is rc.check_delta
    assert reduced.model.check_lam is rc.check_lam
    assert reduced.coefficients.check_lam is rc.check_lam
    assert reduced.flows.check_gradient is rc.check_gradient
