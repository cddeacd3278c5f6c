"""Right-preconditioned full GMRES for the solver's matrix-free linear systems."""

import numpy as np
import scipy.linalg

__all__ = ["gmres"]


def gmres(apply_A, apply_M, b, tol, maxiter):
    """Right-preconditioned full GMRES; returns (x, relative residuals per iteration,
    ``A x``). ``A x`` is ``Σ y_k A M V_k`` from the products of the iterations (A and M
    are linear), so the true residual of x costs no further product. The small
    least-squares problem is kept in QR form by Givens rotations (its residual is the
    last rotated right-hand side), y from one triangular solve at the end."""
    beta = np.linalg.norm(b)
    if beta == 0.0:
        return np.zeros_like(b), [0.0], np.zeros_like(b)
    cplx = np.iscomplexobj(b)
    dtype = np.result_type(b, complex) if cplx else float
    V = np.zeros((maxiter + 1, b.size), dtype=dtype)
    W = np.zeros((maxiter, b.size), dtype=dtype)  # A M V_k
    R = np.zeros((maxiter + 1, maxiter), dtype=dtype)  # H, rotated to upper triangular
    cs = np.zeros(maxiter)
    sn = np.zeros(maxiter, dtype=dtype)
    g = np.zeros(maxiter + 1, dtype=dtype)
    g[0] = beta
    V[0] = b / beta
    hist = []
    k = 0
    for k in range(maxiter):
        w = apply_A(apply_M(V[k]))
        W[k] = w
        h = np.zeros(k + 2, dtype=dtype)
        Vk = V[: k + 1].conj() if cplx else V[: k + 1]
        for _ in range(2):  # Gram–Schmidt twice: orthogonality to machine precision
            hk = Vk @ w
            w = w - hk @ V[: k + 1]
            h[: k + 1] += hk
        h[k + 1] = np.linalg.norm(w)
        if h[k + 1] != 0:
            V[k + 1] = w / h[k + 1]
        for i in range(k):  # the earlier rotations
            a, c = h[i], h[i + 1]
            h[i] = cs[i] * a + sn[i] * c
            h[i + 1] = -np.conj(sn[i]) * a + cs[i] * c
        a, c = h[k], h[k + 1]
        r = np.hypot(abs(a), abs(c))
        if r == 0.0:
            cs[k], sn[k] = 1.0, 0.0
        elif a == 0:
            cs[k], sn[k], h[k] = 0.0, 1.0, c
        else:
            cs[k] = abs(a) / r
            sn[k] = (a / abs(a)) * np.conj(c) / r
            h[k] = (a / abs(a)) * r
        h[k + 1] = 0.0
        g[k + 1] = -np.conj(sn[k]) * g[k]
        g[k] = cs[k] * g[k]
        R[: k + 2, k] = h
        hist.append(float(abs(g[k + 1]) / beta))
        if hist[-1] < tol or r == 0.0 or h[k] == 0:
            break
    n = k + 1
    y = scipy.linalg.solve_triangular(R[:n, :n], g[:n], check_finite=False)
    x = apply_M(y @ V[:n])
    return x, hist, y @ W[:n]
