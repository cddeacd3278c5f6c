"""The full solver judges the reduced model: coefficients by Cauchy extraction, ε-convergence.

Findings these tests pin down (see docs/FINDINGS.md): every coefficient of the appendix is
confirmed by the full boundary-integral solver to about 1e-12 relative, at every λ tried.
"""

import numpy as np
import pytest

from reduced.coefficients import ALL_NAMES, CoefficientSet
from validation.bridge.convergence import convergence_study
from validation.bridge.extraction import bim_sampler, compare, extract
from validation.report import printed_omega_sampler

# Measured: orders 0-1 agree with the appendix to 1e-13..1e-12 at p = 8 (Cauchy circle |eps| = 0.1,
# 16 points); the tolerance leaves a margin of ~30 over the worst case seen.
ORDER01_REL_TOL = 3e-11
# Measured: all orders agree to <= 7e-12 (b5 and c3 worst) at p = 8..12.
ALL_ORDERS_REL_TOL = 1e-10
# F4 has no order-0 part: its Taylor coefficient is solver noise (measured <= 5e-12 relative
# to the part's data scale).
F4_ORDER0_TOL = 1e-10
# Coefficients the project confirms (all) and refutes (none so far, each would be listed with
# the value the full solver gives and the evidence).
CONFIRMED = set(ALL_NAMES)
REFUTED = {}
# The theory claims O(eps^3) for F2 and F4; the truncated theory (eps^2 terms dropped) O(eps^2).
MIN_ORDER = 2.9
TRUNCATED_ORDER_RANGE = (1.9, 2.1)


@pytest.mark.parametrize("lam", [0.5, 5.0])
def test_orders_0_and_1_match_appendix(lam):
    res = extract(bim_sampler(lam, 8), n_states=1, n_flows=1, max_order=1, seed=11)
    cmp = compare(res, CoefficientSet.paper(lam), ORDER01_REL_TOL)
    assert set(cmp) == {"a1", "b1", "a2", "b2", "c1", "c2", "d1"}
    bad = {n: v["rel_diff"] for n, v in cmp.items() if v["flagged"]}
    assert not bad, f"disagreement with the appendix at lam={lam}: {bad}"
    for part in ("kappa", "z0", "flow"):
        assert res.residual[(part, "F4", 0)] < F4_ORDER0_TOL


@pytest.mark.slow
@pytest.mark.parametrize("lam", [0.0, 0.5, 2.0, 4.0, 10.0])
def test_all_coefficients_against_appendix(lam):
    res = extract(bim_sampler(lam, 8), n_states=2, n_flows=2, max_order=2, seed=5)
    cmp = compare(res, CoefficientSet.paper(lam), ALL_ORDERS_REL_TOL)
    assert set(cmp) == set(ALL_NAMES)
    drifted = {n: cmp[n]["rel_diff"] for n in CONFIRMED if cmp[n]["flagged"]}
    assert not drifted, f"confirmed coefficients drifted at lam={lam}: {drifted}"
    for name, expected in REFUTED.items():
        assert cmp[name]["flagged"] and cmp[name]["extracted"] == pytest.approx(expected)
    # the ansatz is complete: every fit residual is at solver noise
    assert max(res.residual.values()) < 1e-10


def test_eps_convergence_orders():
    res = convergence_study(lam=4.0, eps_values=np.geomspace(1e-3, 0.1, 6), n_states=1,
                            degree=12, seed=3)
    assert res["order_F2"] > MIN_ORDER
    assert res["order_F4"] > MIN_ORDER
    lo, hi = TRUNCATED_ORDER_RANGE
    assert lo < res["order_F2_truncated"] < hi
    assert lo < res["order_F4_truncated"] < hi


def test_opposite_rotation_sign_is_refuted_by_full_solver():
    """docs/conventions.md section 3: with Omega = +1/2 curl (the printed sign) the order-1 F2
    fit fails."""
    lam = 0.5
    flipped = printed_omega_sampler(bim_sampler(lam, 8))
    res = extract(flipped, n_states=1, n_flows=2, max_order=1, seed=3)
    cmp = compare(res, CoefficientSet.paper(lam), ORDER01_REL_TOL)
    # the b2 fit no longer describes the data: neither confirmed nor refuted, but undetermined
    assert [n for n, v in cmp.items() if v["verdict"] != "confirmed"] == ["b2"]
    assert cmp["b2"]["verdict"] == "undetermined"
    assert res.residual[("flow", "F2", 1)] > 0.5


@pytest.mark.slow
def test_integer_numerators_recovered_from_full_solver():
    """Fresh extractions at the headline's 8 lambda give every printed integer numerator."""
    from validation.bridge.rational import INTEGER_TOL, recover_numerators
    from validation.report import HEADLINE_LAMS

    lams = list(HEADLINE_LAMS)
    values = [extract(bim_sampler(lam, 8), n_states=2, n_flows=2, seed=5).values for lam in lams]
    rec = recover_numerators(lams, values)
    assert len(rec) == 26
    bad = {k: v["max_dev_from_integer"] for k, v in rec.items() if not v["matches_printed"]}
    assert not bad, f"numerators not recovered (tolerance {INTEGER_TOL}): {bad}"
