"""Fused one-column transforms of the free-tension GMRES product (numba kernels).

The matrix-free product of :func:`bim.saddle._full_ops` applies, per Krylov vector, a chain
of small spherical-harmonic transforms on the geometry grid and on the target grid around
the two layer products. For one column each numpy step costs more in its call than in its
arithmetic; these kernels run each stage of the chain as one call (the φ step as one BLAS
product, ``np.dot``, the rest as loops). Real and complex data alike: the tables are real,
and complex columns go through the φ step as their real view (:func:`_rdot`).

Conventions (those of :mod:`bim.sh` and :mod:`bim.quadrature`, nothing new):

* coefficients of degree ``q − 1`` in the order ``k = l² + l + m``; cos parts m ≥ 0, sin
  parts m < 0;
* Legendre tables ``T[m, i, l]`` (synthesis: ``grid.P``, ``grid.dP``, ``grid.Ps``) and their
  transposes ``TT[m, l, i]`` (``grid.PT``, ...), zero for l < m;
* φ tables of :func:`bim.quadrature._dft`: ``E`` (2q, nphi), rows ``s_m cos mφ_k`` then
  ``s_m sin mφ_k`` (``s_0 = 1``, ``s_m = √2``), and ``Et = Eᵀ``;
* grid columns are laid out longitude-major, ``g[k, c·nlat + i]`` (longitude k, column c,
  latitude i); node ``n = i·nphi + k`` of the flattened grid arrays;
* ``mode`` 0 of a table is the plain transform, mode 1 its (1/sinθ)∂φ: in synthesis the
  cos amplitude of order m is ``m·(Ps a_sin)`` and the sin amplitude ``−m·(Ps a_cos)``;
  the analyses apply the adjoint.

The numbers equal the numpy transforms to rounding (another summation order);
tests/test_bim_transforms.py compares each kernel with its numpy counterpart.
"""

import numpy as np
from numba import njit, types
from numba.extending import overload

from ._kernels import sym6_sum


def _rdot(E, X):
    """``E @ X`` for a real table E and a real or complex (C-contiguous) X."""
    return E @ X


@overload(_rdot, inline="always")
def _rdot_numba(E, X):
    if isinstance(X.dtype, types.Complex):  # real-linear: on the real view of X
        def impl(E, X):
            return np.dot(E, X.view(np.float64)).view(np.complex128)
        return impl
    return lambda E, X: np.dot(E, X)


@njit(cache=True, nogil=True)
def _pad(a, q):
    """Cos and sin coefficients in the padded layout (m, c, l) from columns a (q², nc)."""
    nc = a.shape[1]
    cp = np.zeros((q, nc, q), dtype=a.dtype)
    sp = np.zeros((q, nc, q), dtype=a.dtype)
    for l in range(q):
        base = l * l + l
        for c in range(nc):
            cp[0, c, l] = a[base, c]
        for m in range(1, l + 1):
            for c in range(nc):
                cp[m, c, l] = a[base + m, c]
                sp[m, c, l] = a[base - m, c]
    return cp, sp


@njit(cache=True, nogil=True)
def _legendre_synth(tab, mode, cp, sp, four, col0):
    """Fourier amplitudes of table ``tab`` (q, nlat, q) applied to padded columns cp, sp:
    ``four[m, col0 + c·nlat + i]`` (cos) and ``four[q + m, ...]`` (sin)."""
    q, nlat = tab.shape[0], tab.shape[1]
    nc = cp.shape[1]
    for m in range(q):
        for c in range(nc):
            crow = cp[m, c]
            srow = sp[m, c]
            for i in range(nlat):
                row = tab[m, i]
                sc = 0.0 * crow[0]
                ss = 0.0 * crow[0]
                for l in range(m, q):
                    sc += row[l] * crow[l]
                    ss += row[l] * srow[l]
                j = col0 + c * nlat + i
                if mode == 0:
                    four[m, j] = sc
                    four[q + m, j] = ss
                else:
                    four[m, j] = m * ss
                    four[q + m, j] = -m * sc


