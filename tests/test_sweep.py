"""The sweep layer on a real dask LocalCluster: equality with serial runs, worker deaths, driver
interrupts, a result store that is never trusted blindly, failing tasks, unreachable schedulers,
and the SLURM job script (validation.engine.sweep, validation.engine.store, validation.tasks)."""

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from reduced import figures as rf
from reduced import tables as rt
from validation.engine.store import ResultStore, StoreError, clear_code_version_cache
from validation.engine.sweep import (
    START_ATTEMPTS,
    THREAD_VARIABLES,
    WORKER_ENV,
    SchedulerUnreachableError,
    Sweeper,
    SweepError,
    Task,
    probe_task,
    slurm_cluster,
)
from validation.tasks import sweep_phase_diagram, sweep_tables

ROOT = Path(__file__).resolve().parents[1]
#: small reduced-model studies (a few seconds each)
TABLE_KW = {"deltas": (0.1, 0.2), "small_deltas": (), "omega_variants": False}
PD_KW = {"delta": 0.43, "n_ca": 2, "n_lam": 3}


@pytest.fixture(scope="module")
def client():
    """A real LocalCluster: 2 single-threaded worker processes with pinned thread counts."""
    distributed = pytest.importorskip("distributed")
    import logging

    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       env=dict(WORKER_ENV), dashboard_address=":0",
                                       silence_logs=logging.ERROR)
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def _probe_inputs(n, seconds=0.0, marker_dir=None):
    return [{"x": float(i), "seconds": seconds, "marker_dir": marker_dir} for i in range(n)]


def _markers(d):
    return sorted(float(p.name.split(".")[0] + "." + p.name.split(".")[1])
                  for p in Path(d).iterdir()) if Path(d).exists() else []


def test_worker_threads_pinned(client):
    """Every worker process runs with BLAS, OpenMP and numba on one thread."""
    env = client.run(lambda: {k: os.environ.get(k) for k in WORKER_ENV})
    assert len(env) == 2
    for values in env.values():
        assert values == WORKER_ENV


def test_local_cluster_equals_serial_bitwise(client, tmp_path):
    """Tables and phase diagram on the cluster == the serial sweep == the plain functions."""
    plain_tables = rt.tables(progress=False, **TABLE_KW)
    plain_pd = rf.phase_diagram(progress=False, **PD_KW)
    with Sweeper(store=tmp_path / "s", client=client, progress=False) as sw:
        dist_tables = sweep_tables(sw, corrected=False, **TABLE_KW)
        dist_pd = sweep_phase_diagram(sw, **PD_KW)
        assert sw.stats["computed"] >= 4 + 2 and sw.stats["cached"] == 0
    with Sweeper(store=None, serial=True, progress=False) as sw:
        serial_tables = sweep_tables(sw, corrected=False, **TABLE_KW)
        serial_pd = sweep_phase_diagram(sw, **PD_KW)
    # exact equality of every float (dict ==), not a tolerance
    assert dist_tables == serial_tables == plain_tables
    assert dist_pd == serial_pd == plain_pd
    # the rerun is served from the store, with the same values
    with Sweeper(store=tmp_path / "s", client=client, progress=False) as sw:
        assert sweep_tables(sw, corrected=False, **TABLE_KW) == plain_tables
        assert sw.stats == {**sw.stats, "computed": 0, "cached": 4}


