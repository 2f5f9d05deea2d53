"""CSV tables of simulated traces, written like the authors' oracle files (``%.9g``)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from wormjax.io.errors import atomic_write_text

__all__ = ["write_csv_table"]


def write_csv_table(path: str | Path, header: Sequence[str], rows: np.ndarray) -> None:
    """Write ``rows`` (shape (n_rows, len(header))) as CSV with a header line.

    Integral columns print as integers and NaN as ``nan``, floats with ``%.9g`` (enough digits to
    read a float32 back exactly). The file is written to a temporary name and renamed; an error
    names ``path`` (:func:`~wormjax.io.errors.atomic_write_text`).
    """
    rows = np.asarray(rows, dtype=np.float64)
    if rows.ndim != 2 or rows.shape[1] != len(header):
        raise ValueError(f"rows have shape {rows.shape}; expected (n, {len(header)}).")
    lines = [",".join(header)] + [",".join("%.9g" % x for x in row) for row in rows]
    atomic_write_text(path, "\n".join(lines) + "\n")
