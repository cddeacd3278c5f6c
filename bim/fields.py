"""Spherical-harmonic transforms of fields on the solver's grids, real or complex.

Wrappers of the real transforms of :mod:`bim.quadrature` (scalar: ``synth``, ``proj``,
``synth_grad``; vector: ``vsh_synth``, ``vsh_proj``) that also take complex coefficients or
values (on their real view, real and imaginary parts as interleaved columns), the
grid-value helpers of the layer operators (Cartesian and VSH analysis and synthesis), and
the exact geometry of a radial graph from its coefficients (:func:`radial_geometry`).
"""

import numpy as np

from . import quadrature as qd
from .sh import degree_order

__all__ = ["cart_analysis", "cart_synthesis", "vsh_analysis", "vsh_synthesis",
           "radial_geometry"]


def _real_apply(fn, x, *args):
    """Apply a real-linear transform along the last (batch) axis to real or complex x
    (complex: on its real view, real and imaginary parts interleaved as columns)."""
    if np.iscomplexobj(x) and x.dtype == np.complex128:
        xc = np.ascontiguousarray(x)
        shape = xc.shape
        out = fn(*args, xc.view(float).reshape(shape[:-1] + (2 * shape[-1],)))
        return np.ascontiguousarray(out).view(complex)
    if np.iscomplexobj(x):
        B = x.shape[-1]
        out = fn(*args, np.concatenate([x.real, x.imag], axis=-1))
        return out[..., :B] + 1j * out[..., B:]
    return fn(*args, np.asarray(x, dtype=float))


def _synth(grid, table, a, few=None):
    return _real_apply(lambda g, t, y: qd.synth(g, t, y, few), a, grid, table)


def _synth_grad(grid, a, value=True, ws=None):
    """:func:`bim.quadrature.synth_grad` of real or complex coefficients a (ncoef, B):
    values (or None), ∂θ and (1/sinθ)∂φ, each (n, B) (``ws``: its reusable buffers)."""
    n = grid.nlat * grid.nphi
    if np.iscomplexobj(a):
        B = a.shape[1]
        out = _synth_grad(grid, np.concatenate([a.real, a.imag], axis=1), value, ws)
        return tuple(None if o is None else o[:, :B] + 1j * o[:, B:] for o in out)
    return tuple(None if o is None else o.reshape(n, -1)
                 for o in qd.synth_grad(grid, np.asarray(a, dtype=float), value, ws))


def _proj(grid, tableT, g):
    return _real_apply(lambda gr, t, y: qd.proj(gr, t, y), g, grid, tableT)


def _proj_layers_t(grid, wt, ns, nv, folded=False):
    """:func:`bim.quadrature.proj_layers_t` for real or complex weights (complex scalar
    columns: on the real view of the weights, one transform for both parts)."""
    if np.iscomplexobj(wt) and nv == 0 and wt.flags.c_contiguous:
        return qd.proj_layers_t(grid, wt.view(float), 2 * ns, 0, folded)[0].view(
            complex), None
    if np.iscomplexobj(wt):
        a, b = qd.proj_layers_t(grid, np.ascontiguousarray(wt.real), ns, nv, folded)
        c, d = qd.proj_layers_t(grid, np.ascontiguousarray(wt.imag), ns, nv, folded)
        return a + 1j * c, (None if b is None else b + 1j * d)
    return qd.proj_layers_t(grid, wt, ns, nv, folded)


def _real_view(a):
    """The real view of a complex array (real and imaginary parts interleaved along the
    last axis); real arrays as they are."""
    return a.view(a.real.dtype) if np.iscomplexobj(a) else a


def _proj_wigner_t(grid, wt, blocks, ws=None, folded=False):
    """:func:`bim.quadrature.proj_wigner_t` for real or complex weights (complex: on the
    real view, real and imaginary parts as interleaved columns; the blocks are real)."""
    if np.iscomplexobj(wt):
        wc = np.ascontiguousarray(wt)
        return qd.proj_wigner_t(grid, wc.view(float), blocks, ws, folded).view(complex)
    return qd.proj_wigner_t(grid, wt, blocks, ws, folded)


def _vsh_synth(grid, c):
    """c: (3, ncoef, B) real or complex -> (nlat, nphi, 3, B)."""
    if np.iscomplexobj(c):
        return _vsh_synth(grid, c.real) + 1j * _vsh_synth(grid, c.imag)
    return qd.vsh_synth(grid, c[0], c[1], c[2])


def _vsh_proj(grid, g):
    """g: (nlat, nphi, 3, B) -> (3, ncoef, B)."""
    if np.iscomplexobj(g):
        B = g.shape[-1]
        out = qd.vsh_proj(grid, np.concatenate([g.real, g.imag], axis=-1))
        return out[..., :B] + 1j * out[..., B:]
    return qd.vsh_proj(grid, np.asarray(g, dtype=float))


def cart_analysis(grid, values):
    """Cartesian components (n, 3) on ``grid`` -> SH coefficients (3, ncoef)."""
    v = np.asarray(values).reshape(grid.nlat, grid.nphi, 3) * grid.weights[:, :, None]
    return _proj(grid, grid.PT, v).T


def cart_synthesis(grid, coeffs):
    """(3, ncoef) -> (n, 3)."""
    return _synth(grid, grid.P, np.asarray(coeffs).T).reshape(-1, 3)


def vsh_analysis(grid, values):
    """Vector field (n, 3) -> VSH coefficients (3, ncoef) (orthogonal projection)."""
    v = np.asarray(values).reshape(grid.nlat, grid.nphi, 3, 1) * grid.weights[:, :, None, None]
    return _vsh_proj(grid, v)[..., 0]


def vsh_synthesis(grid, coeffs):
    """VSH coefficients (3, ncoef) -> vector field (n, 3)."""
    return _vsh_synth(grid, np.asarray(coeffs)[..., None])[..., 0].reshape(-1, 3)


def radial_geometry(grid, a_f):
    """Exact geometry of ``R = x(1 + f)`` on a grid from the coefficients of f.

    Parameters
    ----------
    grid : SphereGrid
    a_f : (ncoef, B) coefficients (B surfaces or rotated copies), real or complex.

    Returns
    -------
    rho (nlat, nphi, B), R, NJ, grad_f (nlat, nphi, 3, B), J (nlat, nphi, B)
    """
    rho = 1.0 + _synth(grid, grid.P, a_f)
    l_of = degree_order(grid.p)[0]
    sL = np.sqrt(l_of * (l_of + 1.0))
    zero = np.zeros_like(a_f)
    grad = _vsh_synth(grid, np.stack([zero, sL[:, None] * a_f, zero]))
    x = grid.points[..., None]
    R = x * rho[:, :, None, :]
    NJ = rho[:, :, None, :] * (R - grad)
    J = rho * np.sqrt(rho * rho + np.sum(grad * grad, axis=2))
    return rho, R, NJ, grad, J
