"""Term-by-term account of the Ca → ∞ growth rate: full and reduced vector fields, piece by piece.

At Ca → ∞ the TT branch's loss of stability is set by an O(κ̄) growth rate on top of a neutral
κ̄ = 0 dynamics (docs/FINDINGS.md §3.3), and the full equations' λ_c∞ lies about 3 above the
reduced model's. This module finds which part of the degree-2/4 dynamics makes that gap.

Shape space (both models): the reduced model's, ``f = f0 + ε f2 + ε² f4`` with the state
``c = [c2 (5), c4 (9)]`` of :mod:`reduced.basis` (orthonormal real harmonics, ``∫Y_a Y_b d²x
= δ_ab``). For the full equations f0 is fixed by the exact volume ``V = 4π/3``; the velocity
is solved by :func:`bim.solve` on this shape at the hydrodynamic degree ``hydro_degree``
(``≥ 4``; velocity and tension band-limited there), and ``∂t f`` is projected on degrees 2 and
4: ``dc2/dt = P2[∂t f]/ε``, ``dc4/dt = P4[∂t f]/ε²``. The degree-0 part of ``∂t f`` is slaved
to the volume and the degrees above 4 are dropped (the shape stays in the reduced model's
space); with ``hydro_degree = 4`` this is ``bim`` at degree 4.

Pieces. Both vector fields are linear in the imposed flow, the mean tension and the bending
rigidity, so per degree k = 2, 4::

    dc_k/dt = G_k(c) + Z0 Z_k(c) + κ̄ K_k(c)        (κ = κ̄/ε, Z̄ = Z0/ε)

* full: three solves with prescribed mean tension (docs/conventions.md §6 mode 2): the flow alone
  (G, κ = 0, Z̄ = 0), Z̄ = 1 alone, κ = 1 alone, scaled by 1/ε for Z and K;
* reduced: the paper's terms (:mod:`reduced.projections`), the b_i, d_i and the rotation
  ``−P_k[(∇f_k × x)·ω]`` in G_k, the Z0 slopes of a_i, c_i in Z_k, their κ̄ slopes in K_k.

The six pieces :data:`PIECES` ``G2, G4, Z2, Z4, K2, K4`` and the constraint that fixes Z0
(:data:`CONSTRAINTS`: the reduced model's ``N = 2∫f2² − (2ε/3)∫f2³ = 1`` or the full area
``A = 4π + Δ``; Z0 makes ``dC/dt = 0``) can each be taken from either model. A *hybrid* is
such a choice; the all-reduced hybrid is :class:`reduced.ReducedModel` exactly (tested), the
all-full one is the full equations on the reduced shape space. Swapping one piece at a time
and locating each hybrid's λ_c∞ (the zero of its growth rate Re σ/κ̄ along the TT branch)
attributes the gap to pieces.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from scipy.linalg import null_space

from reduced.units import eps_from_delta

__all__ = [
    "PIECES",
    "CONSTRAINTS",
    "Z_EVEN",
    "Hybrid",
    "full_pieces",
    "reduced_pieces",
    "hybrid_state",
    "hybrid_growth",
    "hybrid_lambda_c",
    "hybrid_fold_lambda",
    "constraint_lambda_c",
    "default_swaps",
    "swap_tasks",
    "swap_summary",
    "SWAP_DIRECTIONS",
]

PIECES = ("G2", "G4", "Z2", "Z4", "K2", "K4")
CONSTRAINTS = ("reduced", "reduced+f4", "full-f2", "full")
N2, N4 = 5, 9
#: state components even under z -> −z (the TT block): Y2 m = −2, 0, 2 and Y4 m = −4, −2, 0, 2, 4
Z_EVEN = (0, 2, 4, 5, 7, 9, 11, 13)
#: relative step of the Richardson-extrapolated central differences of the Jacobian (error
#: O(h⁴) in truncation; the round-off of the full pieces, ~1e-14/ε² per unit state, stays
#: below 1e-9 in the Jacobian at Δ ≥ 0.01)
JAC_STEP = 1e-3
#: Newton tolerance on the hybrid's residual (per unit of the state's rates)
NEWTON_TOL = 1e-11
#: grid degree (× 4) of the degree-4 shape's geometry: 16 integrates the volume's (1+f)³
#: (degree 12) exactly; the area's integrand is smooth, its quadrature spectrally accurate
GEOMETRY_UPSAMPLE = 4
#: volume residual (relative) at which f0's Newton iteration stops (rounding ~1e-16)
VOLUME_TOL = 1e-14


# ------------------------------------------------------------------ bases
@lru_cache(maxsize=8)
def _basis_maps(p):
    """(idx2, T2, idx4, T4): bim coefficient indices of degrees 2 and 4 and the matrices
    taking reduced-basis coefficients to bim's (orthogonal: both bases are orthonormal)."""
    from bim.sh import get_grid, lm_index
    from reduced.basis import eval_y2, eval_y4

    grid = get_grid(max(p, 4))
    pts = np.asarray(grid.points)
    y2, y4 = eval_y2(pts), eval_y4(pts)
    idx2 = np.array([lm_index(2, m) for m in range(-2, 3)])
    idx4 = np.array([lm_index(4, m) for m in range(-4, 5)])
    T2 = np.stack([grid.analysis(y2[:, m])[idx2] for m in range(N2)], axis=1)
    T4 = np.stack([grid.analysis(y4[:, m])[idx4] for m in range(N4)], axis=1)
    for T in (T2, T4):
        if not np.allclose(T.T @ T, np.eye(T.shape[0]), atol=1e-12):
            raise RuntimeError("reduced and bim bases are not related by an orthogonal map")
    return idx2, T2, idx4, T4


