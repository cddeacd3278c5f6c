"""The sweep layer: many independent tasks on dask.distributed, resumable through a result store.

A *task* is a pure function of plain-data inputs, ``fn(**inputs)``, with ``fn`` importable at
module level (so worker processes, local or remote, can run it). :class:`Sweeper` runs a list of
them:

1. every task's key (:func:`validation.engine.store.task_key`: function, inputs, code version) is
   looked up in the :class:`~validation.engine.store.ResultStore`; sound entries are served without
   computing (``fresh=True`` ignores the store). The code version covers the sources the task can
   run, derived from its imports (:mod:`validation.engine.deps`), and the data files it declares
   (``fn.sweep_data``), so that an edit of any of them keys a new result;
2. the others run on the engine: a dask ``LocalCluster`` with one single-threaded worker process
   per core (BLAS, OpenMP and numba pinned to 1 thread, so workers do not oversubscribe the cores)
   by default, an existing cluster with ``scheduler=ADDRESS``, or the calling process itself with
   ``serial=True`` (no dask at all, for debugging);
3. each result is written to the store by the driver as soon as it arrives, so an interrupted
   sweep loses nothing that finished; a worker that dies has its tasks rescheduled by dask
   (said on stderr), and a local worker that dies while the cluster starts is started again or
   left out (:func:`_start_local_cluster`, said on stderr too);
4. a task that raises does not stop the others: the sweep reports the failing inputs and the cause
   on stderr as they happen and raises :class:`SweepError` at the end, once every other result is
   stored.

Progress (one bar over tasks) and logs go to stderr. :func:`add_sweep_arguments` and
:func:`sweeper_from_args` give every subcommand the same ``--scheduler``, ``--workers``,
``--serial``, ``--store`` and ``--fresh`` options (docs/interface.md). :func:`slurm_cluster`
starts workers on a SLURM cluster with dask-jobqueue (docs/sweeps.md).
"""

from __future__ import annotations

import contextlib
import logging
import os
import socket
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

from validation.engine.deps import data_digest, data_files, derive_dependencies
from validation.engine.store import ResultStore, code_version, task_code_version, task_key

__all__ = ["Task", "Sweeper", "SweepError", "SchedulerUnreachableError", "probe_task",
           "DEFAULT_DEPS", "WORKER_ENV", "add_sweep_arguments", "sweeper_from_args",
           "slurm_cluster", "THREAD_VARIABLES", "START_ATTEMPTS"]

#: DEPRECATED, no longer a default: what the code version of a task without ``fn.sweep_deps``
#: covered before the dependencies were derived (:mod:`validation.engine.deps`). Kept only until
#: its last reader computes ``Task(fn, inputs).code_version()`` instead; then removed.
DEFAULT_DEPS = ("bim", "reduced", "validation")
#: Thread-count variables pinned to 1 on every worker process.
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                    "NUMBA_NUM_THREADS", "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")
WORKER_ENV = {v: "1" for v in THREAD_VARIABLES}
#: Rounds in which a local cluster (re)starts the workers that failed to start.
START_ATTEMPTS = 3


class SweepError(RuntimeError):
    """A sweep that could not finish every task.

    Attributes
    ----------
    failures : list of (str, str)
        ``(task label with its inputs, cause)`` of each failed task.
    results : list
        The results in task order, ``None`` where the task failed.
    """

    def __init__(self, message, failures=(), results=()):
        super().__init__(message)
        self.failures = list(failures)
        self.results = list(results)


class SchedulerUnreachableError(SweepError):
    """The dask scheduler given by ``--scheduler`` did not answer in time."""


def _fn_name(fn) -> str:
    return f"{fn.__module__}.{fn.__qualname__}"


