"""CSV tables of simulated traces, written like the authors' oracle files (``%.9g``)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

__all__ = ["write_csv_table"]


def write_csv_table(path: str | Path, header: Sequence[str], rows: np.ndarray) -> None:
    """Write ``rows`` (shape (n_rows, len(header))) as CSV with a header line.

    Integral columns print as integers and NaN as ``nan``, floats with ``%.9g`` (enough digits to
    read a float32 back exactly). The file is written to a temporary name and renamed.
    """
    rows = np.asarray(rows, dtype=np.float64)
    if rows.ndim != 2 or rows.shape[1] != len(header):
        raise ValueError(f"rows have shape {rows.shape}; expected (n, {len(header)}).")
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", encoding="utf-8") as out:
        out.write(",".join(header) + "\n")
        for row in rows:
            out.write(",".join("%.9g" % x for x in row) + "\n")
    tmp.replace(path)
