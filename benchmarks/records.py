"""Argument types and JSON records shared by the benchmark scripts (imported as a sibling module:
``from records import ...``)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any


def positive_int(text: str) -> int:
    """An ``argparse`` type: an integer >= 1 (one error line otherwise)."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text}")
    return value


def non_negative_int(text: str) -> int:
    """An ``argparse`` type: an integer >= 0."""
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text}")
    return value


def non_negative_float(text: str) -> float:
    """An ``argparse`` type: a number >= 0 (NaN rejected)."""
    value = float(text)
    if not value >= 0.0:
        raise argparse.ArgumentTypeError(f"must be a number >= 0, got {text}")
    return value


def append_record(path: str | Path, record: dict[str, Any]) -> str:
    """Append ``record`` as one compact JSON line to ``path`` (its folder made if needed); returns
    the line."""
    line = json.dumps(record, separators=(",", ":"))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("a") as f:
        f.write(line + "\n")
    return line