@dataclass(frozen=True)
class Task:
    """One independent unit of work: ``fn(**inputs)``, keyed by its inputs and code.

    The code version (:meth:`code_version`) hashes, by default, the sources the task can run —
    derived from its imports by :func:`validation.engine.deps.derive_dependencies` — and the data
    files it declares as ``fn.sweep_data`` (a tuple of paths relative to the project root, or a
    callable of the inputs returning one). A task may instead name its sources by hand (the
    form used before the derivation existed, kept so that stored keys do not change until each
    task drops it): ``deps`` here, else ``fn.sweep_deps``.

    Attributes
    ----------
    fn : callable
        A module-level function (workers import it by name).
    inputs : dict
        Plain data (numbers, strings, lists, dicts): they key the store.
    deps : tuple of str, optional
        Packages, modules or data files whose sources the result depends on, overriding the
        derivation (see :func:`validation.engine.store.code_version`); default ``fn.sweep_deps``
        (a tuple, or a callable of the inputs) when the function has one, else derived.
    """

    fn: object
    inputs: dict = field(default_factory=dict)
    deps: tuple | None = None

    @property
    def name(self) -> str:
        """The function's qualified name."""
        return _fn_name(self.fn)

    def _named_deps(self):
        """The hand-written dependencies (``deps``, else ``fn.sweep_deps``), or ``None``."""
        if self.deps is not None:
            return tuple(self.deps)
        d = getattr(self.fn, "sweep_deps", None)
        if d is None:
            return None
        return tuple(d(self.inputs) if callable(d) else d)

    def sources(self):
        """The derived dependencies (:class:`validation.engine.deps.Dependencies`)."""
        return derive_dependencies(self.fn)

    def dependencies(self) -> tuple:
        """The sources hashed into this task's code version (recorded in the provenance).

        The hand-written ones when given; otherwise the derived project modules, then the
        declared data files (their names relative to the project root).
        """
        named = self._named_deps()
        if named is not None:
            return named
        data = data_files(self.fn, self.inputs)
        names = data_digest(data, self.sources().root)[0] if data else ()
        return self.sources().modules + names

    def code_version(self) -> str:
        """Package version + hash of the dependencies' sources (and data files)."""
        named = self._named_deps()
        if named is not None:
            return code_version(named)
        return task_code_version(self.fn, self.inputs)

    def key(self) -> str:
        """The store key."""
        return task_key(self.name, self.inputs, self.code_version())

    def label(self) -> str:
        """``fn(k=v, ...)`` for messages."""
        args = ", ".join(f"{k}={v!r}" for k, v in self.inputs.items())
        return f"{self.fn.__qualname__}({args})"


def probe_task(x=0.0, seconds=0.0, fail=False, marker_dir=None):
    """A tiny task for tests and overhead measurements.

    Sleeps ``seconds``, then returns ``{"x": x, "value": sum(sin(x + 0.1 k), k < 1000)}``.

    Parameters
    ----------
    x : float
    seconds : float
        Simulated work.
    fail : bool
        Raise ``ValueError`` instead (a failing task).
    marker_dir : str, optional
        Create ``marker_dir/<x>.<pid>.<ns>`` on every computation, so a test can count how
        often each task was really computed (a side effect outside the result, used only to
        count).
    """
    import numpy as np

    if marker_dir is not None:
        Path(marker_dir).mkdir(parents=True, exist_ok=True)
        (Path(marker_dir) / f"{x!r}.{os.getpid()}.{time.monotonic_ns()}").touch()
    if seconds:
        time.sleep(seconds)
    if fail:
        raise ValueError(f"probe task asked to fail at x={x!r}")
    return {"x": x, "value": float(np.sin(x + 0.1 * np.arange(1000)).sum())}



