"""Benchmark of the answer block of ``sspm optimize`` (issue 25's budget: it adds at most 50 % to a whole
run): every bundled case and the infeasible 10-strut Case B, each run as a whole ``sspm optimize``
process (import, search, answer, every file written) with the answer's searches and without them (the
private switch ``_SSPM_BENCH_ANSWER=off``: no binding re-solves, no least-violation stage, no
``feasible_without`` re-solves), interleaved, ``--repeat`` times; prints the median wall and CPU seconds
of both side by side and their ratio (CPU: the steadier one on a shared machine).

Run: python benchmarks/bench_answer.py [--repeat 3] [--case optimize-case_a ...]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CASES = {
    "optimize-case_a": ["case_a"],
    "optimize-case_a-free": ["case_a", "--set", "optimize.h=free"],
    "optimize-case_b": ["case_b"],
    "optimize-case_b-free": ["case_b", "--set", "optimize.h=free"],
    "optimize-simona": ["simona"],
    "optimize-simona-free": ["simona", "--set", "optimize.h=free"],
    "optimize-case_a-p90": ["case_a", "--set", "optimize.objective=weights_p90",
                            "--set", "tolerance.weights={distribution: uniform, range: [0, 1]}"],
    "optimize-case_b-10-struts": ["case_b", "--set", "struts=10", "--set", "optimize.h=free"],
}


def _run(args: list[str], answer: bool) -> tuple[float, float]:
    """One whole ``sspm optimize`` process: (wall s, CPU s of the child)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    if not answer:
        env["_SSPM_BENCH_ANSWER"] = "off"
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    with tempfile.TemporaryDirectory() as out:
        clock = time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "sspm_cli", "optimize", *args, "--out", out], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=ROOT, text=True)
        wall = time.perf_counter() - clock
    if done.returncode not in (0, 3):  # 3: the answer is not decoupled or not feasible (--check's code)
        raise SystemExit(f"sspm optimize {' '.join(args)} failed:\n{done.stderr}")
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--case", action="append", choices=sorted(CASES))
    args = parser.parse_args()
    print(f"python {sys.version.split()[0]}, load {os.getloadavg()[0]:.2f}; median of {args.repeat}, interleaved")
    print(f"{'case':28} {'without: wall':>13} {'CPU':>7}   {'with: wall':>10} {'CPU':>7}   {'wall':>6} {'CPU':>6}")
    for name in args.case or list(CASES):
        times: dict[bool, list] = {True: [], False: []}
        for _ in range(args.repeat):
            for answer in (False, True):
                times[answer].append(_run(CASES[name], answer))
        (w0, c0), (w1, c1) = ([statistics.median(t[i] for t in times[a]) for i in (0, 1)] for a in (False, True))
        print(f"{name:28} {w0:13.2f} {c0:7.2f}   {w1:10.2f} {c1:7.2f}   {w1 / w0 - 1:+6.0%} {c1 / c0 - 1:+6.0%}",
              flush=True)
    print(f"load at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