def _shape_coeffs(c, eps, p, f0):
    idx2, T2, idx4, T4 = _basis_maps(p)
    x = np.zeros((p + 1) ** 2)
    x[0] = f0 * math.sqrt(4.0 * math.pi)  # Y00 = 1/√(4π)
    x[idx2] = eps * (T2 @ c[:N2])
    x[idx4] = eps * eps * (T4 @ c[N2:])
    return x


def full_geometry(c, eps):
    """The full shape on the reduced shape space: f0 from ``V = 4π/3`` (Newton).

    Returns
    -------
    coeffs : (25,) bim coefficients of f (degree 4)
    area : float, the exact area
    grad_area : (14,) dA/dc at constant volume (f0 following)
    """
    from bim.linearisation import manifold_gradients
    from bim.surface import Surface

    c = np.asarray(c, dtype=float)
    f0 = -eps * eps * float(c[:N2] @ c[:N2]) / (4.0 * math.pi)
    v0 = 4.0 * math.pi / 3.0
    for _ in range(30):
        x = _shape_coeffs(c, eps, 4, f0)
        s = Surface(x, 4, upsample=GEOMETRY_UPSAMPLE * 4)
        gV, gA = manifold_gradients(s)
        r = s.volume() - v0
        if abs(r) < VOLUME_TOL * v0:
            break
        f0 -= r / (gV[0] * math.sqrt(4.0 * math.pi))
    else:
        raise ValueError(f"no f0 gives the volume 4π/3 (residual {r})")
    idx2, T2, idx4, T4 = _basis_maps(4)
    # ∂f/∂c_k = b_k + (∂f0/∂c_k) e0, ∂f0/∂c_k = −(gV·b_k)/(gV·e0)
    B = np.zeros((25, N2 + N4))
    B[idx2, :N2] = eps * T2
    B[idx4, N2:] = eps * eps * T4
    df0 = -(gV @ B) / gV[0]
    grad = gA @ B + gA[0] * df0
    return x, s.area(), grad


