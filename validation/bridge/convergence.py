"""ε-convergence of the reduced model towards the full equations.

For random states, flows and parameters, the full solver's ``F2_num``, ``F4_num``
(:func:`validation.bridge.projection.full_projections`) are compared with the reduced model's
``P_2[F2]``, ``P_4[F4]`` over a range of ε. The theory claims both differences are O(ε³); the fitted
log-log slope measures the exponent. The same study with the theory truncated one order lower
(the ε² terms dropped) must give exponent 2: this proves the study can see a missing order.
"""

from __future__ import annotations

import numpy as np

from reduced.coefficients import CoefficientSet
from reduced.flows import simple_shear
from validation.bridge.extraction import random_flow
from validation.bridge.projection import ShapeState, full_projections, reduced_projections

__all__ = ["convergence_study", "fit_order", "plot_convergence", "EPS_MAX"]

#: largest ε of the default study: the solver's spectral-tail check stays quiet up to 0.3 at
#: p = 12 and 16 (measured), while at ε = 0.5 the degrees p−1, p hold 23% (p = 12) and 10%
#: (p = 16) of ∂t f, so those points would be under-resolved. The exponents are fitted on
#: ε <= fit_max_eps = 0.1 (the asymptotic range); the larger ε are computed and plotted.
EPS_MAX = 0.3


def fit_order(eps, err, noise_floor=0.0) -> float:
    """Least-squares slope of log(err) against log(eps), over the points above ``noise_floor``."""
    eps = np.asarray(eps, dtype=float)
    err = np.asarray(err, dtype=float)
    keep = err > noise_floor
    if keep.sum() < 3:
        raise ValueError("fewer than 3 points above the noise floor: cannot fit an order")
    return float(np.polyfit(np.log(eps[keep]), np.log(err[keep]), 1)[0])


def convergence_study(lam=1.0, eps_values=None, n_states=2, degree=16, kappa_bar=0.5, z0=1.0,
                      flow=None, seed=0, fit_max_eps=0.1, noise_floor=1e-12, progress=None,
                      random_flows=True):
    """Full-vs-reduced differences of F2, F4 over ε, and the fitted exponents.

    Parameters
    ----------
    lam : float
        Viscosity contrast.
    eps_values : array_like, optional
        ε values (default: 12 points log-spaced from 1e-3 to :data:`EPS_MAX`).
    n_states : int
        Random (seeded) states; the error at each ε is the max over states.
    degree : int
        Solver degree p.
    kappa_bar, z0 : float
        Scaled bending rigidity and mean tension.
    flow : (3, 3) array_like, optional
        Velocity gradient (simple shear by default).
    random_flows : bool
        Each state after the first gets its own random traceless flow (seeded) instead of
        ``flow``, so the study covers general linear flows, not only shear.
    fit_max_eps : float
        The exponent is fitted on ε <= fit_max_eps (the asymptotic range).
    noise_floor : float
        Differences below this (solver precision) are left out of the fit.
    progress : callable, optional
        ``progress(done, total)``.

    Returns
    -------
    dict with keys ``eps``, ``err_F2``, ``err_F4``, ``order_F2``, ``order_F4`` and the truncated
    theory's ``err_F2_truncated``, ``err_F4_truncated``, ``order_F2_truncated``,
    ``order_F4_truncated``.
    """
    eps_values = (np.geomspace(1e-3, EPS_MAX, 12) if eps_values is None
                  else np.asarray(eps_values))
    if np.any(eps_values <= 0):
        raise ValueError("eps values must be positive")
    G = simple_shear() if flow is None else np.asarray(flow, dtype=float)
    coeffs = CoefficientSet.paper(lam)
    rng = np.random.default_rng(seed)
    states = [ShapeState.random(rng) for _ in range(n_states)]
    flows = [G] + [random_flow(rng) if random_flows else G for _ in range(n_states - 1)]
    keys = ("err_F2", "err_F4", "err_F2_truncated", "err_F4_truncated")
    out = {k: np.zeros(len(eps_values)) for k in keys}
    total = len(eps_values) * n_states
    done = 0
    for i, e in enumerate(eps_values):
        for st, Gs in zip(states, flows, strict=True):
            full = full_projections(st, e, lam, kappa_bar, z0, Gs, degree)
            red = reduced_projections(st, e, coeffs, kappa_bar, z0, Gs)
            tru = reduced_projections(st, e, coeffs, kappa_bar, z0, Gs, max_order=1)
            out["err_F2"][i] = max(out["err_F2"][i], np.abs(full["F2"] - red["F2"]).max())
            out["err_F4"][i] = max(out["err_F4"][i], np.abs(full["F4"] - red["F4"]).max())
            out["err_F2_truncated"][i] = max(out["err_F2_truncated"][i],
                                             np.abs(full["F2"] - tru["F2"]).max())
            out["err_F4_truncated"][i] = max(out["err_F4_truncated"][i],
                                             np.abs(full["F4"] - tru["F4"]).max())
            done += 1
            if progress is not None:
                progress(done, total)
    sel = eps_values <= fit_max_eps
    res = {"eps": eps_values.tolist(), "lam": lam, "degree": degree, "kappa_bar": kappa_bar,
           "z0": z0, "n_states": n_states, "fit_max_eps": fit_max_eps,
           "flows": "shear + random" if random_flows and n_states > 1 else "given"}
    for k in keys:
        res[k] = out[k].tolist()
        res[k.replace("err", "order")] = fit_order(eps_values[sel], out[k][sel], noise_floor)
    return res


def plot_convergence(result, path):
    """Log-log plot of the differences with reference slopes 2 and 3 (PNG at ``path``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    eps = np.asarray(result["eps"])
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for k, style in (("err_F2", "o-"), ("err_F4", "s-"), ("err_F2_truncated", "o--"),
                     ("err_F4_truncated", "s--")):
        order = result[k.replace("err", "order")]
        ax.loglog(eps, result[k], style, label=f"{k.replace('err_', '')} (slope {order:.2f})")
    ref = eps / eps[0]
    y0 = max(result["err_F2"][0], result["err_F4"][0])
    ax.loglog(eps, y0 * ref**3, "k:", label=r"$\varepsilon^3$")
    ax.loglog(eps, max(result["err_F2_truncated"][0], 1e-300) * ref**2, "k-.",
              label=r"$\varepsilon^2$")
    ax.set_xlabel(r"$\varepsilon$")
    ax.set_ylabel("max |full − reduced|")
    ax.set_title(rf"F2/F4: full solver vs reduced model, $\lambda$={result['lam']}, "
                 f"p={result['degree']}")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
