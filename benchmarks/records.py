"""Argument types and JSON records shared by the benchmark scripts (imported as a sibling module:
``from records import ...``)."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).parent.parent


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


def git_commit() -> str:
    """The checkout's commit, with ``-dirty`` where tracked files differ from it (``unknown`` where
    git cannot tell)."""
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("-dirty" if dirty else "")


def provenance(packages: tuple[str, ...] = ("jax", "jaxlib", "numpy")) -> dict[str, Any]:
    """What a record needs to be rerun: ``device`` (platform and kind of JAX's first device),
    ``device_count``, ``versions`` of ``packages`` (those installed), ``command`` (this process's
    command line) and ``commit`` (:func:`git_commit`). Imports JAX."""
    from importlib.metadata import PackageNotFoundError, version

    import jax

    device = jax.devices()[0]
    versions = {}
    for name in packages:
        try:
            versions[name] = version(name)
        except PackageNotFoundError:
            pass
    return {
        "device": f"{device.platform}:{getattr(device, 'device_kind', '')}",
        "device_count": jax.device_count(),
        "versions": versions,
        "command": " ".join([Path(sys.executable).name, *sys.argv]),
        "commit": git_commit(),
    }