@njit(cache=True, nogil=True)
def _legendre_analysis(tabT, F, col0, nc, out, mode, sign):
    """Adjoint of :func:`_legendre_synth` for one table ``tabT`` (q, q, nlat): the
    coefficients (q², nc) of the Fourier sums ``F[m / q + m, col0 + c·nlat + i]``, times
    ``sign``, added to ``out``."""
    q, nlat = tabT.shape[0], tabT.shape[2]
    for m in range(q):
        for c in range(nc):
            j0 = col0 + c * nlat
            fc = F[m, j0:j0 + nlat]
            fs = F[q + m, j0:j0 + nlat]
            for l in range(m, q):
                row = tabT[m, l]
                sc = 0.0 * fc[0]
                ss = 0.0 * fc[0]
                for i in range(nlat):
                    sc += row[i] * fc[i]
                    ss += row[i] * fs[i]
                k = l * l + l
                if mode == 0:
                    out[k + m, c] += sign * sc
                    if m > 0:
                        out[k - m, c] += sign * ss
                else:
                    out[k + m, c] -= sign * m * ss
                    if m > 0:
                        out[k - m, c] += sign * m * sc


@njit(cache=True, nogil=True)
def _analysis3(X, tabT_d, E_d):
    """Coefficients (3, qd²) of three weighted grid columns ``X[k, c·nlat + i]``."""
    qd = tabT_d.shape[0]
    F = _rdot(E_d, X)  # (2qd, 3·nlat)
    out = np.zeros((qd * qd, 3), dtype=X.dtype)
    _legendre_analysis(tabT_d, F, 0, 3, out, 0, 1.0)
    return out.T.copy()


@njit(cache=True, nogil=True)
def cart_analysis(Fn, w, tabT_d, E_d, nphi):
    """Coefficients (3, qd²) of the Cartesian components of the field ``Fn`` (n, 3) on the
    geometry nodes (:func:`bim.fields.cart_analysis`: weights w, ``tabT_d`` (qd, qd,
    nlat) the transposed P table of degree qd − 1, ``E_d`` its φ table)."""
    nlat = tabT_d.shape[2]
    X = np.empty((nphi, 3 * nlat), dtype=Fn.dtype)
    for i in range(nlat):
        for k in range(nphi):
            n = i * nphi + k
            for c in range(3):
                X[k, c * nlat + i] = Fn[n, c] * w[n]
    return _analysis3(X, tabT_d, E_d)


@njit(cache=True, nogil=True)
def tension_density(z, tabs, Et, H, N, u, e_t, e_p, w, tabT_d, E_d):
    """Cartesian coefficients (3, qd²) of the tension force of z, weighted for the analysis.

    ``z`` (q²,) tension coefficients (z[0] the scaled mean: ``Z̄ = z[0] Y00``); ``tabs``
    (3, q, nlat, q) the P, dP, Ps tables of degree q − 1 on the geometry nodes, ``Et``
    their φ table; H, N, u, e_t, e_p, w the mean curvature, normal, 1 + f, ê_θ, ê_φ and
    quadrature weights on the geometry nodes (flattened); ``tabT_d`` (qd, qd, nlat) the
    transposed P table of the density degree qd − 1 and ``E_d`` its φ table. The force is
    :func:`bim.constraint._tforce`'s ``2ZH N + 2Z̄(H + 1)N + (I − NNᵀ)∇_S Z / u`` and the
    result :func:`bim.fields.cart_analysis` of it.
    """
    q, nlat = tabs.shape[1], tabs.shape[2]
    nphi = Et.shape[0]
    a = z.reshape(q * q, 1).copy()
    zbar = a[0, 0] / np.sqrt(4.0 * np.pi)
    a[0, 0] = 0.0
    cp, sp = _pad(a, q)
    four = np.empty((2 * q, 3 * nlat), dtype=a.dtype)
    for t in range(3):
        _legendre_synth(tabs[t], 1 if t == 2 else 0, cp, sp, four, t * nlat)
    g = _rdot(Et, four)  # (nphi, 3·nlat): value, ∂θ, (1/sinθ)∂φ
    X = np.empty((nphi, 3 * nlat), dtype=N.dtype)
    for i in range(nlat):
        for k in range(nphi):
            n = i * nphi + k
            Z = g[k, i]
            gt = g[k, nlat + i]
            gp = g[k, 2 * nlat + i]
            g0 = e_t[n, 0] * gt + e_p[n, 0] * gp
            g1 = e_t[n, 1] * gt + e_p[n, 1] * gp
            g2 = e_t[n, 2] * gt + e_p[n, 2] * gp
            ns = N[n, 0] * g0 + N[n, 1] * g1 + N[n, 2] * g2
            normal = 2.0 * Z * H[n] + 2.0 * zbar * (H[n] + 1.0)
            wu = w[n] / u[n]
            X[k, i] = (normal * N[n, 0]) * w[n] + (g0 - N[n, 0] * ns) * wu
            X[k, nlat + i] = (normal * N[n, 1]) * w[n] + (g1 - N[n, 1] * ns) * wu
            X[k, 2 * nlat + i] = (normal * N[n, 2]) * w[n] + (g2 - N[n, 2] * ns) * wu
    return _analysis3(X, tabT_d, E_d)


