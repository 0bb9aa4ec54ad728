"""Speed of ``sspm sweep --specs``: the code before issue 30 against today's, in this process and on a
local Dask cluster of 2 workers, side by side in one run.

Run: python benchmarks/bench_sweep.py [SIDE] [REPEATS]     (default a 32 x 32 grid, 3 repeats)

The sweep is Case A over ``geometry.n = 0.4:1:SIDE`` and ``geometry.h = -0.5:0.1:SIDE`` with the specs, in
the default chunks (64 designs), as ``sspm sweep case_a --param ... --specs [--workers 0 | --workers 2]``
runs it: the chunks through :func:`~sspm_cli.studies.sweep_dask.run_chunks`, each stored as Parquet.
"before" is revision :data:`BEFORE` (the sweep as issue 30 measured it), exported with ``git archive``
into a temporary folder; "now" is this checkout.  Every run is a fresh process with that tree first on
``PYTHONPATH`` (its Dask workers inherit it), the four kinds of run interleaved, ``REPEATS`` times each;
medians are printed.  The wall time counts the chunks only (a local cluster's start-up is printed apart),
"CPU here" is this process's CPU over the run (the scheduler, the client, the Parquet files), "chunk CPU"
the workers' own thread CPU inside the chunks (per design: what a design costs where it runs).  With other jobs on the machine the absolute figures are
inflated; the ratios of runs made side by side are what the benchmark is for, and the 2-worker speed-up
needs free cores: with Linux's ``sched_autogroup`` on, the processes of one session share one session's
part of a busy machine, so two workers get no more CPU than one process (chunk CPU / wall shows it); the
chunk CPU per design then says whether a design costs on a worker what it costs in-process.  Last, the two trees'
datasets are compared column by column: the numbers must be identical.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The revision before issue 30's sweep work (the "today's code" of the issue).
BEFORE = "33162c2a36690e49924d3f3ccf866750c33563ba"
KINDS = (("before", 0), ("now", 0), ("before", 2), ("now", 2))


def one_run(side: int, workers: int, out: str) -> dict:
    """One timed sweep in this process (``workers`` 0) or on a local cluster: what the parent prints."""
    from sspm_cli.config.load import load_config
    from sspm_cli.render.sweep_files import SweepFolder
    from sspm_cli.studies.sweep import SweepKey, plan_sweep
    from sspm_cli.studies.sweep_dask import dask_client, run_chunks

    keys = [SweepKey("geometry.n", 0.4, 1.0, side), SweepKey("geometry.h", -0.5, 0.1, side)]
    plan = plan_sweep(load_config("case_a"), keys, specs=True)
    warm = plan_sweep(load_config("case_a"), keys[:1], specs=True, chunk_size=1)

    def timed(client):
        store = SweepFolder.open(Path(out), plan)
        run_chunks(warm.manifest(), [0, 1], lambda chunk, rows: None, client=client)  # imports, caches
        started, cpu = time.perf_counter(), time.process_time()
        run = run_chunks(plan.manifest(), store.pending(), store.write_chunk, client=client)
        return {"designs": plan.designs, "chunks": plan.chunks, "wall": time.perf_counter() - started,
                "cpu_here": time.process_time() - cpu, "chunk_cpu": sum(run.chunk_cpu_seconds),
                "model": sum(run.chunk_seconds)}

    if workers == 0:
        return timed(None) | {"startup": 0.0}
    started = time.perf_counter()
    with dask_client(workers=workers) as client:
        client.wait_for_workers(workers)
        startup = time.perf_counter() - started
        return timed(client) | {"startup": startup}


def export_before(folder: Path) -> Path:
    """The tree of :data:`BEFORE` under ``folder`` (``git archive``: nothing in this checkout changes)."""
    tree = folder / "before"
    tree.mkdir()
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", BEFORE, "sspm_cli"],
                             check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(tree)], input=archive, check=True)
    return tree


def launch(tree: Path, side: int, workers: int, out: Path) -> dict:
    environment = dict(os.environ, PYTHONPATH=str(tree))
    environment.pop("MALLOC_TRIM_THRESHOLD_", None)
    done = subprocess.run([sys.executable, __file__, "--one", str(side), str(workers), str(out)], cwd=tree,
                          env=environment, check=True, capture_output=True, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def identical(first: Path, second: Path) -> str:
    """"identical", or the first column where the two datasets differ."""
    import numpy as np
    import pyarrow.parquet as pq

    a, b = (pq.read_table(folder / "sweep.parquet") for folder in (first, second))
    if a.column_names != b.column_names or a.num_rows != b.num_rows:
        return "different columns or rows"
    for name in a.column_names:
        x, y = (t.column(name).to_numpy(zero_copy_only=False) for t in (a, b))
        same = np.array_equal(x, y, equal_nan=True) if x.dtype.kind == "f" else np.array_equal(x, y)
        if not same:
            return f"column {name} differs"
    return "identical"


def report(results: dict, side: int, repeats: int, load: float) -> None:
    median = {kind: {key: statistics.median(r[key] for r in runs) for key in runs[0]} for kind, runs in results.items()}
    designs = side * side
    print(f"sspm sweep case_a --specs: {side} x {side} = {designs:,} designs in chunks of 64, median of {repeats}; "
          f"load average {load:.1f} at the start, {os.getloadavg()[0]:.1f} at the end")
    print(f"  {'run':<22} {'wall s':>8} {'designs/s':>10} {'ms/design':>10} {'CPU here s':>11} {'chunk CPU s':>12}"
          f" {'CPU ms/design':>14} {'start-up s':>11}")
    rate = {}
    for (tree, workers), m in median.items():
        rate[tree, workers] = designs / m["wall"]
        label = f"{tree}, " + ("in-process" if workers == 0 else f"{workers} workers")
        print(f"  {label:<22} {m['wall']:8.2f} {rate[tree, workers]:10.1f} {1e3 * m['wall'] / designs:10.2f} "
              f"{m['cpu_here']:11.2f} {m['chunk_cpu']:12.2f} {1e3 * m['chunk_cpu'] / designs:14.2f} {m['startup']:11.1f}")
    for tree in ("before", "now"):
        print(f"  {tree}: 2 workers / in-process {rate[tree, 2] / rate[tree, 0]:.2f}x")
    print(f"  now / before: in-process {rate['now', 0] / rate['before', 0]:.2f}x, 2 workers "
          f"{rate['now', 2] / rate['before', 2]:.2f}x")


def main() -> None:
    if sys.argv[1:2] == ["--one"]:
        side, workers, out = int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
        print(json.dumps(one_run(side, workers, out)))
        return
    side = int(sys.argv[1]) if len(sys.argv) > 1 else 32
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as folder:
        trees = {"before": export_before(Path(folder)), "now": ROOT}
        results: dict = {kind: [] for kind in KINDS}
        for repeat in range(repeats):
            for tree, workers in KINDS:
                out = Path(folder) / f"{tree}-{workers}-{repeat}"
                results[tree, workers].append(launch(trees[tree], side, workers, out))
        report(results, side, repeats, load)
        print("  rows, before and now (in-process): "
              + identical(Path(folder) / "before-0-0", Path(folder) / "now-0-0")
              + "; now, in-process and 2 workers: " + identical(Path(folder) / "now-0-0", Path(folder) / "now-2-0"))


if __name__ == "__main__":
    main()
