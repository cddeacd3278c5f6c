"""Shared test shapes (imported by the test modules; pytest puts tests/ on sys.path)."""

import numpy as np

from bim.sh import lm_index


def random_shape(seed, lmax, amp):
    """Band-limited coefficients of f with every degree 1..lmax (odd ones included), decaying
    like amp/l² (seeded)."""
    rng = np.random.default_rng(seed)
    coeffs = np.zeros((lmax + 1) ** 2)
    for l in range(1, lmax + 1):
        for m in range(-l, l + 1):
            coeffs[lm_index(l, m)] = amp * rng.standard_normal() / l**2
    return coeffs
