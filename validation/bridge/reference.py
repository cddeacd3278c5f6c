"""The stored coefficient reference: the full solver's appendix coefficients at high resolution.

:data:`REFERENCE_FILE` (package data, made by :data:`REFERENCE_COMMAND`) holds the extractions
and the integer numerators recovered from them. This module reads it
(:func:`load_reference`), rebuilds the coefficient set from the recovered numerators
(:func:`corrected_coefficients`), adds the tables computed with that set to a
:func:`reduced.tables.tables` result (:func:`add_corrected_tables`), compares a run's extraction
with the stored one (:func:`stored_comparison`) and writes a coefficient's comparison as Markdown
rows (:func:`coefficient_rows`).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from reduced.coefficients import AFFINE_NAMES, ALL_NAMES, CoefficientSet
from validation.bridge.rational import DENOMINATORS, _denominator

__all__ = ["REFERENCE_FILE", "REFERENCE_COMMAND", "load_reference", "numerators_of",
           "corrected_coefficients", "stored_label", "add_corrected_tables", "coefficient_rows",
           "stored_comparison"]

#: the stored extraction (package data: ships with the wheel)
REFERENCE_FILE = Path(__file__).resolve().parent.parent / "data" / "coefficients_reference.json"
#: the command that remakes :data:`REFERENCE_FILE` (about 1 minute on 2 cores).
REFERENCE_COMMAND = "python scripts/make_reference_coefficients.py"


def load_reference(path=REFERENCE_FILE) -> dict:
    """The stored high-resolution extraction (made by :data:`REFERENCE_COMMAND`)."""
    with open(path) as fh:
        return json.load(fh)


def numerators_of(source: dict) -> dict:
    """The numerator dict of a reference file's content, or ``source`` itself if it is one."""
    return source["numerators"] if "numerators" in source else source


def corrected_coefficients(reference: dict):
    """``lam -> CoefficientSet`` built from the integer numerators recovered from the full solver.

    ``reference`` is a reference file's content (:func:`load_reference`) or the numerator dict
    of :func:`validation.bridge.rational.recover_numerators` itself.

    Raises
    ------
    ValueError
        If some numerator was not recovered (then no exact corrected set exists).
    """
    nums = numerators_of(reference)
    missing = [k for k, v in nums.items() if not v["recovered"]]
    if missing:
        raise ValueError(f"numerators not recovered within INTEGER_TOL: {missing}")
    poly = {k: [round(c) for c in v["fitted"]] for k, v in nums.items()}

    def value(key, lam):
        pref, factors, _ = DENOMINATORS[key]
        label = f"{key[0]}/{key[1]}" if isinstance(key, tuple) else key
        n = sum(c * lam**i for i, c in enumerate(poly[label]))
        return float(pref) * n / _denominator(factors, lam)

    def make(lam):
        vals = {}
        for name in ALL_NAMES:
            if name in AFFINE_NAMES:
                vals[name] = (value((name, "z0"), lam), value((name, "kappa"), lam))
            else:
                vals[name] = value(name, lam)
        return CoefficientSet.from_dict(lam, vals, source="full solver (recovered numerators)")

    return make


def stored_label() -> str:
    """How the report names the stored reference: its file and the command that remakes it."""
    return (f"stored: validation/data/{REFERENCE_FILE.name} (remake: `{REFERENCE_COMMAND}`)")


