"""``sspm sweep``: theta and the step (e) specifications over many config keys at once, on Dask."""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from ...config.load import ConfigError
from ..exit_codes import EXIT_INTERRUPTED
from ..consoles import Consoles
from ..options import CONFIG, ConfigInput, JsonOption, check_cluster_options, out_option, parse_count, parse_sweep_key
from ..subcommand import command


@command(short_help="theta and the step (e) specs over many design keys at once, on Dask: a Parquet dataset and Pareto fronts.")
def sweep(
    consoles: Consoles,
    config: ConfigInput = CONFIG,
    param: List[str] = typer.Option(
        [], "--param", metavar="KEY=LO:HI[:N]",
        help="A numeric config key and its range (repeatable): KEY=LO:HI:N for a grid of N points, KEY=LO:HI "
             "with --samples. Any numeric key: geometry.n, geometry.h, geometry.alpha, payload.mass, "
             "payload.inertia.0 (Ixx), damping.weights.1 (w2: list entries count from 0), struts, limits.stroke, ..."),
    samples: Optional[str] = typer.Option(
        None, "--samples", metavar="N", help="A scrambled Sobol design of N points instead of a grid (a power of 2 "
                                             "keeps Sobol's balance)."),
    seed: int = typer.Option(0, "--seed", metavar="S", help="Seed of the Sobol design."),
    specs: bool = typer.Option(False, "--specs", help="Also every step (e) quantity and its margin; feasible then "
                                                      "means meeting every spec of the config."),
    pareto: Optional[str] = typer.Option(
        None, "--pareto", metavar="OBJ,OBJ[,...]",
        help="Objectives of the Pareto front among the feasible designs, e.g. theta,workspace_volume. theta and "
             "delta are minimised, a spec's quantity maximised (at least) or minimised (at most); OBJ:min or "
             "OBJ:max to choose (swept keys, manipulability)."),
    scheduler: Optional[str] = typer.Option(
        None, "--scheduler", metavar="ADDRESS",
        help="Run on an existing Dask cluster (e.g. tcp://host:8786 of `dask scheduler`; it must answer the "
             "Dask handshake within 20 s); default: a local cluster on this machine."),
    workers: Optional[int] = typer.Option(
        None, "--workers", metavar="N", help="Workers of the local cluster (default: the machine's cores); 0: in "
                                             "this process, without a cluster."),
    chunk_size: Optional[str] = typer.Option(
        None, "--chunk-size", metavar="N",
        help="Designs per chunk (default 4096, with --specs 64; memory per worker grows with it: about 4 MB a "
             "design with --specs)."),
    yes: bool = typer.Option(False, "--yes", help="Run a sweep of more than 1_000_000 designs."),
    as_json: bool = JsonOption,
    out: Optional[Path] = out_option("sweep/"),
):
    """Sweep many config keys at once: every design a full config (validated; invalid ones are rows with
    feasible = false and the reason), evaluated in chunks on Dask (a local cluster, or --scheduler).
    Writes a Parquet dataset (one row per design), the Pareto designs as CSV and PNG, and sweep.json.
    Re-running the same command into the same --out resumes: finished chunks are kept and skipped.

    Example: sspm sweep case_a --param geometry.n=0.3:1:31 --param geometry.h=-0.6:0.2:21 --specs --pareto theta,workspace_volume
    """
    from ...render.sweep_files import SweepFolder
    from ...render.tables import sweep_tables
    from ...studies.sweep_dask import require_sweep_extra

    require_sweep_extra()
    plan = _plan(config, param, samples, seed, chunk_size, specs)
    objectives = _objectives(plan, pareto)
    _check_size_and_cluster(plan, yes, scheduler, workers)
    # checked, not yet created: nothing is written before the cluster is reached
    store = SweepFolder.check(out or Path("sspm-out") / config.file.folder_name / "sweep", plan, [config.file.path])
    # a cluster only when there is work to share: one chunk or none runs here (the same numbers)
    local = workers == 0 or (scheduler is None and len(store.pending()) <= 1)
    report = _run(consoles, store, objectives, config.load().display_name, None if local else (scheduler, workers))
    for note in [*store.notes, f"{report['chunks_run']:,} chunks run, {report['chunks_skipped']:,} already done; "
                 f"{report['feasible']:,} of {report['designs']:,} designs feasible; wrote "
                 f"{len(report['files'])} files into {store.folder}"]:
        consoles.say(note)
    consoles.emit(report, as_json, sweep_tables)