@njit(cache=True, nogil=True)
def constraint(cart, tabs, Et, a_t, a_p, w, tabT, E):
    """The Galerkin inextensibility rows (q²,) of the velocity with Cartesian coefficients
    ``cart`` (3·qd²,) (:func:`bim.constraint._constraint`): the ∂θ and (1/sinθ)∂φ of the three
    components from ``tabs`` (2, qd, nlat, qd) = (dP, Ps) of degree qd − 1 on the geometry
    nodes (φ table ``Et``), dotted with the weights ``a_t``, ``a_p`` (n, 3) and analysed
    with ``tabT`` (q, q, nlat) (the transposed P table of degree q − 1, φ table ``E``) and
    the quadrature weights w."""
    qd, nlat = tabs.shape[1], tabs.shape[2]
    nphi = Et.shape[0]
    q = tabT.shape[0]
    a = cart.reshape(3, qd * qd).T.copy()
    cp, sp = _pad(a, qd)
    four = np.empty((2 * qd, 6 * nlat), dtype=a.dtype)
    _legendre_synth(tabs[0], 0, cp, sp, four, 0)
    _legendre_synth(tabs[1], 1, cp, sp, four, 3 * nlat)
    g = _rdot(Et, four)  # (nphi, 6·nlat): ∂θ of the 3 components, then (1/sinθ)∂φ
    X = np.empty((nphi, nlat), dtype=a_t.dtype)
    for i in range(nlat):
        for k in range(nphi):
            n = i * nphi + k
            s = 0.0 * a_t[n, 0]
            for c in range(3):
                s += a_t[n, c] * g[k, c * nlat + i] + a_p[n, c] * g[k, (3 + c) * nlat + i]
            X[k, i] = s * w[n]
    F = _rdot(E, X)
    out = np.zeros((q * q, 1), dtype=X.dtype)
    _legendre_analysis(tabT, F, 0, 1, out, 0, 1.0)
    return out[:, 0].copy()


