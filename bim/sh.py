"""Spherical-harmonic grid and transforms on the unit sphere (pure numpy).

Basis convention (used everywhere in ``bim``)
---------------------------------------------
Real orthonormal spherical harmonics, ``∫ Y_lm² d²x = 1`` over the unit sphere, **no**
Condon–Shortley phase, with ``x = (sinθ cosφ, sinθ sinφ, cosθ)``:

* ``m = 0``: ``Y_l0 = N_l0 P_l(cosθ)``
* ``m > 0``: ``Y_lm = √2 N_lm P_l^m(cosθ) cos(mφ)``
* ``m < 0``: ``Y_lm = √2 N_l|m| P_l^|m|(cosθ) sin(|m|φ)``

with ``N_lm = sqrt((2l+1)/(4π) (l−m)!/(l+m)!)`` and ``P_l^m(t) = (1−t²)^(m/2) d^m P_l/dt^m``
(positive for ``0 < θ < π`` when ``l = m``). A coefficient vector holds the degrees
``0..p`` in the order ``k = l*l + l + m`` (``ncoef = (p+1)**2``), so the first ``(q+1)**2``
entries are the degree-``≤ q`` part; :func:`resample` pads or truncates.

Grid
----
Gauss–Legendre nodes in ``cosθ`` (``nlat`` of them, θ increasing from near the north pole)
times ``nphi`` uniform longitudes ``φ_j = 2πj/nphi``. Grid values are flattened with the
longitude fastest: ``k = i*nphi + j`` (``i`` latitude, ``j`` longitude).
``weights`` are the product quadrature weights (sum 4π).

Band limit and upsampling
-------------------------
``SHGrid(p)`` (``nlat = p+1``, ``nphi = 2p+2``) integrates exactly every polynomial of degree
``≤ 2p+1`` in ``x``, so ``analysis(synthesis(a)) == a`` for degree-``p`` coefficients.
``SHGrid(p, nlat=q+1, nphi=2q+2)`` with ``q > p`` is a finer grid for the same band limit
``p``: ``synthesis`` evaluates a degree-``p`` field on the fine grid, and ``analysis``
returns the orthogonal projection onto degrees ``≤ p``; it is exact for grid values of any
field of degree ``≤ 2q+1−p`` (e.g. products of degree-``p`` fields when ``q ≥ 3p/2``).

Also: :meth:`SHGrid.hessian` (exact tangential Hessian of a band-limited field),
:meth:`SHGrid.evaluate` / :meth:`SHGrid.basis` at arbitrary unit vectors, :func:`get_grid`
(cached, read-only grids) and :func:`resample`.

Implementation: associated Legendre functions from the standard stable three-term
recurrence (precomputed once per grid), FFT in φ, and the Legendre step as one batched
matrix product over the orders m. shtns is not used and no longer a dependency (issue 12,
docs/bim.md "Speed"): its AVX-512 build aborts the process below 32 latitudes, and where it
is allowed it did not pay: in the assembly's adjoint transforms (hundreds of columns per
latitude, one shtns call each) the layer assembly at p = 32 took 1.9 s with it against
1.0 s with the batched transforms here; on the geometry grid it is faster per call
(0.4 vs 0.7 ms for 9 columns at p = 32) but those transforms are ~5% of a solve.
"""

import functools

import numpy as np

__all__ = ["SHGrid", "get_grid", "resample", "lm_index", "degree_order", "legendre_table",
           "gauss_legendre"]


#: largest Legendre table (bytes) whose derived tables (d/dθ, /sinθ, /sin²θ) a grid keeps
#: after first use; larger grids rebuild them per call (p = 64: the degree-128 geometry
#: grid's four derived tables are 17 MB each, about a hundredth of a solve's time to rebuild,
#: while the stored layer functionals fill the memory budget)
DERIVED_TABLE_BYTES = 8e6


def lm_index(l, m):
    """Coefficient index ``k = l*l + l + m`` of ``Y_lm`` (``|m| <= l``)."""
    l = np.asarray(l)
    m = np.asarray(m)
    if np.any(l < 0) or np.any(np.abs(m) > l):
        raise ValueError("lm_index needs l >= 0 and |m| <= l")
    k = l * l + l + m
    return int(k) if k.ndim == 0 else k


