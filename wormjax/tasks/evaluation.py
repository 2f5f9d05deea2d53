"""What every task's held-out evaluation reports beside its figures: a success rate's 95 %
interval and where the figure was computed (device and versions)."""

from __future__ import annotations

import math
import os
from typing import Any

import jax

from wormjax.io import provenance

__all__ = ["wilson_interval", "run_record"]


def wilson_interval(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """The Wilson score interval of a success rate (95 % for the default ``z``)."""
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def run_record() -> dict[str, Any]:
    """Where a figure was computed: the device (``jax.devices()[0]``) and package versions."""
    versions = provenance.versions(("wormjax", "jax", "jaxlib", "mujoco", "mujoco-mjx"))
    device = jax.devices()[0]
    return {
        "device": str(device),
        "device_kind": getattr(device, "device_kind", ""),
        "cpu_count": os.cpu_count(),
        "versions": versions,
    }
