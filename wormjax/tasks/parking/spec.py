"""The MJX parking task's config (``[task]`` with ``kind = "mjx_parking"``) and registry entry."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from wormjax.tasks.base import StagedTaskConfig, TaskSpec

__all__ = ["MjxParkingConfig", "SPEC"]


@dataclass(frozen=True)
class MjxParkingConfig(StagedTaskConfig):
    """``stage``: ``kinematic`` (the kinematic surrogate from the flag, cheap on a CPU) or ``mjx``
    (closed loop with the MJX street); ``scenes``: training scenes (``mjx``) or surrogate variants
    (``kinematic``) drawn from the experiment's seed."""

    kind: str = "mjx_parking"
    stage: str = "kinematic"
    scenes: int = 4

    STAGES: ClassVar[tuple[str, ...]] = ("kinematic", "mjx")


def build(config: MjxParkingConfig, seed: int):
    """The :class:`~wormjax.tasks.parking.task.MjxParkingTask` of ``config``."""
    from wormjax.tasks.parking.task import MjxParkingTask

    return MjxParkingTask.build(stage=config.stage, scenes=config.scenes, seed=seed)


SPEC = TaskSpec(
    name="mjx_parking",
    summary="the MJX Pioneer 3-AT's three-circuit parking controller on a street (Sec. VII)",
    config=MjxParkingConfig,
    build=build,
)
