"""Shared test shapes (imported by the test modules; pytest puts tests/ on sys.path)."""

import numpy as np

from bim.sh import degree_order, lm_index


def random_shape(seed, lmax, amp):
    """Band-limited coefficients of f with every degree 1..lmax (odd ones included), decaying
    like amp/l² (seeded)."""
    rng = np.random.default_rng(seed)
    coeffs = np.zeros((lmax + 1) ** 2)
    for l in range(1, lmax + 1):
        for m in range(-l, l + 1):
            coeffs[lm_index(l, m)] = amp * rng.standard_normal() / l**2
    return coeffs


def speed_shape(p, seed, odd=True, cplx=False, scale=0.05, mean=True):
    """Coefficients of f for the fast-path tests: every degree 0..p, decaying like
    scale/(1+l)² (seeded); ``odd=False`` zeroes the odd degrees, ``cplx`` rotates them into
    the complex plane (phase 0.3), ``mean=False`` zeroes the constant."""
    rng = np.random.default_rng(seed)
    l_of = degree_order(p)[0]
    a = scale * rng.standard_normal((p + 1) ** 2) / (1.0 + l_of) ** 2
    if not mean:
        a[0] = 0.0
    if not odd:
        a[l_of % 2 == 1] = 0.0
    if cplx:
        a = a * np.exp(0.3j)
    return a
