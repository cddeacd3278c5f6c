"""Numba kernels of the reduced model (private).

All polynomial terms are evaluated at the nodes of a spherical cubature that is exact for the
degrees involved (see ``reduced.projections``) and projected onto the orthonormal bases of
``reduced.basis``; the projections are therefore exact up to rounding.

Term order of :func:`project_terms` (shared with ``reduced.projections.TERM_NAMES``)::

    0 f2             1 f2²            2 f2³           3 f2 f4         4 E2
    5 E2 f2          6 f2 ∂f2·∂E2     7 ∂f2·∂∂f2·∂E2  8 ∂f2·∂∂E2·∂f2  9 E2 f4
    10 f4            11 f2² E2        12 (∇f2 × x)·ω  13 (∇f4 × x)·ω
"""

import numpy as np
from numba import njit

N_TERMS = 14


@njit(cache=True)
def f2_matrix(c2, B2):
    A = np.zeros((3, 3))
    for m in range(5):
        for i in range(3):
            for j in range(3):
                A[i, j] += c2[m] * B2[m, i, j]
    return A


@njit(cache=True)
def effective_rotation(A, S, Om, eps):
    """ω = Ω + (ε/2) e_jkl ∂_ik E2 ∂_il f2 = Ω + ε e_jkl (S A)_kl (∂∂E2 = S, ∂∂f2 = 2A)."""
    M = S @ A
    om = np.empty(3)
    om[0] = Om[0] + eps * (M[1, 2] - M[2, 1])
    om[1] = Om[1] + eps * (M[2, 0] - M[0, 2])
    om[2] = Om[2] + eps * (M[0, 1] - M[1, 0])
    return om


@njit(cache=True)
def _cross_dot(g, x, om):
    # (g × x)·ω
    return ((g[1] * x[2] - g[2] * x[1]) * om[0] + (g[2] * x[0] - g[0] * x[2]) * om[1]
            + (g[0] * x[1] - g[1] * x[0]) * om[2])


@njit(cache=True)
def project_terms(c2, c4, S, om, pts, w, Y2, Y4, dY4, B2, out2, out4):
    """P_2 and P_4 coefficients of every polynomial term (order in the module docstring)."""
    A = f2_matrix(c2, B2)
    out2[:, :] = 0.0
    out4[:, :] = 0.0
    vals = np.empty(N_TERMS)
    g2 = np.empty(3)
    gE = np.empty(3)
    g4 = np.empty(3)
    for n in range(pts.shape[0]):
        x = pts[n]
        for i in range(3):
            g2[i] = 2.0 * (A[i, 0] * x[0] + A[i, 1] * x[1] + A[i, 2] * x[2])
            gE[i] = S[i, 0] * x[0] + S[i, 1] * x[1] + S[i, 2] * x[2]
            g4[i] = 0.0
        f2 = 0.5 * (g2[0] * x[0] + g2[1] * x[1] + g2[2] * x[2])
        E2 = 0.5 * (gE[0] * x[0] + gE[1] * x[1] + gE[2] * x[2])
        f4 = 0.0
        for m in range(9):
            f4 += c4[m] * Y4[n, m]
            for i in range(3):
                g4[i] += c4[m] * dY4[n, m, i]
        g2gE = g2[0] * gE[0] + g2[1] * gE[1] + g2[2] * gE[2]
        t7 = 0.0
        t8 = 0.0
        for i in range(3):
            for j in range(3):
                t7 += g2[i] * 2.0 * A[i, j] * gE[j]
                t8 += g2[i] * S[i, j] * g2[j]
        vals[0] = f2
        vals[1] = f2 * f2
        vals[2] = f2 * f2 * f2
        vals[3] = f2 * f4
        vals[4] = E2
        vals[5] = E2 * f2
        vals[6] = f2 * g2gE
        vals[7] = t7
        vals[8] = t8
        vals[9] = E2 * f4
        vals[10] = f4
        vals[11] = f2 * f2 * E2
        vals[12] = _cross_dot(g2, x, om)
        vals[13] = _cross_dot(g4, x, om)
        for t in range(N_TERMS):
            wv = w[n] * vals[t]
            for m in range(5):
                out2[t, m] += wv * Y2[n, m]
            for m in range(9):
                out4[t, m] += wv * Y4[n, m]


