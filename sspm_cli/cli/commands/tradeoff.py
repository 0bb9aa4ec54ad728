"""``sspm tradeoff``: the optimal front between decoupling and a spec's limit."""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from ...config.load import ConfigError
from ..consoles import Consoles
from ..options import CONFIG, ConfigInput, JsonOption, check_cluster_options, out_option, parse_count, run_folder
from ..subcommand import command


def parse_spec(text: str) -> tuple[str, tuple]:
    """``--spec KEY=LO:HI:N`` (N evenly spaced limits) or ``KEY=V1,V2,...`` -> (KEY, the limits)."""
    from ...studies.tradeoff import grid_values

    key, sep, span = text.partition("=")
    example = "--spec workspace_volume=0.15:0.5:8 or --spec strut_clearance=0.02,0.05,0.08"
    try:
        if not sep or not key.strip():
            raise ValueError
        if ":" in span:
            low, high, count = span.split(":")
            number = parse_count(count, f"--spec {key.strip()}=...:")
            if number < 1:
                raise ValueError
            return key.strip(), grid_values(float(low), float(high), number)
        return key.strip(), tuple(float(value) for value in span.split(","))
    except ValueError:
        raise ConfigError(f"--spec {text}: expected KEY=LO:HI:N or KEY=V1,V2,..., for example {example}") from None


@command(short_help="The optimal front: the best theta sspm optimize reaches at each limit of a spec.")
def tradeoff(
    consoles: Consoles,
    config: ConfigInput = CONFIG,
    spec: List[str] = typer.Option(
        [], "--spec", metavar="KEY=LO:HI:N",
        help="A spec and its limits: N from LO to HI, or KEY=V1,V2,... (give it twice for a grid of limits). "
             "Any spec with a limit: workspace_volume, strut_clearance, excursions.rz, condition_number, ..."),
    scheduler: Optional[str] = typer.Option(
        None, "--scheduler", metavar="ADDRESS", help="Refine the points on an existing Dask cluster (e.g. "
                                                     "tcp://host:8786; the sweep extra)."),
    workers: Optional[int] = typer.Option(
        None, "--workers", metavar="N", help="Refine the points on a local Dask cluster of N workers (the sweep "
                                             "extra); default, or 0: in this process."),
    as_json: bool = JsonOption,
    out: Optional[Path] = out_option("tradeoff/"),
):
    """The optimal front between decoupling and a spec: at each limit, the answer of sspm optimize with
    that one limit changed (the same procedure and guarantee), every other spec unchanged. Steps (a)-(d),
    the grid stage and the refinements are shared between the points, so a looser limit never gives a
    worse optimum (checked). Writes tradeoff.csv, tradeoff.png, tradeoff.json and each point's optimised
    design as points/point-NN.yaml. Exit code 3 when no point meets every specification.

    Example: sspm tradeoff case_a --spec workspace_volume=0.15:0.5:8
    """
    from ...config.load import apply_overrides
    from ...render.tradeoff_files import TRADEOFF_SUMMARY, tradeoff_tables, write_tradeoff_files
    from ...reports.tradeoff import point_yaml, tradeoff_report
    from ..exit_codes import EXIT_SPECS_FAILED

    if not 1 <= len(spec) <= 2:
        raise ConfigError("--spec: give one spec and its limits (or two for a grid), for example "
                          "--spec workspace_volume=0.15:0.5:8")
    parsed = [parse_spec(text) for text in spec]
    cfg = config.load()
    raw = apply_overrides(config.file.raw, config.overrides)
    folder = run_folder(out, config.file, "tradeoff", TRADEOFF_SUMMARY)
    consoles.say(f"tradeoff {cfg.display_name}: sspm optimize at every limit of {' x '.join(k for k, _ in parsed)}")
    result = _front(consoles, cfg, parsed, scheduler, workers)
    report = tradeoff_report(result)
    for entry in report["points"]:
        consoles.say(entry["sentence"])
    texts = [point_yaml(point, raw, config.file.source, k) for k, point in enumerate(result.points, 1)]
    with folder:
        details = write_tradeoff_files(folder, report, texts)
    consoles.say(f"{report['monotonicity']}; {result.seconds:.1f} s")
    consoles.say_run(folder, f"wrote {len(details)} files into {folder.folder}")
    consoles.emit(report, as_json, tradeoff_tables)
    if not report["feasible_points"]:
        raise typer.Exit(EXIT_SPECS_FAILED)


def _front(consoles: Consoles, cfg, parsed: list, scheduler: Optional[str], workers: Optional[int]):
    """The front (:func:`sspm_cli.api.tradeoff`), in this process or on a Dask cluster."""
    from ... import api

    check_cluster_options(scheduler, workers, "refine the points")
    keys = [key for key, _ in parsed]
    arguments = {"spec": keys[0] if len(keys) == 1 else keys,
                 "values": parsed[0][1] if len(keys) == 1 else [values for _, values in parsed],
                 "progress": consoles.say}
    if scheduler is None and not workers:
        return api.tradeoff(cfg, **arguments)
    from ...studies.sweep_dask import describe_client, dask_client, require_sweep_extra

    require_sweep_extra()
    with dask_client(scheduler, workers) as client:
        consoles.say(f"refining on {describe_client(client)[0]}")
        return api.tradeoff(cfg, **arguments, client=client)
