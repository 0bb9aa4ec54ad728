"""The files of ``sspm tolerance``: each design's samples (CSV or NPZ, :mod:`sspm_cli.render.samples`),
the figure in the spirit of the paper's Fig. 9 and the summary JSON.

Every file is written into the run's :class:`sspm_cli.render.output.RunFolder` (one complete run).
"""

from __future__ import annotations

from pathlib import Path

from .output import RunFolder, write_json
from .text import figure_text
from .samples import samples_file_name, write_table
from ..reports.tolerance import run_summaries
from ..studies.tolerance import ToleranceRun, sample_column, sample_columns

#: The samples file of each design: the config's, then the --compare one's.
SAMPLE_STEMS = ("samples", "samples_compare")
#: Sample columns written as integers.
INTEGER_COLUMNS = ("sample", "status")


#: The file that lists a tolerance run's files.
TOLERANCE_SUMMARY = "tolerance.json"


def write_sample_files(out: RunFolder, runs: list[ToleranceRun]) -> list[Path]:
    """One samples table per run (``samples``, ``samples_compare``), block by block in bounded memory;
    returns where they end up."""
    paths = []
    for run, stem in zip(runs, SAMPLE_STEMS):
        name = samples_file_name(stem, run.draws.samples)
        write_table(out.file(name), sample_columns(run), run.draws.samples, run.draws.blocks,
                    lambda column, block, run=run: sample_column(run, column, block), INTEGER_COLUMNS)
        paths.append(out.final(name))
    return paths


def figure_title(runs: list[ToleranceRun]) -> str:
    """The designs, the sample count and seed, the weight distribution and whether the build is perturbed."""
    first = runs[0]
    names = [figure_text(run.config.display_name) for run in runs]
    return (f"{' vs '.join(names)}: {first.draws.samples:,} samples (seed {first.draws.seed}), weights "
            f"{first.weights.describe()}" + (", with build tolerances" if first.tolerance.items() else ""))


def write_tolerance_figure(path: Path, runs: list[ToleranceRun], report: dict) -> Path:
    """theta per sample, its histogram and its empirical CDF, one colour per design."""
    from .plots import tolerance_figure

    series = [{"label": figure_text(s["name"]), "theta_deg": run.theta_deg, "fraction_below": s["fraction_below"],
               "ci": s["fraction_below_ci95"], "not_buildable": s["not_buildable"]["count"]}
              for s, run in zip(run_summaries(report), runs)]
    tolerance_figure(path, series, report["threshold_deg"], figure_title(runs))
    return path


def write_tolerance_files(out: RunFolder, runs: list[ToleranceRun], report: dict) -> list[Path]:
    """Write every file into ``out``: the samples, the figure and last ``tolerance.json`` (the
    report, whose ``files`` lists them all); returns where they end up."""
    files = write_sample_files(out, runs)
    write_tolerance_figure(out.file("tolerance.png"), runs, report)
    files += [out.final("tolerance.png"), out.final(TOLERANCE_SUMMARY)]
    report["files"] = [str(path) for path in files]
    write_json(out.file(TOLERANCE_SUMMARY), report)
    return files
