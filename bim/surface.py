"""The deformed membrane: a radial graph ``R(x) = x (1 + f(x))`` over the unit sphere.

Conventions (docs/conventions.md §2, §4)
----------------------------
* ``u = 1 + f``, ``g = ∇_S f`` (tangential gradient on the unit sphere, Cartesian).
* Unnormalised outward normal ``n = x − g/u`` (the kinematic normal: ``∂t f = v·n``),
  unit normal ``N = n/|n|`` with ``|n| = sqrt(n·n)``.
* Area element ``dA = J d²x`` with ``J = u² |n|``.
* Mean curvature ``H = −½ div_Σ N`` (``H = −1/r`` on a sphere of radius r), Gaussian
  curvature ``K`` (``1/r²`` on that sphere).

All formulas are analytic in f: no ``abs`` or ``conj`` is taken, square roots are principal
branches, so a complex f gives the analytic continuation of every quantity (the solver runs
at complex ε for the order extraction).

Derivation of the calculus (pole free, Cartesian)
-------------------------------------------------
The tangent map of ``x ↦ R`` acts on a tangent vector t of the unit sphere as
``dR(t) = u t + x (g·t)``. A scalar h(x) has unit-sphere gradient ``s = ∇_S h``; its surface
gradient T on the deformed surface is the tangent vector with ``T·dR(t) = s·t`` for all t.
Solving (Sherman–Morrison on the metric ``u²P + g gᵀ``) gives

    ∇_Σ h = (1/u) (I − N Nᵀ) ∇_S h .

For a vector field V(x) with unit-sphere derivative ``D_ij = (∇_S V_i)_j``,
``div_Σ V = (1/u) (tr D − Nᵀ D N)``. With the unit-sphere Hessian
``Q_ij = (∇_S g_i)_j`` of f (exact, :meth:`bim.sh.SHGrid.hessian`), ``L = Δ_S f``,
``G2 = g·g`` and ``W = u² + G2``,

    H = −(1/(2u|n|)) [2 − L/u + G2/W + gᵀQg/(uW)],

and, for a band-limited scalar h with ``s = ∇_S h``, ``Q_h`` its Hessian and ``c = (g·s)/W``,

    u² Δ_Σ h = Δ_S h − c L + c u G2/W − (gᵀQ_h g − c gᵀQg)/W.

K is the determinant of the shape operator: ``K = ((DN t1) × (DN t2))·N / J`` for an
orthonormal positively oriented tangent pair ``t1 × t2 = x``, written basis free with the
cofactor matrix, ``K = (cof(DN) x)·N / J``, with ``DN = Dn/|n| − n ⊗ (nᵀDn)/|n|³`` and
``Dn = P − Q/u + g gᵀ/u²`` (``P = I − x xᵀ``).

Degree and grid
---------------
``degree`` p is the band limit of the shape f and of the solver's unknown fields.
``upsample`` q (an int >= p, default p) sets the grid: ``SHGrid(p, nlat=q+1, nphi=2q+2)``.
Geometric quantities (N, J, H, K) are evaluated *pointwise* on this grid from the exact
spectral derivatives of f, so they carry no aliasing. Derivatives of fields given by grid
values (:meth:`surface_gradient`, :meth:`surface_divergence`, :meth:`laplace_beltrami`)
first analyse the values with the grid's full band limit q (exact for fields of degree
<= q, a pseudo-spectral projection otherwise), so a larger q resolves non-band-limited
fields such as H better. Integrals (:meth:`area`, :meth:`integrate`) are grid quadratures of
non-polynomial integrands, spectrally accurate in q: for a shape with 15% deformations and
content up to p = 6, Gauss–Bonnet is off by 3e-4, 9e-7, 1.5e-9, 4e-12, 4e-15 at
q = p, 2p, 3p, 4p, 6p (1% deformations: 1.7e-7 at q = p, 8e-13 at q = 2p). A q well above
the degree of the shape's actual content is what matters. :meth:`volume` integrates the
polynomial ``(1+f)³`` and is exact once ``2q+1 >= 3p``.
"""

import numpy as np

from .sh import get_grid, resample

__all__ = ["Surface", "TRUNCATION_TOL"]

# Default threshold of the "degree too small" check: relative L2 amplitude of the part of f
# above the truncation degree (measured on an oversampled grid), relative to the
# non-constant part of f.
TRUNCATION_TOL = 1e-3
#: allowed deviation of |x|² from 1 for the points given to :meth:`Surface.evaluate`
UNIT_VECTOR_TOL = 1e-12


def _dot(a, b):
    """Row-wise dot product without conjugation (analytic for complex input)."""
    return np.einsum("ki,ki->k", a, b)


