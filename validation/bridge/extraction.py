"""Every coefficient of the paper extracted from Taylor coefficients of F2_num, F4_num in ε.

Linearity separates the parts (docs/conventions.md section 8): at a fixed shape the solver's ∂t f
is linear in (κ, Z̄, G), so F_num = κ̄·F^κ(ε) + Z0·F^Z(ε) + F^G(ε) with three solves per shape
("kappa" part at κ̄ = 1, Z0 = 0, no flow; "z0" part at Z0 = 1; "flow" part at κ̄ = Z0 = 0 with the
flow G). The Taylor coefficients of each part (a Cauchy integral, :mod:`validation.bridge.orders`)
are then fitted, order by order, by least squares over random states and flows against the paper's
ansatz:

=========  ==========================================  ===========================================
order      F2                                          F4
=========  ==========================================  ===========================================
0          a1 f2 + b1 E2                               (nothing: must vanish)
1          a2 f2² + b2 E2 f2                           c1 f4 + c2 f2² + d1 E2 f2
2          a3 f2³ + a4 f2 f4 + b3 f2∂f2·∂E2            c3 f2³ + c4 f2 f4 + d2 f4 E2 + d3 f2² E2
           + b4 ∂f2·∂∂f2·∂E2 + b5 ∂f2·∂∂E2·∂f2          + d5 f2 ∂E2·∂f2
           + b6 E2 f4
=========  ==========================================  ===========================================

(all projected with P_2 / P_4). The split of the order-2 flow terms of F2 between b3..b5 and the
ω-correction of Df2/Dt is the paper's convention: F2_num is defined with the paper's ω.

The data source is a *sampler* ``sampler(state, eps, part, flow) -> (F2, F4)``, so the same
pipeline runs on the full solver (:func:`bim_sampler`) or on a reduced model with a known
coefficient set (:func:`reduced_sampler`, used to test that the pipeline finds planted errors).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from reduced.coefficients import AFFINE_NAMES, PLAIN_NAMES, CoefficientSet
from reduced.flows import decompose
from reduced.projections import project_terms
from validation.bridge.orders import circle_points, taylor_coefficients
from validation.bridge.projection import ShapeState, full_projections, reduced_projections

__all__ = [
    "PARTS",
    "ANSATZ",
    "bim_sampler",
    "reduced_sampler",
    "sample_taylor",
    "extract",
    "ExtractionResult",
    "random_flow",
    "FIT_CONDITION_MAX",
    "FIT_RESIDUAL_TOL",
    "MIN_EXTRACTION_DEGREE",
    "ExtractionError",
]

#: largest condition number of a fit matrix accepted by :func:`extract`. The solver's data carry
#: relative noise of about 1e-13 and a fit amplifies it by up to the condition number, so 1e4
#: keeps the coefficients to ~1e-9, below the verdict thresholds used (1e-8 and above). Measured:
#: 49 for every block with 2 random states and 2 flows (the same for 1 state and 1 flow).
FIT_CONDITION_MAX = 1e4
#: fit residual (relative to the part's data scale) above which the data do not follow the
#: paper's ansatz, so the block's coefficients are neither confirmed nor refuted ("undetermined").
#: Measured: 2e-13..5e-13 at p = 5..12 for every λ tried; 0.26..0.28 at p = 4 (under-resolved).
FIT_RESIDUAL_TOL = 1e-9
#: lowest solver degree at which the orders 0..2 of F2, F4 come out exact (measured: p = 4 gives
#: errors of order one and fit residuals of 0.27, p = 5..12 agree with the appendix to 4e-12).
#: Below it :func:`bim_sampler` refuses to run.
MIN_EXTRACTION_DEGREE = 5


class ExtractionError(ValueError):
    """The extraction cannot decide: an ill-conditioned fit (too few or degenerate states)."""

PARTS = ("kappa", "z0", "flow")

#: (part, equation, order) -> list of (coefficient name, term name in reduced.projections).
#: The affine coefficients appear in the "kappa" and "z0" parts (their two parts), the others in
#: the "flow" part. "self" stands for the state's own f2 (F2) or f4 (F4).
ANSATZ = {
    ("affine", "F2", 0): [("a1", "self")],
    ("affine", "F2", 1): [("a2", "f2^2")],
    ("affine", "F2", 2): [("a3", "f2^3"), ("a4", "f2 f4")],
    ("affine", "F4", 0): [],
    ("affine", "F4", 1): [("c1", "self"), ("c2", "f2^2")],
    ("affine", "F4", 2): [("c3", "f2^3"), ("c4", "f2 f4")],
    ("flow", "F2", 0): [("b1", "E2")],
    ("flow", "F2", 1): [("b2", "E2 f2")],
    ("flow", "F2", 2): [("b3", "f2 di f2 di E2"), ("b4", "di f2 dij f2 dj E2"),
                        ("b5", "di f2 dij E2 dj f2"), ("b6", "E2 f4")],
    ("flow", "F4", 0): [],
    ("flow", "F4", 1): [("d1", "E2 f2")],
    ("flow", "F4", 2): [("d2", "E2 f4"), ("d3", "f2^2 E2"), ("d5", "f2 di f2 di E2")],
}


def random_flow(rng) -> np.ndarray:
    """A random traceless velocity gradient with strain and rotation parts of order one."""
    G = rng.standard_normal((3, 3))
    return G - np.trace(G) / 3.0 * np.eye(3)


def _part_inputs(part, flow):
    """(κ̄, Z0, flow) of one linear part: κ̄ = 1, Z0 = 1 or the flow alone."""
    kb, z0 = {"kappa": (1.0, 0.0), "z0": (0.0, 1.0), "flow": (0.0, 0.0)}[part]
    return kb, z0, (flow if part == "flow" else np.zeros((3, 3)))


def bim_sampler(lam, degree, solve_kw=None, reuse=True):
    """Sampler running the full solver at viscosity contrast ``lam`` and degree ``degree``.

    With ``reuse`` the operators of each shape (state, ε) are assembled once and shared by the
    parts and flows (the cache holds the shapes of the current state only).

    Raises
    ------
    ValueError
        For ``degree < MIN_EXTRACTION_DEGREE`` (the orders 0..2 are not resolved there).
    """
    if int(degree) != degree or degree < MIN_EXTRACTION_DEGREE:
        raise ValueError(f"solver degree p = {degree} is too small for the coefficient "
                         f"extraction: the orders 0..2 of F2, F4 need p >= "
                         f"{MIN_EXTRACTION_DEGREE} (at p = 4 the errors are of order one)")
    cache = {} if reuse else None
    current = {"state": None}

    def sampler(state, eps, part, flow):
        if cache is not None and current["state"] is not state:
            cache.clear()
            current["state"] = state
        kb, z0, G = _part_inputs(part, flow)
        r = full_projections(state, eps, lam, kb, z0, G, degree, solve_kw=solve_kw, cache=cache)
        return r["F2"], r["F4"]

    return sampler


def reduced_sampler(coeffs: CoefficientSet):
    """Sampler evaluating the reduced model's P2[F2], P4[F4] with the set ``coeffs``."""

    def sampler(state, eps, part, flow):
        kb, z0, G = _part_inputs(part, flow)
        r = reduced_projections(state, eps, coeffs, kb, z0, G)
        return r["F2"], r["F4"]

    return sampler


