"""The legacy parking task's registry entry (its config: :mod:`wormjax.tasks.legacy_parking.config`)."""

from __future__ import annotations

from wormjax.tasks.base import TaskSpec
from wormjax.tasks.legacy_parking.config import LegacyParkingConfig

__all__ = ["SPEC"]


def build(config: LegacyParkingConfig, seed: int):
    """The :class:`~wormjax.tasks.legacy_parking.task.LegacyParkingTask` of ``config`` (the seed
    draws nothing: the task is deterministic); ``task.rollout`` resolved for the default device."""
    from wormjax.tasks.legacy_parking.task import load_legacy_task

    return load_legacy_task(config.network, config.trace, config.rollout, config.ticks)


SPEC = TaskSpec(
    name="legacy_parking",
    summary="the authors' parking network in their kinematic rover, Eq. 2 cost against a trace",
    config=LegacyParkingConfig,
    build=build,
    differentiable=True,
)
