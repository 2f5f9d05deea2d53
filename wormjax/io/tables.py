"""CSV tables of simulated traces, written like the authors' oracle files (``%.9g``)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from wormjax.io.errors import atomic_write_text

__all__ = ["MAX_TABLE_CELLS", "table_size_problem", "write_csv_table"]

MAX_TABLE_CELLS = 5_000_000
"""Most numbers a CSV table may hold (some 60 MB, written in seconds); the commands that write one
check their size before they simulate (:func:`table_size_problem`)."""


def table_size_problem(n_rows: int, n_columns: int) -> str | None:
    """Why a table of ``n_rows`` x ``n_columns`` is refused (None if it is not)."""
    if n_rows * n_columns <= MAX_TABLE_CELLS:
        return None
    return (
        f"the table would hold {n_rows:,} rows x {n_columns:,} columns, more than the "
        f"{MAX_TABLE_CELLS:,} numbers a CSV table may hold"
    )


def write_csv_table(path: str | Path, header: Sequence[str], rows: np.ndarray) -> None:
    """Write ``rows`` (shape (n_rows, len(header))) as CSV with a header line.

    Integral columns print as integers and NaN as ``nan``, floats with ``%.9g`` (enough digits to
    read a float32 back exactly). The file is written to a temporary name and renamed; an error
    names ``path`` (:func:`~wormjax.io.errors.atomic_write_text`).
    """
    rows = np.asarray(rows, dtype=np.float64)
    if rows.ndim != 2 or rows.shape[1] != len(header):
        raise ValueError(f"rows have shape {rows.shape}; expected (n, {len(header)}).")
    problem = table_size_problem(*rows.shape)
    if problem:
        raise ValueError(f"{path}: {problem}.")
    lines = [",".join(header)] + [",".join("%.9g" % x for x in row) for row in rows]
    atomic_write_text(path, "\n".join(lines) + "\n")
