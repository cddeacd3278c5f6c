"""Appendix coefficients vs an independent exact transcription (fractions.Fraction)."""

import math
from fractions import Fraction as Fr

import pytest

from reduced import coefficients as co
from reduced.coefficients import CoefficientSet

FLOAT_REL_TOL = 1e-13  # rational functions of modest degree evaluated in double precision


def exact(lam):
    """The appendix retyped with exact rationals: name -> (Z0 part, κ̄ part) or value."""
    L = Fr(lam)
    P, Q, R = 23 * L + 32, 19 * L + 20, 2 * L + 5
    return {
        "a1": (Fr(-24) / P, Fr(-24) * 6 / P),
        "a2": (24 * (49 * L + 136) / P**2, 24 * (432 * L + 1008) / P**2),
        "a3": (-Fr(8, 175) * (2479595 * L**3 + 6703156 * L**2 + 18601472 * L + 16622592)
               / (P**3 * Q),
               -Fr(8, 175) * (78181390 * L**3 + 390845256 * L**2 + 713624832 * L + 429094912)
               / (P**3 * Q)),
        "a4": (4 * (18335 * L**2 + 57376 * L + 44224) / (Q * P**2),
               4 * (318896 * L**2 + 1026064 * L + 809600) / (Q * P**2)),
        "b1": 120 / P,
        "b2": 2400 * (L - 2) / P**2,
        "b3": Fr(1, 70) * (78420885 * L**4 + 815632786 * L**3 + 2193572112 * L**2
                           + 1954954752 * L + 481607680) / (R * Q * P**3),
        "b4": -Fr(1, 630) * (490295475 * L**4 + 3878418742 * L**3 + 9801602064 * L**2
                             + 9403966464 * L + 2954997760) / (R * Q * P**3),
        "b5": Fr(1, 315) * (136559745 * L**4 + 385825454 * L**3 + 141580368 * L**2
                            - 26564352 * L + 98232320) / (R * Q * P**3),
        "b6": -40 * (241 * L + 344) / P**2,
        "c1": (Fr(-40) / Q, Fr(-40) * 20 / Q),
        "c2": (Fr(16, 3) * (92 - 3 * L) / (Q * P), Fr(16, 3) * (1822 * L + 3112) / (Q * P)),
        "c3": (-Fr(4, 63) * (2552583 * L**3 + 1777744 * L**2 - 913584 * L + 315392)
               / (P**2 * Q**2),
               -Fr(16, 63) * (32203871 * L**3 + 118114286 * L**2 + 154157080 * L + 69803008)
               / (P**2 * Q**2)),
        "c4": (2 * (21383 * L**2 + 63844 * L + 44928) / (P * Q**2),
               2 * 48 * (13411 * L**2 + 35444 * L + 23040) / (P * Q**2)),
        "d1": Fr(20, 3) * (1047 * L + 1072) / (P * Q),
        "d2": 10 * (257 * L - 32) / (P * Q),
        "d3": Fr(1, 6) * (-125055 * L**3 + 594716 * L**2 + 1107168 * L + 392320)
        / (R * P * Q**2),
        # printed as "d4" in the appendix; it is the d5 of F4
        "d5": Fr(1, 42) * (41587815 * L**4 + 95846332 * L**3 - 88522016 * L**2 - 295841536 * L
                           - 152842240) / (R * P**2 * Q**2),
    }


def close(a, b):
    return abs(a - b) <= FLOAT_REL_TOL * max(1.0, abs(b))


@pytest.mark.parametrize("lam", [Fr(0), Fr(1), Fr(3, 2), Fr(7), Fr(41, 3)])
def test_against_exact_transcription(lam):
    ref = exact(lam)
    z0, kb = Fr(3, 7), Fr(5, 11)
    for name in co.ALL_NAMES:
        func = getattr(co, name)
        val = func(float(lam), float(kb), float(z0))
        r = ref[name]
        expect = r[0] * z0 + r[1] * kb if isinstance(r, tuple) else r
        assert close(val, float(expect)), (name, val, float(expect))


def test_a1_closed_form_and_parts():
    # a1 = −24 (Z0 + 6κ̄)/(23λ + 32): the classical relaxation of an l = 2 mode
    for lam, z0, kb in [(0.0, 1.0, 0.0), (2.5, -0.3, 0.7), (10.0, 2.0, 3.0)]:
        assert close(co.a1(lam, kb, z0), -24 * (z0 + 6 * kb) / (23 * lam + 32))
        assert close(co.c1(lam, kb, z0), -40 * (z0 + 20 * kb) / (19 * lam + 20))
        assert close(co.b1(lam), 120 / (23 * lam + 32))


def test_coefficient_set_round_trip():
    s = CoefficientSet.paper(2.0)
    assert close(s.value("a2", kappa_bar=0.3, z0=-1.1), co.a2(2.0, 0.3, -1.1))
    assert close(s.value("d5"), co.d5(2.0))
    d = s.to_dict()["coefficients"]
    back = CoefficientSet.from_dict(
        2.0, {k: ((v["z0_part"], v["kappa_part"]) if isinstance(v, dict) else v)
              for k, v in d.items()})
    assert back.z0_parts == s.z0_parts and back.kappa_parts == s.kappa_parts
    assert back.plain == s.plain


@pytest.mark.parametrize("lam", [-1.0, math.nan, math.inf])
def test_bad_lambda(lam):
    with pytest.raises(ValueError):
        CoefficientSet.paper(lam)
    with pytest.raises(ValueError):
        co.b1(lam)


def test_bad_set():
    with pytest.raises(ValueError):
        CoefficientSet(1.0, (0.0,) * 7, (0.0,) * 8, (0.0,) * 10)
    with pytest.raises(ValueError):
        CoefficientSet(1.0, (math.nan,) * 8, (0.0,) * 8, (0.0,) * 10)
    with pytest.raises(ValueError):
        CoefficientSet.paper(1.0).value("d4")