def degree_order(degree):
    """Arrays ``(l_of, m_of)`` of length ``(degree+1)**2``: degree and order of each index k."""
    l_of = np.repeat(np.arange(degree + 1), 2 * np.arange(degree + 1) + 1)
    k = np.arange((degree + 1) ** 2)
    return l_of, k - l_of * l_of - l_of


def legendre_table(degree, cost, sint):
    """Normalised associated Legendre functions ``N_lm P_l^m(cosθ)`` (no Condon–Shortley phase).

    Parameters
    ----------
    degree : int
        Maximum degree p.
    cost, sint : ndarray, shape (npts,)
        ``cosθ`` and ``sinθ`` of the points (``sint >= 0``), passed separately so that
        ``sinθ`` keeps full relative accuracy near the poles.

    Returns
    -------
    ndarray, shape (p+1, npts, p+1)
        ``table[m, i, l] = N_lm P_l^m(cosθ_i)`` for ``l >= m``, zero for ``l < m``.
    """
    cost = np.asarray(cost, dtype=float)
    sint = np.asarray(sint, dtype=float)
    p = int(degree)
    table = np.zeros((p + 1, cost.size, p + 1))
    pmm = np.full(cost.shape, 1.0 / np.sqrt(4.0 * np.pi))
    for m in range(p + 1):
        if m > 0:
            # sectoral recurrence  Pbar_mm = sqrt((2m+1)/(2m)) sinθ Pbar_{m-1,m-1}
            pmm = np.sqrt((2.0 * m + 1.0) / (2.0 * m)) * sint * pmm
        table[m, :, m] = pmm
        if m < p:
            table[m, :, m + 1] = np.sqrt(2.0 * m + 3.0) * cost * pmm
        for l in range(m + 2, p + 1):
            a = np.sqrt((4.0 * l * l - 1.0) / (l * l - m * m))
            b = np.sqrt(((l - 1.0) ** 2 - m * m) / (4.0 * (l - 1.0) ** 2 - 1.0))
            table[m, :, l] = a * (cost * table[m, :, l - 1] - b * table[m, :, l - 2])
    return table


def _dtheta_table(table):
    """``d/dθ`` of a :func:`legendre_table` (same shape), by the order-shift identities.

    ``dPbar_l0/dθ = −sqrt(l(l+1)) Pbar_l1`` and, for m >= 1,
    ``dPbar_lm/dθ = ½[sqrt((l+m)(l−m+1)) Pbar_l,m−1 − sqrt((l−m)(l+m+1)) Pbar_l,m+1]``.
    """
    p = table.shape[0] - 1
    l = np.arange(p + 1, dtype=float)
    out = np.zeros_like(table)
    if p >= 1:
        out[0] = -np.sqrt(l * (l + 1.0)) * table[1]
    for m in range(1, p + 1):
        down = np.sqrt(np.clip((l + m) * (l - m + 1.0), 0.0, None))
        out[m] = 0.5 * down * table[m - 1]
        if m < p:
            up = np.sqrt(np.clip((l - m) * (l + m + 1.0), 0.0, None))
            out[m] -= 0.5 * up * table[m + 1]
    # entries l < m must stay exactly zero
    mask = np.arange(p + 1)[None, :] >= np.arange(p + 1)[:, None]
    out *= mask[:, None, :]
    return out


def _legendre_and_derivative(n, x):
    """``P_n(x)`` and ``P_n'(x)`` by the three-term recurrence (|x| < 1)."""
    p0, p1 = np.ones_like(x), x.copy()
    for k in range(2, n + 1):
        p0, p1 = p1, ((2 * k - 1) * x * p1 - (k - 1) * p0) / k
    if n == 1:
        p0 = np.ones_like(x)
    return p1, n * (p0 - x * p1) / ((1.0 - x) * (1.0 + x))


