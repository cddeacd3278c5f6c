"""The TT-angle study (``data/full_angles.json``) assembled from what an unfinished run stored.

The angle part of the full study (``python scripts/full_study.py --part angles``) runs for
hours. When it stops for time, :func:`assemble_angles` builds the same result from the tasks
its result store holds (read through :class:`validation.engine.store.ResultStore`, each entry's
checksum verified; whatever code version keyed them, recorded per task): the full-equation
curves not found are reported as not computed, the reduced model's values are computed (they
are cheap). :func:`complete_angles` later computes the curves such an assembly lists as not
computed, and keeps the rest as it is.

Stored tasks are matched by the function's own name (``full_tt_angle``, ``full_branch_scan``)
and their inputs, so that a store written before a module moved is still read.
"""

from __future__ import annotations

import json
import math
import os
import pickle
import time

from validation.engine.output import settings_record
from validation.engine.store import ResultStore, StoreError

__all__ = ["StoredOnly", "FromData", "assemble_angles", "complete_angles", "write_angles",
           "NOT_COMPUTED"]

#: the failure recorded for a curve the stopped run did not reach
NOT_COMPUTED = "not computed (the study stopped for time)"


def _key(fn_name, inputs):
    """The matching key of a task: its function's own name and its inputs (canonical JSON)."""
    return fn_name.rsplit(".", 1)[-1], json.dumps(inputs, sort_keys=True)


def _study_settings(settings):
    from validation.studies.full import FULL_STUDY

    return FULL_STUDY if settings is None else settings


def _angle_study(sweeper, st):
    from validation.studies.full import angle_study

    return angle_study(sweeper, deltas=st["angle_deltas"], lams=st["angle_lams"],
                       cas=st["angle_cas"], degree=st["angle_degree"],
                       curve_deltas=st["curve_deltas"], curve_cas=st["curve_cas"],
                       curve_n=st["curve_n"], curve_degree=st.get("curve_degree"))


class StoredOnly:
    """A sweeper stand-in: full-equation tasks answered from a result store, the others run.

    Parameters
    ----------
    store : str or os.PathLike
        The folder of a :class:`~validation.engine.store.ResultStore`.

    Attributes
    ----------
    found : dict
        ``(function name, inputs JSON) -> value`` of every sound entry.
    versions : dict
        The same keys to the code version each entry was computed with.
    missing : list of dict
        Inputs of the branch scans asked for and not found (answered as not computed).
    corrupt : list of str
        Keys of the entries that failed verification (skipped; the store is left as it is).
    """

    def __init__(self, store):
        self.found, self.versions, self.missing, self.corrupt = {}, {}, [], []
        rs = ResultStore(store)
        for k in rs.keys():
            try:
                value, prov = rs.read(k)
            except (StoreError, pickle.UnpicklingError, EOFError, AttributeError,
                    ImportError):
                self.corrupt.append(k)
                continue
            key = _key(prov["fn"], prov["inputs"])
            self.found[key] = value
            self.versions[key] = prov["code_version"]

    def map(self, fn, inputs, desc=""):
        """The stored results of ``fn`` at ``inputs``, in order (see the class)."""
        out = []
        for kw in inputs:
            key = _key(fn.__qualname__, kw)
            if key in self.found:
                out.append(self.found[key])
            elif fn.__qualname__ == "full_branch_scan":
                self.missing.append(kw)
                out.append(dict(kw, rows=[], crossings=[], ended={"lam": None,
                                                                  "failure": NOT_COMPUTED}))
            else:
                out.append(fn(**kw))
        return out


class FromData(StoredOnly):
    """The stand-in of :func:`complete_angles`: full-equation results read back from an earlier
    assembly, the branch scans it lists as not computed run by ``sweeper``.

    Parameters
    ----------
    data : dict
        An assembly (the content of ``data/full_angles.json``).
    sweeper : object
        Anything with the :meth:`validation.engine.sweep.Sweeper.map` signature.

    Attributes
    ----------
    computed : list of dict
        The branch scans computed now.
    computed_inputs : list of dict
        Their inputs.
    """

    def __init__(self, data, sweeper):
        self.found, self.versions, self.missing, self.corrupt = {}, {}, [], []
        self.sweeper = sweeper
        self.computed, self.computed_inputs = [], []
        an = data["angles"]
        for c in an["convergence"]:
            for r in c["rows"]:
                kw = {"delta": r["delta"], "lam": r["lam"], "ca": r["ca"],
                      "degree": an["degree"], "check": False}
                self.found[_key("full_tt_angle", kw)] = {
                    "inclination": r["full"], "f2_inclination": r["full_f2"],
                    "tail": r["tail"], "residual": r["residual"]}
        self.curve_rows = {}
        for r in an["curves"]:
            if r["full"] is not None:
                self.curve_rows[(r["delta"], r["ca"], r["lam"])] = {
                    "lam": r["lam"], "inclination": r["full"], "f2_inclination": r["full_f2"],
                    "tail": r["tail"], "residual": r["residual"]}
        self.not_computed = [json.dumps(kw, sort_keys=True) for kw in data["not_computed"]]

    def map(self, fn, inputs, desc=""):
        """Branch scans from the assembly or computed; other tasks as :class:`StoredOnly`."""
        if fn.__qualname__ != "full_branch_scan":
            return super().map(fn, inputs, desc)
        out, todo = [None] * len(inputs), []
        for i, kw in enumerate(inputs):
            if json.dumps(kw, sort_keys=True) in self.not_computed:
                todo.append(i)
                continue
            ca = round(math.sqrt(kw["delta"]) / kw["kappa_bar"], 9)
            rows = [self.curve_rows[k] for k in sorted(self.curve_rows)
                    if k[0] == kw["delta"] and round(k[1], 9) == ca]
            out[i] = dict(kw, rows=rows)
        for i, res in zip(todo, self.sweeper.map(fn, [inputs[i] for i in todo], desc=desc),
                          strict=True):
            out[i] = res
            self.computed.append(res)
            self.computed_inputs.append(inputs[i])
        return out


