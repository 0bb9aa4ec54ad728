"""``sspm export``: the matrices a modal-space controller needs, or the mechanism as a MuJoCo model."""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import Optional

import typer

from ...errors import ConfigError
from ..consoles import Consoles
from ..options import CONFIG, ConfigInput, JsonOption, out_option, run_folder
from ..subcommand import command


class ExportFormat(str, Enum):
    json = "json"
    csv = "csv"
    npz = "npz"
    mjcf = "mjcf"


@command(short_help='The matrices a modal-space controller needs, or a MuJoCo model.')
def export(
    consoles: Consoles,
    config: ConfigInput = CONFIG,
    format_: ExportFormat = typer.Option(ExportFormat.json, "--format",
                                         help="The file format: json, csv, npz, or mjcf (a MuJoCo model)."),
    strut_mass: Optional[float] = typer.Option(None, "--strut-mass", metavar="KG", show_default=False,
                                               help="mjcf: the mass of each strut in kg (default: small enough "
                                                    "that the task-space mass matrix changes by < 5e-4)."),
    actuators: bool = typer.Option(False, "--actuators", help="mjcf: a force actuator on every strut's slide."),
    as_json: bool = JsonOption,
    out: Optional[Path] = out_option("export/"),
):
    """The matrices a modal-space controller needs (docs/commands/export.md): J and its (pseudo-)inverse,
    U and its inverse, Omega, M_d, D, and the transforms from strut length errors to modal coordinates
    and from modal forces to strut forces.  --format mjcf writes the mechanism itself as a MuJoCo model
    instead, <name>.xml (docs/commands/export.md).  Needs legs.stiffness.

    Example: sspm export case_a --format csv --out controller/
    """
    if format_ is ExportFormat.mjcf:
        return _export_mjcf(consoles, config, strut_mass, actuators, as_json, out)
    for given, flag in ((strut_mass is not None, "--strut-mass"), (actuators, "--actuators")):
        if given:
            raise ConfigError(f"{flag} is for --format mjcf: add --format mjcf or leave {flag} out")
    from ...render.controller_files import EXPORT_FILES, EXPORT_SUMMARY, write_controller_files
    from ...render.tables import export_table
    from ...reports.export import config_controller_matrices, export_report

    header, matrices = config_controller_matrices(config.load())
    with run_folder(out, config.file, "export", EXPORT_SUMMARY[format_.value], owned=EXPORT_FILES) as folder:
        paths = write_controller_files(folder, format_.value, header, matrices)
    report = export_report(header, format_.value, matrices, paths)
    consoles.say_wrote(folder, report["files"])
    consoles.emit(report, as_json, lambda r: [export_table(r)])


def _export_mjcf(consoles: Consoles, config: ConfigInput, strut_mass: Optional[float], actuators: bool,
                 as_json: bool, out: Optional[Path]) -> None:
    from ...render.mjcf_files import mjcf_file_name, mjcf_table, write_mjcf_file
    from ...reports.mjcf import mjcf_report
    from ...studies.mjcf import mjcf_model

    if strut_mass is not None and not strut_mass > 0:
        raise ConfigError(f"--strut-mass {strut_mass:g}: give the mass of each strut in kg, > 0")
    model = mjcf_model(config.load(), strut_mass, actuators, config_label=config.file.source)
    name = mjcf_file_name(config.file.stem)
    with run_folder(out, config.file, "export", name, owned=(name,)) as folder:
        paths = write_mjcf_file(folder, model, name)
    report = mjcf_report(model, paths)
    consoles.say_wrote(folder, report["files"])
    consoles.emit(report, as_json, lambda r: [mjcf_table(r)])
