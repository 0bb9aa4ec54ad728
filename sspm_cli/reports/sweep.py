"""Plain-data report of a sweep (the ``sspm sweep --json`` object and ``sweep.json``)."""

from __future__ import annotations

import statistics

from ..studies.sweep import SweepPlan, column_names


def sweep_settings(plan: SweepPlan, objectives) -> dict:
    """What was swept and how (the manifest's settings without the config's data)."""
    return {"sampling": "grid" if plan.samples is None else "sobol",
            "keys": [k.as_dict() for k in plan.keys], "samples": plan.samples,
            "seed": plan.seed if plan.samples is not None else None, "chunk_size": plan.chunk_size,
            "specs": plan.specs,
            "pareto": [{"name": o.name, "column": o.column, "sense": o.sense} for o in objectives]}


def sweep_report(plan: SweepPlan, name: str, run, chunks_skipped: int, objectives, summary: dict | None,
                 config_row: dict) -> dict:
    """The report of a run into an output folder; ``summary`` (of :func:`~sspm_cli.render.sweep_files.summarise`)
    is ``None`` while chunks are missing (then ``complete`` is false and there is no Pareto set)."""
    config = plan.config
    model_seconds = sum(run.chunk_seconds)
    report = {
        "name": name,
        "limb": config["limb"],
        "struts": config["struts"],
        "settings": sweep_settings(plan, objectives),
        "designs": plan.designs,
        "chunks": plan.chunks,
        "chunks_run": run.chunks_run,
        "chunks_skipped": chunks_skipped,
        "complete": summary is not None,
        "executor": run.executor,
        "workers": run.workers,
        "seconds": run.seconds,
        "model_seconds": model_seconds,
        "model_cpu_seconds": sum(run.chunk_cpu_seconds),
        "chunk_seconds_median": statistics.median(run.chunk_seconds) if run.chunk_seconds else None,
        "columns": column_names(plan),
        "config_design": config_row,
    }
    if summary is not None:
        report |= {"valid": summary["valid"], "feasible": summary["feasible"],
                   "not_feasible_by_reason": summary["not_feasible_by_reason"],
                   "best_theta": summary["best_theta"], "pareto": summary["pareto"]}
    else:
        report["pareto"] = None
    return report