def _pin_threads():
    """Limit BLAS/OpenMP (threadpoolctl) and numba to one thread in this process."""
    ctx = None
    try:
        from threadpoolctl import threadpool_limits

        ctx = threadpool_limits(1)
    except ImportError:  # pragma: no cover - threadpoolctl comes with scipy's stack
        pass
    try:
        import numba
        from numba.core import config

        # numba reads NUMBA_NUM_THREADS once, at its first import, and refuses to compile if
        # the variable later disagrees. A worker started by the spawn method imports the
        # parent's main module (a script importing the project imports numba) before the
        # nanny sets WORKER_ENV, so numba holds the machine's count while the variable says
        # 1, and the first compilation failed ("Cannot set NUMBA_NUM_THREADS to a different
        # value once the threads have been launched"; a fresh clone, whose kernels are not
        # cached yet). Keep the variable at numba's own value; the threads used are pinned
        # by set_num_threads
        os.environ["NUMBA_NUM_THREADS"] = str(config.NUMBA_NUM_THREADS)
        numba.set_num_threads(1)
    except (ImportError, ValueError):  # pragma: no cover
        pass
    return ctx


def execute(fn, inputs, pin_threads=True):
    """Run one task and return its record (never raises for an error of the task itself).

    Returns
    -------
    dict
        ``ok``, ``value`` or ``error`` / ``error_types`` / ``traceback``, ``seconds``,
        ``host``, ``pid``, ``started`` (Unix time). ``error_types`` names the exception's
        classes (``module.QualName``, its own first, then its bases), so that a caller can tell
        a documented error from a bug without importing the task's packages.
    """
    ctx = _pin_threads() if pin_threads else None
    started = time.time()
    t0 = time.perf_counter()
    rec = {"host": socket.gethostname(), "pid": os.getpid(), "started": started}
    try:
        rec["value"] = fn(**inputs)
        rec["ok"] = True
    except Exception as exc:  # noqa: BLE001 - reported with the task's inputs
        rec["ok"] = False
        rec["error"] = f"{type(exc).__name__}: {exc}"
        rec["error_types"] = [f"{c.__module__}.{c.__qualname__}" for c in type(exc).__mro__]
        rec["traceback"] = traceback.format_exc()
    finally:
        rec["seconds"] = time.perf_counter() - t0
        if ctx is not None:
            ctx.unregister()
    return rec


def _log(msg):
    print(msg, file=sys.stderr, flush=True)


def _root_cause(exc) -> str:
    """``Type: message`` of the first exception in the chain ``exc`` was raised from."""
    for _ in range(8):
        if exc.__cause__ is None:
            break
        exc = exc.__cause__
    return f"{type(exc).__name__}: {exc}"


def _start_local_cluster(n, attempts=None):
    """A dask ``LocalCluster`` of ``n`` single-threaded worker processes, robust to start-up losses.

    ``LocalCluster(n_workers=n)`` fails as a whole (``RuntimeError: Nanny failed to start``) when
    one worker process dies while it starts. Here the scheduler starts alone, then the workers
    are added and started together; those that failed are dropped and started again, for at most
    ``attempts`` rounds (default :data:`START_ATTEMPTS`). With fewer than ``n`` workers running
    at the end, the cluster goes on with them; either way one line on stderr says how many
    workers were lost, why, and how many run.

    Raises
    ------
    SweepError
        When not one worker could be started (the cluster is closed first).
    """
    from distributed import LocalCluster
    from distributed.core import Status

    attempts = START_ATTEMPTS if attempts is None else int(attempts)
    # memory: the share LocalCluster(n_workers=n) gives each worker (a fraction of the machine's)
    cluster = LocalCluster(n_workers=0, threads_per_worker=1, processes=True,
                           env=dict(WORKER_ENV), dashboard_address=":0",
                           silence_logs=logging.ERROR, memory_limit=1.0 / n)
    lost, causes, rounds = 0, [], 0
    try:
        while rounds < attempts:
            running = [w for w in cluster.workers.values() if w.status == Status.running]
            if len(running) >= n:
                break
            rounds += 1
            for _ in range(n - len(running)):
                cluster.worker_spec.update(cluster.new_worker_spec())
            try:
                # what LocalCluster's own constructor runs: start every worker of the spec
                cluster.sync(cluster._correct_state)
            except Exception as exc:  # noqa: BLE001 - a worker that failed to start
                if _root_cause(exc) not in causes:
                    causes.append(_root_cause(exc))
            for name, w in list(cluster.workers.items()):
                if w.status != Status.running:  # failed (and closed itself) while starting
                    lost += 1
                    cluster.worker_spec.pop(name, None)
                    cluster.workers.pop(name, None)
        running = sum(w.status == Status.running for w in cluster.workers.values())
    except BaseException:
        cluster.close()
        raise
    if not running:
        cluster.close()
        raise SweepError(f"no local dask worker could be started ({lost} worker processes "
                         f"failed to start in {rounds} attempts: {'; '.join(causes)})")
    if lost:
        then = ("started again" if running == n else
                f"going on with fewer after {rounds} attempts")
        why = "; ".join(causes) or "exited while starting"
        _log(f"sweep: {lost} worker process{'es' * (lost > 1)} lost at start-up ({why}); "
             f"{then}: {running} of {n} workers run")
    return cluster


