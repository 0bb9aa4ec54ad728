"""Running a sweep's chunks: in this process, on a local Dask cluster, or on an existing one.

Every chunk is :func:`sspm_cli.studies.sweep.evaluate_chunk` of the sweep's manifest (plain data) and
the chunk number, so a worker needs sspm installed and nothing else from this process.  Results come
back to this process, which stores each one as it arrives (the workers need no shared file system).
At most a few chunks per worker thread are in flight, so memory stays bounded by the chunk size
whatever the sweep's size.  Dask (``pip install 'sspm[sweep]'``) is imported only here.
"""

from __future__ import annotations

import logging
import os
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Callable

from ..errors import InputError
from .sweep import SweepError, evaluate_chunk

#: Chunks in flight per worker thread: enough to hide the round trip, few enough to bound memory.
IN_FLIGHT_PER_THREAD = 2
INSTALL_HINT = "pip install 'sspm[sweep]'"


class MissingExtra(SweepError):
    """Dask or pyarrow is not installed."""


def require_sweep_extra() -> None:
    """Raise :class:`MissingExtra` saying how to install the ``sweep`` extra if dask, distributed or
    pyarrow cannot be imported."""
    missing = []
    for module in ("dask", "distributed", "pyarrow"):
        try:
            __import__(module)
        except ImportError:
            missing.append(module)
    if missing:
        raise MissingExtra(f"sspm sweep needs {' and '.join(missing)} (the sweep extra): {INSTALL_HINT}")


@dataclass
class ChunkRun:
    """What running the chunks took: where, how long, and each chunk's own evaluation time (wall clock
    and CPU, as :func:`~sspm_cli.studies.sweep.evaluate_chunk` measured them)."""

    executor: str
    workers: int
    chunks_run: int = 0
    seconds: float = 0.0
    chunk_seconds: list = field(default_factory=list)
    chunk_cpu_seconds: list = field(default_factory=list)

    def add(self, timing: dict) -> None:
        self.chunks_run += 1
        self.chunk_seconds.append(timing["seconds"])
        self.chunk_cpu_seconds.append(timing["cpu_seconds"])


#: How long the scheduler at ``--scheduler`` has to accept a connection, then to send its handshake (s).
CONNECT_SECONDS = 10.0
HANDSHAKE_SECONDS = 10.0
#: The schemes of a remote scheduler's address (inproc:// only reaches a scheduler inside this process).
SCHEMES = ("tcp", "tls")
#: A Dask handshake's first frame is a few hundred bytes; a length past this is not Dask talking.
MAX_HANDSHAKE_BYTES = 1 << 26


def scheduler_address(text: str) -> tuple[str, str, str, int]:
    """``(address, scheme, host, port)`` of a ``--scheduler`` address (``tcp://host:8786``, ``tls://...``,
    or ``host:8786`` for tcp); a malformed one is an :class:`~sspm_cli.errors.InputError` (``scheduler``) saying what an address looks like."""
    shown = repr(text) if text.strip() != text or not text else text
    example = "give tcp://HOST:PORT of a `dask scheduler`, e.g. tcp://127.0.0.1:8786"
    scheme, separator, rest = text.strip().partition("://")
    if not separator:
        scheme, rest = "tcp", text.strip()
    if scheme not in SCHEMES:
        raise InputError("scheduler", f"the scheme {scheme}:// is not one a remote scheduler speaks "
                         f"({', '.join(s + '://' for s in SCHEMES)}); {example}", value=shown)
    host, colon, port = rest.rpartition(":")
    host = host.strip("[]")
    if not colon or not host or not port.isascii() or not port.isdigit() or not 0 < int(port) < 65536:
        raise InputError("scheduler", f"not HOST:PORT with a port 1-65535; {example}", value=shown)
    return f"{scheme}://{rest}", scheme, host, int(port)


def probe_scheduler(text: str) -> str:
    """The address of ``--scheduler text`` once something there has spoken Dask's protocol: connected
    within :data:`CONNECT_SECONDS` and sent the first frame of a Dask handshake within
    :data:`HANDSHAKE_SECONDS` (a scheduler speaks first).  Anything else (nothing listening, an HTTP
    dashboard that waits for a request, a server with a banner) is a one-line InputError."""
    import socket
    import struct

    address, scheme, host, port = scheduler_address(text)
    hint = "start one with `dask scheduler` and workers with `dask worker ADDRESS`"
    try:
        connection = socket.create_connection((host, port), timeout=CONNECT_SECONDS)
    except OSError as exc:
        raise InputError("scheduler", f"cannot connect ({exc.strerror or exc}); {hint}", value=address) from None
    if scheme != "tcp":  # the TLS handshake comes first: the Client's own timeout bounds the rest
        connection.close()
        return address
    with connection:
        connection.settimeout(HANDSHAKE_SECONDS)
        head = b""
        try:
            while len(head) < 8:
                part = connection.recv(8 - len(head))
                if not part:
                    break
                head += part
        except OSError:
            pass
    if len(head) < 8 or not 0 < struct.unpack("<Q", head)[0] <= MAX_HANDSHAKE_BYTES:
        said = (f"sent no Dask handshake within {HANDSHAKE_SECONDS:g} s (a dashboard's HTTP port?)" if not head
                else "speaks another protocol, not Dask's")
        raise InputError("scheduler", f"something listens there but {said}; give the scheduler's own "
                         f"port (8786 by default), or {hint}", value=address)
    return address


