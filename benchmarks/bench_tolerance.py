"""Speed of `sspm tolerance`: 1,000,000 samples, weights only and with a full tolerance section.

Run: python benchmarks/bench_tolerance.py [SAMPLES]

Prints samples per second of the engine (draws + batched evaluation, best of three) and the wall time
of the whole command (Python start, files, PNG) for the same run.
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import tempfile
import time

from sspm_cli.config.load import load_config
from sspm_cli.studies.tolerance import Draws, WeightSampling, run_tolerance

TOLERANCES = ["tolerance.r_a={uniform: 0.002}", "tolerance.r_b={uniform: 0.002}", "tolerance.alpha={normal: 0.005}",
              "tolerance.beta={normal: 0.005}", "tolerance.h={uniform: 0.05}", "tolerance.L={uniform: 0.003}",
              "tolerance.mass={uniform: 0.2, relative: true}", "tolerance.inertia={normal: 0.05, relative: true}"]


def engine_rate(overrides: list[str], samples: int, repeats: int = 3) -> float:
    config = load_config("case_b", overrides)
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        run_tolerance(config, WeightSampling(), config.tolerance, Draws(samples, 0))
        best = min(best, time.perf_counter() - start)
    return samples / best


def command_seconds(overrides: list[str], samples: int) -> float:
    with tempfile.TemporaryDirectory() as folder:
        command = [sys.executable, "-m", "sspm_cli.cli", "-q", "tolerance", "case_b", "--samples", str(samples),
                   "--json", "--out", folder] + [x for o in overrides for x in ("--set", o)]
        start = time.perf_counter()
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
        return time.perf_counter() - start


def main() -> None:
    samples = int(float(sys.argv[1])) if len(sys.argv) > 1 else 1_000_000
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}")
    for label, overrides in (("weights only", []), ("weights + 8 tolerances", TOLERANCES)):
        rate = engine_rate(overrides, samples)
        wall = command_seconds(overrides, samples)
        print(f"{label:24s} {samples:,} samples: engine {rate:,.0f} samples/s ({samples / rate:.2f} s), "
              f"whole command with files {wall:.2f} s")


if __name__ == "__main__":
    main()