@njit(cache=True)
def rhs(c, eps, eps_omega, eps_norm, area4, S, Om, base, zpart, plain, omega_in_f4, pts, w, Y2,
        Y4, dY4, B2, out):
    """Time derivative of the 14-vector state; returns Z0 (the mean tension fixed by the
    excess-area constraint).

    ``base[i]`` / ``zpart[i]``: the affine coefficients a1..a4, c1..c4 at Z0 = 0 and their Z0
    slopes; ``plain``: b1..b6, d1, d2, d3, d5. ``omega_in_f4``: use ω (else Ω) in Df4/Dt.
    ``eps_omega`` multiplies the shape correction of ω and ``eps_norm`` the cubic term of the
    excess-area normalisation (both = eps in the paper's model; 0 for the leading order).
    ``area4`` multiplies the f4 part of the excess area at the next order,
    ``9∫f4² − 2∫f2² f4``, in the constraint (0 in the paper's model; ε² with ``area_f4``).
    Equations: ε Df2/Dt = P2[F2], ε² Df4/Dt = P4[F4].
    """
    c2 = c[:5]
    c4 = c[5:]
    A = f2_matrix(c2, B2)
    om = effective_rotation(A, S, Om, eps_omega)
    om4 = om if omega_in_f4 else Om
    a1, a2, a3, a4 = base[0], base[1], base[2], base[3]
    k1, k2, k3, k4 = base[4], base[5], base[6], base[7]
    a1z, a2z, a3z, a4z = zpart[0], zpart[1], zpart[2], zpart[3]
    k1z, k2z, k3z, k4z = zpart[4], zpart[5], zpart[6], zpart[7]
    b1, b2, b3, b4, b5, b6 = plain[0], plain[1], plain[2], plain[3], plain[4], plain[5]
    d1, d2, d3, d5 = plain[6], plain[7], plain[8], plain[9]
    e2 = eps * eps
    p20 = np.zeros(5)
    p2z = np.zeros(5)
    q2 = np.zeros(5)  # P2[f2²], for the constraint
    s2 = np.zeros(5)  # P2[f2 f4] and P4[f2²]: the f4 part of the constraint (area4)
    q4 = np.zeros(9)
    r2 = np.zeros(5)
    p40 = np.zeros(9)
    p4z = np.zeros(9)
    r4 = np.zeros(9)
    g2 = np.empty(3)
    gE = np.empty(3)
    g4 = np.empty(3)
    for n in range(pts.shape[0]):
        x = pts[n]
        for i in range(3):
            g2[i] = 2.0 * (A[i, 0] * x[0] + A[i, 1] * x[1] + A[i, 2] * x[2])
            gE[i] = S[i, 0] * x[0] + S[i, 1] * x[1] + S[i, 2] * x[2]
            g4[i] = 0.0
        f2 = 0.5 * (g2[0] * x[0] + g2[1] * x[1] + g2[2] * x[2])
        E2 = 0.5 * (gE[0] * x[0] + gE[1] * x[1] + gE[2] * x[2])
        f4 = 0.0
        for m in range(9):
            f4 += c4[m] * Y4[n, m]
            for i in range(3):
                g4[i] += c4[m] * dY4[n, m, i]
        g2gE = g2[0] * gE[0] + g2[1] * gE[1] + g2[2] * gE[2]
        t7 = 0.0
        t8 = 0.0
        for i in range(3):
            for j in range(3):
                t7 += g2[i] * 2.0 * A[i, j] * gE[j]
                t8 += g2[i] * S[i, j] * g2[j]
        f22 = f2 * f2
        f23 = f22 * f2
        f24 = f2 * f4
        F2_0 = (a1 * f2 + eps * a2 * f22 + e2 * (a3 * f23 + a4 * f24) + b1 * E2
                + eps * b2 * E2 * f2
                + e2 * (b3 * f2 * g2gE + b4 * t7 + b5 * t8 + b6 * E2 * f4))
        F2_z = a1z * f2 + eps * a2z * f22 + e2 * (a3z * f23 + a4z * f24)
        F4_0 = (eps * (k1 * f4 + k2 * f22) + e2 * (k3 * f23 + k4 * f24) + eps * d1 * E2 * f2
                + e2 * (d2 * f4 * E2 + d3 * f22 * E2 + d5 * f2 * g2gE))
        F4_z = eps * (k1z * f4 + k2z * f22) + e2 * (k3z * f23 + k4z * f24)
        rot2 = _cross_dot(g2, x, om)
        rot4 = _cross_dot(g4, x, om4)
        wn = w[n]
        for m in range(5):
            y = wn * Y2[n, m]
            p20[m] += F2_0 * y
            p2z[m] += F2_z * y
            q2[m] += f22 * y
            s2[m] += f24 * y
            r2[m] += rot2 * y
        for m in range(9):
            y = wn * Y4[n, m]
            p40[m] += F4_0 * y
            p4z[m] += F4_z * y
            q4[m] += f22 * y
            r4[m] += rot4 * y
    # d/dt [2∫f2² − (2ε/3)∫f2³] = Σ_m (4 c2_m − 2ε P2[f2²]_m) ∂t c2_m = 0 fixes Z0
    num = 0.0
    den = 0.0
    for m in range(5):
        gm = 4.0 * c2[m] - 2.0 * eps_norm * q2[m] - 4.0 * area4 * s2[m]
        num += gm * (p20[m] / eps - r2[m])
        den += gm * p2z[m] / eps
    if area4 != 0.0:  # + d/dt of ε²(9∫f4² − 2∫f2² f4)
        for m in range(9):
            gm = area4 * (18.0 * c4[m] - 2.0 * q4[m])
            num += gm * (p40[m] / e2 - r4[m])
            den += gm * p4z[m] / e2
    z0 = -num / den
    for m in range(5):
        out[m] = (p20[m] + z0 * p2z[m]) / eps - r2[m]
    for m in range(9):
        out[5 + m] = (p40[m] + z0 * p4z[m]) / e2 - r4[m]
    return z0