def test_worker_killed_mid_sweep(tmp_path, capfd):
    """SIGKILL of a busy worker: the sweep completes, each result once and equal to serial,
    and says on stderr that it lost the worker."""
    distributed = pytest.importorskip("distributed")
    import logging

    n = 12
    marks = tmp_path / "marks"
    inputs = _probe_inputs(n, seconds=0.4, marker_dir=str(marks))
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       env=dict(WORKER_ENV), dashboard_address=":0",
                                       silence_logs=logging.CRITICAL)
    c = distributed.Client(cluster)
    killed = {}

    def killer():
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and len(_markers(marks)) < 3:
            time.sleep(0.05)
        pids = c.run(os.getpid)
        busy = [a for a, keys in c.processing().items() if keys and a in pids]
        addr = busy[0] if busy else next(iter(pids))
        killed["pid"], killed["addr"] = pids[addr], addr
        os.kill(pids[addr], signal.SIGKILL)

    th = threading.Thread(target=killer)
    store = ResultStore(tmp_path / "s")
    try:
        with Sweeper(store=store, client=c, progress=False) as sw:
            th.start()
            results = sw.map(probe_task, inputs)
            th.join()
            stats = dict(sw.stats)
    finally:
        c.close()
        cluster.close()
    assert "pid" in killed
    err = capfd.readouterr().err
    assert err.count("lost mid-sweep") == 1 and killed["addr"] in err, err
    with pytest.raises(ProcessLookupError):
        os.kill(killed["pid"], 0)  # the worker really died
    serial = Sweeper(store=None, serial=True, progress=False).map(probe_task, inputs)
    assert results == serial
    assert [r["x"] for r in results] == [kw["x"] for kw in inputs]
    assert stats["computed"] == n and stats["failed"] == 0
    keys = {Task(probe_task, kw).key() for kw in inputs}
    assert set(store.keys()) == keys  # every result stored exactly once, nothing else
    # the killed worker was in the middle of a task, which ran again elsewhere
    assert len(_markers(marks)) > n


def _worker_children(pid):
    """The dask worker processes (multiprocessing spawn children) below process ``pid``."""
    import psutil

    found = []
    try:
        children = psutil.Process(pid).children(recursive=True)
    except psutil.Error:
        return found
    for c in children:
        try:
            if "spawn_main" in " ".join(c.cmdline()):
                found.append((c.create_time(), c.pid, c))
        except psutil.Error:
            continue
    return [c for *_, c in sorted(found, key=lambda t: t[:2])]


def _run_killing_at_start_up(tmp_path, workers, plan):
    """Run the probe command, SIGKILLing its worker processes as they appear, per ``plan``.

    ``plan[i]`` is ``"k"`` (kill) or ``"s"`` (spare) for the i-th worker process that appears;
    those after the plan are spared. Returns (completed process, killed pids, store, marks).
    """
    pytest.importorskip("psutil")
    store, marks = tmp_path / "s", tmp_path / "marks"
    cmd = [sys.executable, "-m", "validation.engine.sweep", "probe", "--n", "8", "--seconds",
           "0.1", "--marker-dir", str(marks), "--store", str(store), "--workers", str(workers),
           "--quiet"]
    env = dict(os.environ, PYTHONPATH=str(ROOT),
               DASK_DISTRIBUTED__WORKER__MULTIPROCESSING_METHOD="spawn")
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, cwd=tmp_path)
    seen, killed = [], []
    deadline = time.monotonic() + 60
    while proc.poll() is None and len(seen) < len(plan) and time.monotonic() < deadline:
        for c in _worker_children(proc.pid):
            if c.pid in {s.pid for s in seen}:
                continue
            if len(seen) == len(plan):  # several appeared in one scan: the plan is done
                break
            seen.append(c)
            if plan[len(seen) - 1] == "k":
                os.kill(c.pid, signal.SIGKILL)  # a real kill, while the cluster starts
                killed.append(c)
        time.sleep(0.005)
    out, err = proc.communicate(timeout=90)
    for c in killed:  # each really died (its pid gone, or reused by another process)
        assert not c.is_running(), c
    assert len(killed) == plan.count("k"), (killed, err)
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err), killed, store, marks


@pytest.mark.parametrize(("plan", "running"), [("k", 2), ("ks" + "k" * (START_ATTEMPTS - 1), 1)],
                         ids=["restarted", "fewer"])
