"""Every shape degree up to the truncation p moves at its physical rate (issue 7).

The force densities of a degree-p shape mode or tension have Cartesian components of
degree p + 1; a degree-p truncation of the density froze the top degree (rate 0 instead of
the classical one). These tests cover every l from 1 to p, odd included, at several p, and
the whole linearised spectrum on the unit sphere.
"""

import warnings

import numpy as np
import pytest
from test_bim_solver import relaxation_rate

import bim
from bim.sh import SHGrid, degree_order

# linear relaxation rates by complex step against the closed form: measured ≤ 5e-15
# relative (every l ≤ p at p = 4, 7, 10)
RELAX_ALL_TOL = 1e-12
# the l = 1 modes are translations, rate 0: measured ≤ 1e-15 of the l = 2 rate
TRANSLATION_RATE_TOL = 1e-12
# unit-sphere Jacobian of ∂t f: eigenvalues against the classical rates (relative to the
# largest rate) and its off-diagonal part (the sphere is diagonal in the SH); measured
# ≤ 4e-15 and ≤ 2e-15
SPECTRUM_TOL = 1e-12

LAM, KAPPA, ZBAR, H = 3.0, 0.7, 2.0, 1e-20


def _column(p, k):
    """Complex-step derivative of the SH coefficients of ∂t f along Y_k at the sphere."""
    a = np.zeros((p + 1) ** 2, dtype=complex)
    a[k] = 1j * H
    surf = bim.Surface(a, p)
    with warnings.catch_warnings():  # ∂t f of a pure degree-p mode is all "spectral tail"
        warnings.simplefilter("ignore", bim.ConvergenceWarning)
        sol = bim.solve(surf, lam=LAM, kappa=KAPPA, tension_mean=ZBAR)
    return SHGrid(p).analysis(sol.dfdt).imag / H


@pytest.mark.parametrize("p", [4, 7, 10])
def test_every_degree_relaxes_at_its_rate(p):
    """f = iδY_lm for every l = 1..p (m = 0, −1, l): the top degree moves too."""
    scale = abs(relaxation_rate(2, LAM, KAPPA, ZBAR))
    for l in range(1, p + 1):
        want = relaxation_rate(l, LAM, KAPPA, ZBAR) if l > 1 else 0.0
        for m in sorted({0, -1, l}):
            k = l * l + l + m
            rate = _column(p, k)[k]
            if l == 1:
                assert abs(rate) < TRANSLATION_RATE_TOL * scale, (p, l, m, rate)
            else:
                assert abs(rate - want) < RELAX_ALL_TOL * abs(want), (p, l, m, rate, want)


def test_sphere_linearisation_spectrum():
    """Jacobian of ∂t f on the unit sphere (prescribed Z̄, p = 6): diagonal, eigenvalues
    the classical rates with multiplicity 2l + 1 for every l ≤ p (0 for l = 0 and the three
    translations)."""
    p = 6
    ncoef = (p + 1) ** 2
    jac = np.stack([_column(p, k) for k in range(ncoef)], axis=1)
    l_of, _ = degree_order(p)
    want = np.array([relaxation_rate(l, LAM, KAPPA, ZBAR) if l > 1 else 0.0 for l in l_of])
    scale = np.abs(want).max()
    off = jac - np.diag(np.diag(jac))
    assert np.abs(off).max() < SPECTRUM_TOL * scale
    eig = np.sort(np.linalg.eigvals(jac).real)
    assert np.abs(eig - np.sort(want)).max() < SPECTRUM_TOL * scale
    # the top degree is the fastest mode, not a frozen one
    assert np.argmin(np.diag(jac)) >= p * p
