"""Speed of the step (e) evaluation against the straightforward implementation it replaced.

Run: python benchmarks/bench_specs.py [BATCH ...]   (default batches 256 1024)

Prints, side by side in one run, the median time per design of the full spec evaluation (workspace
volume with its error estimate, excursions, samples, indices, strut clearance) by the reference
(tests/reference_specs.py, the implementation before issue 11) and by sspm_cli.model.specs: one design (each
bundled config) and random batches; then the speed-up and the largest relative difference of anything
the two report (values, poses, causes, workspace, excursions, samples).  ``volume_error`` and
``unreached_volume`` are differences of two volumes, so theirs is the volumes' round-off (~1e-16)
divided by their size relative to the volume.
"""

from __future__ import annotations

import pathlib
import statistics
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))

import reference_specs  # noqa: E402
from sspm_cli.config.load import load_config  # noqa: E402
from sspm_cli.config.resolve import design_from_config  # noqa: E402
from sspm_cli.model.design import make_design  # noqa: E402
from sspm_cli.model.specs import evaluate_specs  # noqa: E402
from sspm_cli.model.workspace import motion_limits  # noqa: E402
from sspm_cli.config.resolve import config_limits  # noqa: E402


def median_time(function, repeats: int) -> float:
    function()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def random_batch(size: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    design = make_design(3, r_a=rng.uniform(0.4, 1.5, size), r_b=rng.uniform(0.8, 1.6, size),
                         alpha=rng.uniform(0.05, 0.4, size), beta=rng.uniform(0.05, 0.4, size),
                         h=rng.uniform(-0.5, 0.5, size), mass=500.0, Ixx=60.0, Iyy=60.0, Izz=90.0,
                         weights=np.ones(5), constraint="fixed_H", H=rng.uniform(1.0, 2.5, size))
    return design, motion_limits(design, 0.17 * design.L, 0.6), 0.1


def compare(label: str, design, limits, diameter, characteristic_length=None, repeats: int = 5) -> float:
    kwargs = dict(strut_diameter=diameter, characteristic_length=characteristic_length)
    ref = median_time(lambda: reference_specs.evaluate_specs(design, limits, **kwargs), max(1, repeats // 2))
    new = median_time(lambda: evaluate_specs(design, limits, **kwargs), repeats)
    gaps = reference_specs.differences(evaluate_specs(design, limits, **kwargs),
                                       reference_specs.evaluate_specs(design, limits, **kwargs))
    key = max(gaps, key=gaps.get)
    per = 1e3 / design.size
    print(f"{label:<16} {ref * per:9.3f} {new * per:9.3f} {ref / new:8.1f}x   {gaps[key]:.1e} ({key})")
    return gaps[key]


def main() -> None:
    batches = [int(x) for x in sys.argv[1:]] or [256, 1024]
    print(f"{'ms per design':<16} {'reference':>9} {'new':>9} {'speed-up':>9}   largest relative difference")
    for name in ("case_a", "case_b", "simona"):
        config = load_config(name)
        design = design_from_config(config)
        compare(f"{name} (one)", design, config_limits(config, design), config.limits.strut_diameter,
                config.limits.characteristic_length, repeats=21)
    for size in batches:
        compare(f"batch of {size}", *random_batch(size), repeats=5 if size <= 256 else 3)


if __name__ == "__main__":
    main()
