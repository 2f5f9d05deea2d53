"""What a committed figure needs to be rerun (README, "Every figure has a record"): the installed
versions, the checkout's commit, the device and the command, and :func:`append_record` to add one
JSON line to a results file. The run folder's ``environment.json``, ``wormjax evaluate --record``
and the benchmark scripts (``benchmarks/records.py``) all take them from here."""

from __future__ import annotations

import json
import subprocess
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

__all__ = ["append_record", "git_commit", "provenance", "versions"]

PACKAGES = ("wormjax", "jax", "jaxlib", "numpy", "optax", "orbax-checkpoint", "matplotlib")
"""The packages :func:`versions` reports by default."""

_ROOT = Path(__file__).resolve().parents[2]


def versions(packages: tuple[str, ...] = PACKAGES, missing: str | None = "not installed"):
    """``{package: version}`` of ``packages``; one that is not installed maps to ``missing``
    (left out where ``missing`` is None)."""
    out = {}
    for name in packages:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            if missing is not None:
                out[name] = missing
    return out


def git_commit(root: str | Path = _ROOT) -> str:
    """The commit of the checkout at ``root`` (default: the one this package is imported from),
    with ``-dirty`` where tracked files differ from it; ``unknown`` where git cannot tell (an
    installed wheel, no git)."""
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=root,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("-dirty" if dirty else "")


def provenance(
    packages: tuple[str, ...] = ("jax", "jaxlib", "numpy"),
    root: str | Path = _ROOT,
    command: str | None = None,
) -> dict[str, Any]:
    """``device`` (platform and kind of JAX's first device), ``device_count``, ``versions`` of
    ``packages`` (those installed), ``command`` (default: this process's command line, the
    interpreter's name first) and ``commit`` (:func:`git_commit` of ``root``). Imports JAX."""
    import jax

    device = jax.devices()[0]
    return {
        "device": f"{device.platform}:{getattr(device, 'device_kind', '')}",
        "device_count": jax.device_count(),
        "versions": versions(packages, missing=None),
        "command": command or " ".join([Path(sys.executable).name, *sys.argv]),
        "commit": git_commit(root),
    }


def append_record(path: str | Path, record: dict[str, Any]) -> str:
    """Append ``record`` as one compact JSON line to ``path`` (its folder made if needed); returns
    the line."""
    line = json.dumps(record, separators=(",", ":"))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("a") as f:
        f.write(line + "\n")
    return line