class Sweeper:
    """Runs sweeps of independent tasks (see the module docstring).

    Parameters
    ----------
    store : str or path or ResultStore or None
        The result store (``None``: no store, everything is computed).
    fresh : bool
        Ignore stored results (new results are still written).
    serial : bool
        Run the tasks one after another in this process, without dask.
    scheduler : str, optional
        Address of an existing dask scheduler (``tcp://host:8786``) or a scheduler file.
    workers : int, optional
        Local cluster: number of worker processes (default: this machine's cores). With
        ``scheduler``: wait until at least this many workers are connected.
    progress : bool
        A progress bar over tasks on stderr.
    connect_timeout : float
        Seconds to wait for the scheduler (and for ``workers`` workers) before giving up.
    client : distributed.Client, optional
        Use this client (tests); it is not closed by :meth:`close`.
    expected_errors : iterable of str
        Qualified names (``module.QualName``) of exceptions the tasks raise by design (no
        steady state, an unresolved shape...): a task failing with one of them (or a subclass)
        is logged by its one-line cause only; any other failure, a bug, with its traceback.

    Attributes
    ----------
    stats : dict
        Counts over every sweep run by this object: ``tasks``, ``cached``, ``computed``,
        ``failed``, ``corrupt``; and ``seconds_tasks`` (sum of the tasks' own run times).
    """

    def __init__(self, store=None, fresh=False, serial=False, scheduler=None, workers=None,
                 progress=True, connect_timeout=10.0, client=None, expected_errors=()):
        self.store = (store if isinstance(store, ResultStore) or store is None
                      else ResultStore(store))
        self.fresh = bool(fresh)
        self.serial = bool(serial)
        self.scheduler = scheduler
        self.workers = None if workers is None else int(workers)
        if self.workers is not None and self.workers < 1:
            raise ValueError(f"--workers must be >= 1, got {workers}")
        self.progress = bool(progress)
        self.connect_timeout = float(connect_timeout)
        self.expected_errors = frozenset(expected_errors)
        self._client = client
        self._own_client = client is None
        self._cluster = None
        self.stats = {"tasks": 0, "cached": 0, "computed": 0, "failed": 0, "corrupt": 0,
                      "seconds_tasks": 0.0}

    # ------------------------------------------------------------------ engine

    @property
    def engine(self) -> str:
        """``serial``, ``local`` or ``scheduler ADDRESS``."""
        if self.serial:
            return "serial"
        if self.scheduler:
            return f"scheduler {self.scheduler}"
        return "local"

    def client(self):
        """The dask client, started on first use (a LocalCluster unless ``scheduler`` is set).

        A local worker that fails to start (its process killed or crashed while the cluster
        starts) is started again, up to :data:`START_ATTEMPTS` rounds; the sweep then goes on
        with the workers that run, and says so in one line on stderr (:func:`_start_local_cluster`).

        Raises
        ------
        SchedulerUnreachableError
            When the scheduler does not answer within ``connect_timeout`` seconds.
        SweepError
            When no local worker at all could be started.
        """
        if self._client is not None:
            return self._client
        from distributed import Client

        if self.scheduler:
            kw = ({"scheduler_file": self.scheduler} if os.path.isfile(self.scheduler)
                  else {"address": self.scheduler})
            try:
                self._client = Client(timeout=self.connect_timeout, **kw)
            except (OSError, TimeoutError) as exc:
                raise SchedulerUnreachableError(
                    f"cannot reach the dask scheduler at {self.scheduler!r} within "
                    f"{self.connect_timeout:g} s ({type(exc).__name__}: {exc}); is it running, "
                    "and is the address (tcp://HOST:PORT) right?") from None
            if self.workers:
                try:
                    self._client.wait_for_workers(self.workers, timeout=self.connect_timeout)
                except (OSError, TimeoutError) as exc:
                    n = len(self._client.scheduler_info().get("workers", {}))
                    self.close()
                    raise SchedulerUnreachableError(
                        f"the scheduler at {self.scheduler!r} has {n} workers, fewer than "
                        f"--workers {self.workers}, after {self.connect_timeout:g} s "
                        f"({type(exc).__name__})") from None
        else:
            self._cluster = _start_local_cluster(self.workers or os.cpu_count() or 1)
            self._client = Client(self._cluster)
        return self._client

    def close(self):
        """Close the client and the local cluster this object started."""
        if self._own_client and self._client is not None:
            try:
                self._client.close()
            finally:
                self._client = None
        if self._cluster is not None:
            try:
                self._cluster.close()
            finally:
                self._cluster = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    # ------------------------------------------------------------------ running

    def map(self, fn, inputs, desc=None, deps=None) -> list:
        """Run ``fn(**kw)`` for every ``kw`` in ``inputs``; the results in the same order.

        Raises
        ------
        SweepError
            If some task failed (after every other one has finished and been stored).
        """
        return self.run([Task(fn, dict(kw), deps) for kw in inputs], desc=desc)

    def run(self, tasks, desc=None) -> list:
        """Run :class:`Task` objects; their results in order (see :meth:`map`)."""
        from tqdm import tqdm

        tasks = list(tasks)
        desc = desc or (tasks[0].fn.__name__ if tasks else "sweep")
        keys = [t.key() for t in tasks]
        unique = {}
        for t, k in zip(tasks, keys, strict=True):
            unique.setdefault(k, t)
        values, failures = {}, {}
        todo = []
        for k, t in unique.items():
            if self.store is not None and not self.fresh:
                n_bad = len(self.store.corrupt)
                ok, value, _ = self.store.get(k)
                if len(self.store.corrupt) > n_bad:
                    self.stats["corrupt"] += 1
                    _log(f"sweep: store entry of {t.label()} is corrupt "
                         f"({self.store.last_error}); recomputing it")
                if ok:
                    values[k] = value
                    continue
            todo.append((k, t))
        self.stats["tasks"] += len(unique)
        self.stats["cached"] += len(values)
        bar = tqdm(total=len(unique), initial=len(values), desc=desc, file=sys.stderr,
                   disable=not self.progress, leave=False)
        try:
            if todo:
                runner = self._run_serial if self.serial else self._run_dask
                for k, t, rec in runner(todo):
                    self._accept(k, t, rec, values, failures)
                    bar.update()
        finally:
            bar.close()
        results = [values.get(k) for k in keys]
        if failures:
            lines = [f"  {lab}: {cause}" for lab, cause in failures.values()]
            raise SweepError(f"{len(failures)} of {len(unique)} tasks of {desc!r} failed "
                             f"(the other {len(unique) - len(failures)} results are kept"
                             + (f" in {self.store.root}" if self.store is not None else "")
                             + "):\n" + "\n".join(lines),
                             failures=list(failures.values()), results=results)
        return results

    def _accept(self, k, t, rec, values, failures):
        if rec["ok"]:
            values[k] = rec["value"]
            self.stats["computed"] += 1
            self.stats["seconds_tasks"] += rec["seconds"]
            if self.store is not None:
                prov = {"fn": t.name, "inputs": t.inputs, "code_version": t.code_version(),
                        "deps": list(t.dependencies()), "degree": t.inputs.get("degree"),
                        "seconds": rec["seconds"], "started": rec["started"],
                        "host": rec["host"], "pid": rec["pid"], "engine": self.engine,
                        "stored": time.time()}
                self.store.put(k, rec["value"], prov)
        else:
            self.stats["failed"] += 1
            failures[k] = (t.label(), rec["error"])
            tb = rec.get("traceback", "").rstrip().replace("\n", "\n    ")
            if self.expected_errors.intersection(rec.get("error_types", ())):
                tb = ""  # a documented error of the task: its one-line cause says it all
            _log(f"sweep: task FAILED: {t.label()}\n  cause: {rec['error']}"
                 + (f"\n    {tb}" if tb else ""))

    def _run_serial(self, todo):
        for k, t in todo:
            yield k, t, execute(t.fn, t.inputs)

    def _run_dask(self, todo):
        from distributed import as_completed

        client = self.client()
        watch = {"on": True}

        def lost(event):  # a scheduler event, in the client's thread
            msg = event[1] if isinstance(event, (tuple, list)) and len(event) == 2 else {}
            if (watch["on"] and isinstance(msg, dict) and msg.get("action") == "remove-worker"
                    and not msg.get("expected")):
                n = len(msg.get("processing-tasks") or ())
                _log(f"sweep: worker {msg.get('worker')} lost mid-sweep; the {n} "
                     f"task{'s' * (n != 1)} assigned to it run again on the others"
                     + (" (its nanny starts it again)" if self._cluster is not None else ""))

        client.subscribe_topic("all", lost)
        futures = {}
        for k, t in todo:
            fut = client.submit(execute, t.fn, t.inputs, key=f"{t.fn.__name__}-{k[:24]}",
                                pure=False)
            futures[fut] = (k, t)
        try:
            for fut in as_completed(list(futures)):
                k, t = futures[fut]
                try:
                    rec = fut.result()
                except Exception as exc:  # noqa: BLE001 - e.g. KilledWorker: a task that kills
                    rec = {"ok": False, "error": f"{type(exc).__name__}: {exc}",
                           "traceback": ""}
                yield k, t, rec
                fut.release()
        finally:
            watch["on"] = False
            with contextlib.suppress(Exception):  # a closed client: nothing left to watch
                client.unsubscribe_topic("all")
            for fut in futures:
                fut.release()