def full_pieces(c, delta, lam, hydro_degree=4, which=("G", "Z", "K")):
    """The full equations' pieces G, Z, K at state ``c`` (each (14,), per unit of flow, Z0, κ̄).

    Parameters
    ----------
    c : (14,) reduced-basis state; delta : Δ; lam : λ
    hydro_degree : int >= 4, the band limit of velocity and tension
    which : the pieces wanted (the others are not solved for)

    Returns
    -------
    dict with "G", "Z", "K" as asked, and "area", "grad_area" of the constraint
    """
    import bim
    from bim.flows import SHEAR
    from bim.sh import resample
    from bim.solver import ConvergenceWarning

    p = int(hydro_degree)
    if p < 4:
        raise ValueError(f"hydro_degree must be >= 4 (the shape has degree 4), got {p}")
    eps = eps_from_delta(delta)
    x4, area, grad = full_geometry(c, eps)
    out = {"area": area, "grad_area": grad}
    if not which:
        return out
    surf = bim.Surface(resample(x4, p), p)
    prep = bim.prepare(surf, float(lam))
    idx2, T2, idx4, T4 = _basis_maps(p)
    runs = {"G": dict(flow=SHEAR, kappa=0.0, tension_mean=0.0, scale=1.0),
            "Z": dict(flow=None, kappa=0.0, tension_mean=1.0, scale=1.0 / eps),
            "K": dict(flow=None, kappa=1.0, tension_mean=0.0, scale=1.0 / eps)}
    for name in which:
        kw = dict(runs[name])
        scale = kw.pop("scale")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            sol = bim.solve(surf, float(lam), prepared=prep, **kw)
        d = surf.grid.analysis(sol.dfdt)
        out[name] = scale * np.concatenate([T2.T @ d[idx2] / eps, T4.T @ d[idx4] / eps**2])
    return out


def reduced_pieces(c, delta, coeffs, omega_in_f4=True):
    """The reduced model's pieces G, Z, K at state ``c`` (each (14,)), N and dN/dc, and N with
    the next order's f4 terms (``norm_f4``, ``grad_norm_f4``).

    Parameters
    ----------
    c : (14,) state; delta : Δ; coeffs : reduced.CoefficientSet; omega_in_f4 : as in
    :class:`reduced.ReducedModel`
    """
    from reduced.basis import f2_matrix
    from reduced.coefficients import AFFINE_NAMES, PLAIN_NAMES
    from reduced.flows import decompose, simple_shear
    from reduced.model import ReducedModel
    from reduced.projections import project_terms

    c = np.asarray(c, dtype=float)
    eps = eps_from_delta(delta)
    S, Om = decompose(simple_shear())
    A = f2_matrix(c[:N2])
    M = S @ A
    om = Om + eps * np.array([M[1, 2] - M[2, 1], M[2, 0] - M[0, 2], M[0, 1] - M[1, 0]])
    t = project_terms(c[:N2], c[N2:], S, om)
    t4rot = t["rot f4"][1] if omega_in_f4 else project_terms(c[:N2], c[N2:], S, Om)["rot f4"][1]
    z = dict(zip(AFFINE_NAMES, coeffs.z0_parts, strict=True))
    k = dict(zip(AFFINE_NAMES, coeffs.kappa_parts, strict=True))
    b = dict(zip(PLAIN_NAMES, coeffs.plain, strict=True))
    e2 = eps * eps

    def p2(name):
        return t[name][0]

    def p4(name):
        return t[name][1]

    def aff2(a):
        return (a["a1"] * p2("f2") + eps * a["a2"] * p2("f2^2")
                + e2 * (a["a3"] * p2("f2^3") + a["a4"] * p2("f2 f4"))) / eps

    def aff4(a):
        return (eps * (a["c1"] * p4("f4") + a["c2"] * p4("f2^2"))
                + e2 * (a["c3"] * p4("f2^3") + a["c4"] * p4("f2 f4"))) / e2

    g2 = (b["b1"] * p2("E2") + eps * b["b2"] * p2("E2 f2")
          + e2 * (b["b3"] * p2("f2 di f2 di E2") + b["b4"] * p2("di f2 dij f2 dj E2")
                  + b["b5"] * p2("di f2 dij E2 dj f2") + b["b6"] * p2("E2 f4"))) / eps
    g2 = g2 - p2("rot f2")
    g4 = (eps * b["d1"] * p4("E2 f2")
          + e2 * (b["d2"] * p4("E2 f4") + b["d3"] * p4("f2^2 E2")
                  + b["d5"] * p4("f2 di f2 di E2"))) / e2 - t4rot
    model = ReducedModel(delta, coeffs=coeffs, kappa_bar=0.0, omega_in_f4=omega_in_f4)
    # N with the f4 part of the excess area at the next order (ReducedModel's area_f4)
    model4 = ReducedModel(delta, coeffs=coeffs, kappa_bar=0.0, omega_in_f4=omega_in_f4,
                          area_f4=True)
    return {"G": np.concatenate([g2, g4]), "Z": np.concatenate([aff2(z), aff4(z)]),
            "K": np.concatenate([aff2(k), aff4(k)]),
            "norm": model.excess_area_norm(c), "grad_norm": model.excess_area_gradient(c),
            "norm_f4": model4.excess_area_norm(c), "grad_norm_f4": model4.excess_area_gradient(c)}


