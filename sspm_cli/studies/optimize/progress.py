"""The progress lines of a run (``run_optimize``'s ``progress``), all in one place: one short line per
stage as it starts, for the person watching; the results themselves are data (:mod:`.result`)."""

from __future__ import annotations

from typing import Callable

import numpy as np

Say = Callable[[str], None]


def maps_c(say: Say, alpha_beta: tuple[float, float], resolution: int) -> None:
    alpha0, beta0 = alpha_beta
    say(f"step (c): theta over (n, h) at alpha = {alpha0:g}, beta = {beta0:g} rad, {resolution} x {resolution} designs")


def map_d(say: Say, carried: dict) -> None:
    say(f"step (d): theta over (alpha, beta) at n = {carried['n']:.6g}, h = {carried['h']:.6g} m")


def line_d(say: Say, s_star: float, alpha: np.ndarray, beta: np.ndarray, tie: str) -> None:
    say(f"step (d): alpha + beta = {s_star:.6g} rad; " + (
        f"the line meets the bounds only at alpha = {alpha[0]:.4g}, beta = {beta[0]:.4g} rad" if alpha.size == 1
        else f"splitting it by {tie} at {alpha.size} points"))


def search_e(say: Say, failing: list[str]) -> None:
    say("step (e): " + (f"the step (d) design fails {', '.join(failing)}" if failing else
                        "the step (d) design meets every spec") + "; global search over the bounds")


def grid_e(say: Say, designs: int, sizes: list[int], coordinates, passing: int, cells: int, order_by: str) -> None:
    say(f"step (e): grid of {designs:,} designs ({' x '.join(map(str, sizes))} over {', '.join(coordinates)}); "
        f"{passing:,} of {cells:,} cells pass the neutral-pose checks; full specs in increasing {order_by} order")


def evolution_e(say: Say, coordinates, population: int, generations: int, seed: int) -> None:
    say(f"step (e): differential evolution over {', '.join(coordinates)}: {population} designs per "
        f"generation, at most {generations} generations (seed {seed})")


def refinement_e(say: Say, objectives: list[float], minimizer: str, lockstep: bool, what: str) -> None:
    say(f"step (e): {len(objectives)} refinement{'s' if len(objectives) != 1 else ''} with {minimizer}"
        + (", in lockstep," if lockstep else "") + f" from {what} = "
        + ", ".join(f"{value:.4g}" for value in objectives) + " deg")
