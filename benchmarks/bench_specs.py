"""Speed of the step (e) evaluation: one design (what the optimiser calls in its loop) and a batch.

Run: python benchmarks/bench_specs.py [BATCH]

Prints the median time of one full spec evaluation of each bundled config (workspace volume with its
error estimate, excursions, samples, indices, clearance) and the time per design of a random batch.
"""

from __future__ import annotations

import statistics
import sys
import time

import numpy as np

from sspm_cli.config.load import load_config
from sspm_cli.model.design import make_design
from sspm_cli.reports.specs import config_specs
from sspm_cli.model.specs import evaluate_specs
from sspm_cli.model.workspace import motion_limits


def median_time(function, repeats: int = 20) -> float:
    function()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    batch = int(sys.argv[1]) if len(sys.argv) > 1 else 50
    for name in ("case_a", "case_b", "simona"):
        config = load_config(name)
        print(f"{name}: one design {1e3 * median_time(lambda: config_specs(config)):.1f} ms")
    rng = np.random.default_rng(0)
    design = make_design(3, r_a=rng.uniform(0.4, 1.5, batch), r_b=rng.uniform(0.8, 1.6, batch),
                         alpha=rng.uniform(0.05, 0.4, batch), beta=rng.uniform(0.05, 0.4, batch),
                         h=rng.uniform(-0.5, 0.5, batch), mass=500.0, Ixx=60.0, Iyy=60.0, Izz=90.0,
                         weights=np.ones(5), constraint="fixed_H", H=rng.uniform(1.0, 2.5, batch))
    limits = motion_limits(design, 0.17 * design.L, 0.6)
    seconds = median_time(lambda: evaluate_specs(design, limits, strut_diameter=0.1), repeats=3)
    print(f"batch of {batch}: {1e3 * seconds / batch:.1f} ms per design")


if __name__ == "__main__":
    main()