# ------------------------------------------------------------------ hybrids
@dataclass
class Hybrid:
    """A vector field on the reduced shape space with each piece from one model.

    Attributes
    ----------
    delta, lam, kappa_bar : parameters (κ = κ̄/ε, Z̄ = Z0/ε)
    full : frozenset of :data:`PIECES` taken from the full equations (the rest reduced)
    constraint : how Z0 is fixed: "reduced" (dN/dt = 0, state on N = 1), "reduced+f4" (N
        with the f4 part of the excess area at the next order added,
        ``N + ε²(9∫f4² − 2∫f2² f4) = 1``; analytic, no full solve), "full" (dA/dt = 0,
        state on A = 4π + Δ) or "full-f2" (Z0 from the exact area's gradient with its f4
        components dropped, state on A = 4π + Δ: the area's f2 content to all orders, without
        the f4 content that N leaves out)
    hydro_degree : band limit of the full solves
    omega_in_f4 : the reduced model's option
    """

    delta: float
    lam: float
    kappa_bar: float
    full: frozenset = field(default_factory=frozenset)
    constraint: str = "reduced"
    hydro_degree: int = 4
    omega_in_f4: bool = True

    def __post_init__(self):
        self.delta = float(self.delta)
        self.lam = float(self.lam)
        self.kappa_bar = float(self.kappa_bar)
        if not (0.0 < self.delta < 4.0 * math.pi):
            raise ValueError(f"excess area delta must be in (0, 4π), got {self.delta}")
        if not (math.isfinite(self.lam) and self.lam >= 0.0):
            raise ValueError(f"lam must be finite and >= 0, got {self.lam}")
        if not (math.isfinite(self.kappa_bar) and self.kappa_bar > 0.0):
            raise ValueError(f"kappa_bar must be finite and > 0, got {self.kappa_bar}")
        self.full = frozenset(self.full)
        bad = self.full - set(PIECES)
        if bad:
            raise ValueError(f"unknown pieces {sorted(bad)}; choose from {PIECES}")
        if self.constraint not in CONSTRAINTS:
            raise ValueError(f"constraint must be one of {CONSTRAINTS}, got {self.constraint!r}")
        from reduced.coefficients import CoefficientSet

        self.coeffs = CoefficientSet.paper(self.lam)
        self.eps = eps_from_delta(self.delta)

    @property
    def label(self):
        parts = sorted(self.full, key=PIECES.index)
        s = "+".join(parts) if parts else "none"
        return f"full {s}, {self.constraint} constraint"

    def target(self):
        """The constraint's value on the manifold."""
        return 1.0 if self.constraint.startswith("reduced") else 4.0 * math.pi + self.delta

    def evaluate(self, c):
        """(dc/dt (14,), Z0, constraint value, constraint gradient (14,)) at state ``c``."""
        c = np.asarray(c, dtype=float)
        red = reduced_pieces(c, self.delta, self.coeffs, self.omega_in_f4)
        which = tuple(sorted({p[0] for p in self.full}))
        ful = (full_pieces(c, self.delta, self.lam, self.hydro_degree, which)
               if which or self.constraint.startswith("full") else {})
        sl = {"2": slice(0, N2), "4": slice(N2, N2 + N4)}
        pieces = {}
        for kind in "GZK":
            v = np.empty(N2 + N4)
            for deg, s in sl.items():
                src = ful if kind + deg in self.full else red
                v[s] = src[kind][s]
            pieces[kind] = v
        if self.constraint == "reduced":
            C, g = red["norm"], red["grad_norm"]
        elif self.constraint == "reduced+f4":
            C, g = red["norm_f4"], red["grad_norm_f4"]
        else:
            C, g = ful["area"], ful["grad_area"].copy()
            if self.constraint == "full-f2":
                g[N2:] = 0.0
        base = pieces["G"] + self.kappa_bar * pieces["K"]
        den = float(g @ pieces["Z"])
        if den == 0.0:
            raise ValueError("Z0 undetermined: the constraint does not see the tension")
        z0 = -float(g @ base) / den
        return base + z0 * pieces["Z"], z0, C, g