def gauss_legendre(n):
    """Gauss–Legendre nodes (decreasing, i.e. θ increasing) and weights on [−1, 1].

    numpy's ``leggauss`` nodes are polished by two Newton steps and the weights recomputed
    as ``2 / ((1−x²) P_n'(x)²)``: numpy rescales its weights to sum 2, which leaves errors
    up to ~1e-14 in the individual weights for some n (e.g. n = 41).
    """
    x = np.polynomial.legendre.leggauss(n)[0][::-1].copy()
    if n == 1:
        return x, np.array([2.0])
    for _ in range(2):
        pn, dpn = _legendre_and_derivative(n, x)
        x = x - pn / dpn
    x = 0.5 * (x - x[::-1])  # exact symmetry about 0
    _, dpn = _legendre_and_derivative(n, x)
    w = 2.0 / ((1.0 - x) * (1.0 + x) * dpn**2)
    return x, 0.5 * (w + w[::-1])


def resample(coeffs, p_new):
    """Zero-pad or truncate coefficients (leading axis ``(p+1)**2``) to degree ``p_new``."""
    coeffs = np.asarray(coeffs)
    n_old = coeffs.shape[0]
    p_old = int(round(np.sqrt(n_old))) - 1
    if (p_old + 1) ** 2 != n_old:
        raise ValueError(f"coefficient array length {n_old} is not a square (p+1)**2")
    if p_new < 0:
        raise ValueError("p_new must be >= 0")
    n_new = (p_new + 1) ** 2
    if n_new <= n_old:
        return coeffs[:n_new].copy()
    out = np.zeros((n_new,) + coeffs.shape[1:], dtype=coeffs.dtype)
    out[:n_old] = coeffs
    return out


#: longitudes up to which the grid transforms do their φ step as one real matrix product
#: with a cached cos/sin table instead of an FFT (the solver's grids: p = 6 has 14 and 26
#: longitudes, where one small product beats pocketfft's per-call cost and its complex
#: temporaries; the same numbers to rounding, tests/test_bim_speed_steps.py)
DFT_MAX_NPHI = 130


@functools.lru_cache(maxsize=64)
def _trig_table(p, nphi):
    """``(E, T)``: E (2(p+1), nphi) rows ``cos mφ_j`` then ``sin mφ_j`` (m = 0..p), and its
    transpose T (contiguous); read-only."""
    # cos and sin of 2π r / nphi for the residues r = m·j mod nphi, with the symmetries of
    # the angles exact (r + nphi/2: negated; nphi − r: cos equal, sin negated), so that a
    # function with a symmetry has exactly symmetric products (an even shape's analysis
    # keeps its odd-degree part at rounding, below bim.operators.CENTRO_SYMMETRY_TOL)
    r = np.arange(nphi)
    ang = 2.0 * np.pi * r / nphi
    cs, sn = np.cos(ang), np.sin(ang)
    refl = (nphi - r) % nphi
    low = r <= nphi // 2
    cs = np.where(low, cs, cs[refl])
    sn = np.where(low, sn, -sn[refl])
    if nphi % 2 == 0:
        h = nphi // 2
        cs[h:] = -cs[:h]
        sn[h:] = -sn[:h]
    res = (np.arange(p + 1)[:, None] * r[None, :]) % nphi
    E = np.concatenate([cs[res], sn[res]], axis=0)
    T = np.ascontiguousarray(E.T)
    E.setflags(write=False)
    T.setflags(write=False)
    return E, T


@functools.lru_cache(maxsize=16)
def get_grid(degree, nlat=None, nphi=None):
    """Shared (cached) ``SHGrid(degree, nlat, nphi)``; its public arrays are read-only."""
    return SHGrid(degree, nlat=nlat, nphi=nphi)


