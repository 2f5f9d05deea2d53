"""Reference trajectories of the legacy parking task (the authors' ``robot_trace.dat``).

One point a line: ``t x y`` or ``t x y theta`` (s, m, m, rad), times non-decreasing. The Eq. 2 cost
adds the squared position error at each point, and the squared heading error where a line has one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wormjax.io.errors import CircuitFileError, read_text_file

__all__ = ["ReferenceTrace", "parse_trace", "read_trace"]


@dataclass(frozen=True)
class ReferenceTrace:
    """Trajectory points (host-side NumPy data).

    Attributes:
        t_s: Point times, s, shape (points,).
        xy_m: Positions, m, shape (points, 2).
        theta_rad: Headings, rad, shape (points,) (0 where the point has none).
        has_theta: Whether each point constrains the heading, shape (points,).
    """

    t_s: np.ndarray
    xy_m: np.ndarray
    theta_rad: np.ndarray
    has_theta: np.ndarray

    @property
    def n_points(self) -> int:
        return int(self.t_s.shape[0])


def parse_trace(text: str, source: str | Path = "<string>") -> ReferenceTrace:
    """Parse trace text; raises CircuitFileError naming the file and line for a bad line."""
    rows: list[tuple[float, float, float, float, bool]] = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        tokens = line.split()
        if len(tokens) not in (3, 4):
            raise CircuitFileError(
                source,
                f"a trace point is 't x y' or 't x y theta', got {len(tokens)} values",
                lineno,
            )
        try:
            values = [float(tok) for tok in tokens]
        except ValueError:
            raise CircuitFileError(source, f"not a number in {line!r}", lineno) from None
        if not all(math.isfinite(x) for x in values):
            raise CircuitFileError(source, f"non-finite value in {line!r}", lineno)
        if rows and values[0] < rows[-1][0]:
            raise CircuitFileError(
                source, f"time {values[0]} is before the previous point's", lineno
            )
        theta = values[3] if len(values) == 4 else 0.0
        rows.append((values[0], values[1], values[2], theta, len(values) == 4))
    if not rows:
        raise CircuitFileError(source, "no trajectory points")
    arr = np.array([r[:4] for r in rows], dtype=np.float64)
    return ReferenceTrace(
        t_s=arr[:, 0],
        xy_m=arr[:, 1:3],
        theta_rad=arr[:, 3],
        has_theta=np.array([r[4] for r in rows], dtype=bool),
    )


def read_trace(path: str | Path) -> ReferenceTrace:
    """Read a trace file (see :func:`parse_trace`)."""
    return parse_trace(read_text_file(path, "trace"), source=path)
