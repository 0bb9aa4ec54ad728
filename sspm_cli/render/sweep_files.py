"""The files of ``sspm sweep``: the manifest, the Parquet dataset of every design, the Pareto CSV and
PNG and ``sweep.json``.

Layout of the output folder::

    sweep-manifest.json            the sweep's settings (a resumed run must match them)
    sweep.parquet/chunk-000000.parquet, ...   one file per chunk: pandas.read_parquet("sweep.parquet")
    pareto.csv, pareto.png, sweep.json

Every file is written through :func:`sspm_cli.render.output.atomic_path`: a chunk file exists only
complete (its temporary name starts with a dot, which Parquet readers skip), so a chunk file present
is a chunk done.  Reading the dataset back goes chunk by chunk: memory stays bounded by the chunk size.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
from pathlib import Path

import numpy as np

from ..studies.sweep import SweepPlan, column_names, non_dominated, objective_matrix
from .output import OutputError, WriteError, atomic_path, prepare_folder, write_json, write_summary, write_text

MANIFEST = "sweep-manifest.json"
DATASET = "sweep.parquet"
#: Every name a sweep writes directly into its folder (the dataset is a folder of chunk files).
NAMES = (MANIFEST, DATASET, "pareto.csv", "pareto.png", "sweep.json")
#: At most this many designs of each kind are drawn in the Pareto figure (evenly by design index).
PLOT_POINTS = 20_000


def chunk_name(chunk: int) -> str:
    return f"chunk-{chunk:06d}.parquet"


class SweepFolder:
    """An output folder holding (part of) one sweep."""

    def __init__(self, folder: Path, plan: SweepPlan, protected=()):
        self.folder = Path(folder)
        self.plan = plan
        #: The input configs (never written over): a sweep file that would be one of them, or the dataset
        #: folder when one is inside it, is named ``<config stem>_<name>`` instead (see :attr:`notes`).
        self.protected = tuple(str(path) for path in protected)
        self.notes: list[str] = []
        self.names = {name: self._name(name) for name in NAMES}
        self.dataset = self.folder / self.names[DATASET]

    def _clashes(self, path: Path) -> str | None:
        """The protected config that ``path`` is, or is a folder above; None when it is neither."""
        real = os.path.realpath(path)
        for config in self.protected:
            inside = os.path.realpath(config)
            if inside == real or inside.startswith(real.rstrip(os.sep) + os.sep):
                return config
        return None

    def _name(self, name: str) -> str:
        final = name
        while (config := self._clashes(self.folder / final)) is not None:
            final = f"{Path(config).stem}_{final}"
        if final != name:
            self.notes.append(f"note: {self.folder / name} is the input config, which sspm never writes over: "
                              f"writing {self.folder / final} instead")
        return final

    def path(self, name: str) -> Path:
        """Where the sweep file ``name`` (one of :data:`NAMES`) is, beside an input config of that name."""
        return self.folder / self.names[name]

    @classmethod
    def check(cls, folder, plan: SweepPlan, protected=()) -> "SweepFolder":
        """The folder for ``plan``, not created: refused (:class:`OutputError`) if it holds a different sweep."""
        if str(folder) == "":
            raise OutputError("--out is empty: give a folder (--out . for the current one)")
        store = cls(Path(folder), plan, protected)
        _check_creatable(store.folder)
        if store.path(MANIFEST).exists():
            store._check_manifest(plan.manifest())
        return store

    @classmethod
    def open(cls, folder, plan: SweepPlan, protected=()) -> "SweepFolder":
        """The folder for ``plan``: created with its manifest, or an existing one of the same sweep.  A
        folder holding a different sweep is refused (:class:`OutputError`)."""
        store = cls(prepare_folder(folder), plan, protected)
        manifest = plan.manifest()
        try:
            if store.path(MANIFEST).exists():
                store._check_manifest(manifest)
            else:
                write_json(store.path(MANIFEST), manifest)
        except OSError as exc:
            if isinstance(exc, OutputError):
                raise
            raise WriteError(f"{store.path(MANIFEST)}: could not write the sweep's manifest: "
                             f"{exc.strerror or exc}; nothing was changed") from None
        prepare_folder(store.dataset)
        return store

    def _check_manifest(self, manifest: dict) -> None:
        folder = self.folder
        path = self.path(MANIFEST)
        try:
            found = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            raise OutputError(f"{path}: unreadable; remove the folder or choose another") from None
        ours = json.loads(json.dumps(manifest))
        if found != ours:
            differ = [key for key in sorted(set(found) | set(ours)) if found.get(key) != ours.get(key)]
            raise OutputError(f"{folder}: holds a different sweep (its {path.name} differs in "
                              f"{', '.join(differ)}); choose another output folder, or delete this one")

    def chunk_path(self, chunk: int) -> Path:
        return self.dataset / chunk_name(chunk)

    def finished(self) -> list[int]:
        return [c for c in range(self.plan.chunks) if self.chunk_path(c).exists()]

    def pending(self) -> list[int]:
        return [c for c in range(self.plan.chunks) if not self.chunk_path(c).exists()]

    def write_chunk(self, chunk: int, rows: dict) -> Path:
        """Store a chunk's rows as one Parquet file, atomically."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.table({name: rows[name] for name in column_names(self.plan)})
        path = self.chunk_path(chunk)
        with self.writing(), atomic_path(path) as temporary:
            pq.write_table(table, temporary)
        return path

    @contextlib.contextmanager
    def writing(self):
        """Writing fails (a full disk, a file size limit): :class:`WriteError`, one line saying what is kept."""
        try:
            yield
        except OSError as exc:
            if isinstance(exc, OutputError):
                raise
            raise WriteError(f"{self.folder}: could not write the sweep's files: {exc.strerror or exc}; every file "
                             f"in place is complete ({len(self.finished()):,} of {self.plan.chunks:,} chunks are "
                             f"stored): run the same command again to resume") from None

    def tables(self, columns=None):
        """Each chunk's table in order (only ``columns``, when given)."""
        import pyarrow.parquet as pq

        for chunk in range(self.plan.chunks):
            yield pq.read_table(self.chunk_path(chunk), columns=columns)


