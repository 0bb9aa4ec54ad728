"""The ``sspm tolerance --json`` object, made from the typed runs of :mod:`sspm_cli.studies.tolerance`: each
design's :class:`~sspm_cli.studies.tolerance.ToleranceSummary` with what was drawn and how.
"""

from __future__ import annotations

from typing import Any

from ..model.limbs import FREE_WEIGHTS
from ..studies.tolerance import ToleranceRun, WorstSample, nominal_values


def worst_entry(worst: WorstSample | None) -> dict | None:
    """The report's ``worst``: the sample with the largest theta."""
    if worst is None:
        return None
    return {"index": worst.index, "theta_deg": worst.theta_deg, "weights": list(worst.weights),
            "free_weights": dict(worst.free_weights), "offsets": dict(worst.offsets), "values": dict(worst.values)}


def run_summary(run: ToleranceRun, threshold_deg: float) -> dict:
    """The statistics of one design's run (the per-design part of the ``--json`` report)."""
    summary = run.summary(threshold_deg)
    return {
        "name": run.config.display_name,
        "config": run.source,
        "limb": run.config.limb,
        "constraint": run.config.geometry.constraint,
        "free_weights": list(FREE_WEIGHTS[run.config.limb]),
        "nominal": nominal_values(run.config),
        "evaluated": summary.evaluated,
        "not_buildable": {"count": summary.not_buildable, "reasons": dict(summary.not_buildable_reasons)},
        "stats": dict(summary.stats),
        "count_below": summary.count_below,
        "fraction_below": summary.fraction_below,
        "fraction_below_ci95": list(summary.fraction_below_ci95),
        "worst": worst_entry(summary.worst),
    }


def tolerance_report(runs: list[ToleranceRun], threshold_deg: float) -> dict:
    """The ``sspm tolerance --json`` object: the first run's summary at the top level, the second
    (``--compare``) under ``compare``."""
    first = runs[0]
    report: dict[str, Any] = {
        "command": "tolerance",
        "samples": first.draws.samples,
        "seed": first.draws.seed,
        "threshold_deg": threshold_deg,
        "weights": {"distribution": first.weights.distribution, "range": [first.weights.low, first.weights.high]},
        "tolerance": {key: {"distribution": p.distribution, "amount": p.amount, "relative": p.relative}
                      for key, p in first.tolerance.items()},
        "ci_method": "Wilson score interval, 95 %",
        "percentile_method": "linear interpolation between order statistics (numpy default)",
    }
    report.update(run_summary(first, threshold_deg))
    report["compare"] = run_summary(runs[1], threshold_deg) if len(runs) > 1 else None
    if report["compare"] is not None and report["compare"]["name"] == report["name"]:
        report["compare"]["name"] += " (compare)"  # two columns, two curves: keep them apart
    return report


def run_summaries(report: dict) -> list[dict]:
    """The per-design summaries of a :func:`tolerance_report`: the first design's, then the compared one's."""
    return [report] + ([report["compare"]] if report["compare"] else [])