def _jacobian(h, c, cols):
    """Richardson-extrapolated central differences of dc/dt over the state components
    ``cols`` (rows: all 14)."""
    J = np.empty((N2 + N4, len(cols)))
    for j, k in enumerate(cols):
        step = JAC_STEP * max(1.0, abs(c[k]))
        d = []
        for hh in (step, 2 * step):
            cp, cm = c.copy(), c.copy()
            cp[k] += hh
            cm[k] -= hh
            d.append((h.evaluate(cp)[0] - h.evaluate(cm)[0]) / (2 * hh))
        J[:, j] = (4.0 * d[0] - d[1]) / 3.0
    return J


def hybrid_state(h, guess, max_iter=12):
    """TT fixed point of the hybrid ``h`` (z-even block) by Gauss-Newton on
    ``[dc/dt = 0, C(c) = target]`` from ``guess`` (14,).

    Returns
    -------
    dict with c, z0, residual, iterations, jacobian (8x8 z-even), constraint gradient
    """
    cols = list(Z_EVEN)
    c = np.array(guess, dtype=float)
    c[[k for k in range(N2 + N4) if k not in cols]] = 0.0
    for it in range(1, max_iter + 1):
        f, z0, C, g = h.evaluate(c)
        scale = max(1.0, float(np.abs(f).max()))
        res = max(float(np.abs(f).max()), abs(C - h.target()))
        J = _jacobian(h, c, cols)
        if res < NEWTON_TOL * scale:
            return {"c": c, "z0": z0, "residual": res, "iterations": it,
                    "jacobian": J[cols], "grad": g[cols]}
        A = np.vstack([J[cols], g[cols][None, :]])
        r = np.concatenate([f[cols], [C - h.target()]])
        dx = np.linalg.lstsq(A, -r, rcond=None)[0]
        c[cols] += dx
    raise ValueError(f"no TT state of the hybrid ({h.label}) at λ = {h.lam}: "
                     f"residual {res:.2e} after {max_iter} Newton steps")


def hybrid_growth(h, guess):
    """TT state and spectrum of a hybrid: the eigenvalues on the constraint's tangent space
    (z-even block), largest real part first, and ``re_over_kappa_bar`` of the leading one."""
    st = hybrid_state(h, guess)
    Q = null_space(st["grad"][None, :])
    ev = np.linalg.eigvals(Q.T @ st["jacobian"] @ Q)
    ev = ev[np.argsort(-ev.real, kind="stable")]
    st.update(eigenvalues=ev, re_over_kappa_bar=float(ev[0].real) / h.kappa_bar,
              frequency=float(abs(ev[0].imag)))
    return st


def _reduced_guess(delta, lam, kappa_bar, require_stable=False):
    from reduced.stability import tt_state

    fp = tt_state(delta, lam, kappa_bar, require_stable=require_stable)
    if not fp.converged:
        raise ValueError(f"no reduced TT state at Δ = {delta}, λ = {lam}, κ̄ = {kappa_bar}")
    return fp.c