def _check_creatable(folder: Path) -> None:
    """Refuse (:class:`OutputError`, as :func:`~sspm_cli.render.output.prepare_folder` would) a folder that
    could not be created or written, without creating anything."""
    above = folder
    while not above.exists() and above != above.parent:
        above = above.parent
    if above.exists() and not above.is_dir():
        raise OutputError(f"--out {folder}: cannot create the folder: {above} is a file, not a folder")
    if above.exists() and not os.access(above, os.W_OK | os.X_OK):
        raise OutputError(f"--out {folder}: the folder {above} is not writable; choose another with --out")


# ---------------------------------------------------------------------------------------------
# the summary over the dataset

def _rows(table) -> dict:
    return {name: table.column(name).to_numpy(zero_copy_only=False) for name in table.column_names}


def _stride(plan: SweepPlan) -> int:
    return max(1, math.ceil(plan.designs / PLOT_POINTS))


def summarise(folder: SweepFolder, objectives) -> dict:
    """One pass over the dataset: counts, the reasons designs are not feasible, the lowest-theta
    feasible design, the Pareto front of ``objectives`` among the feasible designs (all its columns)
    and a thinned sample of objective values for the figure."""
    import pyarrow as pa

    plan = folder.plan
    stride = _stride(plan)
    valid = feasible = 0
    reasons: dict[str, int] = {}
    best = None
    front = None
    sample = {"feasible": [], "infeasible": []}
    for table in folder.tables():
        rows = _rows(table)
        valid += int(np.count_nonzero(rows["valid"]))
        ok = rows["feasible"]
        feasible += int(np.count_nonzero(ok))
        for text in rows["reason"][~ok]:
            reasons[text] = reasons.get(text, 0) + 1
        theta = np.where(ok, rows["theta_deg"], np.nan)
        if np.any(np.isfinite(theta)):
            i = int(np.nanargmin(theta))
            if best is None or theta[i] < best["theta_deg"]:
                best = {name: rows[name][i] for name in rows}
        if objectives:
            values = objective_matrix(rows, objectives)
            kept = np.flatnonzero(ok)[non_dominated(values[ok])]
            candidates = table.take(pa.array(kept))
            front = candidates if front is None else pa.concat_tables([front, candidates])
            front = front.take(pa.array(non_dominated(objective_matrix(_rows(front), objectives))))
            thin = rows["design"] % stride == 0
            sample["feasible"].append(values[thin & ok])
            sample["infeasible"].append(values[thin & ~ok])
    pareto = []
    if front is not None:
        columns = _rows(front)
        pareto = [{name: columns[name][i] for name in columns} for i in range(front.num_rows)]
    return {"valid": valid, "feasible": feasible,
            "not_feasible_by_reason": dict(sorted(reasons.items(), key=lambda item: -item[1])),
            "best_theta": best, "pareto": pareto,
            "sample": {kind: np.concatenate(parts) if parts else np.empty((0, len(objectives or ())))
                       for kind, parts in sample.items()}, "sample_stride": stride}


# ---------------------------------------------------------------------------------------------
# the files

def pareto_csv_text(plan: SweepPlan, pareto: list[dict]) -> str:
    """The Pareto designs, one row each, every column (numbers to full precision)."""
    names = column_names(plan)

    def cell(value):
        if isinstance(value, (bool, np.bool_)):
            return "true" if value else "false"
        if isinstance(value, (float, np.floating)):
            return repr(float(value)) if math.isfinite(value) else "nan"
        if isinstance(value, str):
            return '"' + value.replace('"', '""') + '"' if ("," in value or '"' in value) else value
        return str(value)

    buffer = io.StringIO()
    buffer.write(",".join(names) + "\n")
    for row in pareto:
        buffer.write(",".join(cell(row[name]) for name in names) + "\n")
    return buffer.getvalue()


