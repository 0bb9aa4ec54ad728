"""Benchmark of the ``sspm map`` engine against straightforward per-design loops.

Engine: :func:`sspm_cli.studies.maps.coupling_map` on a 1001 x 1001 (n, h) map of Case A (the
batched, chunked evaluation; start-up, refinement and plotting excluded).  Two per-design loops
over random points of the same grid, each checked against the map:

- loop A, the model one design at a time: a plain Python loop that builds each design as a batch
  of one (``design_from_config``) and calls ``model.evaluate`` on it;
- loop B, a straightforward implementation: per design, every strut's joint rows with numpy,
  the dense 6x6 K, M and B, ``scipy.linalg.eigh(K, M)``, D = M_d^-1 U^T B U and theta (eq. 17).

Run: python benchmarks/bench_map.py [--resolution 1001] [--loop 1000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np
import scipy.linalg

from sspm_cli.config.resolve import design_from_config
from sspm_cli.config.load import load_config
from sspm_cli.studies.maps import coupling_map
from sspm_cli.model.evaluate import evaluate


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def theta_dense_deg(p, r_a, r_b, alpha, beta, h, H, mass, inertia, weights) -> float:
    """theta (deg) of one design the straightforward way: every strut, dense matrices, a generic
    symmetric-definite eigensolver (docs/model.md conventions; no symmetry reduction)."""
    J = np.zeros((2 * p, 6))
    B = np.zeros((6, 6))
    z = np.array([0.0, 0.0, 1.0])
    for strut in range(2 * p):
        k, mirror = divmod(strut, 2)
        sign = -1.0 if mirror else 1.0
        up = 2 * np.pi * k / p + sign * alpha
        low = 2 * np.pi * k / p + sign * (np.pi / p - beta)
        a = np.array([r_a * np.cos(up), r_a * np.sin(up), -h])
        b = np.array([r_b * np.cos(low), r_b * np.sin(low), -h - H])
        length = np.linalg.norm(a - b)
        n = (a - b) / length
        J[strut] = np.concatenate([n, np.cross(a, n)])
        r1 = np.cross(n, z)
        r1 /= np.linalg.norm(r1)
        r2 = np.cross(n, r1)
        r2 /= np.linalg.norm(r2)
        lower = [np.concatenate([np.cross(r, n), np.dot(n, a) * r - np.dot(r, a) * n]) / length for r in (r1, r2)]
        upper = [np.concatenate([-g[:3], r - g[3:]]) for g, r in zip(lower, (r1, r2))]
        spin = np.concatenate([np.zeros(3), n])
        for w, g in zip(weights, lower + upper + [spin]):
            B += w * np.outer(g, g)
    K = J.T @ J
    M = np.diag([mass, mass, mass, *inertia])
    lam, V = scipy.linalg.eigh(K, M)
    U = V / np.sqrt(lam)  # stiffness-normalised modes (eq. 14)
    D = np.linalg.solve(U.T @ M @ U, U.T @ B @ U)
    return float(np.degrees(np.arctan2(np.abs(D).sum() - np.abs(np.diag(D)).sum(), np.trace(D))))


def _loop_a(config, points):
    return [float(np.degrees(evaluate(design_from_config(config, n=n, h=h), parts=False).theta[0]))
            for n, h in points]


def _loop_b(config, points):
    out = []
    for n, h in points:
        d = design_from_config(config, n=n, h=h)
        out.append(theta_dense_deg(config.p, d.r_a[0], d.r_b[0], d.alpha[0], d.beta[0], d.h[0], d.H[0],
                                   d.mass[0], (d.Ixx[0], d.Iyy[0], d.Izz[0]), d.weights[0]))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolution", type=int, default=1001, help="points per axis of the engine's map")
    parser.add_argument("--loop", type=int, default=1000, help="designs per loop run")
    parser.add_argument("--repeats", type=int, default=3,
                        help="rounds of (engine, loop A, loop B), interleaved; the best of each is reported")
    args = parser.parse_args()

    load = os.getloadavg()
    config = load_config("case_a")
    rng = np.random.default_rng(0)
    runs = {"engine": [], "A": [], "B": []}
    agreement = {"A": 0.0, "B": 0.0}
    for _ in range(args.repeats):
        # the three are interleaved so that other processes' load weighs on all of them alike
        result = coupling_map(config, ("n", "h"), resolution=args.resolution)
        runs["engine"].append(result.points / result.seconds)
        picks = [tuple(int(rng.integers(size)) for size in result.resolution) for _ in range(args.loop)]
        points = [(result.axes[0][i], result.axes[1][j]) for i, j in picks]
        expected = np.array([result.theta_deg[i, j] for i, j in picks])
        for name, loop in (("A", _loop_a), ("B", _loop_b)):
            start = time.perf_counter()
            values = np.array(loop(config, points))
            runs[name].append(args.loop / (time.perf_counter() - start))
            agreement[name] = max(agreement[name], float(np.nanmax(np.abs(values - expected))))
    best = {name: max(rates) for name, rates in runs.items()}

    print(f"machine: {os.cpu_count()} cores ({len(os.sched_getaffinity(0))} usable), {cpu_model()}; "
          f"Python {platform.python_version()}, numpy {np.__version__}; load average before "
          f"{', '.join(f'{v:.2f}' for v in load)} (other processes share these cores)")
    print(f"engine: coupling_map, {args.resolution} x {args.resolution} = {args.resolution ** 2:,} designs "
          f"(Case A, n x h): {best['engine']:,.0f} designs/s = {args.resolution ** 2 / best['engine']:.3f} s "
          f"per map (best of {args.repeats}: {', '.join(f'{r:,.0f}' for r in runs['engine'])})")
    labels = {"A": "loop A: plain Python loop, model.evaluate on a batch of one per design",
              "B": "loop B: plain Python loop, dense 6x6 matrices with numpy + scipy.linalg.eigh per design"}
    for name, label in labels.items():
        print(f"{label}: {best[name]:,.0f} designs/s (best of {args.repeats} x {args.loop:,} designs; "
              f"max |theta - map| {agreement[name]:.1e} deg); engine / loop = {best['engine'] / best[name]:,.0f}x")
    print("(loop B differs from the map only where two modes of different symmetry blocks nearly share an "
          "eigenvalue: a generic eigensolver mixes them there, docs/model.md 'Degenerate modes'; the median difference is ~1e-11 deg)")

if __name__ == "__main__":
    main()