def hybrid_lambda_c(delta, kappa_bar, full=(), constraint="reduced", hydro_degree=4,
                    bracket=None, guess=None, xtol=1e-3, max_evals=16, omega_in_f4=True):
    """λ_c∞ of a hybrid: the zero of its growth rate Re σ/κ̄ along the TT branch.

    Parameters
    ----------
    delta, kappa_bar : parameters (the branch beyond the inclination collapse, κ̄ small)
    full, constraint, hydro_degree, omega_in_f4 : the hybrid (:class:`Hybrid`)
    bracket : (lo, hi) starting λ pair for the secant (default ±4% of the reduced model's
        λ_c at κ̄, :func:`reduced.stability.lambda_c_at_kappa`)
    guess : a (14,) state near the branch at ``bracket[0]`` (default the reduced TT state)
    xtol : absolute tolerance in λ; max_evals : cap on the states solved

    Returns
    -------
    dict: lambda_c, last_step (the secant's last λ step, below ``xtol``), points
    [(λ, Re σ/κ̄, frequency, z0)], evaluations, seconds
    """
    t0 = time.perf_counter()
    if bracket is None:
        from reduced.stability import lambda_c_at_kappa

        lr = lambda_c_at_kappa(delta, kappa_bar).lambda_c
        bracket = (0.96 * lr, 1.04 * lr)
    lo, hi = (float(x) for x in bracket)
    state = {"c": _reduced_guess(delta, lo, kappa_bar) if guess is None else np.asarray(guess)}
    points = []

    def g(lam):
        if len(points) >= max_evals:
            raise ValueError(f"hybrid λ_c: no convergence in {max_evals} states")
        h = Hybrid(delta, lam, kappa_bar, frozenset(full), constraint, hydro_degree,
                   omega_in_f4)
        near = min(points, key=lambda p: abs(p[0] - lam))[4] if points else state["c"]
        st = hybrid_growth(h, near)
        points.append((lam, st["re_over_kappa_bar"], st["frequency"], st["z0"], st["c"]))
        return st["re_over_kappa_bar"]

    # secant iteration (g is smooth and nearly linear in λ near its zero)
    glo, ghi = g(lo), g(hi)
    while True:
        if ghi == glo:
            raise ValueError("hybrid λ_c: the growth rate does not change along the branch")
        new = hi - ghi * (hi - lo) / (ghi - glo)
        span = abs(hi - lo)  # at most three spans beyond the last pair, on either side
        new = min(max(new, min(lo, hi) - 3 * span), max(lo, hi) + 3 * span)
        step = abs(new - hi)
        lo, glo, hi, ghi = hi, ghi, new, g(new)
        if step < xtol:
            break
    lam_c = hi
    pts = sorted(points)
    return {"lambda_c": float(lam_c), "last_step": float(step),
            "points": [[float(p[0]), float(p[1]), float(p[2]), float(p[3])] for p in pts],
            "evaluations": len(points), "seconds": time.perf_counter() - t0}


#: the swaps of :func:`swap_tasks`: (name, full pieces, constraint, direction); "into
#: reduced" rows put the full version of one part into the reduced model, "out of full"
#: rows put the reduced version of one part into the full equations
def default_swaps():
    rows = [("reduced", (), "reduced", "base"), ("full", PIECES, "full", "base"),
            ("constraint", (), "full", "into reduced"),
            ("constraint (f2 part)", (), "full-f2", "into reduced"),
            ("constraint (analytic ε⁴ f4 terms)", (), "reduced+f4", "into reduced")]
    rows += [(p, (p,), "reduced", "into reduced") for p in PIECES]
    rows += [("all six pieces", PIECES, "reduced", "into reduced")]
    rows += [("constraint", PIECES, "reduced", "out of full"),
             ("constraint (f4 part)", PIECES, "full-f2", "out of full"),
             ("constraint (beyond the analytic ε⁴ f4 terms)", PIECES, "reduced+f4",
              "out of full")]
    rows += [(p, tuple(q for q in PIECES if q != p), "full", "out of full") for p in PIECES]
    return rows


SWAP_DIRECTIONS = ("base", "into reduced", "out of full")


def swap_tasks(deltas, kappa_bar, hydro_degree=4, swaps=None):
    """Inputs of :func:`hybrid_lambda_c` (one task per Δ and swap) and their labels."""
    swaps = default_swaps() if swaps is None else swaps
    tasks, labels = [], []
    for d in deltas:
        for name, full, constraint, direction in swaps:
            tasks.append({"delta": float(d), "kappa_bar": float(kappa_bar),
                          "full": list(full), "constraint": constraint,
                          "hydro_degree": int(hydro_degree)})
            labels.append({"name": name, "direction": direction})
    return tasks, labels