# ---------------------------------------------------------------------- command line


def add_sweep_arguments(parser):
    """Add ``--scheduler``, ``--workers``, ``--serial``, ``--store``, ``--fresh`` to a parser."""
    g = parser.add_argument_group("sweep engine (docs/sweeps.md)")
    g.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run the tasks on an existing dask.distributed cluster "
                        "(tcp://HOST:PORT or a scheduler file); default: a local cluster")
    g.add_argument("--workers", type=int, default=None, metavar="N",
                   help="local cluster: N worker processes (default: one per core); with "
                        "--scheduler: wait for N workers")
    g.add_argument("--serial", action="store_true",
                   help="run the tasks one after another in this process (no dask)")
    g.add_argument("--store", default=None, metavar="DIR",
                   help="resumable result store (default: OUT/store, i.e. out/store)")
    g.add_argument("--fresh", action="store_true", help="ignore the stored results")
    g.add_argument("--connect-timeout", type=float, default=10.0, metavar="S",
                   help="seconds to wait for --scheduler before giving up (default 10)")
    return parser


def sweeper_from_args(args, expected_errors=()) -> Sweeper:
    """The :class:`Sweeper` of a parsed command line (see :func:`add_sweep_arguments`).

    ``expected_errors``: qualified names (``module.QualName``) of the exceptions a task may
    raise by design; a task failing with one of them is logged by its one-line cause, any
    other failure with its traceback as well.
    """
    store = args.store if args.store is not None else os.path.join(args.out, "store")
    if args.serial and args.scheduler:
        raise ValueError("--serial and --scheduler exclude each other")
    return Sweeper(store=store, fresh=args.fresh, serial=args.serial, scheduler=args.scheduler,
                   workers=args.workers, progress=not getattr(args, "quiet", False),
                   connect_timeout=args.connect_timeout, expected_errors=expected_errors)


