"""The worker threads of the layer-operator assembly and of the GMRES layer products.

Target latitudes of the assembly and longitude blocks of a product are independent; each
worker holds its own kernel buffers. :data:`THREADS` (set with :func:`set_threads`) fixes
their number; ``None`` uses the cores not busy with other processes
(:func:`auto_threads`). The BLAS pools stay at one thread (:mod:`bim._threads`): the
threads here each call single-threaded BLAS.
"""

import os
import time
from collections import deque
from concurrent.futures import ThreadPoolExecutor

__all__ = ["THREADS", "set_threads", "auto_threads", "assembly_threads", "product_threads",
           "PARALLEL_MIN_DEGREE", "PRODUCT_MIN_DEGREE", "AUTO_THREADS_TTL"]


#: worker threads of the assembly (target latitudes are independent; each worker holds its
#: own kernel buffers) and of the GMRES products (longitude blocks); ``None``: the idle
#: cores (:func:`auto_threads`).
#: Set with :func:`set_threads`. The BLAS pools stay at one thread (bim._threads): the
#: threads here each call single-threaded BLAS.
THREADS = None


#: smallest degree at which the assembly uses several threads (below, thread start-up
#: costs more than it saves; measured side by side, docs/bim.md "Speed")
PARALLEL_MIN_DEGREE = 8


def set_threads(n):
    """Set :data:`THREADS` (``None``: one per core)."""
    global THREADS
    if n is not None and int(n) < 1:
        raise ValueError(f"threads must be >= 1 or None, got {n}")
    THREADS = None if n is None else int(n)


def _cores():
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


_CPU_SAMPLES = deque(maxlen=256)


def _own_load():
    """This process's mean number of busy threads over about the last minute: its CPU
    time (all threads) over the wall time since the oldest sample of the last 60 s, at
    least 1 (the caller is running); 1 until a second of samples exists."""
    now, cpu = time.monotonic(), time.process_time()
    _CPU_SAMPLES.append((now, cpu))
    while len(_CPU_SAMPLES) > 1 and now - _CPU_SAMPLES[0][0] > 60.0:
        _CPU_SAMPLES.popleft()
    t0, c0 = _CPU_SAMPLES[0]
    if now - t0 < 1.0:
        return 1.0
    return max(1.0, (cpu - c0) / (now - t0))


def auto_threads():
    """Threads for :data:`THREADS` = None: the cores not busy with other processes, judged
    from the 1-minute load average less this process's own share (:func:`_own_load`, at
    least 1). On the shared 2-core machine threads lost to the serial path whenever
    another process was running (p = 32 assembly 1.05 s with 2 threads against 0.69 s
    serial at load 2.2-2.6; docs/bim.md "Speed"), so a busy machine gets the serial path;
    on an idle one they won (p = 32 solve 0.58 s against 0.82-0.86 s serial). Subtracting
    the process's own measured share rather than one thread keeps a run on two threads from
    reading its own load as another process's and falling back to serial after a minute.

    The answer is kept for :data:`AUTO_THREADS_TTL` seconds (a GMRES solve asks once per
    layer product; the load average moves over a minute), which also keeps the samples of
    :func:`_own_load` spread over its minute."""
    now = time.monotonic()
    if _AUTO_THREADS and now - _AUTO_THREADS[0] < AUTO_THREADS_TTL:
        return _AUTO_THREADS[1]
    n = _cores()
    try:
        others = max(0.0, os.getloadavg()[0] - _own_load())
    except (AttributeError, OSError):
        others = 0.0
    out = max(1, min(n, int(round(n - others))))
    _AUTO_THREADS[:] = [now, out]
    return out


#: seconds for which :func:`auto_threads` keeps its answer
AUTO_THREADS_TTL = 0.5


_AUTO_THREADS = []  # [time, threads] of the last decision


#: smallest degree at which the GMRES layer products split their longitudes over threads
PRODUCT_MIN_DEGREE = 24


_POOL = {}


def _product_pool(n):
    """A persistent pool of n worker threads for the GMRES products (one product lasts
    0.3-15 ms at p = 16-32, about the cost of starting threads anew)."""
    pool = _POOL.get(n)
    if pool is None:
        pool = _POOL[n] = ThreadPoolExecutor(n, thread_name_prefix="bim-products")
    return pool


def product_threads(p, tasks):
    """Worker threads of one layer product of degree p over ``tasks`` longitudes."""
    if p < PRODUCT_MIN_DEGREE:
        return 1
    n = auto_threads() if THREADS is None else THREADS
    return max(1, min(n, tasks))


def assembly_threads(p, tasks):
    """Worker threads for ``tasks`` independent pieces of the degree-p assembly."""
    if p < PARALLEL_MIN_DEGREE:
        return 1
    n = auto_threads() if THREADS is None else THREADS
    return max(1, min(n, tasks))
