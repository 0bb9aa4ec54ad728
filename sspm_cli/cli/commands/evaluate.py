"""``sspm evaluate``: everything about one design."""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import Optional

import typer

from ...render.output import write_json
from ..consoles import Consoles
from ..options import CONFIG, ConfigInput, JsonOption, OutOption, parse_pose, run_folder
from ..exit_codes import EXIT_SPECS_FAILED
from ..subcommand import command


class Normalization(str, Enum):
    stiffness = "stiffness"
    mass = "mass"


@command(short_help='Everything about one design: theta, modes, D, damped modes, the step (e) specifications.')
def evaluate(
    consoles: Consoles,
    config: ConfigInput = CONFIG,
    normalization: Normalization = typer.Option(
        Normalization.stiffness, "--normalization",
        help="Mode normalisation for D: stiffness (the paper's eq. 14) or mass (symmetric D)."),
    check: bool = typer.Option(
        False, "--check", help="Exit with code 3 when the design fails a step (e) specification (for scripts)."),
    pose: Optional[str] = typer.Option(
        None, "--pose", metavar="x=X,rz=RZ",
        help="Evaluate at a moved pose: keys x, y, z (m, COG displacement) and rx, ry, rz (rad, rotation "
             "vector), omitted ones 0, e.g. --pose x=0.1,rz=0.2. Outside the stroke/joint limits is an error."),
    as_json: bool = JsonOption,
    out: Optional[Path] = OutOption,
):
    """Everything about one design: resolved geometry, theta and delta, each joint part's theta,
    the modes and the modal damping matrix D, and the step (e) specifications. A failing
    specification is reported (and named on stderr); the exit code is 0 unless --check is given.
    With --pose, theta, delta, the matrices and the modes at that pose (the model at a moved pose:
    docs/model.md).

    Example: sspm evaluate case_b --set geometry.alpha=0 --set geometry.beta=0
    """
    from ...reports.evaluate import evaluate_report, near_singular_warning
    from ...render.tables import evaluate_tables
    from ...studies.pose import pose_text

    cfg = config.load()
    moved = None if pose is None else parse_pose(pose)
    report = evaluate_report(cfg, normalization.value, moved)
    if moved is not None and report.get("pose_warning"):
        consoles.say(f"warning: --pose {pose_text(moved)}: {report['pose_warning']}")
    warning = near_singular_warning(report)
    if warning:
        consoles.say(warning)
    if out is not None:
        with run_folder(out, config.file, "", "evaluate.json") as run:
            path = run.final("evaluate.json")
            report["files"] = [str(path)]
            write_json(run.file("evaluate.json"), report)
        if not as_json:
            consoles.say_run(run, f"wrote {path}")
    consoles.emit(report, as_json, evaluate_tables)
    report_failed_specs(consoles, report, check)


def report_failed_specs(consoles: Consoles, report: dict, check: bool) -> None:
    """Name the step (e) specifications the reported design fails on stderr; with ``check`` exit with
    :data:`EXIT_SPECS_FAILED` then (without, the command evaluated what it was asked to: exit 0)."""
    summary = report.get("specs_summary") or {}
    if summary.get("failed"):
        consoles.say(f"{'error' if check else 'note'}: the design fails its specifications: "
                     f"{', '.join(summary['failed'])}"
                     + (f" (exit code {EXIT_SPECS_FAILED}, --check)" if check else " (--check makes this exit code 3)"))
        if check:
            raise typer.Exit(EXIT_SPECS_FAILED)
