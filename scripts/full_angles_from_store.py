"""Write data/full_angles.json from a result store of ``scripts/full_study.py --part angles``
whose run did not finish: the tasks found in the store are used as they are (whatever code
version keyed them, recorded per task), the missing ones are reported as not computed, and
the reduced model's values are computed here (cheap). Used when the angle study ran out of
time; the full command remains ``python scripts/full_study.py --part angles``.

    python scripts/full_angles_from_store.py STORE [--data data/full_angles.json]
"""

import argparse
import glob
import json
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


def main(argv=None):
    from validation.full import FULL_STUDY, angle_study, plot_angles, study_markdown
    from validation.output import to_jsonable

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("store")
    ap.add_argument("--data", default=os.path.join(ROOT, "data", "full_angles.json"))
    ap.add_argument("--out", default=os.path.join(ROOT, "out"))
    args = ap.parse_args(argv)
    sw = StoredOnly(args.store)
    st = FULL_STUDY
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
    with open(args.data, "w") as fh:
        json.dump(to_jsonable(result), fh, indent=1)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "full_angles.md"), "w") as fh:
        fh.write(study_markdown(result))
    plot_angles(os.path.join(args.out, "full_tt_angle.png"), an)
    print(f"wrote {args.data}: {len(sw.missing)} curve(s) not computed", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