def assemble_angles(store, settings=None) -> dict:
    """The angle study's result from the result store of an unfinished run.

    Parameters
    ----------
    store : str or os.PathLike
        The store of ``scripts/full_study.py --part angles``.
    settings : dict, optional
        The study's settings (default :data:`validation.studies.full.FULL_STUDY`).

    Returns
    -------
    dict
        The content of ``data/full_angles.json``: ``settings``, ``angles``, ``not_computed``
        (the curves not found), ``code_versions`` (of the entries used), ``wall_seconds`` (the
        sum of the stored tasks' own seconds) and the commands.
    """
    st = _study_settings(settings)
    sw = StoredOnly(store)
    an = _angle_study(sw, st)
    full_s = sum(r.get("seconds", 0.0) for r in sw.found.values() if isinstance(r, dict))
    return {"settings": settings_record(st),
            "angles": an, "lambda_c": None,
            "wall_seconds": full_s,
            "command": "python scripts/full_study.py --part angles",
            "assembled_by": "python scripts/full_angles_from_store.py STORE",
            "not_computed": sw.missing,
            "code_versions": sorted(set(sw.versions.values())),
            "note": "wall_seconds is the sum of the stored tasks' own seconds"}


def complete_angles(old, sweeper, settings=None) -> dict:
    """An assembly with the curves it lists as not computed computed now.

    Parameters
    ----------
    old : dict
        The assembly (the content of ``data/full_angles.json``).
    sweeper : validation.engine.sweep.Sweeper
        Runs the missing branch scans.
    settings : dict, optional
        As :func:`assemble_angles`.

    Returns
    -------
    dict
        ``old`` with the new ``angles``, ``not_computed`` empty, the computed curves' own
        seconds added to ``wall_seconds``, their code version added to ``code_versions`` and a
        ``completed`` record (curves, wall seconds, the sweep's statistics).
    """
    from validation.engine.sweep import Task
    from validation.studies.full_points import full_branch_scan

    st = _study_settings(settings)
    t0 = time.perf_counter()
    sw = FromData(old, sweeper)
    an = _angle_study(sw, st)
    stats = dict(sweeper.stats)
    # the code version of the curves run now (the first one's: they share their sources)
    version = Task(full_branch_scan,
                   sw.computed_inputs[0] if sw.computed_inputs else {}).code_version()
    return dict(old, angles=an, not_computed=[],
                wall_seconds=old["wall_seconds"] + sum(r.get("seconds", 0.0)
                                                       for r in sw.computed),
                code_versions=sorted(set(old["code_versions"]) | {version}),
                completed_by="python scripts/full_angles_from_store.py --complete",
                completed={"curves": [{k: r[k] for k in ("delta", "kappa_bar", "degree")}
                                      for r in sw.computed],
                           "wall_seconds": time.perf_counter() - t0, "sweep": stats},
                note=old.get("note", "") + "; the curves in 'completed' were computed by "
                "--complete and their own seconds added")


def write_angles(result, data, out):
    """Write ``result`` to ``data`` (JSON), ``OUT/full_angles.md`` and ``OUT/full_tt_angle.png``.

    Parameters
    ----------
    result : dict
        From :func:`assemble_angles` or :func:`complete_angles`.
    data : str or os.PathLike
    out : str or os.PathLike
    """
    from validation.engine.output import to_jsonable
    from validation.studies.full import plot_angles, study_markdown

    with open(data, "w") as fh:
        json.dump(to_jsonable(result), fh, indent=1)
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "full_angles.md"), "w") as fh:
        fh.write(study_markdown(result))
    plot_angles(os.path.join(out, "full_tt_angle.png"), result["angles"])
