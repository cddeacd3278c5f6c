"""The full study and the Fig. 1 study run through a sweeper, with the record of the run.

:func:`run_full_study` (``scripts/full_study.py``) runs :func:`validation.studies.full.run_study`
on one part or both; :func:`run_fig1_study` (``scripts/full_fig1.py``) runs
:func:`validation.studies.fig1.run_fig1`, optionally with the full border's λ_c tasks taken
from a result store whatever code version keyed them (:func:`border_from_store`). Each returns
the content of its data file: the result, the wall seconds, the sweep's statistics, the
command and the machine, with the store named as the caller gives it (portable: no machine
paths, :mod:`validation.studies.records`).
"""

from __future__ import annotations

import os
import platform
import time

__all__ = ["STUDY_PARTS", "study_settings", "study_data_name", "run_full_study",
           "border_from_store", "fig1_task_seconds", "run_fig1_study"]

#: the parts of the full study: both, (a) the TT angles only, (b) λ_c only
STUDY_PARTS = ("all", "angles", "lambda_c")


def _machine(**extra) -> dict:
    m = {"cores": os.cpu_count(), "processor": platform.machine(),
         "python": platform.python_version()}
    m.update(extra)
    return m


def study_settings(part="all", quick=False) -> dict:
    """The settings of one part of the full study.

    Parameters
    ----------
    part : {"all", "angles", "lambda_c"}
    quick : bool
        :data:`validation.studies.full.QUICK_STUDY` instead of ``FULL_STUDY``.
    """
    from validation.studies.full import FULL_STUDY, QUICK_STUDY

    if part not in STUDY_PARTS:
        raise ValueError(f"part must be one of {STUDY_PARTS}, got {part!r}")
    settings = dict(QUICK_STUDY if quick else FULL_STUDY)
    if part == "angles":
        settings["lc_deltas"] = ()
    elif part == "lambda_c":
        settings.update(angle_deltas=(), curve_deltas=())
    return settings


def study_data_name(part="all", quick=False) -> str:
    """The data file of a part: ``full_study.json``, ``full_angles.json`` or
    ``full_lambda_c.json`` (``*_quick.json`` with ``quick``)."""
    name = {"all": "full_study", "angles": "full_angles", "lambda_c": "full_lambda_c"}[part]
    return f"{name}_quick.json" if quick else f"{name}.json"


def run_full_study(sweeper, out, settings, command, store=None, log=None) -> dict:
    """The full study with ``settings`` (:func:`study_settings`) and its run record.

    Parameters
    ----------
    sweeper : validation.engine.sweep.Sweeper
    out : str
        Folder of the Markdown and the plots.
    settings : dict
    command : str
        The command that made the run (recorded).
    store : str, optional
        The store as the data file names it (portable).
    log : callable, optional
        Progress lines.

    Returns
    -------
    dict
        :func:`validation.studies.full.run_study`'s result with ``wall_seconds``, ``sweep``
        (engine, store, statistics), ``command`` and ``machine``.
    """
    from validation.studies.full import run_study

    t0 = time.perf_counter()
    result = run_study(out, sweeper, settings, progress_log=log)
    result["wall_seconds"] = time.perf_counter() - t0
    result["sweep"] = {"engine": sweeper.engine, "store": store, **dict(sweeper.stats)}
    result["command"] = command
    result["machine"] = _machine(openblas_threads=os.environ.get("OPENBLAS_NUM_THREADS"))
    return result


