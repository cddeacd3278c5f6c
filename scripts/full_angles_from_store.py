"""Write data/full_angles.json from a result store of ``scripts/full_study.py --part angles``
whose run did not finish: the tasks found in the store are used as they are (whatever code
version keyed them, recorded per task), the missing ones are reported as not computed, and
the reduced model's values are computed here (cheap). Used when the angle study ran out of
time; the full command remains ``python scripts/full_study.py --part angles``.

    python scripts/full_angles_from_store.py STORE [--data data/full_angles.json]
    python scripts/full_angles_from_store.py --complete [--workers N]  # the missing curves

``--complete``: the full-equation results already in ``--data`` (an earlier assembly) are
used as they are, and the curves listed there as not computed are computed now through the
sweep layer (store ``out/full_angles_store``, resumable); ``code_versions`` and
``wall_seconds`` then cover both.
"""

import argparse
import glob
import json
import math
import os
import pickle
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)


class StoredOnly:
    """A sweeper stand-in that answers full-equation tasks from a store and runs the others."""

    def __init__(self, store):
        self.found, self.versions, self.missing = {}, {}, []
        for f in glob.glob(os.path.join(store, "*", "*.res")):
            with open(f, "rb") as fh:
                b = fh.read()
            i = b.index(b"\n", 9)
            prov = json.loads(b[9:i])["provenance"]
            key = (prov["fn"], json.dumps(prov["inputs"], sort_keys=True))
            self.found[key] = pickle.loads(b[i + 1:])
            self.versions[key] = prov["code_version"]

    def map(self, fn, inputs, desc=""):
        name = f"{fn.__module__}.{fn.__qualname__}"
        out = []
        for kw in inputs:
            key = (name, json.dumps(kw, sort_keys=True))
            if key in self.found:
                out.append(self.found[key])
            elif name.endswith("full_branch_scan"):
                self.missing.append(kw)
                out.append(dict(kw, rows=[], crossings=[], ended={"lam": None,
                                "failure": "not computed (the study stopped for time)"}))
            else:
                out.append(fn(**kw))
        return out


class FromData(StoredOnly):
    """The stand-in for ``--complete``: full-equation results read back from an earlier
    assembly (``data``), the missing branch scans run by ``sweeper``."""

    def __init__(self, data, sweeper):
        self.found, self.versions, self.missing, self.sweeper = {}, {}, [], sweeper
        self.computed = []
        an = data["angles"]
        for c in an["convergence"]:
            for r in c["rows"]:
                kw = {"delta": r["delta"], "lam": r["lam"], "ca": r["ca"],
                      "degree": an["degree"], "check": False}
                self.found[("validation.studies.full.full_tt_angle", json.dumps(kw, sort_keys=True))] \
                    = {"inclination": r["full"], "f2_inclination": r["full_f2"],
                       "tail": r["tail"], "residual": r["residual"]}
        self.curve_rows = {}
        for r in an["curves"]:
            if r["full"] is not None:
                self.curve_rows[(r["delta"], r["ca"], r["lam"])] = {
                    "lam": r["lam"], "inclination": r["full"], "f2_inclination": r["full_f2"],
                    "tail": r["tail"], "residual": r["residual"]}
        self.not_computed = [json.dumps(kw, sort_keys=True) for kw in data["not_computed"]]

    def map(self, fn, inputs, desc=""):
        name = f"{fn.__module__}.{fn.__qualname__}"
        if not name.endswith("full_branch_scan"):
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
        return out


def main(argv=None):
    from validation.studies.full import FULL_STUDY, angle_study
    from validation.engine.sweep import add_sweep_arguments

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("source", nargs="?", default=None, metavar="STORE",
                    help="the store of an unfinished angle study to assemble from")
    ap.add_argument("--data", default=os.path.join(ROOT, "data", "full_angles.json"))
    ap.add_argument("--out", default=os.path.join(ROOT, "out"))
    ap.add_argument("--complete", action="store_true",
                    help="compute the curves --data lists as not computed (no STORE read)")
    add_sweep_arguments(ap).set_defaults(store=os.path.join(ROOT, "out", "full_angles_store"))
    args = ap.parse_args(argv)
    if args.complete == (args.source is not None):
        ap.error("give either STORE or --complete")
    st = FULL_STUDY
    if args.complete:
        return complete(args, st)
    sw = StoredOnly(args.source)
    an = angle_study(sw, deltas=st["angle_deltas"], lams=st["angle_lams"], cas=st["angle_cas"],
                     degree=st["angle_degree"], curve_deltas=st["curve_deltas"],
                     curve_cas=st["curve_cas"], curve_n=st["curve_n"],
                     curve_degree=st.get("curve_degree"))
    full_s = sum(r.get("seconds", 0.0) for r in sw.found.values() if isinstance(r, dict))
    result = {"settings": {k: (list(v) if isinstance(v, tuple) else v) for k, v in st.items()},
              "angles": an, "lambda_c": None,
              "wall_seconds": full_s,
              "command": "python scripts/full_study.py --part angles",
              "assembled_by": "python scripts/full_angles_from_store.py STORE",
              "not_computed": sw.missing,
              "code_versions": sorted(set(sw.versions.values())),
              "note": "wall_seconds is the sum of the stored tasks' own seconds"}
    return _write(args, result, f"{len(sw.missing)} curve(s) not computed")


def complete(args, st):
    """``--complete``: see the module docstring."""
    import time

    from validation.studies.full import angle_study
    from validation.engine.sweep import sweeper_from_args

    with open(args.data) as fh:
        old = json.load(fh)
    t0 = time.perf_counter()
    with sweeper_from_args(args) as real:
        sw = FromData(old, real)
        an = angle_study(sw, deltas=st["angle_deltas"], lams=st["angle_lams"],
                         cas=st["angle_cas"], degree=st["angle_degree"],
                         curve_deltas=st["curve_deltas"], curve_cas=st["curve_cas"],
                         curve_n=st["curve_n"], curve_degree=st.get("curve_degree"))
        stats = dict(real.stats)
    from validation.studies.full import full_branch_scan
    from validation.engine.store import code_version
    from validation.engine.sweep import DEFAULT_DEPS

    deps = getattr(full_branch_scan, "sweep_deps", DEFAULT_DEPS)
    version = code_version(deps(None) if callable(deps) else deps)  # of the curves run now
    result = dict(old, angles=an, not_computed=[],
                  wall_seconds=old["wall_seconds"] + sum(r.get("seconds", 0.0)
                                                         for r in sw.computed),
                  code_versions=sorted(set(old["code_versions"]) | {version}),
                  completed_by="python scripts/full_angles_from_store.py --complete",
                  completed={"curves": [{k: r[k] for k in ("delta", "kappa_bar", "degree")}
                                        for r in sw.computed],
                             "wall_seconds": time.perf_counter() - t0, "sweep": stats},
                  note=old.get("note", "") + "; the curves in 'completed' were computed by "
                  "--complete and their own seconds added")
    return _write(args, result, f"{len(sw.computed)} curve(s) computed")


def _write(args, result, what):
    """Write ``--data``, ``out/full_angles.md`` and ``out/full_tt_angle.png``."""
    from validation.studies.full import plot_angles, study_markdown
    from validation.engine.output import to_jsonable

    with open(args.data, "w") as fh:
        json.dump(to_jsonable(result), fh, indent=1)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "full_angles.md"), "w") as fh:
        fh.write(study_markdown(result))
    plot_angles(os.path.join(args.out, "full_tt_angle.png"), result["angles"])
    print(f"wrote {args.data}: {what}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