def _cross(a, b):
    return np.stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
                     a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                     a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]], axis=1)


def _check_degrees(degree, upsample):
    if isinstance(degree, bool) or int(degree) != degree or degree < 1:
        raise ValueError(f"degree must be an integer >= 1, got {degree!r}")
    degree = int(degree)
    if upsample is None:
        return degree, degree
    if isinstance(upsample, bool) or int(upsample) != upsample or upsample < degree:
        raise ValueError(
            f"upsample is the grid degree q (nlat = q+1, nphi = 2q+2) and must be an "
            f"integer >= degree = {degree}, got {upsample!r}")
    return degree, int(upsample)


def _check_degree(degree):
    """Band limit of the grid on which a callable f is analysed: ``min(2p+2, p+32)``."""
    return min(2 * degree + 2, degree + 32)


def _tail_check(coeffs, degree, tol, what):
    """Raise if the coefficients above ``degree`` hold more than ``tol`` of the shape."""
    p_have = int(round(np.sqrt(coeffs.shape[0]))) - 1
    if p_have <= degree:
        return
    energy = coeffs.real**2 + coeffs.imag**2  # diagnostic only, not part of the geometry
    tail = np.sqrt(energy[(degree + 1) ** 2:].sum())
    body = np.sqrt(energy[1:].sum())
    scale = np.sqrt(energy.sum())
    if tail > tol * max(body, 1e-12 * scale):
        raise ValueError(
            f"degree {degree} is too small for this {what}: the part above degree {degree} "
            f"has relative amplitude {tail / max(body, 1e-300):.2e} > {tol:.1e} "
            f"(raise degree or truncation_tol)")