def border_from_store(store, settings):
    """The newest stored result of each full border task of Fig. 1, whatever code version
    keyed it (the border is expensive; an edit elsewhere in :mod:`bim` changes every key).

    Parameters
    ----------
    store : str or os.PathLike
        A result store (entries read with their checksums; unreadable ones skipped).
    settings : dict
        The Fig. 1 settings (:func:`validation.studies.fig1.border_inputs`).

    Returns
    -------
    results : list of dict
        In the order of the border's inputs.
    code_versions : list of str
    entries : list of dict
        ``degree``, ``kappa_bar``, ``code_version`` and ``stored`` of each result used.

    Raises
    ------
    LookupError
        When a border task is not in the store.
    """
    from validation.engine.store import ResultStore, canonical_inputs
    from validation.studies.fig1 import border_inputs

    rs = ResultStore(store)
    want = [canonical_inputs(kw) for kw in border_inputs(settings)]
    best = [None] * len(want)
    for k in rs.keys():
        try:
            value, prov = rs.read(k)
        except Exception:  # noqa: BLE001 - a corrupt entry is skipped
            continue
        if prov.get("fn", "").rsplit(".", 1)[-1] != "full_lambda_c_kappa":
            continue
        inp = canonical_inputs(prov.get("inputs", {}))
        for i, w in enumerate(want):
            if inp == w and (best[i] is None or prov["stored"] > best[i][1]["stored"]):
                best[i] = (value, prov)
    missing = [w for w, b in zip(want, best, strict=True) if b is None]
    if missing:
        raise LookupError(f"{len(missing)} border tasks are not in the store, e.g. "
                          f"{missing[0]}")
    return ([b[0] for b in best],
            sorted({b[1]["code_version"] for b in best}),
            [{"degree": b[1]["degree"], "kappa_bar": b[1]["inputs"]["kappa_bar"],
              "code_version": b[1]["code_version"], "stored": b[1]["stored"]} for b in best])


def fig1_task_seconds(result) -> list:
    """Per-task seconds of a Fig. 1 result (as each task measured itself; from the store when
    cached)."""
    rows = []
    for r in result["border"]["rows"]:
        for key in ("full", "check"):
            t = r[key]
            if t is not None:
                rows.append({"task": "full_lambda_c_kappa", "ca": r["ca"], "degree": t["degree"],
                             "seconds": t["seconds"]})
    for c in result["border"]["block_checks"]:
        rows.append({"task": "block_check", "ca": c["ca"], "lam": c["lam"],
                     "degree": c["degree"], "seconds": c["seconds"]})
    for pt in result["evolution"]["points"]:
        rows.append({"task": "reduced_start", "ca": pt["ca"], "lam": pt["lam"],
                     "seconds": pt["reduced"]["seconds"]})
        rows.append({"task": "full_evolution_point", "ca": pt["ca"], "lam": pt["lam"],
                     "degree": pt["full"]["degree"], "seconds": pt["full"]["seconds"]})
    return rows


def run_fig1_study(sweeper, settings, out, command, store=None, border_store=None,
                   log=None) -> dict:
    """Fig. 1 at Δ = 0.43 (:func:`validation.studies.fig1.run_fig1`) and its run record.

    Parameters
    ----------
    sweeper : validation.engine.sweep.Sweeper
    settings : dict
        :data:`validation.studies.fig1.FIG1_STUDY` or ``QUICK_FIG1``.
    out : str
        Folder of ``full_fig1.md`` and ``full_fig1.png``.
    command : str
    store : str, optional
        The store as the data file names it (portable).
    border_store : str, optional
        Take the full border from this store (:func:`border_from_store`), recorded under
        ``border_from_store``.
    log : callable, optional

    Returns
    -------
    dict
        The result with ``wall_seconds``, ``sweep``, ``task_seconds``, ``command``,
        ``script`` and ``machine``.
    """
    from validation.studies.fig1 import run_fig1

    reused = lc_results = None
    if border_store is not None:
        lc_results, versions, entries = border_from_store(border_store, settings)
        reused = {"code_versions": versions, "entries": entries}
    t0 = time.perf_counter()
    result = run_fig1(sweeper, settings, out=out, progress_log=log,
                      lambda_c_results=lc_results)
    result["wall_seconds"] = time.perf_counter() - t0
    result["sweep"] = {"engine": sweeper.engine, "store": store, **dict(sweeper.stats)}
    result["task_seconds"] = fig1_task_seconds(result)
    if reused is not None:
        result["border_from_store"] = reused
    result["command"] = command
    result["script"] = "scripts/full_fig1.py"
    result["machine"] = _machine(load_average=list(os.getloadavg()),
                                 openblas_threads=os.environ.get("OPENBLAS_NUM_THREADS"),
                                 numba_threads=os.environ.get("NUMBA_NUM_THREADS"))
    return result
