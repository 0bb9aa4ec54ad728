"""The files of ``sspm export``: one design's controller matrices as JSON, CSV or NPZ.

Every file is written into the run's :class:`sspm_cli.render.output.RunFolder` (one complete run).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..studies.controller import FORMATS, MATRICES, matrix_records
from .output import RunFolder, dumps, write_text

#: The file of each format that is moved into place last (for csv: the one that lists the CSVs).
EXPORT_SUMMARY = {"json": "controller.json", "csv": "matrices.json", "npz": "controller.npz"}
#: Every file sspm export may write (an earlier export in another format is replaced, nothing else).
EXPORT_FILES = tuple(EXPORT_SUMMARY.values()) + tuple(f"{name}.csv" for name in MATRICES)


def _csv(values, row_labels, column_labels) -> str:
    lines = [",".join(["row", *column_labels])]
    lines += [",".join([label, *(f"{v:.17g}" for v in row)]) for label, row in zip(row_labels, values)]
    return "\n".join(lines) + "\n"


def write_controller_files(out: RunFolder, fmt: str, header: dict, matrices: dict[str, np.ndarray],
                           index: int = 0) -> list[Path]:
    """Write one design's matrices in ``fmt`` into ``out``; returns where the files end up.

    json: ``controller.json`` (the ``header`` keys plus ``matrices``: labels, unit, definition and
    values of each); csv: one ``<name>.csv`` per matrix (a ``row`` label column, then one column per
    label) and ``matrices.json`` with the header, labels, units and definitions; npz:
    ``controller.npz`` with each matrix, ``<name>_rows`` and ``<name>_columns`` label arrays and
    ``metadata`` (a JSON string).
    """
    if fmt not in FORMATS:
        raise ValueError(f"format must be one of {FORMATS}")
    records = matrix_records(matrices, index)
    if fmt == "json":
        texts = {"controller.json": dumps(header | {"matrices": records}) + "\n"}
    elif fmt == "csv":
        texts = {f"{name}.csv": _csv(r["values"], r["rows"], r["columns"]) for name, r in records.items()}
        meta = header | {"matrices": {name: {k: v for k, v in r.items() if k != "values"} | {"file": f"{name}.csv"}
                                      for name, r in records.items()}}
        texts["matrices.json"] = dumps(meta) + "\n"
    else:
        arrays = {}
        for name, record in records.items():
            arrays[name] = np.asarray(record["values"], dtype=float)
            arrays[f"{name}_rows"] = np.array(record["rows"])
            arrays[f"{name}_columns"] = np.array(record["columns"])
        meta = header | {"matrices": {name: {"unit": r["unit"], "definition": r["definition"]}
                                      for name, r in records.items()}}
        arrays["metadata"] = np.array(json.dumps(json.loads(dumps(meta))))
        with open(out.file("controller.npz"), "wb") as handle:
            np.savez(handle, **arrays)
        return [out.final("controller.npz")]
    for name, text in texts.items():
        write_text(out.file(name), text)
    return [out.final(name) for name in texts]
