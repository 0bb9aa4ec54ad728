"""Benchmark of what each ``optimize.objective`` costs per design, side by side in one run.

Case A designs over (n, alpha, beta), in one batch (``--designs``), through the optimiser's own
evaluation (:meth:`sspm_cli.studies.optimize.DesignSpace.measure`):

- ``neutral``: theta at the neutral pose (the reference);
- ``weights_p90``: one modal analysis per design, theta for every draw of the weights from the parts'
  modal damping (``optimize.weight_samples`` draws), and a straightforward reference beside it: the
  design evaluated once per draw (the path ``sspm tolerance`` takes for one design);
- ``workspace_max`` / ``workspace_mean``: theta at the 433 workspace samples of every design;
- the full step (e) specs of Case A, for scale (what the grid stage pays per design anyway).

Run: python benchmarks/bench_objective.py [--designs 256] [--draws 1000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import platform

import numpy as np

from bench_pose import best_of  # the script's folder is on the path
from sspm_cli.config.load import load_config
from sspm_cli.model.evaluate import evaluate
from sspm_cli.studies.optimize import DesignSpace


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=256)
    parser.add_argument("--draws", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    config = load_config("case_a", ["tolerance.weights={distribution: uniform, range: [0, 1]}",
                                    f"optimize.weight_samples={args.draws}"])
    space = DesignSpace.from_config(config, "strut_clearance")
    rng = np.random.default_rng(0)
    points = {"n": rng.uniform(0.4, 1.0, args.designs), "h": np.full(args.designs, config.geometry.h),
              "alpha": rng.uniform(0, 0.3, args.designs), "beta": rng.uniform(0, 0.3, args.designs)}
    design = space.design(points)
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, load average "
          f"{os.getloadavg()[0]:.2f}; Case A, {args.designs} designs in one batch, best of {args.repeats}")

    rows = []
    for name in ("neutral", "weights_p90", "workspace_max"):
        seconds, value = best_of(args.repeats, lambda: space.measure(name, design))
        rows.append((name, seconds, value))
    assert space.draws is not None
    weights = space.draws.weights

    def one_evaluation_per_draw():
        repeated = design.take(np.repeat(np.arange(design.size), len(weights)))
        repeated = repeated.with_values(weights=np.tile(weights, (design.size, 1)))
        theta = np.degrees(evaluate(repeated, parts=False).theta).reshape(design.size, len(weights))
        return np.percentile(theta, 90, axis=1)

    seconds, reference = best_of(args.repeats, one_evaluation_per_draw)
    p90 = rows[1][2]
    rows.insert(2, ("weights_p90, one evaluation per draw", seconds, reference))
    seconds, _ = best_of(args.repeats, lambda: space.margins(design, np.zeros(design.size, dtype=bool)))
    rows.append(("full step (e) specs (no objective)", seconds, None))

    neutral = rows[0][1]
    print(f"{'':40s} {'ms/design':>10s} {'x neutral':>10s}")
    for name, seconds, _ in rows:
        print(f"{name:40s} {1e3 * seconds / args.designs:10.3f} {seconds / neutral:10.1f}")
    print(f"weights_p90: the two paths agree to {np.nanmax(np.abs(p90 - reference)):.1e} deg "
          f"({len(weights)} draws)")


if __name__ == "__main__":
    main()
