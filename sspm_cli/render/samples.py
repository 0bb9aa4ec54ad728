"""Tables of many samples written to CSV or NPZ, block by block, atomically.

A table is given by its column names, its row count, its number of blocks and a function
``column(name, block) -> array`` for one column of one block, so that a table of any length is
written in bounded memory: CSV row block by row block, NPZ (one ``.npy`` member per column, as
``numpy.savez`` writes it) column by column.
"""

from __future__ import annotations

import zipfile

import numpy as np

from .output import atomic_path

#: Above this many rows the samples go to NPZ (CSV is convenient but large and slow to read).
CSV_MAX_ROWS = 100_000


def write_csv(path, columns, blocks: int, column, integer_columns=()) -> None:
    """Write a header line and the rows; integer columns as integers, the rest with 17 significant
    digits (exact round trip of a double)."""
    formats = ["%d" if name in integer_columns else "%.17g" for name in columns]
    with atomic_path(path) as temporary, open(temporary, "w", encoding="utf-8", newline="\n") as handle:
        handle.write(",".join(columns) + "\n")
        for block in range(blocks):
            rows = np.column_stack([column(name, block) for name in columns])
            np.savetxt(handle, rows, fmt=formats, delimiter=",")


def write_npz(path, columns, rows: int, blocks: int, column, dtypes: dict | None = None) -> None:
    """Write an uncompressed NPZ with one array per column (``numpy.load(path)[name]``)."""
    dtypes = dtypes or {}
    with atomic_path(path) as temporary:
        with zipfile.ZipFile(temporary, "w", compression=zipfile.ZIP_STORED, allowZip64=True) as archive:
            for name in columns:
                dtype = np.dtype(dtypes.get(name, np.float64))
                with archive.open(f"{name}.npy", "w", force_zip64=True) as member:
                    np.lib.format.write_array_header_1_0(
                        member, {"descr": np.lib.format.dtype_to_descr(dtype), "fortran_order": False,
                                 "shape": (rows,)})
                    for block in range(blocks):
                        member.write(np.ascontiguousarray(column(name, block), dtype=dtype).tobytes())


def samples_file_name(stem: str, rows: int) -> str:
    """``stem.csv`` up to :data:`CSV_MAX_ROWS` rows, ``stem.npz`` above."""
    return f"{stem}.csv" if rows <= CSV_MAX_ROWS else f"{stem}.npz"


def write_table(path, columns, rows: int, blocks: int, column, integer_columns=()) -> None:
    """CSV or NPZ by the suffix of ``path``."""
    if str(path).endswith(".npz"):
        write_npz(path, columns, rows, blocks, column,
                  {name: np.int64 for name in integer_columns})
    else:
        write_csv(path, columns, blocks, column, integer_columns)
