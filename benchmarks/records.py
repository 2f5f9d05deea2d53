"""Argument types and JSON records shared by the benchmark scripts (imported as a sibling module:
``from records import ...``)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from wormjax.io import provenance as _provenance
from wormjax.io.provenance import append_record  # noqa: F401 (the scripts' import)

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


def git_commit() -> str:
    """The checkout's commit, with ``-dirty`` where tracked files differ from it (``unknown`` where
    git cannot tell)."""
    return _provenance.git_commit(ROOT)


def provenance(packages: tuple[str, ...] = ("jax", "jaxlib", "numpy")) -> dict[str, Any]:
    """What a record needs to be rerun (:func:`wormjax.io.provenance.provenance` of this
    checkout): ``device``, ``device_count``, ``versions`` of ``packages``, ``command``, ``commit``.
    Imports JAX."""
    return _provenance.provenance(packages, root=ROOT)