class Surface:
    """A star-shaped membrane ``R = x(1+f(x))`` on a spherical-harmonic grid.

    Build it with :meth:`from_function` or :meth:`from_coefficients`.

    Attributes
    ----------
    degree : int
        Band limit p of f.
    grid : SHGrid
        ``SHGrid(p, nlat=q+1, nphi=2q+2)``, the geometry and solver grid (flattened
        ``k = i*nphi + j``).
    coeffs : (ncoef,) SH coefficients of f (degree <= p); f : (n,) its grid values.
    is_complex : bool
    x : (n,3) unit vectors (grid points); u : (n,) ``1 + f``; grad_f : (n,3) ``∇_S f``.
    R : (n,3) positions; n_raw : (n,3) unnormalised normal ``x − ∇_S f/u``;
    N : (n,3) unit outward normal; J : (n,) area element (dA = J d²x); H, K : (n,).
    weights : (n,) ``grid.weights * J``, the quadrature weights for ``∫ · dA``.
    """

    def __init__(self, coeffs, degree, upsample=None):
        degree, q = _check_degrees(degree, upsample)
        coeffs = np.asarray(coeffs)
        if coeffs.shape != ((degree + 1) ** 2,):
            raise ValueError(f"expected {(degree + 1) ** 2} coefficients, got {coeffs.shape}")
        if not np.all(np.isfinite(coeffs)):
            raise ValueError("shape coefficients contain non-finite values")
        self.degree = degree
        self.upsample = q
        self.grid = get_grid(degree, q + 1, 2 * q + 2)
        self._dgrid = self.grid if q == degree else get_grid(q, q + 1, 2 * q + 2)
        self.is_complex = bool(np.iscomplexobj(coeffs))
        self.coeffs = coeffs.copy()
        self._compute_geometry()

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_function(cls, f, degree, upsample=None, truncation_tol=TRUNCATION_TOL):
        """Surface ``R = x(1+f(x))`` with f truncated to degree p.

        Parameters
        ----------
        f : callable
            ``f(x)`` for unit vectors ``x`` of shape (m, 3), returning (m,) real or complex
            values.
        degree : int
            Band limit p >= 1 of the shape (and of the solver's fields).
        upsample : int, optional
            Grid degree q >= p (nlat = q+1, nphi = 2q+2); default p.
        truncation_tol : float, optional
            f is analysed on an oversampled grid (band limit ``min(2p+2, p+32)``, which
            also fixes its coefficients up to degree p); if the part above
            degree p has relative L2 amplitude (w.r.t. the non-constant part) above this
            value, a ValueError says the degree is too small.

        Raises
        ------
        ValueError
            f not callable or returning the wrong shape, non-finite values, ``1 + Re f <= 0``
            somewhere, or a degree too small for f.
        """
        if not callable(f):
            raise ValueError("f must be a callable taking (m, 3) unit vectors")
        degree, q = _check_degrees(degree, upsample)
        check = get_grid(_check_degree(degree))
        vals = np.asarray(f(check.points.copy()))  # the grid arrays are read-only
        if vals.shape != (check.n,):
            raise ValueError(f"f must return shape ({check.n},) for ({check.n}, 3) input, "
                             f"got {vals.shape}")
        if not (np.issubdtype(vals.dtype, np.floating) or np.issubdtype(vals.dtype, np.integer)
                or np.issubdtype(vals.dtype, np.complexfloating)):
            raise ValueError(f"f must return numbers, got dtype {vals.dtype}")
        if not np.all(np.isfinite(vals)):
            raise ValueError("f returned non-finite values")
        if np.any(1.0 + vals.real <= 0.0):
            raise ValueError("1 + f <= 0 somewhere: not a valid radial graph")
        vals = vals.astype(complex if np.iscomplexobj(vals) else float)
        full = check.analysis(vals)
        _tail_check(full, degree, truncation_tol, "function")
        return cls(resample(full, degree), degree, upsample=q)

    @classmethod
    def from_coefficients(cls, coeffs, degree, upsample=None, truncation_tol=TRUNCATION_TOL):
        """Surface from SH coefficients of f (index ``k = l*l+l+m``, any length (P+1)**2).

        Coefficients above ``degree`` are dropped after the same truncation check as in
        :meth:`from_function`; shorter arrays are zero padded.
        """
        coeffs = np.asarray(coeffs)
        if coeffs.ndim != 1:
            raise ValueError(f"coeffs must be 1-D, got shape {coeffs.shape}")
        if not (np.issubdtype(coeffs.dtype, np.number)):
            raise ValueError(f"coeffs must be numbers, got dtype {coeffs.dtype}")
        if not np.all(np.isfinite(coeffs)):
            raise ValueError("shape coefficients contain non-finite values")
        degree, q = _check_degrees(degree, upsample)
        coeffs = coeffs.astype(complex if np.iscomplexobj(coeffs) else float)
        try:
            resample(coeffs, 0)
        except ValueError as err:
            raise ValueError(f"invalid coefficient array: {err}") from None
        _tail_check(coeffs, degree, truncation_tol, "coefficient array")
        return cls(resample(coeffs, degree), degree, upsample=q)

    # ------------------------------------------------------------------ geometry
    def _compute_geometry(self):
        grid = self.grid
        a = self.coeffs
        x = grid.points
        f = grid.synthesis(a)
        u = 1.0 + f
        if np.any(u.real <= 0.0):
            raise ValueError("1 + f <= 0 at a grid point: not a valid radial graph")
        g = grid.gradient(a)
        q = grid.hessian(a)
        lap_f = grid.synthesis(grid.laplacian_eigenvalues() * a)
        g2 = _dot(g, g)
        w = u * u + g2
        n_raw = x - g / u[:, None]
        n_abs = np.sqrt(w / (u * u))  # |n| = sqrt(n·n), n·n = W/u²
        N = n_raw / n_abs[:, None]
        gqg = np.einsum("ki,kij,kj->k", g, q, g)

        self.x, self.f, self.u, self.grad_f, self.hess_f, self.lap_f = x, f, u, g, q, lap_f
        self._g2, self._w = g2, w
        self.R = x * u[:, None]
        self.n_raw, self.n_abs, self.N = n_raw, n_abs, N
        self.J = u * u * n_abs
        self.weights = grid.weights * self.J
        self.H = -(2.0 - lap_f / u + g2 / w + gqg / (u * w)) / (2.0 * u * n_abs)

        # K = (cof(DN) x)·N / J with DN = Dn/|n| − n ⊗ (nᵀDn)/|n|³, Dn = P − Q/u + g gᵀ/u²
        proj = np.eye(3)[None] - x[:, :, None] * x[:, None, :]
        dn = proj - q / u[:, None, None] + g[:, :, None] * g[:, None, :] / (u * u)[:, None, None]
        ndn = np.einsum("ki,kij->kj", n_raw, dn)
        dN = dn / n_abs[:, None, None] - n_raw[:, :, None] * ndn[:, None, :] / (n_abs**3)[
            :, None, None]
        c1, c2, c3 = dN[:, :, 0], dN[:, :, 1], dN[:, :, 2]
        cof_x = (_cross(c2, c3) * x[:, :1] + _cross(c3, c1) * x[:, 1:2]
                 + _cross(c1, c2) * x[:, 2:3])
        self.K = _dot(cof_x, N) / self.J

    @property
    def projector(self):
        """Tangent projector ``I − N Nᵀ`` of the deformed surface, shape (n, 3, 3)."""
        return np.eye(3)[None] - self.N[:, :, None] * self.N[:, None, :]

    def tangent_map(self, t):
        """``dR(t) = (1+f) t + x (∇_S f · t)`` for unit-sphere tangent vectors t (n, 3)."""
        t = self._values(t, (3,))
        return self.u[:, None] * t + self.x * _dot(self.grad_f, t)[:, None]

    # ------------------------------------------------------------------ calculus
    def _values(self, values, trailing):
        values = np.asarray(values)
        if values.shape[:1 + len(trailing)] != (self.grid.n,) + trailing:
            want = (self.grid.n,) + trailing
            raise ValueError(f"expected values of shape {want} (+ trailing axes), "
                             f"got {values.shape}")
        return values

    def _project_tangent(self, s):
        """(1/u)(I − N Nᵀ) s for s of shape (n, 3, ...)."""
        N = self.N.reshape(self.N.shape + (1,) * (s.ndim - 2))
        u = self.u.reshape(self.u.shape + (1,) * (s.ndim - 1))
        ns = np.sum(N * s, axis=1, keepdims=True)
        return (s - N * ns) / u

    def surface_gradient(self, values):
        """Surface gradient ∇_Σ on the deformed surface of a scalar field (grid values).

        Parameters
        ----------
        values : array, shape (n,) or (n, k); real or complex

        Returns
        -------
        ndarray, shape (n, 3) or (n, 3, k): tangent to the deformed surface.
        """
        values = self._values(values, ())
        dgrid = self._dgrid
        s = dgrid.gradient(dgrid.analysis(values))
        return self._project_tangent(s)

    def surface_divergence(self, vectors):
        """Surface divergence div_Σ of an ambient vector field (n, 3) given on the grid.

        ``div_Σ V = tr((I − N Nᵀ) ∇_Σ V) = (1/u)(tr D − Nᵀ D N)``, ``D_ij = (∇_S V_i)_j``;
        the normal component of V contributes ``−2H V·N``.
        """
        vectors = self._values(vectors, (3,))
        if vectors.ndim != 2:
            raise ValueError(f"vectors must have shape (n, 3), got {vectors.shape}")
        dgrid = self._dgrid
        d = np.swapaxes(dgrid.gradient(dgrid.analysis(vectors)), 1, 2)  # (n, i, j)
        tr = np.trace(d, axis1=1, axis2=2)
        ndn = np.einsum("ki,kij,kj->k", self.N, d, self.N)
        return (tr - ndn) / self.u

    def laplace_beltrami(self, values):
        """Laplace–Beltrami operator Δ_Σ of the deformed surface on a scalar field (n,).

        The field is analysed with the grid's band limit q; Δ_Σ of that band-limited field
        is then exact pointwise (closed form in the module docstring, from the exact
        unit-sphere gradient and Hessian).
        """
        values = self._values(values, ())
        if values.ndim != 1:
            raise ValueError(f"values must have shape (n,), got {values.shape}")
        dgrid = self._dgrid
        g, u, w = self.grad_f, self.u, self._w
        # gᵀQ_h g (g tangent: the covariant Hessian), ∇_S h and Δ_S h from one set of
        # syntheses on this grid (SHGrid.hessian_along)
        gqhg, s, lap_h = dgrid.hessian_along(dgrid.analysis(values), g)
        c = _dot(g, s) / w
        gqg = np.einsum("ki,kij,kj->k", g, self.hess_f, g)
        return (lap_h - c * self.lap_f + c * u * self._g2 / w - (gqhg - c * gqg) / w) / (u * u)

    # ------------------------------------------------------------------ integrals
    def integrate(self, values):
        """``∫ values dA`` over the deformed surface (grid quadrature; leading axis n)."""
        values = self._values(values, ())
        return np.tensordot(self.weights, values, axes=(0, 0))

    def area(self):
        """Area ``∫ J d²x``."""
        return np.sum(self.weights)

    def volume(self):
        """Enclosed volume ``(1/3)∫ R·N dA = (1/3)∫ (1+f)³ d²x``."""
        return np.sum(self.grid.weights * self.u**3) / 3.0

    def evaluate(self, x):
        """f at arbitrary unit vectors x (n, 3), by its spherical-harmonic expansion.

        Raises
        ------
        ValueError
            x not of shape (n, 3), non-finite, or not unit vectors (to 1e-12).
        """
        x = np.asarray(x, dtype=float)
        if x.ndim != 2 or x.shape[1] != 3:
            raise ValueError(f"x must have shape (n, 3), got {x.shape}")
        if not np.all(np.isfinite(x)):
            raise ValueError("x contains non-finite values")
        if x.size and np.abs(np.einsum("ki,ki->k", x, x) - 1.0).max() > UNIT_VECTOR_TOL:
            raise ValueError("x must hold unit vectors (|x| = 1)")
        return self.grid.evaluate(self.coeffs, x)