def sample_taylor(sampler, state, part, flow, radius, n_points, n_orders=3, conjugate=True):
    """Taylor coefficients (orders 0..n_orders-1) of F2 and F4 of one part at one state.

    With ``conjugate=True`` only the points with Im ε >= 0 are solved and the others filled by
    ``F(conj ε) = conj F(ε)`` (the equations are real for real ε): half the solves. The
    imaginary-part noise estimate of :class:`validation.bridge.orders.TaylorResult` then vanishes by
    construction and the M-vs-M/2 estimate remains.
    """
    pts = circle_points(radius, n_points)
    M = len(pts)
    vals = [None] * M
    for j in range(M):
        if conjugate and j > M // 2:
            vals[j] = np.conj(vals[M - j])
        else:
            vals[j] = np.concatenate(sampler(state, pts[j], part, flow))
    return taylor_coefficients(np.array(vals), pts, n_orders)


def _term_vectors(state, S):
    t = project_terms(state.c2, state.c4, S)
    t["self"] = (state.c2, state.c4)
    return t


@dataclass
class ExtractionResult:
    """Extracted coefficients with their fit diagnostics.

    Attributes
    ----------
    values : dict
        name -> value for b_i, d_i; name -> (z0_part, kappa_part) for a_i, c_i.
    residual : dict
        (part, equation, order) -> least-squares residual ‖Ax − y‖ relative to the largest data
        norm ‖y‖ of the same part over all equations and orders (so a block whose data vanishes
        with its coefficient, like b2 at λ = 2, is judged on the part's scale), or, when the
        ansatz is empty (F4 at order 0), the data norm on that scale.
    taylor_error : float
        Largest Cauchy error estimate over all samples (absolute).
    condition : dict
        (part, equation, order) -> condition number of the fit matrix (each at most
        :data:`FIT_CONDITION_MAX`, checked by :func:`extract`).
    blocks : dict
        coefficient name -> the (part, equation, order) fits that determined it.
    """

    values: dict = field(default_factory=dict)
    residual: dict = field(default_factory=dict)
    taylor_error: float = 0.0
    condition: dict = field(default_factory=dict)
    blocks: dict = field(default_factory=dict)

    def fit_residual(self, name) -> float:
        """Largest residual of the fits that determined coefficient ``name``."""
        return max(self.residual[k] for k in self.blocks[name])

    def coefficient_set(self, lam, source="full solver") -> CoefficientSet:
        """The extracted values as a :class:`reduced.coefficients.CoefficientSet` (all needed)."""
        return CoefficientSet.from_dict(lam, self.values, source=source)


