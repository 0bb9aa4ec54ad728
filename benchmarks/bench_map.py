"""Benchmark of the ``sspm map`` engine against a straightforward per-design loop.

Engine: :func:`sspm_cli.coupling_map.coupling_map` on a 1001 x 1001 (n, h) map of Case A (the
batched, chunked evaluation; start-up, refinement and plotting excluded), best of a few runs.
Loop: a plain Python loop that, for each of a few thousand points of the same grid, builds the
design as a batch of one (``design_from_config``) and calls ``model.evaluate`` on it: the same
model, one design at a time.  The loop's theta values are checked against the map's.

Run: python benchmarks/bench_map.py [--resolution 1001] [--loop 3000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from sspm_cli.config import design_from_config, load_config
from sspm_cli.coupling_map import coupling_map
from sspm_cli.model import evaluate


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolution", type=int, default=1001, help="points per axis of the engine's map")
    parser.add_argument("--loop", type=int, default=3000, help="designs evaluated one at a time")
    parser.add_argument("--repeats", type=int, default=3, help="engine runs (the best is reported)")
    args = parser.parse_args()

    config = load_config("case_a")
    params = ("n", "h")
    times = []
    result = None
    for _ in range(args.repeats):
        result = coupling_map(config, params, resolution=args.resolution)
        times.append(result.seconds)
    engine_seconds = min(times)
    engine_rate = result.points / engine_seconds

    rng = np.random.default_rng(0)
    picks = [tuple(int(rng.integers(size)) for size in result.resolution) for _ in range(args.loop)]
    loop_theta = np.empty(args.loop)
    start = time.perf_counter()
    for k, (i, j) in enumerate(picks):
        design = design_from_config(config, n=result.axes[0][i], h=result.axes[1][j])
        loop_theta[k] = np.degrees(evaluate(design, parts=False).theta[0])
    loop_seconds = time.perf_counter() - start
    loop_rate = args.loop / loop_seconds
    map_theta = np.array([result.theta_deg[i, j] for i, j in picks])
    agreement = float(np.nanmax(np.abs(loop_theta - map_theta)))

    print(f"machine: {os.cpu_count()} cores ({len(os.sched_getaffinity(0))} usable), {cpu_model()}; "
          f"Python {platform.python_version()}, numpy {np.__version__}; load average "
          f"{', '.join(f'{v:.2f}' for v in os.getloadavg())}")
    print(f"engine: coupling_map, {result.resolution[0]} x {result.resolution[1]} = {result.points:,} designs "
          f"(Case A, n x h), best of {args.repeats}: {engine_seconds:.3f} s = {engine_rate:,.0f} designs/s "
          f"(runs: {', '.join(f'{t:.3f}' for t in times)} s)")
    print(f"loop:   plain Python loop, model.evaluate on a batch of one per design, {args.loop:,} designs: "
          f"{loop_seconds:.3f} s = {loop_rate:,.0f} designs/s (max |theta difference| to the map "
          f"{agreement:.1e} deg)")
    print(f"ratio:  engine / loop = {engine_rate / loop_rate:,.0f}x")


if __name__ == "__main__":
    main()