# ---------------------------------------------------------------------- clusters


def slurm_cluster(cores=16, memory="32GB", walltime="02:00:00", queue=None, account=None,
                  python=None, **kw):
    """A dask-jobqueue ``SLURMCluster`` whose jobs run one single-threaded worker per core.

    Each job asks for ``cores`` cores and ``memory``, starts ``cores`` worker processes of one
    thread each and exports :data:`WORKER_ENV` first (BLAS, OpenMP and numba on one thread).
    Scale it with ``cluster.scale(jobs=J)``, then pass ``cluster.scheduler_address`` to
    ``--scheduler`` (recipe: docs/sweeps.md). Needs the optional extra ``cluster``
    (``pip install -e '.[cluster]'``).

    Returns
    -------
    dask_jobqueue.SLURMCluster
    """
    try:
        from dask_jobqueue import SLURMCluster
    except ImportError as exc:  # pragma: no cover - depends on the optional extra
        raise ImportError("slurm_cluster needs dask-jobqueue: pip install -e '.[cluster]'") \
            from exc
    prologue = [f"export {k}={v}" for k, v in WORKER_ENV.items()]
    prologue += list(kw.pop("job_script_prologue", []))
    return SLURMCluster(cores=cores, processes=cores, memory=memory, walltime=walltime,
                        queue=queue, account=account, python=python or sys.executable,
                        job_script_prologue=prologue, **kw)


