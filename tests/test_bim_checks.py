"""The input checks of bim, written once in bim._checks: what they accept, what they refuse,
and that every refusal is a ValueError naming the parameter and the value given."""

import numpy as np
import pytest

import bim
from bim._checks import (
    FLOW_TRACE_TOL,
    check_choice,
    check_flow,
    check_integer,
    check_nonnegative,
    check_positive,
    check_real,
    check_scalar,
    check_surface,
)


@pytest.mark.parametrize("value", [-1.0, np.nan, np.inf, 1j, True, "2", None, [1.0]])
def test_nonnegative_refuses_and_names_the_value(value):
    with pytest.raises(ValueError, match=r"lam must be a finite real number >= 0, got ") as err:
        check_nonnegative("lam", value)
    assert repr(value) in str(err.value)


@pytest.mark.parametrize("value, want", [(0, 0.0), (2, 2.0), (np.float32(0.5), 0.5),
                                         (np.array(3.0), 3.0), (np.int64(7), 7.0)])
def test_nonnegative_accepts_real_numbers_as_floats(value, want):
    got = check_nonnegative("lam", value)
    assert type(got) is float and got == want


def test_positive_and_minimum():
    assert check_positive("dt", 1e-300) == 1e-300
    with pytest.raises(ValueError, match="dt must be a finite real number > 0, got 0.0"):
        check_positive("dt", 0.0)
    assert check_real("tension_mean", -3) == -3.0  # no bound: any sign
    with pytest.raises(ValueError, match="x must be a finite real number >= 2"):
        check_real("x", 1.5, minimum=2)


@pytest.mark.parametrize("value", [np.nan, np.inf, "1", True, None, np.zeros(2)])
def test_scalar_refuses(value):
    with pytest.raises(ValueError, match="kappa must be a finite number"):
        check_scalar("kappa", value)


def test_scalar_keeps_complex_and_its_sign_rule():
    z = 1.0 + 1e-20j
    assert check_scalar("kappa", z, nonnegative=True) is z  # complex: no sign
    with pytest.raises(ValueError, match="kappa must be >= 0, got -0.5"):
        check_scalar("kappa", -0.5, nonnegative=True)


@pytest.mark.parametrize("value", [1, 1.5, True, "3", np.nan])
def test_integer_refuses(value):
    with pytest.raises(ValueError, match="degree must be an integer >= 2, got "):
        check_integer("degree", value, 2)


def test_integer_accepts_integral_values():
    assert check_integer("degree", 4.0, 2) == 4 and check_integer("n", np.int32(3), 1) == 3


def test_choice_lists_the_choices():
    with pytest.raises(ValueError, match="method must be 'auto', 'direct' or 'gmres', got 'lu'"):
        check_choice("method", "lu", ("auto", "direct", "gmres"))
    assert check_choice("symmetry", "none", ("auto", "none")) == "none"


def test_surface():
    with pytest.raises(ValueError, match="surf must be a bim.Surface, got ndarray"):
        check_surface(np.zeros(4))


def test_flow_shapes_dtypes_and_trace():
    assert np.array_equal(check_flow(None), np.zeros((3, 3)))
    G = np.array([[0, 1, 0], [0, 0, 0], [0, 0, 0]])
    assert check_flow(G) is not None and check_flow(G).dtype == G.dtype  # as given
    assert check_flow(G, real=True).dtype == float
    assert np.iscomplexobj(check_flow(G + 1e-20j * G))
    for bad, match in [(np.eye(2), "3x3"), ("shear", "3x3"), (np.full((3, 3), np.nan), "finite"),
                       (np.eye(3), r"traceless \(incompressible\): tr G = "),
                       (G + 1e-20j * G, "3x3 real")]:
        with pytest.raises(ValueError, match=match):
            check_flow(bad, real=isinstance(bad, np.ndarray) and np.iscomplexobj(bad))
    # the trace tolerance is relative to the Frobenius norm
    T = np.diag([1.0, -1.0, 0.0]) * 1e8
    T[2, 2] = 0.5 * FLOW_TRACE_TOL * 1e8
    check_flow(T)
    T[2, 2] = 2.0 * FLOW_TRACE_TOL * 1e8 * np.sqrt(2.0)
    with pytest.raises(ValueError, match="traceless"):
        check_flow(T)


def test_public_entry_points_share_the_messages():
    """solve, evolve and tank_treading refuse a bad λ and a compressible flow in the same
    words (the ones of bim._checks)."""
    surf = bim.Surface(np.r_[0.0, np.zeros(3), 0.05, np.zeros(4)], 2)
    calls = [lambda lam, G: bim.solve(surf, lam, 1.0, G),
             lambda lam, G: bim.evolve(surf, lam, 1.0, G, 1.0),
             lambda lam, G: bim.tank_treading(0.1, lam, 1.0, 2, flow=G)]
    for call in calls:
        with pytest.raises(ValueError, match=r"lam must be a finite real number >= 0, got -1"):
            call(-1, bim.SHEAR)
        with pytest.raises(ValueError, match="flow must be traceless"):
            call(1.0, np.eye(3))


def test_zero_dimensional_array_gives_the_same_solve():
    surf = bim.Surface(np.r_[0.0, np.zeros(3), 0.05, np.zeros(4)], 2)
    a = bim.solve(surf, 2.0, 1.0, bim.SHEAR)
    b = bim.solve(surf, np.array(2.0), np.array(1.0), bim.SHEAR)
    assert np.array_equal(a.dfdt, b.dfdt)
