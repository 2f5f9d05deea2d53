"""The rover parking task's registry entry (its config: :mod:`wormjax.tasks.rover.config`)."""

from __future__ import annotations

from wormjax.tasks.base import TaskSpec
from wormjax.tasks.rover.config import RoverParkingConfig

__all__ = ["SPEC"]


def build(config: RoverParkingConfig, seed: int):
    """The :class:`~wormjax.tasks.rover.task.RoverParkingTask` of ``config``."""
    from wormjax.tasks.rover.task import RoverParkingTask

    return RoverParkingTask.build(
        scenes=config.scenes,
        seed=seed,
        ticks=config.ticks,
        avoidance_scenes=config.avoidance_scenes,
    )


SPEC = TaskSpec(
    name="mjx_parking",
    summary="the skid-steer Pioneer 3-AT's three-circuit parking controller on a street (Sec. VII)",
    config=RoverParkingConfig,
    build=build,
    evaluates=True,
)