def test_worker_killed_at_start_up(tmp_path, plan, running):
    """SIGKILL of a worker process while the local cluster starts: the sweep goes on.

    One kill: the worker is started again, 2 of 2 run. The same slot killed in every start-up
    round: the sweep goes on with 1 of 2. Either way every task is computed once, equal to the
    serial result, and stderr says what was lost and how many workers run.
    """
    out, killed, store, marks = _run_killing_at_start_up(tmp_path, 2, plan)
    assert out.returncode == 0, out.stderr
    assert f"{len(killed)} worker process" in out.stderr and "lost at start-up" in out.stderr
    assert f"{running} of 2 workers run" in out.stderr, out.stderr
    assert ("going on with fewer" in out.stderr) is (running < 2)
    res = json.loads(out.stdout)
    inputs = _probe_inputs(8, 0.1)
    serial = Sweeper(store=None, serial=True, progress=False).map(probe_task, inputs)
    assert res["results"] == serial
    assert res["stats"]["computed"] == 8 and res["stats"]["failed"] == 0
    assert _markers(marks) == [kw["x"] for kw in inputs]  # each task ran exactly once
    assert len(ResultStore(store).keys()) == 8
    pids = {int(p.name.split(".")[2]) for p in marks.iterdir()}
    assert len(pids) == running  # the tasks ran on the workers said to run
    assert not pids & {c.pid for c in killed}


def test_no_worker_starts_is_a_sweep_error(tmp_path):
    """Every start-up attempt killed: a SweepError naming the cause (exit 3), not a raw trace."""
    out, killed, store, _ = _run_killing_at_start_up(tmp_path, 1, "k" * START_ATTEMPTS)
    assert out.returncode == 3, out.stderr
    assert "no local dask worker could be started" in out.stderr
    assert f"{START_ATTEMPTS} worker processes failed to start" in out.stderr
    assert "Traceback" not in out.stderr and out.stdout == ""
    assert not Path(store).exists() or not ResultStore(store).keys()


def _probe_cmd(store, marks, *extra):
    return [sys.executable, "-m", "validation.engine.sweep", "probe", "--n", "16", "--seconds",
            "0.4", "--marker-dir", str(marks), "--store", str(store), "--workers", "2", "--quiet",
            *extra]


def _sigint_default():
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_sigint_then_rerun_recomputes_no_finished_task(tmp_path):
    """Interrupt the driver (SIGINT), rerun: only the unfinished tasks are computed again."""
    store, marks = tmp_path / "s", tmp_path / "marks"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    # a test run from a background job inherits SIGINT ignored, and Python then installs no
    # KeyboardInterrupt handler: the driver gets the default disposition, as from a terminal
    proc = subprocess.Popen(_probe_cmd(store, marks), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path,
                            preexec_fn=_sigint_default)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(ResultStore(store).keys()) < 4:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err
    finished = ResultStore(store).keys()
    assert 4 <= len(finished) < 16
    done_x = {ResultStore(store).read(k)[1]["inputs"]["x"] for k in finished}
    first_run_marks = _markers(marks)

    out = subprocess.run(_probe_cmd(store, marks), capture_output=True, text=True, env=env,
                         cwd=tmp_path, timeout=120)
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    assert res["stats"]["cached"] == len(finished)
    assert res["stats"]["computed"] == 16 - len(finished)
    second_run = list(_markers(marks))
    for x in first_run_marks:
        second_run.remove(x)
    assert len(second_run) == 16 - len(finished)  # counted by the tasks themselves
    assert not set(second_run) & done_x  # no finished task computed again
    serial = Sweeper(store=None, serial=True, progress=False).map(
        probe_task, _probe_inputs(16, 0.0, None))
    assert [r["value"] for r in res["results"]] == [r["value"] for r in serial]


def test_corrupt_entries_detected_and_recomputed(tmp_path):
    """Truncated, bit-flipped and garbled entries are detected, set aside and recomputed."""
    inputs = _probe_inputs(6)
    store = ResultStore(tmp_path / "s")
    first = Sweeper(store=store, serial=True, progress=False).map(probe_task, inputs)
    keys = [Task(probe_task, kw).key() for kw in inputs]
    p0, p1, p2 = (store.path(k) for k in keys[:3])
    p0.write_bytes(p0.read_bytes()[:-7])  # truncated payload
    raw = bytearray(p1.read_bytes())
    raw[-3] ^= 0x01  # one flipped bit in the payload
    p1.write_bytes(bytes(raw))
    p2.write_bytes(p2.read_bytes()[:20])  # truncated inside the header
    for k in keys[:3]:
        with pytest.raises(StoreError):
            store.read(k)
    sw = Sweeper(store=ResultStore(tmp_path / "s"), serial=True, progress=False)
    again = sw.map(probe_task, inputs)
    assert again == first
    assert sw.stats["corrupt"] == 3 and sw.stats["computed"] == 3 and sw.stats["cached"] == 3
    assert all(store.path(k).with_suffix(".corrupt").exists() for k in keys[:3])
    for k in keys:  # the recomputed entries are sound again
        assert store.read(k)[0] == first[keys.index(k)]
    fresh = Sweeper(store=store, fresh=True, serial=True, progress=False)
    fresh.map(probe_task, inputs)
    assert fresh.stats["computed"] == 6 and fresh.stats["cached"] == 0


