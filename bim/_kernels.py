"""numba kernels: Stokeslet and stresslet weights on rotated quadrature grids.

All geometry is given in the frame rotated so that the target sits on the z axis at height
``rho_t`` (the target is ``(0, 0, rho_t)``). With ``r = R_target − R_source``:

* single layer ``G_ij(r) = (δ_ij/r + r_i r_j/r³)/(8π)``,
* double layer ``K_ijk(r) N_k = (3/4π) r_i r_j (r·N)/r⁵``.

``r`` is computed as ``sqrt(r·r)`` without conjugation so that complex geometry (complex ε)
gives the analytic continuation of the real operators.
"""

import numpy as np
from numba import njit, types
from numba.extending import overload


def _sqrt(z):
    """Principal square root; in the kernels a branch-light complex version (below)."""
    return np.sqrt(z)


def _rsqrt(z):
    """``1 / sqrt(z)``, principal branch; in the kernels a branch-light complex version."""
    return 1.0 / np.sqrt(z)


@njit(inline="always")
def _half_angle(a, b):
    """``(|z|, t)`` for z = a + ib with ``t = sqrt((|z| + |a|)/2)``: the magnitude of the
    larger part of sqrt z (its real part for a >= 0, its imaginary part otherwise), the
    step :func:`_sqrt_numba` and :func:`_rsqrt_numba` share."""
    m = np.sqrt(a * a + b * b)
    return m, np.sqrt(0.5 * (m + abs(a)))


@overload(_sqrt, inline="always")
def _sqrt_numba(z):
    """Complex z = a + ib: ``t = sqrt((|z| + a)/2)``, ``sqrt z = t + i b/(2t)`` for a >= 0
    (else the mirrored formula), the standard stable form (a few ulps; numba's own complex
    sqrt handles the special values and cost a fifth of the complex kernel's time)."""
    if isinstance(z, types.Complex):
        def impl(z):
            a, b = z.real, z.imag
            t = _half_angle(a, b)[1]
            if a >= 0.0:
                if t == 0.0:
                    return complex(0.0, b)
                return complex(t, 0.5 * b / t)
            return complex(0.5 * abs(b) / t, np.copysign(t, b))
        return impl
    return lambda z: np.sqrt(z)


@overload(_rsqrt, inline="always")
def _rsqrt_numba(z):
    """Complex z: ``1/sqrt z = conj(sqrt z) / |z|`` with sqrt z as in :func:`_sqrt_numba`
    (z = 0 never occurs: the source and target points differ)."""
    if isinstance(z, types.Complex):
        def impl(z):
            a, b = z.real, z.imag
            m, t = _half_angle(a, b)
            if a >= 0.0:
                return complex(t / m, -0.5 * b / (t * m))
            return complex(0.5 * abs(b) / (t * m), -np.copysign(t, b) / m)
        return impl
    return lambda z: 1.0 / np.sqrt(z)


@njit(cache=True, inline="always")
def _source_weights(q, rho_t, rho, g_t, g_p, W, Q, frame, nphi_q, want_double, out, KS):
    """Weights of source point q for every target (the body of :func:`layer_weights_t_serial`)."""
    nb = rho.shape[1]
    c1 = 1.0 / (8.0 * np.pi)
    c2 = 3.0 / (4.0 * np.pi)
    ilat = q // nphi_q
    ilon = q - ilat * nphi_q
    y0, y1, y2 = frame[q, 0, 0], frame[q, 0, 1], frame[q, 0, 2]
    t0, t1, t2 = frame[q, 1, 0], frame[q, 1, 1], frame[q, 1, 2]
    p0, p1, p2 = frame[q, 2, 0], frame[q, 2, 1], frame[q, 2, 2]
    for b in range(nb):
        u = rho[q, b]
        gt = g_t[q, b]
        gp = g_p[q, b]
        r0 = -u * y0
        r1 = -u * y1
        r2 = rho_t[b] - u * y2
        ir = _rsqrt(r0 * r0 + r1 * r1 + r2 * r2)
        ir3 = ir * ir * ir
        o0 = Q[b, 0, 0] * r0 + Q[b, 0, 1] * r1 + Q[b, 0, 2] * r2
        o1 = Q[b, 1, 0] * r0 + Q[b, 1, 1] * r1 + Q[b, 1, 2] * r2
        o2 = Q[b, 2, 0] * r0 + Q[b, 2, 1] * r1 + Q[b, 2, 2] * r2
        g = c1 * W[q] * u * _sqrt(u * u + gt * gt + gp * gp)
        out[ilon, ilat, b] = g * (ir + o0 * o0 * ir3)
        out[ilon, ilat, nb + b] = g * (ir + o1 * o1 * ir3)
        out[ilon, ilat, 2 * nb + b] = g * (ir + o2 * o2 * ir3)
        out[ilon, ilat, 3 * nb + b] = g * o0 * o1 * ir3
        out[ilon, ilat, 4 * nb + b] = g * o0 * o2 * ir3
        out[ilon, ilat, 5 * nb + b] = g * o1 * o2 * ir3
        if want_double:
            n0 = u * (u * y0 - gt * t0 - gp * p0)
            n1 = u * (u * y1 - gt * t1 - gp * p1)
            n2 = u * (u * y2 - gt * t2 - gp * p2)
            rn = r0 * n0 + r1 * n1 + r2 * n2
            k = c2 * W[q] * rn * ir3 * ir * ir
            base = 6 * nb + b
            out[ilon, ilat, base] = k * o0 * o0
            out[ilon, ilat, base + nb] = k * o1 * o1
            out[ilon, ilat, base + 2 * nb] = k * o2 * o2
            out[ilon, ilat, base + 3 * nb] = k * o0 * o1
            out[ilon, ilat, base + 4 * nb] = k * o0 * o2
            out[ilon, ilat, base + 5 * nb] = k * o1 * o2
            KS[q, 0, b] = k * r0 * r0
            KS[q, 1, b] = k * r1 * r1
            KS[q, 2, b] = k * r2 * r2
            KS[q, 3, b] = k * r0 * r1
            KS[q, 4, b] = k * r0 * r2
            KS[q, 5, b] = k * r1 * r2