#: Dask settings of a local cluster (set while it runs: a worker process takes its environment and
#: config from them).  Dask's nanny sets ``MALLOC_TRIM_THRESHOLD_=65536`` in every worker by default,
#: which fixes glibc's mmap threshold at 128 kB: each of a chunk's large numpy temporaries (a block of
#: step (e) workspace samples is megabytes) is then mapped, page-faulted in and unmapped again, and a
#: design costs 2.3x the CPU it costs in this process (measured: 744,000 page faults for 192 designs
#: against 32,000).  ``None`` unsets it (glibc's own adaptive thresholds).  The BLAS pools stay at one
#: thread (one single-threaded worker per core).  The statistical profiler (for a dashboard this cluster
#: does not start) is off, and the housekeeping ticks are slower: idle, the scheduler, nannies and
#: workers took 12 % of a core between them at Dask's defaults, 2.4 % at these.
LOCAL_CLUSTER_CONFIG = {
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
    **{f"distributed.nanny.pre-spawn-environ.{name}": 1
       for name in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")},
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.worker.memory.monitor-interval": "1s",
}


@contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None, processes: bool = True):
    """A ``dask.distributed`` Client: of the scheduler at ``scheduler`` (e.g. ``tcp://host:8786``), or of
    a LocalCluster of ``workers`` single-threaded workers (default: this machine's cores) on 127.0.0.1, set
    up as :data:`LOCAL_CLUSTER_CONFIG` says, closed after.  Workers started apart run chunks up to 2.3x faster
    with that trim threshold raised: ``MALLOC_TRIM_THRESHOLD_=268435456 dask worker ADDRESS``."""
    from distributed import Client, LocalCluster

    if scheduler is not None:
        scheduler = probe_scheduler(scheduler)
        try:
            client = Client(scheduler, timeout=f"{CONNECT_SECONDS:g}s")
        except (OSError, TimeoutError) as exc:
            raise SweepError(f"scheduler {scheduler}: cannot connect ({exc}); start one with "
                             f"`dask scheduler` and `dask worker {scheduler}`") from None
        try:
            yield client
        finally:
            client.close()
        return
    import dask

    count = workers or os.cpu_count() or 1
    with dask.config.set(LOCAL_CLUSTER_CONFIG):
        with _workers_ignore_ctrl_c():
            cluster = LocalCluster(n_workers=count, threads_per_worker=1, processes=processes,
                                   dashboard_address=None, silence_logs=logging.ERROR)
        with cluster, Client(cluster) as client:
            yield client


@contextmanager
def _workers_ignore_ctrl_c():
    """Start worker processes with SIGINT ignored (a disposition they inherit; Python then installs no
    KeyboardInterrupt handler): a Ctrl-C reaches the whole process group, and only this process should
    answer it (it stops the cluster, which ends the workers quietly) instead of every nanny and worker
    printing its own traceback."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def describe_client(client) -> tuple[str, int]:
    """A line saying what ``client`` runs on, and its worker thread count."""
    info = client.scheduler_info()
    threads = sum(w.get("nthreads", 1) for w in info.get("workers", {}).values())
    return f"dask {info.get('address', '?')} ({len(info.get('workers', {}))} workers, {threads} threads)", threads


def run_chunks(manifest: dict, chunks, store: Callable, client=None,
               progress: Callable | None = None) -> ChunkRun:
    """Evaluate ``chunks`` (chunk numbers) of the sweep ``manifest`` and call ``store(chunk, rows)`` for
    each as it finishes (in completion order), then ``progress(done, total)``.  ``client``: a Dask
    Client, or ``None`` to run in this process.  Ctrl-C cancels what is in flight; stored chunks stay."""
    chunks = list(chunks)
    started = time.perf_counter()
    if client is None:
        run = ChunkRun(executor="in-process", workers=1)
        for chunk in chunks:
            rows, timing = evaluate_chunk(manifest, chunk)
            store(chunk, rows)
            run.add(timing)
            if progress:
                progress(run.chunks_run, len(chunks))
        run.seconds = time.perf_counter() - started
        return run

    from distributed import as_completed

    executor, threads = describe_client(client)
    if threads == 0:
        client.wait_for_workers(1, timeout=60)
        executor, threads = describe_client(client)
    run = ChunkRun(executor=executor, workers=threads)
    window = max(1, IN_FLIGHT_PER_THREAD * threads)
    pending = iter(chunks)
    running = {}

    def submit():
        for chunk in pending:
            # the manifest (a few kB) travels with each task: no scattered data a lost worker could take along
            future = client.submit(evaluate_chunk, manifest, chunk, pure=False)
            running[future] = chunk
            return future
        return None

    futures = as_completed([f for f in (submit() for _ in range(window)) if f is not None])
    try:
        for future in futures:
            rows, timing = future.result()
            chunk = running.pop(future)
            future.release()
            store(chunk, rows)
            run.add(timing)
            if progress:
                progress(run.chunks_run, len(chunks))
            following = submit()
            if following is not None:
                futures.add(following)
    except BaseException:
        client.cancel(list(running))
        raise
    run.seconds = time.perf_counter() - started
    return run
