"""Shared fixtures. Runs on the CPU and without fused multiply-add, so that float32 results can be
compared with the authors' simulator (their C++ is compiled without FMA; see README, "Matching the
authors' simulator"). test_fma_default.py checks the default (FMA) arithmetic separately."""

import os
import platform

os.environ.setdefault("JAX_PLATFORMS", "cpu")
if platform.machine().lower() in ("x86_64", "amd64") and "xla_cpu_max_isa" not in os.environ.get(
    "XLA_FLAGS", ""
):
    os.environ["XLA_FLAGS"] = (os.environ.get("XLA_FLAGS", "") + " --xla_cpu_max_isa=AVX").strip()

from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

ORACLE = Path(__file__).parent / "data" / "oracle"
PARKING_DESIGN = (
    Path(__file__).parent.parent / "wormjax" / "data" / "designs" / "parking_trajectory.toml"
)
"""The paper's parking-trajectory circuit as a task description (the five rules' worked example)."""


def load_oracle(name: str) -> tuple[list[str], np.ndarray]:
    """Header and rows (float64; 'nan' allowed) of an oracle CSV in tests/data/oracle."""
    path = ORACLE / name
    with open(path) as f:
        header = f.readline().strip().split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


@pytest.fixture(scope="session")
def oracle():
    return load_oracle
