"""Benchmark of theta at moved poses (:func:`sspm_cli.model.pose_coupling.pose_coupling`).

Engine: Case A's design at random poses inside its workspace box (|x|, |y|, |z| <= 0.1 m,
|rx|, |ry|, |rz| <= 0.3 rad), in one call.  Side by side in the same run:

- ``numpy.linalg.eigh`` alone on as many 6 x 6 matrices (the floor of any path that decomposes one
  symmetric matrix per pose);
- a straightforward per-pose loop: the dense ``K``, ``M``, ``B`` of the pose
  (:func:`sspm_cli.model.pose.pose_rows`), ``scipy.linalg.eigh(K, M)``, ``D = M_d^-1 U^T B U`` and
  theta (eq. 17), checked against the engine;
- a 201 x 201 (x, rz) pose map (:func:`sspm_cli.studies.maps.coupling_map`, with the limit checks;
  start-up and plotting excluded).

Run: python benchmarks/bench_pose.py [--poses 100000] [--loop 300] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np
import scipy.linalg

from sspm_cli.config.load import load_config
from sspm_cli.config.resolve import design_from_config
from sspm_cli.model.pose import pose_rows
from sspm_cli.model.pose_coupling import pose_coupling
from sspm_cli.studies.maps import coupling_map


def best_of(repeats, function):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
    return min(times), result


def loop_theta(design, poses):
    out = []
    for pose in poses:
        rows = pose_rows(design, pose[None, None, :])
        K, M, B = rows.K_unit[0, 0], rows.M[0, 0], rows.B[0, 0]
        lam, U = scipy.linalg.eigh(K, M)
        U = U / np.sqrt(lam)                       # stiffness-normalised, U^T K U = I
        D = np.diag(lam) @ U.T @ B @ U             # M_d^-1 U^T B U, M_d = diag(1 / lambda)
        off = np.sum(np.abs(D)) - np.sum(np.abs(np.diag(D)))
        out.append(np.arctan2(off, np.trace(D)))
    return np.array(out)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=100_000)
    parser.add_argument("--loop", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print(f"python {platform.python_version()}, numpy {np.__version__}, {os.cpu_count()} cpus, "
          f"load average {os.getloadavg()[0]:.2f}")
    config = load_config("case_a", [])
    design = design_from_config(config)
    rng = np.random.default_rng(1)
    poses = rng.uniform(-1, 1, (args.poses, 6)) * np.array([0.1, 0.1, 0.1, 0.3, 0.3, 0.3])

    seconds, result = best_of(args.repeats, lambda: pose_coupling(design, poses))
    assert np.all(result.valid)
    print(f"engine   pose_coupling:       {args.poses:,} poses in {seconds:.3f} s = {args.poses / seconds:,.0f} poses/s")
    A = np.broadcast_to(np.eye(6), (args.poses, 6, 6)) + 1e-3 * rng.normal(size=(args.poses, 6, 6))
    A = A + np.swapaxes(A, -1, -2)
    floor, _ = best_of(args.repeats, lambda: np.linalg.eigh(A))
    print(f"floor    numpy.linalg.eigh:   {args.poses:,} matrices in {floor:.3f} s = {args.poses / floor:,.0f} /s "
          f"({100 * floor / seconds:.0f} % of the engine's time)")
    loop_seconds, theta = best_of(1, lambda: loop_theta(design, poses[:args.loop]))
    error = np.max(np.abs(theta - result.theta[:args.loop, 0]))
    print(f"loop     per pose, scipy eigh: {args.loop:,} poses in {loop_seconds:.3f} s = "
          f"{args.loop / loop_seconds:,.0f} poses/s (engine {loop_seconds / args.loop * args.poses / seconds:.0f}x "
          f"faster); max |theta difference| {error:.2e} rad")
    map_seconds, grid = best_of(args.repeats, lambda: coupling_map(config, ("x", "rz"), None, 201))
    print(f"map      201 x 201 (x, rz):    {grid.points:,} points in {map_seconds:.3f} s "
          f"({grid.masked:,} outside the limits); theta alone {grid.seconds:.3f} s")


if __name__ == "__main__":
    main()
