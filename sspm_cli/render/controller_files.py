"""The files of ``sspm export``: one design's controller matrices as JSON, CSV or NPZ.

Every file is written through :mod:`sspm_cli.render.output` (complete or absent).
"""

from __future__ import annotations

import io
import json

import numpy as np

from ..studies.controller import FORMATS, matrix_records
from .output import atomic_path, dumps, write_text


def _csv(values, row_labels, column_labels) -> str:
    lines = [",".join(["row", *column_labels])]
    lines += [",".join([label, *(f"{v:.17g}" for v in row)]) for label, row in zip(row_labels, values)]
    return "\n".join(lines) + "\n"


def write_controller_files(folder, fmt: str, header: dict, matrices: dict[str, np.ndarray], index: int = 0):
    """Write one design's matrices in ``fmt`` into ``folder``; returns the paths written.

    json: ``controller.json`` (the ``header`` keys plus ``matrices``: labels, unit, definition and
    values of each); csv: one ``<name>.csv`` per matrix (a ``row`` label column, then one column per
    label) and ``matrices.json`` with the header, labels, units and definitions; npz:
    ``controller.npz`` with each matrix, ``<name>_rows`` and ``<name>_columns`` label arrays and
    ``metadata`` (a JSON string).  Every file is written under a temporary name and renamed into place.
    """
    if fmt not in FORMATS:
        raise ValueError(f"format must be one of {FORMATS}")
    records = matrix_records(matrices, index)
    if fmt == "json":
        return [write_text(folder / "controller.json", dumps(header | {"matrices": records}) + "\n")]
    if fmt == "csv":
        # render everything first, so that a failure leaves no partial set behind
        texts = {f"{name}.csv": _csv(r["values"], r["rows"], r["columns"]) for name, r in records.items()}
        meta = header | {"matrices": {name: {k: v for k, v in r.items() if k != "values"} | {"file": f"{name}.csv"}
                                      for name, r in records.items()}}
        texts["matrices.json"] = dumps(meta) + "\n"
        return [write_text(folder / filename, text) for filename, text in texts.items()]
    arrays = {}
    for name, record in records.items():
        arrays[name] = np.asarray(record["values"], dtype=float)
        arrays[f"{name}_rows"] = np.array(record["rows"])
        arrays[f"{name}_columns"] = np.array(record["columns"])
    meta = header | {"matrices": {name: {"unit": r["unit"], "definition": r["definition"]}
                                  for name, r in records.items()}}
    arrays["metadata"] = np.array(json.dumps(json.loads(dumps(meta))))
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)  # type: ignore[arg-type]  # numpy's stub: a keyword could be allow_pickle
    path = folder / "controller.npz"
    with atomic_path(path) as temporary:
        temporary.write_bytes(buffer.getvalue())
    return [path]