def add_corrected_tables(result: dict, reference: dict | None = None, progress=True,
                         omega_in_f4=True, source: str | None = None,
                         lambda_c_map=None, area_f4=False) -> dict:
    """Add the ``"corrected"`` rows to a :func:`reduced.tables.tables` result, in place.

    They are the same fits with the coefficient set rebuilt from the recovered integer
    numerators (``reference``: a reference file's content or a numerator dict; default the
    stored file, labelled as stored). When every numerator equals the printed one the rebuilt
    set *is* the appendix's, so the rows are the ``"present"`` ones by construction: they are
    copied, not recomputed, and marked ``"identical_to_present": true``. Nothing is added when
    no numerators exist or some were not recovered. ``lambda_c_map`` goes to
    :func:`reduced.tables.tables` when the rows must be recomputed, with ``area_f4`` (the f4
    part of the excess area in the constraint, as the ``"present"`` rows were computed).
    """
    from reduced.tables import tables

    if reference is None:
        if not REFERENCE_FILE.exists():
            return result
        reference = load_reference()
        source = source or stored_label()
    nums = numerators_of(reference)
    if not all(v["recovered"] for v in nums.values()):
        return result
    n_equal = sum(v["matches_printed"] for v in nums.values())
    source = source or "integer numerators recovered from the full solver"
    if n_equal == len(nums):
        for key in ("lambda_c0", "lambda_cinf"):
            result[key]["corrected"] = dict(result[key]["present"], source=source,
                                            identical_to_present=True,
                                            numerators_equal_printed=f"{n_equal}/{len(nums)}")
        return result
    kw = {} if lambda_c_map is None else {"lambda_c_map": lambda_c_map}
    corr = tables(coeffs=corrected_coefficients(nums), progress=progress,
                  omega_in_f4=omega_in_f4, omega_variants=False, area_f4=area_f4, **kw)
    for key in ("lambda_c0", "lambda_cinf"):
        result[key]["corrected"] = dict(corr[key]["present"], source=source,
                                        identical_to_present=False,
                                        numerators_equal_printed=f"{n_equal}/{len(nums)}")
    return result


def _fmt(v):
    return f"{v:.12g}"


def coefficient_rows(name, v, lam=None) -> list:
    """Markdown table rows (paper, extracted, rel. diff, fit residual, verdict) of a coefficient.

    ``v`` is one entry of :func:`validation.bridge.extraction.compare`; affine coefficients give
    one row per part. With ``lam`` a λ column is included.
    """
    verdict = v.get("verdict", "REFUTED" if v["flagged"] else "confirmed")
    res = v.get("fit_residual")
    rcol = "-" if res is None else f"{res:.1e}"
    col = "" if lam is None else f" {lam:g} |"
    if isinstance(v["extracted"], dict):
        return [f"| {name} | {part} |{col} {_fmt(v['paper'][part])} | "
                f"{_fmt(v['extracted'][part])} | {v['rel_diff']:.1e} | {rcol} | {verdict} |"
                for part in ("z0_part", "kappa_part")]
    return [f"| {name} | |{col} {_fmt(v['paper'])} | {_fmt(v['extracted'])} | "
            f"{v['rel_diff']:.1e} | {rcol} | {verdict} |"]


def stored_comparison(comparisons, reference):
    """Largest relative difference between this run and the stored extraction at common λ."""
    stored = {e["lam"]: e["values"] for e in reference["extractions"]}
    common = sorted(set(stored) & set(comparisons))
    if not common:
        return None
    worst = 0.0
    for lam in common:
        for name, v in comparisons[lam]["coefficients"].items():
            sv = stored[lam][name]
            if isinstance(v["extracted"], dict):
                a = np.array([v["extracted"]["z0_part"], v["extracted"]["kappa_part"]])
                b = np.asarray(sv, dtype=float)
                ref = np.array([v["paper"]["z0_part"], v["paper"]["kappa_part"]])
            else:
                a, b = np.array([v["extracted"]]), np.array([float(sv)])
                ref = np.array([v["paper"]])
            # the scale of compare(): the paper's value, absolute where it vanishes (b2, λ = 2)
            scale = float(np.abs(ref).max()) or 1.0
            worst = max(worst, float(np.abs(a - b).max() / scale))
    return {"common_lams": common, "max_rel_diff": worst,
            "stored_lams": sorted(stored), "degree": reference["settings"]["degree"],
            "worst_dev": max(v["max_dev_from_integer"]
                             for v in reference["numerators"].values())}