class SHGrid:
    """Gauss–Legendre (in cosθ) × uniform-φ grid with real orthonormal SH transforms to degree p.

    Parameters
    ----------
    degree : int
        Band limit p of the transforms (p >= 0).
    nlat : int, optional
        Number of Gauss–Legendre latitudes, default ``p+1`` (must be ``>= p+1``).
    nphi : int, optional
        Number of longitudes, default ``2p+2`` (must be ``>= 2p+1``).

    Attributes
    ----------
    degree, nlat, nphi, n (= nlat*nphi), ncoef (= (p+1)**2)
    theta : (nlat,) colatitudes (increasing); phi : (nphi,) longitudes
    points : (n, 3) unit vectors, flattened as ``k = i*nphi + j``
    weights : (n,) quadrature weights, sum 4π
    l_of, m_of : (ncoef,) degree and order of each coefficient index
    """

    def __init__(self, degree, nlat=None, nphi=None):
        if int(degree) != degree or degree < 0:
            raise ValueError(f"degree must be a non-negative integer, got {degree!r}")
        p = int(degree)
        nlat = p + 1 if nlat is None else int(nlat)
        nphi = 2 * p + 2 if nphi is None else int(nphi)
        if nlat < p + 1:
            raise ValueError(f"nlat = {nlat} < degree + 1 = {p + 1}: transforms would alias")
        if nphi < 2 * p + 1:
            raise ValueError(f"nphi = {nphi} < 2*degree + 1 = {2 * p + 1}: transforms would alias")
        self._init(p, nlat, nphi)

    def _init(self, p, nlat, nphi):
        self._can_analyse = True
        self._aux = None  # grids used by hessian, built on first use
        self._ext = None
        self.degree, self.nlat, self.nphi = p, nlat, nphi
        self.n = nlat * nphi
        self.ncoef = (p + 1) ** 2

        self._cost, self._wlat = gauss_legendre(nlat)
        self._sint = np.sqrt((1.0 - self._cost) * (1.0 + self._cost))
        self.theta = np.arccos(self._cost)
        self.phi = 2.0 * np.pi * np.arange(nphi) / nphi
        cp, sp = np.cos(self.phi), np.sin(self.phi)
        st, ct = self._sint[:, None], self._cost[:, None]
        self.points = np.stack(
            [(st * cp).ravel(), (st * sp).ravel(), np.broadcast_to(ct, (nlat, nphi)).ravel()],
            axis=1,
        )
        self.weights = (self._wlat[:, None] * np.full(nphi, 2.0 * np.pi / nphi)).ravel()
        # local orthonormal frame (used by gradient)
        self._e_theta = np.stack(
            [(ct * cp).ravel(), (ct * sp).ravel(), np.broadcast_to(-st, (nlat, nphi)).ravel()],
            axis=1,
        )
        self._e_phi = np.stack(
            [np.broadcast_to(-sp, (nlat, nphi)).ravel(), np.broadcast_to(cp, (nlat, nphi)).ravel(),
             np.zeros(self.n)],
            axis=1,
        )

        self.l_of, self.m_of = degree_order(p)
        # padded (m, l) layout of the coefficients: cos part (m >= 0) and sin part (m >= 1)
        mm, ll = np.meshgrid(np.arange(p + 1), np.arange(p + 1), indexing="ij")
        valid = ll >= mm
        self._valid_cos = valid
        self._valid_sin = valid & (mm >= 1)
        self._k_cos = np.where(valid, ll * ll + ll + mm, 0)
        self._k_sin = np.where(self._valid_sin, ll * ll + ll - mm, 0)
        scale = np.where(mm == 0, 1.0, np.sqrt(2.0))  # √2 for m != 0
        self._scale = scale

        self._plm = legendre_table(p, self._cost, self._sint)  # (m, i, l)
        self._dplm = None  # lazily: d/dθ table and table / sinθ for gradients
        self._plm_over_sint = None
        self._dplm_over_sint = None  # lazily: the tables of hessian_along
        self._plm_over_sint2 = None
        # analysis operator: weights and √2 folded in, transposed to (m, l, i)
        wphi = 2.0 * np.pi / nphi
        self._plm_analysis = np.ascontiguousarray(
            np.transpose(self._plm * (self._wlat * wphi)[None, :, None], (0, 2, 1))
            * scale[:, :, None]
        )
        # grids are shared through get_grid: freeze the public arrays
        for arr in (self.theta, self.phi, self.points, self.weights, self.l_of, self.m_of):
            arr.flags.writeable = False

    @classmethod
    def _synthesis_only(cls, degree, nlat, nphi):
        """A grid on the nodes of ``SHGrid(*, nlat, nphi)`` that only synthesises, to a degree
        up to ``nphi // 2`` (beyond the analysis limit): used for exact Hessians."""
        if degree > nphi // 2:
            raise ValueError(f"synthesis degree {degree} exceeds nphi // 2 = {nphi // 2}")
        grid = cls.__new__(cls)
        grid._init(int(degree), int(nlat), int(nphi))
        grid._can_analyse = False
        return grid

    # ------------------------------------------------------------------ helpers
    def _split_columns(self, arr, lead):
        """Reshape to a real (lead, ncols) array; returns it and a function undoing it.

        Complex input is split into real and imaginary column blocks (the transforms are
        real-linear). The restore function acts on an array ``(lead', ..., ncols)`` whose
        last axis holds those columns and returns ``(lead', ..., *tail)``.
        """
        arr = np.asarray(arr)
        if arr.ndim == 0 or arr.shape[0] != lead:
            raise ValueError(f"expected leading dimension {lead}, got shape {arr.shape}")
        tail = arr.shape[1:]
        is_complex = np.iscomplexobj(arr)
        flat = arr.reshape(lead, -1)
        ncols = flat.shape[1]
        if is_complex:
            flat = np.concatenate([flat.real, flat.imag], axis=1)
        flat = np.asarray(flat, dtype=float)

        def restore(out):
            if is_complex:
                out = out[..., :ncols] + 1j * out[..., ncols:]
            return out.reshape(out.shape[:-1] + tail)

        return flat, restore

    def _fourier_to_grid(self, acos, asin):
        """Grid values from latitude-wise Fourier coefficients.

        ``acos, asin`` have shape (p+1, nlat, c): ``v(θ_i, φ) = Σ_m acos[m,i] cos mφ +
        asin[m,i] sin mφ``. Returns (n, c).
        """
        p, nphi = self.degree, self.nphi
        c = acos.shape[2]
        if nphi <= DFT_MAX_NPHI:  # one real matrix product (see DFT_MAX_NPHI)
            T = _trig_table(p, nphi)[1]  # (nphi, 2(p+1))
            both = np.concatenate([acos, asin], axis=0).reshape(2 * (p + 1), -1)
            vals = (T @ both).reshape(nphi, self.nlat, c)
            return np.ascontiguousarray(np.swapaxes(vals, 0, 1)).reshape(self.n, c)
        spec = np.zeros((self.nlat, nphi // 2 + 1, c), dtype=complex)
        spec[:, : p + 1, :] = np.transpose(acos - 1j * asin, (1, 0, 2))
        # irfft convention: bins 0 and nphi/2 (Nyquist, only on a synthesis-only grid)
        # count once, the others twice; sin(nphi/2 φ_j) = 0 at the nodes.
        half = np.full(p + 1, 0.5 * nphi)
        half[0] = nphi
        if nphi % 2 == 0 and p >= nphi // 2:
            half[nphi // 2] = nphi
        spec[:, : p + 1, :] *= half[None, :, None]
        vals = np.fft.irfft(spec, n=nphi, axis=1)
        return vals.reshape(self.n, c)

    def _coeffs_to_fourier(self, a, table):
        """Legendre synthesis with the given (m, i, l) table: returns acos, asin (p+1, nlat, c)."""
        ccos = np.where(self._valid_cos[:, :, None], a[self._k_cos], 0.0) * self._scale[:, :, None]
        csin = np.where(self._valid_sin[:, :, None], a[self._k_sin], 0.0) * self._scale[:, :, None]
        both = np.concatenate([ccos, csin], axis=2)  # (m, l, 2c)
        res = np.matmul(table, both)  # (m, i, 2c)
        c = a.shape[1]
        return res[:, :, :c], res[:, :, c:]

    # ------------------------------------------------------------------ transforms
    def analysis(self, values):
        """Grid values -> SH coefficients (orthogonal projection onto degrees <= p).

        Parameters
        ----------
        values : array, shape (n,) or (n, ...)
            Grid values in the flattened order ``k = i*nphi + j``; real or complex.

        Returns
        -------
        ndarray, shape (ncoef,) or (ncoef, ...), same kind (real/complex) as the input.
        """
        if not self._can_analyse:
            raise RuntimeError("this grid only synthesises (degree beyond its analysis limit)")
        flat, restore = self._split_columns(values, self.n)
        p, c = self.degree, flat.shape[1]
        if self.nphi <= DFT_MAX_NPHI:  # one real matrix product (see DFT_MAX_NPHI)
            E = _trig_table(p, self.nphi)[0]  # (2(p+1), nphi): cos mφ_j, then sin mφ_j
            g = np.ascontiguousarray(np.swapaxes(flat.reshape(self.nlat, self.nphi, c), 0, 1))
            t = (E @ g.reshape(self.nphi, -1)).reshape(2, p + 1, self.nlat, c)
            tcos, tsin = t[0], t[1]  # (m, i, c): Σ_j v cos(mφ_j), Σ_j v sin(mφ_j)
        else:
            spec = np.fft.rfft(flat.reshape(self.nlat, self.nphi, c), axis=1)[:, : p + 1, :]
            tcos = np.transpose(spec.real, (1, 0, 2))  # (m, i, c):  Σ_j v cos(mφ_j)
            tsin = np.transpose(-spec.imag, (1, 0, 2))  # Σ_j v sin(mφ_j)
        res = np.matmul(self._plm_analysis, np.concatenate([tcos, tsin], axis=2))  # (m, l, 2c)
        out = np.empty((self.ncoef, c))
        out[self._k_cos[self._valid_cos]] = res[:, :, :c][self._valid_cos]
        out[self._k_sin[self._valid_sin]] = res[:, :, c:][self._valid_sin]
        return restore(out)

    def synthesis(self, coeffs):
        """SH coefficients (ncoef,) or (ncoef, ...) -> grid values (n,) or (n, ...); complex ok."""
        flat, restore = self._split_columns(coeffs, self.ncoef)
        acos, asin = self._coeffs_to_fourier(flat, self._plm)
        return restore(self._fourier_to_grid(acos, asin))

    def _gradient_tables(self):
        """``dPbar/dθ`` and ``Pbar/sinθ`` (kept when small: :data:`DERIVED_TABLE_BYTES`)."""
        if self._dplm is not None:
            return self._dplm, self._plm_over_sint
        out = _dtheta_table(self._plm), self._plm / self._sint[None, :, None]
        if self._plm.nbytes <= DERIVED_TABLE_BYTES:
            self._dplm, self._plm_over_sint = out
        return out

    def gradient(self, coeffs):
        """Tangential gradient ∇_S on the unit sphere, Cartesian components.

        Parameters
        ----------
        coeffs : array, shape (ncoef,) or (ncoef, ...)

        Returns
        -------
        ndarray, shape (n, 3) or (n, 3, ...)
            ``∇_S g = e_θ ∂_θ g + e_φ (1/sinθ) ∂_φ g`` on the grid (never at a pole).
        """
        flat, restore = self._split_columns(coeffs, self.ncoef)
        dtab, stab = self._gradient_tables()
        acos, asin = self._coeffs_to_fourier(flat, dtab)
        g_theta = self._fourier_to_grid(acos, asin)
        # ∂_φ: cos mφ -> −m sin mφ, sin mφ -> m cos mφ
        bcos, bsin = self._coeffs_to_fourier(flat, stab)
        m = np.arange(self.degree + 1, dtype=float)[:, None, None]
        g_phi = self._fourier_to_grid(m * bsin, -m * bcos)
        grad = (self._e_theta[:, :, None] * g_theta[:, None, :]
                + self._e_phi[:, :, None] * g_phi[:, None, :])  # (n, 3, c)
        return restore(grad)

    def hessian(self, coeffs):
        """Tangential Hessian on the unit sphere, exact for the band-limited field.

        ``Q[k, i, j] = (∇_S (∇_S h)_i)_j`` at grid point k (Cartesian). Rows and columns
        satisfy ``Q x = 0``, ``xᵀQ = −(∇_S h)ᵀ`` and ``tr Q = Δ_S h``. The components of
        ``∇_S h`` have degree p+1, so their coefficients are found on an auxiliary grid of
        band limit p+1 and their gradients synthesised on this grid's nodes.

        Parameters
        ----------
        coeffs : array, shape (ncoef,) or (ncoef, ...)

        Returns
        -------
        ndarray, shape (n, 3, 3) or (n, 3, 3, ...)
        """
        coeffs = np.asarray(coeffs)
        if coeffs.ndim == 0 or coeffs.shape[0] != self.ncoef:
            raise ValueError(f"expected {self.ncoef} coefficients, got shape {coeffs.shape}")
        if self.degree + 1 > self.nphi // 2:
            raise ValueError(f"hessian needs nphi >= 2*degree + 2 = {2 * self.degree + 2}, "
                             f"this grid has nphi = {self.nphi}")
        if self._aux is None:
            self._aux = get_grid(self.degree + 1)
            self._ext = SHGrid._synthesis_only(self.degree + 1, self.nlat, self.nphi)
        grad_aux = self._aux.gradient(resample(coeffs, self.degree + 1))  # (naux, 3, ...)
        cgrad = self._aux.analysis(grad_aux)  # exact: degree p+1
        q = self._ext.gradient(cgrad)  # (n, 3 [j], 3 [i], ...)
        return np.swapaxes(q, 1, 2)

    def _hessian_tables(self):
        """``dPbar/dθ / sinθ`` and ``Pbar / sin²θ`` (lazily; :meth:`hessian_along`)."""
        if self._dplm_over_sint is not None:
            return self._dplm_over_sint, self._plm_over_sint2
        dtab, stab = self._gradient_tables()
        out = dtab / self._sint[None, :, None], stab / self._sint[None, :, None]
        if self._plm.nbytes <= DERIVED_TABLE_BYTES:
            self._dplm_over_sint, self._plm_over_sint2 = out
        return out

    def hessian_along(self, coeffs, t):
        """``tᵀ Q t``, ``∇_S h`` and ``Δ_S h`` on the grid for a scalar h of this degree.

        ``Q`` is the tangential Hessian of :meth:`hessian`, contracted with tangent vectors
        t (n, 3) (real or complex): for tangent t only the covariant Hessian enters,
        ``tᵀQt = t_θ² h_θθ + 2 t_θ t_φ (h_θφ − cotθ h_φ)/sinθ + t_φ² (h_φφ/sin²θ +
        cotθ h_θ)`` with ``t_θ = t·ê_θ``, ``t_φ = t·ê_φ`` and, from the Laplacian,
        ``h_θθ = Δ_S h − cotθ h_θ − h_φφ/sin²θ`` (the ê_θ, ê_φ derivatives along t bring the
        cotθ terms; their x components are normal to t). Exact for the band-limited field,
        from the grid's own tables (no auxiliary grids: :meth:`hessian` at degree 128 holds
        about 140 MB of them).

        Parameters
        ----------
        coeffs : array (ncoef,), real or complex
        t : array (n, 3), tangent to the unit sphere at the grid points

        Returns
        -------
        (tQt (n,), gradient (n, 3), laplacian (n,))
        """
        coeffs = np.asarray(coeffs)
        t = np.asarray(t)
        if coeffs.shape != (self.ncoef,):
            raise ValueError(f"expected {self.ncoef} coefficients, got shape {coeffs.shape}")
        if t.shape != (self.n, 3):
            raise ValueError(f"t must have shape ({self.n}, 3), got {t.shape}")
        flat, restore = self._split_columns(coeffs[:, None], self.ncoef)
        m = np.arange(self.degree + 1, dtype=float)[:, None, None]
        sint = self._sint[None, :, None]

        def grid(table, phi_order):
            a, b = self._coeffs_to_fourier(flat, table)
            if phi_order == 1:  # ∂φ: cos mφ -> −m sin mφ, sin mφ -> m cos mφ
                a, b = m * b, -m * a
            elif phi_order == 2:
                a, b = -m * m * a, -m * m * b
            return restore(self._fourier_to_grid(a, b))[:, 0]

        if self._plm.nbytes <= DERIVED_TABLE_BYTES:  # small: the tables are kept
            dtab, stab = self._gradient_tables()
            dstab, s2tab = self._hessian_tables()
            h_t, h_p = grid(dtab, 0), grid(stab, 1)
            h_pp, h_tp = grid(s2tab, 2), grid(dstab, 1)
        else:  # large: one derived table at a time, each dropped after use
            tab = _dtheta_table(self._plm)
            h_t = grid(tab, 0)  # ∂θ h
            tab /= sint
            h_tp = grid(tab, 1)  # (1/sinθ) ∂θφ h
            tab = self._plm / sint
            h_p = grid(tab, 1)  # (1/sinθ) ∂φ h
            tab /= sint
            h_pp = grid(tab, 2)  # (1/sin²θ) ∂φφ h
            del tab
        lap = restore(self._fourier_to_grid(*self._coeffs_to_fourier(
            self.laplacian_eigenvalues()[:, None] * flat, self._plm)))[:, 0]
        cot = np.repeat(self._cost / self._sint, self.nphi)
        h_tt = lap - cot * h_t - h_pp
        tt = np.sum(t * self._e_theta, axis=1)
        tp = np.sum(t * self._e_phi, axis=1)
        tqt = tt * tt * h_tt + 2.0 * tt * tp * (h_tp - cot * h_p) + tp * tp * (h_pp + cot * h_t)
        grad = self._e_theta * h_t[:, None] + self._e_phi * h_p[:, None]
        return tqt, grad, lap

    def laplacian_eigenvalues(self):
        """``−l(l+1)`` for each coefficient index (unit-sphere Laplace–Beltrami)."""
        return -(self.l_of * (self.l_of + 1.0))

    def lm_index(self, l, m):
        """Coefficient index ``k = l*l + l + m``."""
        if l > self.degree:
            raise ValueError(f"l = {l} exceeds the grid degree {self.degree}")
        return lm_index(l, m)

    def integrate(self, values):
        """Quadrature ``∫ values d²x`` over the unit sphere (sums the leading axis)."""
        values = np.asarray(values)
        if values.shape[0] != self.n:
            raise ValueError(f"expected leading dimension {self.n}, got shape {values.shape}")
        return np.tensordot(self.weights, values, axes=(0, 0))

    def basis(self, pts):
        """Matrix ``Y[i, k] = Y_k(pts[i])`` of all basis functions at unit vectors (m, 3)."""
        pts = np.asarray(pts, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ValueError(f"pts must have shape (m, 3), got {pts.shape}")
        rad = np.linalg.norm(pts, axis=1)
        if not np.all(np.isfinite(rad)) or np.any(np.abs(rad - 1.0) > 1e-8):
            raise ValueError("pts must be unit vectors")
        x, y, z = (pts / rad[:, None]).T
        sint = np.hypot(x, y)
        phi = np.arctan2(y, x)
        table = legendre_table(self.degree, z, sint)  # (m, i, l)
        l_of, m_of = self.l_of, self.m_of
        am = np.abs(m_of)
        leg = table[am, :, l_of].T  # (i, k)
        trig = np.where(m_of[None, :] >= 0, np.cos(am[None, :] * phi[:, None]),
                        np.sin(am[None, :] * phi[:, None]))
        scale = np.where(m_of == 0, 1.0, np.sqrt(2.0))
        return leg * trig * scale[None, :]

    def evaluate(self, coeffs, pts, chunk=4096):
        """Evaluate the expansion at arbitrary unit vectors ``pts`` (m, 3); complex ok."""
        coeffs = np.asarray(coeffs)
        if coeffs.shape[0] != self.ncoef:
            raise ValueError(f"expected {self.ncoef} coefficients, got shape {coeffs.shape}")
        pts = np.asarray(pts, dtype=float)
        out = [self.basis(pts[s : s + chunk]) @ coeffs for s in range(0, len(pts), chunk)]
        if not out:
            return np.zeros((0,) + coeffs.shape[1:], dtype=coeffs.dtype)
        return np.concatenate(out, axis=0)
