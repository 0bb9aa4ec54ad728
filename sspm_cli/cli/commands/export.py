"""``sspm export``: the matrices a modal-space controller needs."""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import Optional

import typer

from ..consoles import Consoles
from ..options import CONFIG, ConfigInput, JsonOption, out_option, run_folder
from ..subcommand import command


class ExportFormat(str, Enum):
    json = "json"
    csv = "csv"
    npz = "npz"


@command(short_help='The matrices a modal-space controller needs.')
def export(
    consoles: Consoles,
    config: ConfigInput = CONFIG,
    format_: ExportFormat = typer.Option(ExportFormat.json, "--format", help="The file format: json, csv or npz."),
    as_json: bool = JsonOption,
    out: Optional[Path] = out_option("export/"),
):
    """The matrices a modal-space controller needs (README "Dynamics"): J and its (pseudo-)inverse,
    U and its inverse, Omega, M_d, D, and the transforms from strut length errors to modal coordinates
    and from modal forces to strut forces. Needs legs.stiffness.

    Example: sspm export case_a --format csv --out controller/
    """
    from ...render.controller_files import EXPORT_FILES, EXPORT_SUMMARY, write_controller_files
    from ...render.tables import export_table
    from ...reports.export import config_controller_matrices, export_report

    header, matrices = config_controller_matrices(config.load())
    with run_folder(out, config.file, "export", EXPORT_SUMMARY[format_.value], owned=EXPORT_FILES) as folder:
        paths = write_controller_files(folder, format_.value, header, matrices)
    report = export_report(header, format_.value, matrices, paths)
    consoles.say_wrote(folder, report["files"])
    consoles.emit(report, as_json, lambda r: [export_table(r)])
