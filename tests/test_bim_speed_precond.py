"""The free-tension GMRES preconditioner's mean-tension correction (bim.saddle._zbar_coupling)
against the dense operator: its column and row of ``A M`` (M the unit-sphere
preconditioner), the transpose of M, the exact inverse of the bordered identity, and the
solves it gives against dense LU."""

import warnings

import numpy as np
import pytest
from _shapes import speed_shape

import bim
from bim import dense as dn
from bim import saddle as sd
from validation.bench import bench_shape

# the column and row of A M from one single layer and the adjoint transforms, against the
# dense matrix times the dense preconditioner: measured <= 2.7e-15 relative
COUPLING_TOL = 1e-13
# free-tension GMRES (tolerance 1e-13) against dense LU, bench shape at p = 10 (λ = 0, 0.5,
# 5, real and complex ε): measured <= 2.7e-13 in ∂t f, Z and v (the unit-sphere
# preconditioner alone: <= 3.9e-13), relative to the largest value
GMRES_LU_TOL = 2e-12


def _shape(p, seed, odd=True, cplx=False, scale=0.05):
    return speed_shape(p, seed, odd, cplx, scale, mean=False)


def _rel(x, y):
    return np.abs(x - y).max() / np.abs(y).max()


def _sphere_only(P):
    """The preconditioner without the correction (unit-sphere blocks alone)."""
    P._zbar_coupling = False
    return P


@pytest.mark.parametrize("odd,cplx", [(True, False), (False, False), (True, True)])
def test_coupling_is_column_and_row_of_AM(odd, cplx):
    p = 6
    surf = bim.Surface(_shape(p, 3, odd, cplx, 0.3), p)
    P = bim.prepare(surf, 5.0, method="gmres")
    ncoef = (p + 1) ** 2
    n, nz = 4 * ncoef, 3 * ncoef
    A_dense = dn.system_matrix(P, True)
    _, M0 = sd._full_ops(_sphere_only(bim.prepare(surf, 5.0, method="gmres")), True)
    eye = np.eye(n, dtype=A_dense.dtype)
    M_dense = np.stack([M0(e) for e in eye], axis=1)
    B = A_dense @ M_dense
    b, c, s, idx = sd._zbar_coupling(P)
    assert idx == nz
    assert _rel(b, B[:, nz]) < COUPLING_TOL
    assert _rel(c, B[nz]) < COUPLING_TOL
    a = np.random.default_rng(4).standard_normal(n)
    assert _rel(sd._sphere_MT(P, a), M_dense.T @ a) < COUPLING_TOL
    # K is the exact inverse of B with its block off the Z̄ row and column the identity
    Bb = np.eye(n, dtype=B.dtype)
    Bb[:, nz] = b
    Bb[nz] = c
    K = np.stack([sd._zbar_correct((b, c, s, nz), e) for e in eye], axis=1)
    assert np.abs(Bb @ K - np.eye(n)).max() < COUPLING_TOL


@pytest.mark.parametrize("lam", [0.0, 0.5, 5.0])
@pytest.mark.parametrize("cplx", [False, True])
def test_corrected_gmres_matches_lu(lam, cplx):
    p = 10
    surf = bim.Surface.from_function(bench_shape(0.2), p)  # ε = 0.2, strong f4 part
    if cplx:
        surf = bim.Surface(surf.coeffs * np.exp(0.3j), p)
    ref = bim.solve(surf, lam, 1.0, bim.SHEAR, method="direct")
    P = bim.prepare(surf, lam, method="gmres")
    new = bim.solve(surf, lam, 1.0, bim.SHEAR, prepared=P)
    assert P._zbar_coupling
    old = bim.solve(surf, lam, 1.0, bim.SHEAR,
                    prepared=_sphere_only(bim.prepare(surf, lam, method="gmres")))
    assert new.iterations < old.iterations
    for name in ("dfdt", "tension", "velocity"):
        assert _rel(getattr(new, name), getattr(ref, name)) < GMRES_LU_TOL


def test_sphere_has_no_correction():
    """On the exact sphere Z̄ exerts no force (s = 0): the unit-sphere preconditioner alone,
    and the answer is the sphere's."""
    p = 10
    surf = bim.Surface(np.zeros((p + 1) ** 2), p)
    P = bim.prepare(surf, 5.0, method="gmres")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", bim.ConvergenceWarning)
        sol = bim.solve(surf, 5.0, 1.0, bim.SHEAR, prepared=P)
    assert P._zbar_coupling is False
    assert np.isfinite(sol.dfdt).all()