@njit(cache=True, nogil=True)
def layer_weights_t_serial(rho_t, rho, g_t, g_p, W, Q, frame, nphi_q, want_double, out, KS,
                           fold=False):
    """Kernel weights laid out for the adjoint transforms (longitude-major, targets last).

    Runs on one thread without the GIL: the assembly calls it once per target latitude from
    each of its worker threads (:func:`bim.workers.assembly_threads`).

    Parameters
    ----------
    rho_t : (nb,) target heights (target b sits at (0, 0, rho_t[b]) in its rotated frame).
    rho, g_t, g_p : (nq, nb) ``ρ = 1 + f`` and the components of ``∇_S f`` along ê_θ, ê_φ
        at the rotated grid's points (rotated frames); source index ``q = ilat*nphi_q +
        ilon``. Geometry: ``R = ρ ŷ``, ``N J = ρ(ρ ŷ − ∇_S ρ)``, ``J = ρ sqrt(ρ² + |∇_S ρ|²)``.
    W : (nq,) singular weights.
    Q : (nb, 3, 3) rotation of each target's frame to the original frame.
    frame : (nq, 3, 3) rows ŷ, ê_θ, ê_φ of the rotated grid's points (rotated frame).
    nphi_q : number of longitudes of the rotated grid; want_double : bool.
    out : (nphi_q, nlat_q, 6nb [+ 6nb]) output. Columns ``c*nb + b``: single-layer weights
        ``G_ic(Q r̂) J W`` in the ORIGINAL frame, components c = (xx, yy, zz, xy, xz, yz).
        Columns ``6nb + c*nb + b`` (double layer): ``(K N)_c J W = k (Q r̂)_a (Q r̂)_b``, the
        symmetric double-layer kernel on the Cartesian components of v in the original
        frame, same six components.
    KS : (nq, 6, nb) output: per-source terms ``k r̂_a r̂_c`` (rotated frame) whose sum over
        q is ``Σ K̂ N J W`` (the caller sums: no shared accumulation).
    fold : bool, return ``out`` folded over half a turn (even nphi_q): rows ``i <
        nphi_q/2`` hold ``w_i + w_{i + nphi_q/2}``, the others ``w_i − w_i'`` (i' = i −
        nphi_q/2), the form :func:`bim.quadrature.proj_wigner_t` takes (its DFT then costs
        half the products: ``cos m(φ + π) = (−1)^m cos mφ``). Each rotated latitude is
        folded as soon as it is written, while it is in cache.
    """
    half = nphi_q // 2
    for q in range(rho.shape[0]):
        _source_weights(q, rho_t, rho, g_t, g_p, W, Q, frame, nphi_q, want_double, out, KS)
        if fold and (q + 1) % nphi_q == 0:  # a rotated latitude done: fold it (in cache)
            ilat = q // nphi_q
            for i in range(half):
                for c in range(out.shape[2]):
                    a = out[i, ilat, c]
                    b = out[i + half, ilat, c]
                    out[i, ilat, c] = a + b
                    out[i + half, ilat, c] = a - b