def test_store_entry_keeps_provenance(tmp_path):
    store = ResultStore(tmp_path / "s")
    sw = Sweeper(store=store, serial=True, progress=False)
    sw.map(probe_task, [{"x": 1.5, "seconds": 0.01}])
    [key] = store.keys()
    value, prov = store.read(key)
    assert value == probe_task(1.5)
    assert prov["inputs"] == {"x": 1.5, "seconds": 0.01}
    assert prov["fn"] == "validation.engine.sweep.probe_task"
    assert prov["code_version"] == Task(probe_task, {"x": 1.5, "seconds": 0.01}).code_version()
    # the derived dependencies (validation.engine.deps): the probe's module and its packages
    assert prov["deps"] == ["validation", "validation.engine", "validation.engine.sweep"]
    assert prov["seconds"] >= 0.01 and prov["engine"] == "serial"


def test_other_code_version_not_reused(tmp_path, monkeypatch):
    """Editing a dependency's source, or another package version, changes every key."""
    pkg = tmp_path / "sweepdemo_pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    src = pkg / "work.py"
    src.write_text("def square(x):\n    return x * x\n\n\nsquare.sweep_deps = "
                   "('sweepdemo_pkg',)\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    clear_code_version_cache()
    from sweepdemo_pkg.work import square

    inputs = [{"x": float(i)} for i in range(4)]
    store = ResultStore(tmp_path / "s")

    def run():
        sw = Sweeper(store=store, serial=True, progress=False)
        out = sw.map(square, inputs)
        return out, sw.stats

    out, st = run()
    assert st["computed"] == 4 and out == [0.0, 1.0, 4.0, 9.0]
    assert run()[1]["cached"] == 4
    original = src.read_text()
    src.write_text(original + "# an edit of the source\n")
    clear_code_version_cache()
    st = run()[1]
    assert st["computed"] == 4 and st["cached"] == 0
    src.write_text(original)  # back to the first version: its entries are still valid
    clear_code_version_cache()
    assert run()[1]["cached"] == 4
    monkeypatch.setattr("validation.engine.store.package_version", lambda: "99.0")
    clear_code_version_cache()
    st = run()[1]
    assert st["cached"] == 0 and st["computed"] == 4
    clear_code_version_cache()


def test_failing_task_named_others_kept(client, tmp_path, capfd):
    """A raising task: its inputs and cause are reported, every other result is stored."""
    inputs = _probe_inputs(6)
    inputs[3]["fail"] = True
    store = ResultStore(tmp_path / "s")
    with Sweeper(store=store, client=client, progress=False) as sw:
        with pytest.raises(SweepError) as info:
            sw.map(probe_task, inputs)
    err = capfd.readouterr().err
    assert "x=3.0" in str(info.value) and "probe task asked to fail" in str(info.value)
    assert "task FAILED" in err and "x=3.0" in err and "ValueError" in err
    assert [f[0] for f in info.value.failures] == [Task(probe_task, inputs[3]).label()]
    res = info.value.results
    assert res[3] is None and all(r is not None for i, r in enumerate(res) if i != 3)
    assert len(store.keys()) == 5
    # the command line exits non-zero
    out = subprocess.run([sys.executable, "-m", "validation.engine.sweep", "probe", "--n", "4",
                          "--fail-at", "2", "--serial", "--store", str(tmp_path / "c"),
                          "--quiet"], capture_output=True, text=True,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=60)
    assert out.returncode == 3 and "x=2.0" in out.stderr


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_unreachable_scheduler_is_a_clear_error(tmp_path):
    """No scheduler at the address: a message naming it within the timeout, not a hang."""
    pytest.importorskip("distributed")
    addr = f"tcp://127.0.0.1:{_free_port()}"
    t0 = time.monotonic()
    with pytest.raises(SchedulerUnreachableError, match="cannot reach the dask scheduler"):
        Sweeper(store=None, scheduler=addr, connect_timeout=2, progress=False).map(
            probe_task, _probe_inputs(2))
    assert time.monotonic() - t0 < 20
    out = subprocess.run([sys.executable, "-m", "validation", "tables", "--json", "--no-files",
                          "--scheduler", addr, "--connect-timeout", "2", "--quiet",
                          "--store", str(tmp_path / "s")], capture_output=True, text=True,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=60)
    assert out.returncode == 3
    assert addr in out.stderr and "cannot reach" in out.stderr and out.stdout == ""


def test_slurm_job_script():
    """The dask-jobqueue job script: resources, one single-threaded worker per core, pinning."""
    pytest.importorskip("dask_jobqueue", reason="optional extra 'cluster' not installed")
    cluster = slurm_cluster(cores=8, memory="16GB", walltime="01:30:00", queue="compute",
                            account="vesicles")
    try:
        script = cluster.job_script()
    finally:
        cluster.close()
    lines = script.splitlines()
    assert lines[0].startswith("#!")
    for directive in ("#SBATCH -p compute", "#SBATCH -A vesicles", "#SBATCH -n 1",
                      "#SBATCH --cpus-per-task=8", "#SBATCH -t 01:30:00"):
        assert directive in lines, (directive, script)
    assert any(line.startswith("#SBATCH --mem=") for line in lines)
    for var in WORKER_ENV:
        assert f"export {var}=1" in lines
    start = [line for line in lines if "distributed.cli.dask_worker" in line]
    assert len(start) == 1 and start[0].startswith(sys.executable)
    assert "--nworkers 8" in start[0] and "--nthreads 1" in start[0]
    assert cluster.scheduler_address.split(":")[-1] in start[0]


def test_documented_task_errors_are_one_line_bugs_keep_their_traceback(tmp_path, capfd):
    # probe_task(fail=True) raises ValueError: declared expected, its traceback is not logged;
    # undeclared (a bug), it is
    for expected, shows_traceback in ((("builtins.ValueError",), False), ((), True)):
        sw = Sweeper(store=tmp_path / f"s{len(expected)}", serial=True, progress=False,
                     expected_errors=expected)
        with pytest.raises(SweepError):
            sw.map(probe_task, [{"x": 1.0, "fail": True}])
        err = capfd.readouterr().err
        assert "task FAILED: probe_task(x=1.0, fail=True)" in err
        assert "cause: ValueError" in err
        assert ("Traceback" in err) is shows_traceback


_MAIN_IMPORTING_NUMBA = '''
import numba  # noqa: F401 - a spawned worker imports this module before its environment is set
from validation.engine.sweep import Sweeper
import fresh_compile

if __name__ == "__main__":
    with Sweeper(workers=1, store=None, progress=False) as sw:
        print(sw.map(fresh_compile.task, [{"x": 2}]))
'''
_FRESH_COMPILE = '''
def task(x):
    import numba

    @numba.njit(cache=False)
    def f(y):
        return y + 1

    return int(f(x))
'''


def test_worker_compiles_when_the_main_module_imported_numba(tmp_path):
    """A script that imports numba at the top (every project script does, through bim): the
    spawned worker imports it before the nanny sets WORKER_ENV, so numba holds the machine's
    thread count while NUMBA_NUM_THREADS says 1, and the first compilation in the worker
    failed. Needs a machine with more than one core to fail without the fix (this one has 2)."""
    (tmp_path / "main.py").write_text(_MAIN_IMPORTING_NUMBA)
    (tmp_path / "fresh_compile.py").write_text(_FRESH_COMPILE)
    env = {k: v for k, v in os.environ.items() if k not in THREAD_VARIABLES}
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), str(ROOT)])
    out = subprocess.run([sys.executable, "main.py"], capture_output=True, text=True, env=env,
                         cwd=tmp_path, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    assert out.stdout.strip().splitlines()[-1] == "[3]", out.stdout
