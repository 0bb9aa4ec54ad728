"""Benchmark of ``sspm tradeoff``: an 8-point front beside one ``sspm optimize`` run of the same config
(the issue's target: the front costs at most 3x the run), each timed in this process, alternating
(the machine's load changes both alike); also each stage of the front and its refinement count.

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
        clock = time.perf_counter()
        run = optimize(config)
        single = time.perf_counter() - clock
        clock = time.perf_counter()
        front = tradeoff(config, spec=key, values=np.linspace(float(low), float(high), int(count)))
        seconds = time.perf_counter() - clock
        refined = sum(1 for p in front.points if p.run.search.refinement.starts)
        print(f"optimize: {single:6.2f} s (theta {run.final.theta_deg:.4f} deg)   "
              f"tradeoff, {len(front.points)} points: {seconds:6.2f} s = {seconds / single:.2f}x   "
              f"stages " + ", ".join(f"{name} {value:.2f} s" for name, value in front.stages.items())
              + f"; {refined} points refined, {front.designs_evaluated:,} designs; monotone: {front.monotone}")


if __name__ == "__main__":
    main()