def _plan(config: ConfigInput, param: List[str], samples: Optional[str], seed: int, chunk_size: Optional[str],
          specs: bool):
    """The sweep's plan (:func:`~sspm_cli.studies.sweep.plan_sweep`, which checks it) from its options."""
    from ...studies.sweep import plan_sweep

    if not param:
        raise ConfigError("--param: give at least one key to sweep, for example --param geometry.n=0.3:1:31")
    count = None if samples is None else parse_count(samples, "--samples")
    keys = [parse_sweep_key(text, count is not None) for text in param]
    cfg = config.load()
    size = None if chunk_size is None else parse_count(chunk_size, "--chunk-size")
    return plan_sweep(cfg, keys, samples=count, seed=seed, chunk_size=size, specs=specs)


def _objectives(plan, pareto: Optional[str]) -> list:
    """The objectives of ``--pareto OBJ,OBJ[,...]`` (each ``name`` or ``name:min|max``), two or more."""
    from ...studies.sweep import SweepError, objective

    objectives = []
    for text in (pareto.split(",") if pareto else []):
        name, _, sense = text.strip().partition(":")
        chosen = objective(plan, name, sense or None)
        if any(other.column == chosen.column for other in objectives):
            raise SweepError(f"--pareto {pareto}: {name} given twice; each objective once")
        objectives.append(chosen)
    if pareto is not None and len(objectives) < 2:
        raise SweepError(f"--pareto {pareto}: give two or more objectives separated by commas, e.g. theta,delta")
    return objectives


def _check_size_and_cluster(plan, yes: bool, scheduler: Optional[str], workers: Optional[int]) -> None:
    """A sweep over :data:`~sspm_cli.studies.sweep.CONFIRM_DESIGNS` needs ``--yes``; ``--workers``
    sizes a local cluster only."""
    from ...studies.sweep import CONFIRM_DESIGNS, SweepError

    if plan.designs > CONFIRM_DESIGNS and not yes:
        raise SweepError(f"{plan.designs:,} designs is more than {CONFIRM_DESIGNS:,}".replace(",", "_")
                         + f" ({plan.chunks:,} chunks): add --yes to run it")
    check_cluster_options(scheduler, workers, "run the chunks")


def _run(consoles: Consoles, store, objectives: list, name: str,
         cluster: Optional[tuple[Optional[str], Optional[int]]]) -> dict:
    """Run the sweep's pending chunks into ``store`` (a checked SweepFolder), in this process (``cluster``
    None) or on a Dask cluster (``(scheduler, workers)``), with a live bar on a terminal; a Ctrl-C says how
    much is kept."""
    from ...render.sweep_files import SweepFolder, sweep_into
    from ...studies.sweep_dask import dask_client

    folder, plan, protected = store.folder, store.plan, store.protected

    def with_progress(client):
        consoles.say(f"sweep {name}: {plan.designs:,} designs in {plan.chunks:,} chunks into {folder}")
        if consoles.stderr.quiet or not consoles.stderr.is_terminal:
            return sweep_into(folder, plan, objectives, client=client, progress=None, name=name,
                              protected=protected)
        from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeRemainingColumn

        with consoles.progress_bar(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(), TextColumn("chunks"),
                                   TimeRemainingColumn()) as update:
            return sweep_into(folder, plan, objectives, client=client, progress=update, name=name,
                              protected=protected)

    try:
        if cluster is None:
            report, _ = with_progress(None)
        else:
            with dask_client(*cluster) as client:
                report, _ = with_progress(client)
    except KeyboardInterrupt:
        done = plan.chunks - len(SweepFolder(folder, plan, protected).pending())
        consoles.errors.print(f"interrupted: {done:,} of {plan.chunks:,} chunks are stored in {folder}; run the same "
                              f"command again to resume", highlight=False, soft_wrap=True)
        raise typer.Exit(EXIT_INTERRUPTED) from None
    return report
