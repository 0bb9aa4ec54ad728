"""``sspm optimize``: the paper's design procedure, steps (a)-(e)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..consoles import Consoles
from ..options import CONFIG, ConfigInput, JsonOption, out_option, run_folder
from ..exit_codes import EXIT_SPECS_FAILED
from ..subcommand import command


@command(short_help="The paper's design procedure (a)-(e): from a given machine and payload to a better one.")
def optimize(
    consoles: Consoles,
    config: ConfigInput = CONFIG,
    as_json: bool = JsonOption,
    out: Optional[Path] = out_option("optimize/"),
    check: bool = typer.Option(False, "--check", help="exit 3 unless the answer is decoupled (theta <= "
                                                      "optimize.threshold) and meets every spec"),
):
    """The paper's design procedure (section 5.2), steps (a)-(e): (c) theta over (n, h) at alpha = beta = 0,
    h free and h held, refined; (d) the optimal line alpha + beta = s*, split by a step (e) criterion;
    (e) the specifications, and while one fails, theta minimised with every required spec as a constraint.
    Settings in the config's optimize: section (docs/optimizer.md). Writes the optimised design as a config that
    sspm evaluate loads, the two maps, a drawing of the start and final designs and a JSON summary.
    Exit code 3 when no design meets every specification, and with --check also when the answer is not
    decoupled (theta > optimize.threshold).

    Example: sspm optimize case_a --set optimize.h=free --out my_run/
    """
    from ... import api
    from ...config.load import apply_overrides
    from ...render.optimize_files import OPTIMIZE_SUMMARY, optimised_config_path, write_optimize_files
    from ...render.optimize_tables import optimize_tables
    from ...reports.evaluate import evaluate_report
    from ...reports.optimize import optimised_config, optimize_report

    cfg = config.load()
    raw = apply_overrides(config.file.raw, config.overrides)  # the data the optimised config is a copy of
    folder = run_folder(out, config.file, "optimize", OPTIMIZE_SUMMARY)
    consoles.say(f"optimize {cfg.display_name}: steps (a)-(e) of section 5.2")
    run = api.optimize(cfg, progress=consoles.say)

    text, final = optimised_config(run, raw, config.file.source, optimised_config_path(folder))
    report = optimize_report(run, evaluate_report(cfg), final)
    consoles.say(f"step (e): {report['search']['guarantee']}")  # the guarantee is the report's words
    with folder:
        details = write_optimize_files(folder, run, report, text)
    consoles.say(f"theta {report['theta_start_deg']:.4g} deg -> {report['theta_final_deg']:.4g} deg; "
                 f"{report['verdict']}; {run.seconds:.1f} s")
    consoles.say(f"answer: {report['answer']['verdict']}")
    consoles.say_run(folder, f"wrote {len(details)} files into {folder.folder}")
    consoles.emit(report, as_json, optimize_tables)
    status = exit_status(report, check)
    if status:
        raise typer.Exit(status)


def exit_status(report: dict, check: bool) -> int:
    """3 when a spec fails, and with ``--check`` also when the answer is not decoupled; else 0."""
    return EXIT_SPECS_FAILED if not report["specs_ok"] or (check and not report["answer"]["decoupled"]) else 0