def extract(sampler, n_states=4, n_flows=2, radius=0.1, n_points=16, max_order=2, seed=0,
            progress=None, states=None):
    """Fit the paper's coefficients from Taylor coefficients of a sampler's F2, F4.

    Parameters
    ----------
    sampler : callable
        ``sampler(state, eps, part, flow) -> (F2 (5,), F4 (9,))`` (complex ε).
    n_states, n_flows : int
        Random states (seeded) and random flows per state used in the least-squares fits.
    radius, n_points : float, int
        Cauchy circle ``|ε| = radius`` with n_points points.
    max_order : {0, 1, 2}
        Highest order fitted (orders 0 and 1 only: ``max_order=1``).
    progress : callable, optional
        Called as ``progress(done, total)`` after each sample.
    states : sequence of ShapeState, optional
        The states to use instead of ``n_states`` random ones (the flows stay random).

    Returns
    -------
    ExtractionResult

    Raises
    ------
    ExtractionError
        When a fit matrix has a condition number above :data:`FIT_CONDITION_MAX` (too few or
        degenerate states: the coefficients would carry amplified noise).
    """
    if max_order not in (0, 1, 2):
        raise ValueError("max_order must be 0, 1 or 2")
    if states is None and (int(n_states) != n_states or n_states < 1):
        raise ValueError(f"n_states must be a positive integer, got {n_states}")
    if int(n_flows) != n_flows or n_flows < 1:
        raise ValueError(f"n_flows must be a positive integer, got {n_flows}")
    rng = np.random.default_rng(seed)
    given = None if states is None else list(states)
    if given is not None:
        n_states = len(given)
    n_orders = max_order + 1
    rows = {}  # (part, eq, order) -> list of (A rows, y)
    total = n_states * (2 + n_flows)
    done = 0
    taylor_err = 0.0
    for i in range(n_states):
        state = ShapeState.random(rng) if given is None else given[i]
        for part in PARTS:
            flows = [random_flow(rng) for _ in range(n_flows)] if part == "flow" else [None]
            for G in flows:
                S = decompose(G)[0] if G is not None else np.zeros((3, 3))
                tr = sample_taylor(sampler, state, part, G, radius, n_points, n_orders)
                taylor_err = max(taylor_err, float(tr.error.max()))
                terms = _term_vectors(state, S)
                kind = "flow" if part == "flow" else "affine"
                for order in range(n_orders):
                    for eq, sl, k in (("F2", slice(0, 5), 0), ("F4", slice(5, 14), 1)):
                        names = ANSATZ[(kind, eq, order)]
                        y = tr.coeffs[order][sl]
                        A = (np.stack([terms[t][k] for _, t in names], axis=1) if names
                             else np.zeros((y.size, 0)))
                        rows.setdefault((part, eq, order), []).append((A, y))
                done += 1
                if progress is not None:
                    progress(done, total)

    res = ExtractionResult(taylor_error=taylor_err)
    affine = {}
    scale = {}
    for (part, _, _), blocks in rows.items():
        y = np.concatenate([b[1] for b in blocks])
        scale[part] = max(scale.get(part, 0.0), float(np.linalg.norm(y)))
    for (part, eq, order), blocks in rows.items():
        A = np.concatenate([b[0] for b in blocks])
        y = np.concatenate([b[1] for b in blocks])
        kind = "flow" if part == "flow" else "affine"
        names = [n for n, _ in ANSATZ[(kind, eq, order)]]
        sc = scale[part] if scale[part] > 0 else 1.0
        if not names:
            res.residual[(part, eq, order)] = float(np.linalg.norm(y)) / sc
            continue
        cond = float(np.linalg.cond(A))
        if not cond <= FIT_CONDITION_MAX:
            raise ExtractionError(
                f"ill-conditioned fit of {', '.join(names)} ({part} part, {eq}, order {order}):"
                f" condition number {cond:.1e} > FIT_CONDITION_MAX = {FIT_CONDITION_MAX:.0e};"
                f" use more (or less degenerate) states or flows")
        x, *_ = np.linalg.lstsq(A, y, rcond=None)
        res.residual[(part, eq, order)] = float(np.linalg.norm(A @ x - y)) / sc
        res.condition[(part, eq, order)] = cond
        for n in names:
            res.blocks.setdefault(n, []).append((part, eq, order))
        for n, v in zip(names, x, strict=True):
            if part == "flow":
                res.values[n] = float(v)
            else:
                affine.setdefault(n, [0.0, 0.0])[0 if part == "z0" else 1] = float(v)
    for n, (z, k) in affine.items():
        res.values[n] = (z, k)
    return res


