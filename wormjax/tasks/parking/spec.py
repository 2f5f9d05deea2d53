"""The MJX parking task's registry entry (its config: :mod:`wormjax.tasks.parking.config`)."""

from __future__ import annotations

from wormjax.tasks.base import TaskSpec
from wormjax.tasks.parking.config import MjxParkingConfig

__all__ = ["SPEC"]


def build(config: MjxParkingConfig, seed: int):
    """The :class:`~wormjax.tasks.parking.task.MjxParkingTask` of ``config``."""
    from wormjax.tasks.parking.task import MjxParkingTask

    return MjxParkingTask.build(stage=config.stage, scenes=config.scenes, seed=seed)


SPEC = TaskSpec(
    name="mjx_parking",
    summary="the MJX Pioneer 3-AT's three-circuit parking controller on a street (Sec. VII)",
    config=MjxParkingConfig,
    build=build,
    evaluates=True,
)