@njit(cache=True, nogil=True)
def store_rotated(h, col0, k0, j0, c, s, partner, lo, hi, w):
    """Store adjoint-transformed functionals, rotated to act on the unrotated input.

    ``h`` (ncols, m, nk, w·K): functionals of the targets (latitude j0 + j, longitude
    k0 + k) on coefficients rotated by ``Rz(φ_k)``; columns ``col0 .. col0 + 5`` are the
    six components stored here. The functional on the unrotated coefficients a is
    ``F'[n] = F[n] c[k, n] + F[partner(n)] s[k, partner(n)]`` (``a_k[n] = c[k, n] a[n] +
    s[k, n] a[partner(n)]``, partner an involution within each (l, |m|) pair). The leading
    ``nlo = lo.shape[3] / w`` coefficient columns go to ``lo`` (nphi, nst, 6, w·nlo), the
    others to ``hi`` (mixed storage; a dummy of last dimension 0 otherwise). ``w = 2``:
    complex data as real views (real and imaginary parts interleaved), ``w = 1``: real.
    """
    m, nk = h.shape[1], h.shape[2]
    K = h.shape[3] // w
    nlo = lo.shape[3] // w
    tmp = np.empty(h.shape[3])  # the partner terms, gathered first: contiguous passes
    for comp in range(6):
        for j in range(m):
            for k in range(nk):
                kk = k0 + k
                row = h[col0 + comp, j, k]
                cr = c[kk]
                sr = s[kk]
                dst = lo[kk, j0 + j, comp]
                if w == 1:
                    for n in range(K):
                        q = partner[n]
                        tmp[n] = row[q] * sr[q]
                    for n in range(nlo):
                        dst[n] = row[n] * cr[n] + tmp[n]
                    if K > nlo:
                        dst2 = hi[kk, j0 + j, comp]
                        for n in range(nlo, K):
                            dst2[n - nlo] = row[n] * cr[n] + tmp[n]
                else:
                    for n in range(K):
                        q = partner[n]
                        tmp[2 * n] = row[2 * q] * sr[q]
                        tmp[2 * n + 1] = row[2 * q + 1] * sr[q]
                    for n in range(nlo):
                        dst[2 * n] = row[2 * n] * cr[n] + tmp[2 * n]
                        dst[2 * n + 1] = row[2 * n + 1] * cr[n] + tmp[2 * n + 1]
                    if K > nlo:
                        dst2 = hi[kk, j0 + j, comp]
                        for n in range(nlo, K):
                            i = 2 * (n - nlo)
                            dst2[i] = row[2 * n] * cr[n] + tmp[2 * n]
                            dst2[i + 1] = row[2 * n + 1] * cr[n] + tmp[2 * n + 1]


@njit(cache=True, nogil=True, fastmath=True)
def sym6_sum(f, x):
    """``(Σ_c F_0c x_c, Σ_c F_1c x_c, Σ_c F_2c x_c)`` of one target: f (6, K) its six
    symmetric components (xx, yy, zz, xy, xz, yz) on K coefficients, x (3, K) the Cartesian
    components' coefficients; nine sums in one pass (fastmath: any summation order)."""
    K = f.shape[1]
    a00 = a10 = a20 = a30 = a31 = a40 = a42 = a51 = a52 = 0.0 * f[0, 0] * x[0, 0]
    for n in range(K):
        x0 = x[0, n]
        x1 = x[1, n]
        x2 = x[2, n]
        f3 = f[3, n]
        f4 = f[4, n]
        f5 = f[5, n]
        a00 += f[0, n] * x0
        a10 += f[1, n] * x1
        a20 += f[2, n] * x2
        a30 += f3 * x0
        a31 += f3 * x1
        a40 += f4 * x0
        a42 += f4 * x2
        a51 += f5 * x1
        a52 += f5 * x2
    return a00 + a31 + a42, a30 + a10 + a52, a40 + a51 + a20


@njit(cache=True, nogil=True, fastmath=True)
def sym6_apply(F, X, t0, t1, out, accumulate):
    """Grid values of the stored symmetric layer functionals applied to Cartesian
    coefficients, for the targets ``t0 <= t < t1``.

    ``F`` (T, 6, K): per target the six components (xx, yy, zz, xy, xz, yz) of the
    symmetric kernel functional on K coefficients; ``X`` (R, 3, B, K): R input sets of B
    columns of the Cartesian components' coefficients. ``out`` (T, R, 3, B):
    ``out[t, r, i, b] = Σ_c Σ_n F[t, (ic), n] X[r, c, b, n]`` (added to ``out`` with
    ``accumulate``). One pass over F (the memory traffic of a product; the R·B passes of
    one target read it from the cache); the summation order is free (fastmath), so the
    results agree with a BLAS product to rounding.
    """
    R, B = X.shape[0], X.shape[2]
    Xc = np.ascontiguousarray(X.transpose(0, 2, 1, 3))  # (R, B, 3, K): C-contiguous rows
    for t in range(t0, t1):
        for r in range(R):
            for b in range(B):
                v0, v1, v2 = sym6_sum(F[t], Xc[r, b])
                if accumulate:
                    out[t, r, 0, b] += v0
                    out[t, r, 1, b] += v1
                    out[t, r, 2, b] += v2
                else:
                    out[t, r, 0, b] = v0
                    out[t, r, 1, b] = v1
                    out[t, r, 2, b] = v2
