"""``sspm simulate``: the free response in modal coordinates."""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from ...config.load import ConfigError, ConfigFile, load_config, open_config
from ..consoles import Consoles
from ..options import CONFIG, ConfigInput, JsonOption, out_option, run_folder
from ..subcommand import command


@command(short_help='The free response in modal coordinates: what theta does to cross-talk.')
def simulate(
    consoles: Consoles,
    config: ConfigInput = CONFIG,
    mode: str = typer.Option(
        "2", "--mode", metavar="K",
        help="The excited mode: 1..6 in the paper's order (1 yaw, 2 y-rx 1, 3 y-rx 2, 4 heave, 5 x-ry 1, "
             "6 x-ry 2) or its label."),
    duration: Optional[float] = typer.Option(
        None, "--duration", metavar="T", help="Simulated time in s. Default: 20 periods of the excited mode."),
    compare: Optional[str] = typer.Option(
        None, "--compare", metavar="OTHER",
        help="A second design, simulated side by side on the same time grid (--set applies to CONFIG only)."),
    compare_set: List[str] = typer.Option(
        [], "--compare-set", metavar="KEY.PATH=VALUE", help="Override a key of OTHER (repeatable)."),
    as_json: bool = JsonOption,
    out: Optional[Path] = out_option("simulate/"),
):
    """Free response of M x'' + B x' + K x = 0 from a unit displacement in one modal coordinate
    (exact, from one eigendecomposition of the state matrix): all six modal coordinates against time and the cross-talk ratio.
    Needs legs.stiffness. Writes simulate.png, response.csv and simulate.json.

    Example: sspm simulate case_a --mode 2 --compare case_a --compare-set geometry.alpha=0
    """
    from ...render.simulate_files import SIMULATE_SUMMARY, write_simulate_files
    from ...render.tables import simulate_table
    from ...studies.simulate import parse_mode, simulate_configs

    column = parse_mode(mode)
    configs = [config.load()]
    others: tuple[ConfigFile, ...] = ()
    if compare is not None:
        others = (open_config(compare),)
        other = load_config(others[0], compare_set)
        if other.display_name == configs[0].display_name:  # the same name: tell them apart by the changes
            changes = ", ".join(compare_set) if compare_set else "again"
            other = other.replace(name=f"{other.display_name} ({changes})"[:200])
        configs.append(other)
    elif compare_set:
        raise ConfigError("--compare-set needs --compare OTHER")
    report, times, responses = simulate_configs(configs, column, duration)
    with run_folder(out, config.file, "simulate", SIMULATE_SUMMARY, others) as folder:
        files = write_simulate_files(folder, report, times, responses, column)
    consoles.say_wrote(folder, files)
    consoles.emit(report, as_json, lambda r: [simulate_table(r)])