# ---------------------------------------------------------------------- probe command


def main(argv=None) -> int:
    """``python -m validation.engine.sweep probe``: a sweep of :func:`probe_task` (overheads).

    Prints one JSON object (``results``, ``stats``, ``seconds``) on stdout. Exit codes as the
    main command line: 0, 3 for failed tasks or no scheduler, 130 when interrupted.
    """
    import argparse
    import json

    from validation.engine.sweep import probe_task as task  # by its importable name, not __main__'s

    p = argparse.ArgumentParser(prog="python -m validation.engine.sweep")
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("probe", help="a sweep of tiny probe tasks")
    s.add_argument("--n", type=int, default=16, help="number of tasks")
    s.add_argument("--seconds", type=float, default=0.0, help="simulated work per task")
    s.add_argument("--fail-at", type=int, nargs="*", default=[], help="indices that raise")
    s.add_argument("--marker-dir", default=None, help="count computations (probe_task)")
    s.add_argument("--out", default="out")
    s.add_argument("--quiet", action="store_true")
    add_sweep_arguments(s)
    args = p.parse_args(argv)
    inputs = [{"x": float(i), "seconds": args.seconds, "fail": i in args.fail_at,
               "marker_dir": args.marker_dir} for i in range(args.n)]
    t0 = time.perf_counter()
    try:
        with sweeper_from_args(args) as sw:
            results = sw.map(task, inputs, desc="probe")
    except SweepError as exc:
        _log(f"error: {exc}")
        return 3
    except KeyboardInterrupt:
        _log("interrupted: every finished task is in the store; rerun to resume")
        return 130
    json.dump({"results": results, "stats": sw.stats, "seconds": time.perf_counter() - t0},
              sys.stdout)
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
