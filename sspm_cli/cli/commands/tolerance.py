"""``sspm tolerance``: how robust a design's decoupling is (the paper's Fig. 9)."""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import Optional

import typer

from ...config.load import load_config, open_config
from ..consoles import Consoles
from ..options import CONFIG, ConfigInput, JsonOption, out_option, parse_samples, parse_weight_range, run_folder
from ..subcommand import command


class WeightDistribution(str, Enum):
    uniform = "uniform"
    loguniform = "loguniform"


@command(short_help='How robust the decoupling is to unknown joint damping and build tolerances (Fig. 9).')
def tolerance(
    consoles: Consoles,
    config: ConfigInput = CONFIG,
    samples: str = typer.Option(
        "1000", "--samples", metavar="N",
        help="Number of random samples, 1 to 20_000_000 (1000, 1_000_000 or 1e6 all work)."),
    seed: int = typer.Option(0, "--seed", metavar="S", help="Random seed; the same seed gives the same samples."),
    weights: Optional[WeightDistribution] = typer.Option(
        None, "--weights",
        help="How each free joint weight is drawn: uniform or loguniform on --weight-range. Without --weights "
             "and --weight-range: the config's tolerance.weights, else uniform on 0:1."),
    weight_range: Optional[str] = typer.Option(
        None, "--weight-range", metavar="LO:HI",
        help="Range of the random weights. Default 0:1 (uniform), 0.01:1 (loguniform, needs LO > 0). theta does "
             "not change when every weight is scaled alike, so only the ratio HI/LO matters."),
    threshold: float = typer.Option(
        15.0, "--threshold", metavar="DEG",
        help="theta at or below this counts as nearly proportional damping (the paper's 15 deg)."),
    compare: Optional[str] = typer.Option(
        None, "--compare", metavar="OTHER_CONFIG",
        help="A second design run on the same draws (same weights and perturbations); --set applies to the "
             "first design only, and the tolerance section of the first config is used for both."),
    as_json: bool = JsonOption,
    out: Optional[Path] = out_option("tolerance/"),
):
    """How robust a design's decoupling is (the paper's Fig. 9): theta for random combinations of the
    joint weights (the limb type's free ones), and with a tolerance: section in the config also for random
    build and payload perturbations. Writes the samples (CSV up to 100_000, NPZ above), a PNG and the report.

    Example: sspm tolerance case_b --samples 1e5 --compare case_a
    """
    from ...render.tables import tolerance_tables
    from ...render.tolerance_files import TOLERANCE_SUMMARY, write_tolerance_files
    from ...reports.tolerance import run_summaries, tolerance_report
    from ...studies.tolerance import (MAX_SAMPLES, Draws, check_seed, check_threshold, chosen_weight_sampling,
                                      run_tolerance_designs)

    draws = Draws(parse_samples(samples, MAX_SAMPLES), check_seed(seed))
    threshold = check_threshold(threshold)
    given_range = parse_weight_range(weight_range)
    cfg = config.load()
    sampling = chosen_weight_sampling(cfg, weights.value if weights is not None else None, given_range)
    designs, others = _designs(consoles, config, compare)
    runs = run_tolerance_designs(designs, [config.file.stem] + [other.stem for other in others], sampling, draws,
                                 progress=consoles.say)
    report = tolerance_report(runs, threshold)
    for summary in run_summaries(report):
        if not summary["evaluated"]:
            consoles.say(f"warning: no sample of {summary['name']} is a buildable machine, so there are no "
                         f"statistics; reduce the tolerances")
    with run_folder(out, config.file, "tolerance", TOLERANCE_SUMMARY, others) as folder:
        files = write_tolerance_files(folder, runs, report)
    consoles.say_wrote(folder, files)
    consoles.emit(report, as_json, tolerance_tables)


def _designs(consoles: Consoles, config: ConfigInput, compare: Optional[str]):
    """The designs run on the same draws (the config, and the --compare one with the config's tolerance
    section) and the files of the other designs."""
    from ...studies.tolerance import check_tolerance_applies

    cfg = config.load()
    if compare is None:
        return [cfg], ()
    other_file = open_config(compare)
    other = load_config(other_file)
    check_tolerance_applies(cfg.tolerance, other, compare)
    if other.tolerance.items() and other.tolerance != cfg.tolerance:
        consoles.say(f"note: the tolerance section of {compare} is not used; both designs get the "
                     f"perturbations of {config.name or 'the first config'}")
    return [cfg, other], (other_file,)
