"""Critical viscosity contrasts of the full equations at Δ = 0.05, and the TT branch at small κ.

:func:`lambda_c_points` computes with :func:`bim.critical_lambda` (TT block monitored) at
Δ = 0.05: Ca = 1 at p = 6 and 10; κ̄ = √Δ κ = 100 (towards Ca → 0) at p = 6; κ̄ = 0.004
(towards Ca → ∞) at p = 6 and 9; and the reduced model's values at the same (Δ, Ca). Then it
follows the TT branch at κ̄ = 0.004, p = 6, for λ = 14..26 in steps of 0.5, recording the
inclination, Z̄ and the leading eigenvalues of the classes 0 and 1 (the near-degenerate window
where the inclination vanishes and Re σ is of order 1e-4) (``scripts/bim_lambda_c_points.py``,
data/bim_lambda_c_points.json).
"""

from __future__ import annotations

import os
import time

import numpy as np

from reduced.units import ca_from_kappa, eps_from_delta, kappa_bar_from_kappa, kappa_from_kappa_bar

__all__ = ["DELTA", "EPS", "POINTS", "BRANCH_LAMS", "lambda_c_points"]

DELTA = 0.05
EPS = eps_from_delta(DELTA)
#: (κ, p) of the critical points
POINTS = [(1.0, 6), (1.0, 10), (kappa_from_kappa_bar(100.0, EPS), 6),
          (kappa_from_kappa_bar(0.004, EPS), 6), (kappa_from_kappa_bar(0.004, EPS), 9)]
#: λ of the branch followed at κ̄ = 0.004, p = 6
BRANCH_LAMS = np.arange(14.0, 26.01, 0.5)


def lambda_c_points(log=None) -> dict:
    """The critical points of :data:`POINTS` and the branch of :data:`BRANCH_LAMS`.

    Parameters
    ----------
    log : callable, optional
        Told each row.

    Returns
    -------
    dict
        ``delta``, ``machine``, ``points`` (``lambda_c``, ``kind``, ``error_estimate``,
        ``eigenvalue``, ``seconds`` and the reduced model's ``reduced``, ``reduced_kind``) and
        ``branch`` (``lam``, ``inclination``, ``tension_mean``, ``residual``, ``sigma0``,
        ``sigma1``).
    """
    import bim
    from reduced.stability import lambda_c_ca

    out = dict(delta=DELTA, script="scripts/bim_lambda_c_points.py",
               machine=f"{os.cpu_count()} cores", points=[], branch=[])
    for kappa, p in POINTS:
        t = time.perf_counter()
        cr = bim.critical_lambda(DELTA, kappa, p, classes=[0])
        red = lambda_c_ca(DELTA, ca_from_kappa(kappa))
        row = dict(kappa=kappa, kappa_bar=kappa_bar_from_kappa(kappa, EPS),
                   ca=ca_from_kappa(kappa), degree=p,
                   lambda_c=cr.lambda_c, kind=cr.kind, error_estimate=cr.error_estimate,
                   eigenvalue=[cr.eigenvalue.real, cr.eigenvalue.imag],
                   seconds=time.perf_counter() - t, reduced=red.lambda_c,
                   reduced_kind=red.kind)
        out["points"].append(row)
        if log is not None:
            log(row)
    kappa, p = 0.004 / EPS, 6
    states, J = [], None
    for lam in BRANCH_LAMS:
        guess = None
        if len(states) >= 2:
            (l1, c1), (l2, c2) = states[-2], states[-1]
            guess = c2 + (lam - l2) / (l2 - l1) * (c2 - c1)
        tt = bim.tank_treading(DELTA, float(lam), kappa, p, guess=guess,
                               coarse_degree=p if guess is not None else 6, jac0=J)
        sp = bim.spectrum(tt, [0, 1])
        J = sp.jacobians[0][1]
        states.append((float(lam), tt.surface.coeffs))
        e0, e1 = sp.by_block(0)[0], sp.by_block(1)[0]
        row = dict(lam=float(lam), inclination=tt.inclination, tension_mean=tt.tension_mean,
                   residual=tt.residual, sigma0=[e0.real, e0.imag], sigma1=[e1.real, e1.imag])
        out["branch"].append(row)
        if log is not None:
            log(row)
    return out
