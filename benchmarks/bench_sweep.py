"""Speed of ``sspm sweep`` on Dask: a sweep with specs on 2 workers against 1, and Dask's per-chunk
overhead against the model's own time.

Run: python benchmarks/bench_sweep.py [DESIGNS] [CHUNK]      (default 256 designs, chunks of 16)

Side by side in one run, on the same chunks: in this process (no Dask), a LocalCluster of 1 worker and
one of 2 (process workers, one thread each).  Times are wall-clock of the chunks only (the cluster's
start-up is printed apart); "model" is the sum of the chunks' own evaluation times measured inside
:func:`~sspm_cli.studies.sweep.evaluate_chunk`; the overhead per chunk is (workers x wall - model) / chunks:
scheduling, moving the rows back and writing them; "CPU" is the chunks' thread CPU time, and CPU / wall
says how many cores the run got (less than its workers when other jobs share the machine).  A second part measures the overhead alone with
chunks of one design, theta only.
"""

from __future__ import annotations

import logging
import math
import sys
import tempfile
import time
from pathlib import Path

from distributed import Client, LocalCluster

from sspm_cli.config.load import load_config
from sspm_cli.render.sweep_files import SweepFolder
from sspm_cli.studies.sweep import SweepKey, plan_sweep
from sspm_cli.studies.sweep_dask import run_chunks


def timed_run(plan, client):
    with tempfile.TemporaryDirectory() as folder:
        store = SweepFolder.open(Path(folder), plan)
        started = time.perf_counter()
        run = run_chunks(plan.manifest(), store.pending(), store.write_chunk, client=client)
        return time.perf_counter() - started, sum(run.chunk_seconds), sum(run.chunk_cpu_seconds)


def cluster(workers):
    started = time.perf_counter()
    local = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                         silence_logs=logging.ERROR)
    client = Client(local)
    client.wait_for_workers(workers)
    return local, client, time.perf_counter() - started


def row(label, wall, model, cpu, chunks, workers):
    overhead = (workers * wall - model) / chunks
    print(f"  {label:<22} {wall:7.2f} s wall   model {model:6.2f} s (CPU {cpu:6.2f} s)   overhead/chunk "
          f"{1e3 * overhead:6.1f} ms   model/chunk {1e3 * model / chunks:7.1f} ms   busy {model / (workers * wall):4.0%}")


def main() -> None:
    designs = int(sys.argv[1]) if len(sys.argv) > 1 else 256
    chunk = int(sys.argv[2]) if len(sys.argv) > 2 else 16
    config = load_config("case_a")
    side = math.isqrt(designs)
    specs = plan_sweep(config, [SweepKey("geometry.n", 0.3, 0.9, side), SweepKey("geometry.h", -0.5, 0.3, designs // side)],
                       chunk_size=chunk, specs=True)
    tiny = plan_sweep(config, [SweepKey("geometry.n", 0.3, 0.9, 200)], chunk_size=1)
    print(f"sweep with specs: {specs.designs} designs (case_a over n, h) in {specs.chunks} chunks of {chunk}")
    row("in-process (no Dask)", *timed_run(specs, None), specs.chunks, 1)
    results = {}
    for workers in (1, 2):
        local, client, startup = cluster(workers)
        try:
            timed_run(tiny, client)  # warm the workers' imports
            timing = timed_run(specs, client)
            results[workers] = timing
            row(f"LocalCluster {workers} worker{'s' if workers > 1 else ''}", *timing, specs.chunks, workers)
            row("  1-design chunks", *timed_run(tiny, client), tiny.chunks, workers)
            print(f"  {'':<22} (cluster start-up {startup:.1f} s)")
        finally:
            client.close()
            local.close()
    (wall1, _, cpu1), (wall2, _model2, cpu2) = results[1], results[2]
    print(f"speed-up 2 workers / 1 worker: {wall1 / wall2:.2f}x (wall clock); the chunks' CPU time over the wall "
          f"time of their run: {cpu2 / wall2:.2f} cores in use with 2 workers, {cpu1 / wall1:.2f} with 1 (a free "
          f"2-core machine gives 2 and 1)")


if __name__ == "__main__":
    main()
