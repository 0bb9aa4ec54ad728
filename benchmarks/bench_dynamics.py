"""Benchmark of the damped-mode analysis and the free response.

Batched: :func:`sspm_cli.model.dynamics.damped_modes` on N random designs at once (the symmetry blocks,
numpy's batched eig, the greedy pairing vectorised over the batch).  Loop: the same function called
once per design (a batch of one each), on the first few thousand designs; their eigenvalues are
checked against the batched ones.  Also: one ``modal_free_response`` on the default grid of Case A.

Run: python benchmarks/bench_dynamics.py [--designs 100000] [--loop 2000]
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from conftest import random_designs  # noqa: E402
from sspm_cli.config.resolve import design_from_config  # noqa: E402
from sspm_cli.config.load import load_config
from sspm_cli.model.dynamics import damped_modes, modal_free_response  # noqa: E402
from sspm_cli.studies.simulate import time_grid  # noqa: E402
from sspm_cli.model.evaluate import evaluate  # noqa: E402

K_LEG = 2.0e6


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--designs", type=int, default=100_000)
    parser.add_argument("--loop", type=int, default=2000)
    args = parser.parse_args()
    designs = random_designs(np.random.default_rng(1), args.designs)
    evaluation = evaluate(designs)
    start = time.perf_counter()
    batched = damped_modes(evaluation, K_LEG)
    batched_time = time.perf_counter() - start

    start = time.perf_counter()
    looped = [damped_modes(evaluate(designs.take(np.array([i]))), K_LEG).exact.eigenvalues[0]
              for i in range(args.loop)]
    loop_time = time.perf_counter() - start
    assert np.allclose(np.array(looped), batched.exact.eigenvalues[:args.loop], rtol=1e-12)

    config = load_config("case_a")
    case_a = evaluate(design_from_config(config))
    frequencies = np.sqrt(K_LEG * case_a.eigenvalues) / (2 * np.pi)
    times = time_grid(frequencies, 1, None)
    start = time.perf_counter()
    modal_free_response(case_a, K_LEG, 1, times)
    response_time = time.perf_counter() - start

    print(f"python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}")
    print(f"damped_modes, batched: {args.designs:,} designs in {batched_time:.2f} s "
          f"({1e6 * batched_time / args.designs:.1f} us per design)")
    print(f"damped_modes, one design at a time (evaluate included): {args.loop:,} designs in {loop_time:.2f} s "
          f"({1e6 * loop_time / args.loop:.0f} us per design)")
    print(f"modal_free_response, Case A default grid ({times.size:,} samples): {response_time:.3f} s")


if __name__ == "__main__":
    main()