def swap_summary(rows):
    """Per Δ: the gap λ_c(full) − λ_c(reduced) and each swap's share of it.

    An "into reduced" swap's shift is λ_c(hybrid) − λ_c(reduced); an "out of full" swap's is
    λ_c(full) − λ_c(hybrid) (what the part brings to the full equations' value). Returns
    ``{Δ: {"reduced", "full", "gap", "shifts": {direction: {name: (shift, share)}}}}``.
    """
    out = {}
    for d in sorted({r["delta"] for r in rows}):
        rs = [r for r in rows if r["delta"] == d]
        base = {r["name"]: r["lambda_c"] for r in rs if r["direction"] == "base"}
        if not {"reduced", "full"} <= set(base):
            continue
        gap = base["full"] - base["reduced"]
        shifts = {}
        for r in rs:
            if r["direction"] == "into reduced":
                s = r["lambda_c"] - base["reduced"]
            elif r["direction"] == "out of full":
                s = base["full"] - r["lambda_c"]
            else:
                continue
            shifts.setdefault(r["direction"], {})[r["name"]] = (s, s / gap)
        out[d] = {"reduced": base["reduced"], "full": base["full"], "gap": gap,
                  "shifts": shifts}
    return out


def hybrid_fold_lambda(delta, kappa_bar, full=(), constraint="reduced", hydro_degree=4,
                       lam_start=None, step=None, xtol=1e-4, omega_in_f4=True):
    """λ of the fold where a hybrid's TT branch ends (the Ca → 0 loss of stability).

    The branch is followed upwards from ``lam_start`` (default 0.97 × the reduced model's
    λ_c at κ̄) in steps ``step`` (default 0.5% of it), each state by Newton from the last;
    the first λ without a state, or with a non-negative real leading eigenvalue, ends it, and
    the end is bisected to ``xtol``. Returns dict: lambda_c, last (Re σ of the last stable
    state), steps, seconds.
    """
    t0 = time.perf_counter()
    if lam_start is None:
        from reduced.stability import lambda_c_at_kappa

        lam_start = 0.97 * lambda_c_at_kappa(delta, kappa_bar).lambda_c
    step = 0.005 * lam_start if step is None else float(step)
    # at large κ̄ Newton from the LOT state can land on an unstable fixed point
    c = _reduced_guess(delta, lam_start, kappa_bar, require_stable=True)

    def stable_state(lam, guess):
        h = Hybrid(delta, lam, kappa_bar, frozenset(full), constraint, hydro_degree,
                   omega_in_f4)
        try:
            st = hybrid_growth(h, guess)
        except ValueError:
            return None
        if st["eigenvalues"][0].real >= 0 or np.abs(st["c"] - guess).max() > 0.05:
            return None  # unstable, or a jump to another state
        return st

    lo, st_lo = float(lam_start), stable_state(lam_start, c)
    if st_lo is None:
        raise ValueError(f"no stable TT state of the hybrid at λ = {lam_start}")
    n = 0
    while True:
        n += 1
        st = stable_state(lo + step, st_lo["c"])
        if st is None:
            hi = lo + step
            break
        lo, st_lo = lo + step, st
        if n > 400:
            raise ValueError("hybrid fold: no end of the branch within 400 steps")
    while hi - lo > xtol:
        mid = 0.5 * (lo + hi)
        st = stable_state(mid, st_lo["c"])
        if st is None:
            hi = mid
        else:
            lo, st_lo = mid, st
    return {"lambda_c": 0.5 * (lo + hi), "bracket": [lo, hi],
            "last": float(st_lo["eigenvalues"][0].real), "steps": n,
            "seconds": time.perf_counter() - t0}


def constraint_lambda_c(delta, kappa_bar, limit, constraint="reduced"):
    """λ_c at one κ̄ of the reduced model with the constraint ``constraint`` (no full solve):
    the Hopf zero of Re σ/κ̄ for ``limit = "cainf"``, the fold for ``limit = "ca0"``.

    A pure task for the sweep layer; a failure is returned as ``{"failure": message}``.
    """
    if limit not in ("ca0", "cainf"):
        raise ValueError(f"limit must be 'ca0' or 'cainf', got {limit!r}")
    try:
        if limit == "cainf":
            r = hybrid_lambda_c(delta, kappa_bar, (), constraint)
        else:
            r = hybrid_fold_lambda(delta, kappa_bar, (), constraint)
    except ValueError as exc:
        return {"failure": f"{type(exc).__name__}: {exc}"}
    return {"lambda_c": r["lambda_c"], "seconds": r["seconds"]}