def _axis_label(objective) -> str:
    unit = "deg, " if objective.column.endswith("_deg") else ""
    return f"{objective.name} ({unit}{'maximised' if objective.maximise else 'minimised'})"


def pareto_figure(path: Path, plan: SweepPlan, objectives, summary: dict, config_row: dict, title: str):
    """The first two objectives: thinned feasible and infeasible designs, the front, the config's
    design.  Returns the saved figure."""
    from . import canvas

    with canvas.style():
        return _pareto_figure(path, objectives, summary, config_row, title)


def _pareto_figure(path: Path, objectives, summary: dict, config_row: dict, title: str):
    from . import canvas

    sign = np.array([-1.0 if o.maximise else 1.0 for o in objectives[:2]])
    fig = canvas.new_figure((8, 6), layout=None)
    ax = fig.subplots()
    thinned = f" (every {summary['sample_stride']}th)" if summary["sample_stride"] > 1 else ""
    for kind, colour, size in (("infeasible", "0.75", 4), ("feasible", "tab:blue", 6)):
        points = summary["sample"][kind][:, :2] * sign
        drawn = np.all(np.isfinite(points), axis=1)
        missing = f", {np.count_nonzero(~drawn):,} without a value" if not drawn.all() else ""
        ax.scatter(points[drawn, 0], points[drawn, 1], s=size, c=colour, linewidths=0,
                   label=f"{kind}{thinned}: {np.count_nonzero(drawn):,}{missing}")
    if summary["pareto"]:
        front = np.array([[row[o.column] for o in objectives[:2]] for row in summary["pareto"]], dtype=float)
        order = np.argsort(front[:, 0])
        ax.plot(front[order, 0], front[order, 1], "-o", color="tab:red", ms=4, lw=1,
                label=f"Pareto front ({len(front)} designs)")
    x, y = (config_row.get(o.column, np.nan) for o in objectives[:2])
    if np.isfinite(x) and np.isfinite(y):
        ax.plot([x], [y], marker="*", ms=14, color="black", ls="none", label="the config's design")
    ax.set_xlabel(_axis_label(objectives[0]))
    ax.set_ylabel(_axis_label(objectives[1]))
    ax.set_title(title, fontsize=10)
    ax.grid(True)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return canvas.save_png(fig, path)


def write_sweep_files(folder: SweepFolder, report: dict, objectives, summary: dict, config_row: dict) -> list[dict]:
    """Write ``pareto.csv`` and ``pareto.png`` (with objectives) and last ``sweep.json`` (the report,
    listing every file); returns one ``{"path", "kind"}`` entry per file."""
    files = [{"path": str(folder.dataset), "kind": f"every design (Parquet dataset, {folder.plan.chunks} file{'' if folder.plan.chunks == 1 else 's'})"}]
    if objectives:
        path = write_text(folder.path("pareto.csv"), pareto_csv_text(folder.plan, summary["pareto"]))
        files.append({"path": str(path), "kind": "Pareto designs (CSV)"})
        if len(objectives) >= 2:
            path = folder.path("pareto.png")
            names = " vs ".join(o.name for o in objectives[:2])
            pareto_figure(path, folder.plan, objectives, summary, config_row,
                          f"{report['name']}: Pareto front of {names} over {report['designs']:,} designs")
            files.append({"path": str(path), "kind": "Pareto front (PNG)"})
    files.append({"path": str(folder.path("sweep.json")), "kind": "summary (JSON)"})
    write_summary(folder.path("sweep.json"), report, files)
    return files


# ---------------------------------------------------------------------------------------------
# a whole run

def sweep_into(out, plan: SweepPlan, objectives=(), client=None, progress=None, name: str = "design",
               chunk_limit: int | None = None, protected=()) -> tuple[dict, list[dict]]:
    """Run the chunks of ``plan`` not yet in the folder ``out`` (at most ``chunk_limit`` of them) on
    ``client`` (a Dask Client; ``None``: this process), then, when every chunk is there, summarise and
    write the files.  Returns the report (the ``sweep.json`` object) and the file entries (empty for
    an unfinished sweep).  ``protected``: the input configs, never written over (:class:`SweepFolder`)."""
    from ..reports.sweep import sweep_report
    from ..studies.sweep import config_row as base_row
    from ..studies.sweep_dask import run_chunks

    folder = SweepFolder.open(out, plan, protected)
    pending = folder.pending()
    skipped = plan.chunks - len(pending)
    if chunk_limit is not None:
        pending = pending[:chunk_limit]
    run = run_chunks(plan.manifest(), pending, folder.write_chunk, client=client, progress=progress)
    complete = not folder.pending()
    summary = summarise(folder, objectives) if complete else None
    row = base_row(plan)
    report = sweep_report(plan, name, run, skipped, objectives, summary, row)
    if not complete:
        return report, []
    with folder.writing():
        return report, write_sweep_files(folder, report, objectives, summary, row)
