"""Speed of the strut clearance's exact stage: the tied candidates, before and after issue 30 item 3.

Run: python benchmarks/bench_clearance.py [BATCH]   (default 256 random designs, as bench_specs.py's)

The clearance (``sspm_cli.model.specs._closest_struts``) screens every strut pair at every sample by a
one-candidate squared distance and computes the exact five-candidate distance at each sample and pair
within round-off of the smallest ("candidates").  Symmetric designs have whole orbits of such ties:
struts whose closest points are their neighbouring lower joints (the same distance at every pose) or
upper joints.  Before: every candidate took all five candidates (``segment_candidates``) through
three-index gathers.  After: ``segments.segment_minimum`` takes one corner where convexity proves it the
least (bit for bit the same minimum), and the coordinates come by flat ``np.take``.

Prints the candidate counts, then the clearance time per design and that of its exact stage alone, by
the old and the new exact stage, interleaved in one run (median of the repeats, which goes first
alternating), and checks that both give the same sample, pair and distance (exactly).  The old stage
is a copy kept here, not in the package.
"""

from __future__ import annotations

import pathlib
import statistics
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

import sspm_cli.model.specs as specs  # noqa: E402
from bench_specs import random_batch  # noqa: E402
from sspm_cli.config.load import load_config  # noqa: E402
from sspm_cli.config.resolve import config_limits, design_from_config  # noqa: E402
from sspm_cli.model.segments import segment_candidates  # noqa: E402


def captured_calls(design, limits, diameter, characteristic_length=None) -> list:
    """The arguments of every ``_closest_struts`` call of one evaluation (one per block of designs)."""
    calls, original = [], specs._closest_struts

    def spy(*args):
        calls.append(args)
        return original(*args)

    specs._closest_struts = spy
    try:
        specs.evaluate_specs(design, limits, strut_diameter=diameter, characteristic_length=characteristic_length)
    finally:
        specs._closest_struts = original
    return calls


def clearance(args, old: bool):
    """``_closest_struts(*args)`` and the seconds its exact stage took; with ``old`` the exact stage as
    before issue 30 item 3: every candidate through all five candidates of :func:`segment_candidates`,
    its coordinates by three-index gathers."""
    design, samples, a, b, upper, strut, length_sq = args
    i, j = specs.strut_pairs(design.struts)
    r = tuple(b[..., k][:, i] - b[..., k][:, j] for k in range(3))
    P = i.size
    original, spent = specs._first_minimum, [0.0]

    def old_exact(flat, k):
        q, pairs = np.divmod(flat, P)
        distance = segment_candidates(tuple(x[q, k, i[pairs]] for x in strut), tuple(x[q, k, j[pairs]] for x in strut),
                                      tuple(x[k, pairs] for x in r))[0]
        return np.min(distance, axis=0)

    def first_minimum(estimate, exact, margin, absolute=0.0):
        def timed(flat, k):
            start = time.perf_counter()
            value = (old_exact if old else exact)(flat, k)
            spent[0] += time.perf_counter() - start
            return value
        return original(estimate, timed, margin, absolute)

    specs._first_minimum = first_minimum
    try:
        return specs._closest_struts(*args), spent[0]
    finally:
        specs._first_minimum = original


def candidate_counts(args) -> np.ndarray:
    """Per design of one block, the number of candidates that take an exact distance."""
    per_design: list[np.ndarray] = []
    original = specs._first_minimum

    def spy(estimate, exact, margin, absolute=0.0):
        first = np.argmin(estimate, axis=0)
        low = estimate[first, np.arange(estimate.shape[1])]
        with np.errstate(invalid="ignore"):
            _, k = np.nonzero(estimate <= np.where(np.isfinite(low), low + absolute, -np.inf))
        per_design.append(np.bincount(k, minlength=estimate.shape[1]))
        return original(estimate, exact, margin, absolute)

    specs._first_minimum = spy
    try:
        specs._closest_struts(*args)
    finally:
        specs._first_minimum = original
    return per_design[0]


def compare(label: str, calls: list, size: int, repeats: int) -> float:
    """Interleaved old/new timing of the clearance over ``calls`` (alternating which goes first); checks
    that the results agree exactly."""
    counts = np.concatenate([candidate_counts(args) for args in calls])
    for args in calls:
        for x, y in zip(clearance(args, old=True)[0], clearance(args, old=False)[0]):
            np.testing.assert_array_equal(x, y)
    times: dict[bool, list] = {True: [], False: []}
    for repeat in range(repeats):
        for old in ((True, False) if repeat % 2 == 0 else (False, True)):
            start, exact = time.perf_counter(), 0.0
            for args in calls:
                exact += clearance(args, old)[1]
            times[old].append((time.perf_counter() - start, exact))
    old, old_exact, new, new_exact = [statistics.median(t[m] for t in times[key]) * 1e3 / size
                                      for key in (True, False) for m in (0, 1)]
    print(f"{label:<18} {counts.sum():>9,d} {counts.mean():>7.1f} {np.median(counts):>6.0f} {counts.max():>6d}"
          f"   {old:8.3f} {new:8.3f} {old / new:7.2f}x   {old_exact:8.3f} {new_exact:8.3f} {old_exact / new_exact:7.2f}x")
    return old / new


def main() -> None:
    size = int(sys.argv[1]) if len(sys.argv) > 1 else 256
    print(f"{'':<18} {'candidates: total':>17} {'mean':>6} {'median':>6} {'max':>5}   {'clearance ms per design':<27}"
          f"  {'its exact stage':<27}")
    print(f"{'':<18} {'':>17} {'':>6} {'':>6} {'':>5}" + f"   {'old':>8} {'new':>8} {'speed-up':>8}" * 2)
    for name in ("case_a", "case_b", "simona"):
        config = load_config(name)
        design = design_from_config(config)
        calls = captured_calls(design, config_limits(config, design), config.limits.strut_diameter,
                               config.limits.characteristic_length)
        compare(f"{name} (one)", calls, 1, repeats=41)
    compare(f"batch of {size}", captured_calls(*random_batch(size)), size, repeats=7)


if __name__ == "__main__":
    main()
