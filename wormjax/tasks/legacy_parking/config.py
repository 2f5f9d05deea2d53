"""The ``[task]`` config of ``kind = "legacy_parking"`` (its registry entry: :mod:`wormjax.tasks.legacy_parking.spec`)."""

from __future__ import annotations

from dataclasses import dataclass

from wormjax.tasks.base import TaskConfig

__all__ = ["LegacyParkingConfig"]


@dataclass(frozen=True)
class LegacyParkingConfig(TaskConfig):
    """``network``: the topology and constants (a shipped name such as ``opt_1``, or a file; its
    weights are what ``init = "network"`` starts from); ``trace``: the reference trajectory
    (default: the authors' ``robot_trace.dat``)."""

    kind: str = "legacy_parking"
    network: str = "opt_1"
    trace: str = ""