def compare(result: ExtractionResult, reference: CoefficientSet, rel_tol: float,
            residual_tol: float = FIT_RESIDUAL_TOL):
    """Per-coefficient comparison with a reference set, with a verdict.

    The verdict is "undetermined" when a fit that determined the coefficient has a residual
    above ``residual_tol`` (the data do not follow the ansatz: the solver degree is too low, or
    a term is missing), else "REFUTED" when the relative difference exceeds ``rel_tol``, else
    "confirmed".

    Returns
    -------
    dict name -> {"extracted", "paper", "rel_diff", "verdict", "flagged" (verdict is
    "REFUTED"), "fit_residual", and for affine ones "z0_part", "kappa_part"}; ``rel_diff`` is
    relative to the largest of the reference's parts (so a part that vanishes in the reference
    is compared on the scale of the coefficient).
    """
    ref = reference.to_dict()["coefficients"]
    out = {}

    def verdict(d, resid):
        if not resid <= residual_tol:
            return "undetermined"
        return "REFUTED" if d > rel_tol else "confirmed"

    for name, val in result.values.items():
        resid = result.fit_residual(name) if name in result.blocks else 0.0
        if name in AFFINE_NAMES:
            rz, rk = ref[name]["z0_part"], ref[name]["kappa_part"]
            scale = max(abs(rz), abs(rk))
            d = max(abs(val[0] - rz), abs(val[1] - rk)) / scale
            v = verdict(d, resid)
            out[name] = {"extracted": {"z0_part": val[0], "kappa_part": val[1]},
                         "paper": {"z0_part": rz, "kappa_part": rk},
                         "z0_part": val[0], "kappa_part": val[1],
                         "rel_diff": d, "verdict": v, "flagged": v == "REFUTED",
                         "fit_residual": resid}
        elif name in PLAIN_NAMES:
            r = ref[name]
            # a reference that vanishes (b2 at λ = 2) is compared absolutely
            d = abs(val - r) / abs(r) if r != 0 else abs(val)
            v = verdict(d, resid)
            out[name] = {"extracted": val, "paper": r, "rel_diff": d, "verdict": v,
                         "flagged": v == "REFUTED", "absolute": r == 0, "fit_residual": resid}
    return out
