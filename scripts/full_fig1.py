"""Fig. 1 at Δ = 0.43 from the full equations beside the reduced model (issue 9 c).

Runs :func:`validation.studies.fig1.run_fig1` through the sweep layer (a dask LocalCluster by default,
``--serial``, ``--workers N`` or ``--scheduler ADDRESS``) with a resumable result store (default
``out/full_fig1_store``): an interrupted run resumes where it stopped. Writes
``data/full_fig1.json`` (with the command that remakes it, the machine and the per-task
seconds) and ``out/full_fig1.md``, ``out/full_fig1.png``.

    python scripts/full_fig1.py --serial        # the study (FIG1_STUDY)
    python scripts/full_fig1.py --quick --serial  # a smoke run (QUICK_FIG1), not stored in data/
    python scripts/full_fig1.py --from-data       # only the table and plot, from the JSON
"""

import argparse
import json
import os
import platform
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)


def _task_seconds(result):
    """Per-task seconds (as each task measured itself; from the store when cached)."""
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


def _border_from_store(store_dir, settings):
    """The newest stored result of each border task, whatever the code version it was keyed
    with, and the code versions used (the border is expensive; an edit elsewhere in bim/ or
    validation/studies/full.py changes every key)."""
    from validation.studies.fig1 import border_inputs
    from validation.engine.store import ResultStore, canonical_inputs

    store = ResultStore(store_dir)
    want = [canonical_inputs(kw) for kw in border_inputs(settings)]
    best = [None] * len(want)
    for k in store.keys():
        try:
            value, prov = store.read(k)
        except Exception:  # noqa: BLE001 - a corrupt entry is skipped
            continue
        if prov.get("fn") != "validation.studies.full.full_lambda_c_kappa":
            continue
        inp = canonical_inputs(prov.get("inputs", {}))
        for i, w in enumerate(want):
            if inp == w and (best[i] is None or prov["stored"] > best[i][1]["stored"]):
                best[i] = (value, prov)
    missing = [w for w, b in zip(want, best, strict=True) if b is None]
    if missing:
        raise SystemExit(f"--border-from-store: {len(missing)} border tasks are not in "
                         f"{store_dir}, e.g. {missing[0]}")
    return ([b[0] for b in best],
            sorted({b[1]["code_version"] for b in best}),
            [{"degree": b[1]["degree"], "kappa_bar": b[1]["inputs"]["kappa_bar"],
              "code_version": b[1]["code_version"], "stored": b[1]["stored"]} for b in best])


def main(argv=None):
    from validation.studies.fig1 import FIG1_STUDY, QUICK_FIG1, run_fig1
    from validation.engine.output import to_jsonable
    from validation.engine.sweep import add_sweep_arguments, sweeper_from_args

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="a smoke run (QUICK_FIG1)")
    ap.add_argument("--out", default=os.path.join(ROOT, "out"))
    ap.add_argument("--data", default=None,
                    help="JSON result (default data/full_fig1.json; with --quick "
                         "out/full_fig1_quick.json)")
    add_sweep_arguments(ap).set_defaults(store=os.path.join(ROOT, "out", "full_fig1_store"))
    ap.add_argument("--border-from-store", action="store_true",
                    help="take the full border's lambda_c results from the store whatever "
                         "code version keyed them (the newest of each; recorded in the JSON)")
    ap.add_argument("--from-data", action="store_true",
                    help="compute nothing: write the table and the plot from the stored JSON")
    args = ap.parse_args(argv)
    data = args.data or (os.path.join(ROOT, "out", "full_fig1_quick.json") if args.quick
                         else os.path.join(ROOT, "data", "full_fig1.json"))
    if args.from_data:
        from validation.studies.fig1 import fig1_markdown, plot_fig1

        with open(data) as fh:
            result = json.load(fh)
        os.makedirs(args.out, exist_ok=True)
        with open(os.path.join(args.out, "full_fig1.md"), "w") as fh:
            fh.write(fig1_markdown(result))
        plot_fig1(os.path.join(args.out, "full_fig1.png"), result)
        print(f"wrote {args.out}/full_fig1.md and {args.out}/full_fig1.png from {data}",
              file=sys.stderr)
        return 0
    settings = QUICK_FIG1 if args.quick else FIG1_STUDY
    reused = None
    lc_results = None
    if args.border_from_store:
        lc_results, versions, entries = _border_from_store(args.store, settings)
        reused = {"code_versions": versions, "entries": entries}
    t0 = time.perf_counter()
    with sweeper_from_args(args) as sw:
        result = run_fig1(sw, settings, out=args.out,
                          progress_log=lambda m: print(m, file=sys.stderr, flush=True),
                          lambda_c_results=lc_results)
        stats = dict(sw.stats)
    result["wall_seconds"] = time.perf_counter() - t0
    result["sweep"] = {"engine": sw.engine, "store": os.path.relpath(args.store, ROOT), **stats}
    result["task_seconds"] = _task_seconds(result)
    if reused is not None:
        result["border_from_store"] = reused
    result["command"] = ("python scripts/full_fig1.py" + (" --quick" if args.quick else "")
                         + (" --serial" if args.serial else "")
                         + (f" --workers {args.workers}" if args.workers else "")
                         + (" --border-from-store" if args.border_from_store else ""))
    result["script"] = "scripts/full_fig1.py"
    result["machine"] = {"cores": os.cpu_count(), "processor": platform.machine(),
                         "python": platform.python_version(),
                         "load_average": list(os.getloadavg()),
                         "openblas_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
                         "numba_threads": os.environ.get("NUMBA_NUM_THREADS")}
    os.makedirs(os.path.dirname(data), exist_ok=True)
    with open(data, "w") as fh:
        json.dump(to_jsonable(result), fh, indent=1)
    print(f"wrote {data}, {args.out}/full_fig1.md and {args.out}/full_fig1.png in "
          f"{result['wall_seconds']:.0f} s (tasks' own time {stats['seconds_tasks']:.0f} s; "
          f"{stats['computed']} computed, {stats['cached']} from the store)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
