"""The reference coefficients: every coefficient of the reduced model from the full solver.

:func:`reference_coefficients` runs the Cauchy-integral extraction
(:func:`validation.bridge.extraction.extract` of :func:`validation.bridge.extraction.bim_sampler`)
at the viscosity contrasts :data:`REFERENCE_LAMS`, then recovers the integer numerators over
the printed denominators (:func:`validation.bridge.rational.recover_numerators`). Its result is
``validation/data/coefficients_reference.json`` (``scripts/make_reference_coefficients.py``),
which :mod:`validation.report` reads.
"""

from __future__ import annotations

import os
import platform
import time

__all__ = ["REFERENCE_LAMS", "REFERENCE_SETTINGS", "reference_coefficients"]

#: the viscosity contrasts of the extraction
REFERENCE_LAMS = [0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 4.0]

#: the extraction's settings besides the degree (recorded in the file)
REFERENCE_SETTINGS = {"n_states": 2, "n_flows": 2, "seed": 5, "cauchy_radius": 0.1,
                      "cauchy_points": 16}


def reference_coefficients(degree=10, log=None) -> dict:
    """The extraction at each λ of :data:`REFERENCE_LAMS` and the recovered numerators.

    Parameters
    ----------
    degree : int
        The full solver's degree.
    log : callable, optional
        Told the seconds of each λ.

    Returns
    -------
    dict
        ``script``, ``settings``, ``machine``, ``seconds``, ``extractions`` (per λ: the
        values, the Taylor error and the largest fit residual) and ``numerators``
        (:func:`validation.bridge.rational.recover_numerators`).
    """
    from validation.bridge.extraction import bim_sampler, extract
    from validation.bridge.rational import recover_numerators

    t0 = time.perf_counter()
    per_lam = []
    for lam in REFERENCE_LAMS:
        t = time.perf_counter()
        res = extract(bim_sampler(lam, degree), n_states=REFERENCE_SETTINGS["n_states"],
                      n_flows=REFERENCE_SETTINGS["n_flows"],
                      radius=REFERENCE_SETTINGS["cauchy_radius"],
                      n_points=REFERENCE_SETTINGS["cauchy_points"],
                      seed=REFERENCE_SETTINGS["seed"])
        per_lam.append({"lam": lam, "values": res.values, "taylor_error": res.taylor_error,
                        "max_fit_residual": max(res.residual.values())})
        if log is not None:
            log(f"lam={lam}: {time.perf_counter() - t:.1f} s")
    rec = recover_numerators(REFERENCE_LAMS, [e["values"] for e in per_lam])
    return {"script": "scripts/make_reference_coefficients.py",
            "settings": {"degree": degree, **REFERENCE_SETTINGS},
            "machine": f"{platform.machine()}, {os.cpu_count()} cores",
            "seconds": time.perf_counter() - t0,
            "extractions": per_lam, "numerators": rec}
