"""Benchmark of ``sspm tradeoff``: an 8-point front beside one ``sspm optimize`` run of the same config
(the issue's target: the front costs at most 3x the run), each timed in this process, wall clock and
CPU (on a shared machine the CPU ratio is the steadier one); also each stage of the front.

Run: python benchmarks/bench_tradeoff.py [--config case_a] [--spec workspace_volume=0.15:0.5:8] [--repeat 1]
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # this checkout's sspm_cli
from sspm_cli.api import optimize, tradeoff  # noqa: E402
from sspm_cli.config.load import load_config  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--config", default="case_a")
    parser.add_argument("--spec", default="workspace_volume=0.15:0.5:8")
    parser.add_argument("--repeat", type=int, default=1)
    args = parser.parse_args()
    key, _, span = args.spec.partition("=")
    low, high, count = span.split(":")
    config = load_config(args.config)
    print(f"{platform.processor() or platform.machine()}, python {platform.python_version()}; "
          f"{args.config}, --spec {args.spec}")
    for _ in range(args.repeat):
        clock, cpu = time.perf_counter(), time.process_time()
        run = optimize(config)
        single, single_cpu = time.perf_counter() - clock, time.process_time() - cpu
        clock, cpu = time.perf_counter(), time.process_time()
        front = tradeoff(config, spec=key, values=np.linspace(float(low), float(high), int(count)))
        seconds, front_cpu = time.perf_counter() - clock, time.process_time() - cpu
        refined = sum(1 for p in front.points if p.run.search.refinement.starts)
        print(f"optimize: {single:6.2f} s, CPU {single_cpu:6.2f} s (theta {run.final.theta_deg:.4f} deg)   "
              f"tradeoff, {len(front.points)} points: {seconds:6.2f} s = {seconds / single:.2f}x, CPU {front_cpu:6.2f} s "
              f"= {front_cpu / single_cpu:.2f}x   "
              f"stages " + ", ".join(f"{name} {value:.2f} s" for name, value in front.stages.items())
              + f"; {refined} points refined, {front.designs_evaluated:,} designs; monotone: {front.monotone}")


if __name__ == "__main__":
    main()