@njit(cache=True, nogil=True, fastmath=True)
def sym6_grid(F, x, par, nlat, nphi, sym, scale, out, accumulate, t0, t1):
    """Grid values ``out`` (nlat, nphi, 3) (``+=`` with ``accumulate``) of the stored
    symmetric layer functionals F (nphi·nst, 6, K) (target t = k·nst + j, components xx,
    yy, zz, xy, xz, yz) applied to ``scale`` times the Cartesian coefficients x (3·K,),
    for the stored targets ``t0 <= t < t1`` (each output node is written by one target
    only, so disjoint ranges may run in parallel threads).
    ``sym``: only the northern nst latitudes are stored, the inverted target
    (nlat − 1 − j, k + nphi/2) of j < nlat // 2 sees the input signed by ``par`` (K,)
    (:func:`bim.operators._lon_signs`). The nine sums of :func:`bim._kernels.sym6_sum`
    per input; an inverted target's second pass reads F[t] from the cache, so F is read
    from memory once."""
    T, K = F.shape[0], F.shape[2]
    nst = T // nphi
    half = nlat // 2
    xs = np.empty((3, K), dtype=x.dtype)
    xp = np.empty((3, K), dtype=x.dtype)
    for c in range(3):
        for n in range(K):
            xs[c, n] = scale * x[c * K + n]
            xp[c, n] = xs[c, n] * par[n]
    for t in range(t0, t1):
        k = t // nst
        j = t - k * nst
        v0, v1, v2 = sym6_sum(F[t], xs)
        _put(out, j, k, v0, v1, v2, accumulate)
        if sym and j < half:  # the second pass reads F[t] from the cache
            v0, v1, v2 = sym6_sum(F[t], xp)
            _put(out, nlat - 1 - j, (k + nphi // 2) % nphi, v0, v1, v2, accumulate)


@njit(cache=True, nogil=True)
def _put(out, j, k, v0, v1, v2, accumulate):
    """``out[j, k] = (v0, v1, v2)`` (``+=`` with ``accumulate``)."""
    if accumulate:
        out[j, k, 0] += v0
        out[j, k, 1] += v1
        out[j, k, 2] += v2
    else:
        out[j, k, 0] = v0
        out[j, k, 1] = v1
        out[j, k, 2] = v2


@njit(cache=True, nogil=True, fastmath=True)
def _sym6_pass_c(f, xr, xi, K):
    """The three values ``Σ_c F_ic x_c`` of one target for complex F given as its real view
    f (6, 2K) (real and imaginary parts interleaved) and x as real and imaginary parts
    (3, K): real arithmetic, 18 scalar sums."""
    a0r = a1r = a2r = a3r = a4r = a5r = a6r = a7r = a8r = 0.0
    a0i = a1i = a2i = a3i = a4i = a5i = a6i = a7i = a8i = 0.0
    for n in range(K):
        f0r, f1r, f2r = f[0, 2 * n], f[1, 2 * n], f[2, 2 * n]
        f3r, f4r, f5r = f[3, 2 * n], f[4, 2 * n], f[5, 2 * n]
        f0i, f1i, f2i = f[0, 2 * n + 1], f[1, 2 * n + 1], f[2, 2 * n + 1]
        f3i, f4i, f5i = f[3, 2 * n + 1], f[4, 2 * n + 1], f[5, 2 * n + 1]
        x0r, x1r, x2r = xr[0, n], xr[1, n], xr[2, n]
        x0i, x1i, x2i = xi[0, n], xi[1, n], xi[2, n]
        a0r += f0r * x0r - f0i * x0i
        a0i += f0r * x0i + f0i * x0r
        a1r += f1r * x1r - f1i * x1i
        a1i += f1r * x1i + f1i * x1r
        a2r += f2r * x2r - f2i * x2i
        a2i += f2r * x2i + f2i * x2r
        a3r += f3r * x0r - f3i * x0i  # xy on x
        a3i += f3r * x0i + f3i * x0r
        a4r += f3r * x1r - f3i * x1i  # xy on y
        a4i += f3r * x1i + f3i * x1r
        a5r += f4r * x0r - f4i * x0i  # xz on x
        a5i += f4r * x0i + f4i * x0r
        a6r += f4r * x2r - f4i * x2i  # xz on z
        a6i += f4r * x2i + f4i * x2r
        a7r += f5r * x1r - f5i * x1i  # yz on y
        a7i += f5r * x1i + f5i * x1r
        a8r += f5r * x2r - f5i * x2i  # yz on z
        a8i += f5r * x2i + f5i * x2r
    return (complex(a0r + a4r + a6r, a0i + a4i + a6i),
            complex(a3r + a1r + a8r, a3i + a1i + a8i),
            complex(a5r + a7r + a2r, a5i + a7i + a2i))


@njit(cache=True, nogil=True, fastmath=True)
def sym6_grid_c(Fv, x, par, nlat, nphi, sym, scale, out, accumulate, t0, t1):
    """:func:`sym6_grid` for complex functionals, given as their real view Fv (nphi·nst, 6,
    2K), and complex x, out: real arithmetic on the interleaved parts (numba's complex
    products did not vectorise: 0.95 -> 0.75 ms at p = 16 in isolation), one pass over a
    target's functionals per input (the inverted target's second pass reads them from the
    cache)."""
    T, K = Fv.shape[0], Fv.shape[2] // 2
    nst = T // nphi
    half = nlat // 2
    xr = np.empty((3, K))
    xi = np.empty((3, K))
    pr = np.empty((3, K))
    pi = np.empty((3, K))
    for c in range(3):
        for n in range(K):
            v = scale * x[c * K + n]
            xr[c, n] = v.real
            xi[c, n] = v.imag
            pr[c, n] = v.real * par[n]
            pi[c, n] = v.imag * par[n]
    for t in range(t0, t1):
        k = t // nst
        j = t - k * nst
        v0, v1, v2 = _sym6_pass_c(Fv[t], xr, xi, K)
        _put(out, j, k, v0, v1, v2, accumulate)
        if sym and j < half:
            v0, v1, v2 = _sym6_pass_c(Fv[t], pr, pi, K)
            _put(out, nlat - 1 - j, (k + nphi // 2) % nphi, v0, v1, v2, accumulate)


@njit(cache=True, nogil=True)
def add_local(cart, scale, tab, Et, local, out):
    """``out += local · v`` on the target grid (nlat, nphi, 3): v the grid values of the
    Cartesian coefficients ``scale · cart`` (3·qd²,), synthesised with ``tab`` (qd, nlat,
    qd) (the degree-(qd − 1) P table on the target nodes, φ table ``Et``), ``local``
    (nlat, nphi, 3, 3) the local part of the double layer."""
    qd, nlat = tab.shape[0], tab.shape[1]
    nphi = Et.shape[0]
    a = cart.reshape(3, qd * qd).T.copy()
    cp, sp = _pad(a, qd)
    four = np.empty((2 * qd, 3 * nlat), dtype=a.dtype)
    _legendre_synth(tab, 0, cp, sp, four, 0)
    g = _rdot(Et, four)
    for i in range(nlat):
        for k in range(nphi):
            v0 = scale * g[k, i]
            v1 = scale * g[k, nlat + i]
            v2 = scale * g[k, 2 * nlat + i]
            for r in range(3):
                L = local[i, k, r]
                out[i, k, r] += L[0] * v0 + L[1] * v1 + L[2] * v2


@njit(cache=True, nogil=True)
def vsh_analysis(vals, points, e_t, e_p, w, tabT, E, inv_sqrtL):
    """VSH coefficients (3, q²) (radial, Ψ, Φ) of the vector field ``vals`` (nlat, nphi, 3)
    on the target grid: :func:`bim.fields.vsh_analysis` (``tabT`` (3, q, q, nlat) = PT,
    dPT, PsT of degree q − 1, ``E`` its φ table; points, ê_θ, ê_φ (nlat, nphi, 3), weights
    (nlat, nphi), ``inv_sqrtL`` (q²,) = 1/√(l(l + 1)), 0 at l = 0)."""
    q, nlat = tabT.shape[1], tabT.shape[3]
    nphi = E.shape[1]
    X = np.empty((nphi, 3 * nlat), dtype=vals.dtype)
    for i in range(nlat):
        for k in range(nphi):
            v0, v1, v2 = vals[i, k, 0], vals[i, k, 1], vals[i, k, 2]
            ww = w[i, k]
            X[k, i] = ww * (points[i, k, 0] * v0 + points[i, k, 1] * v1 + points[i, k, 2] * v2)
            X[k, nlat + i] = ww * (e_t[i, k, 0] * v0 + e_t[i, k, 1] * v1 + e_t[i, k, 2] * v2)
            X[k, 2 * nlat + i] = ww * (e_p[i, k, 0] * v0 + e_p[i, k, 1] * v1
                                       + e_p[i, k, 2] * v2)
    F = _rdot(E, X)  # (2q, 3·nlat): radial, θ and φ components
    r = np.zeros((q * q, 1), dtype=X.dtype)
    psi = np.zeros((q * q, 1), dtype=X.dtype)
    phi = np.zeros((q * q, 1), dtype=X.dtype)
    _legendre_analysis(tabT[0], F, 0, 1, r, 0, 1.0)
    # Ψ = dP·t_θ + (adjoint ∂φ) Ps·t_φ ; Φ = dP·t_φ − (adjoint ∂φ) Ps·t_θ
    _legendre_analysis(tabT[1], F, nlat, 1, psi, 0, 1.0)
    _legendre_analysis(tabT[2], F, 2 * nlat, 1, psi, 1, 1.0)
    _legendre_analysis(tabT[1], F, 2 * nlat, 1, phi, 0, 1.0)
    _legendre_analysis(tabT[2], F, nlat, 1, phi, 1, -1.0)
    out = np.empty((3, q * q), dtype=X.dtype)
    for n in range(q * q):
        out[0, n] = r[n, 0]
        out[1, n] = psi[n, 0] * inv_sqrtL[n]
        out[2, n] = phi[n, 0] * inv_sqrtL[n]
    return out


@njit(cache=True, nogil=True)
def csr_matvec(indptr, indices, data, x):
    """``A x`` for a CSR matrix (indptr, indices, data) and a vector x."""
    nrow = indptr.shape[0] - 1
    out = np.empty(nrow, dtype=x.dtype)
    for r in range(nrow):
        s = 0.0 * x[0]
        for j in range(indptr[r], indptr[r + 1]):
            s += data[j] * x[indices[j]]
        out[r] = s
    return out
