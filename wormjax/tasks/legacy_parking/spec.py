"""The legacy parking task's config (``[task]`` with ``kind = "legacy_parking"``) and registry entry."""

from __future__ import annotations

from dataclasses import dataclass

from wormjax.tasks.base import TaskConfig, TaskSpec

__all__ = ["LegacyParkingConfig", "SPEC"]


@dataclass(frozen=True)
class LegacyParkingConfig(TaskConfig):
    """``network``: the topology and constants (a shipped name such as ``opt_1``, or a file; its
    weights are what ``init = "network"`` starts from); ``trace``: the reference trajectory
    (default: the authors' ``robot_trace.dat``)."""

    kind: str = "legacy_parking"
    network: str = "opt_1"
    trace: str = ""


def build(config: LegacyParkingConfig, seed: int):
    """The :class:`~wormjax.tasks.legacy_parking.task.LegacyParkingTask` of ``config`` (the seed
    draws nothing: the task is deterministic)."""
    from wormjax.tasks.legacy_parking.task import load_legacy_task

    return load_legacy_task(config.network, config.trace)


SPEC = TaskSpec(
    name="legacy_parking",
    summary="the authors' parking network in their kinematic rover, Eq. 2 cost against a trace",
    config=LegacyParkingConfig,
    build=build,
    differentiable=True,
)
