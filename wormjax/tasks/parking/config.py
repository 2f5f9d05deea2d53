"""The ``[task]`` config of ``kind = "mjx_parking"`` (its registry entry: :mod:`wormjax.tasks.parking.spec`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from wormjax.tasks.base import StagedTaskConfig

__all__ = ["MjxParkingConfig"]


@dataclass(frozen=True)
class MjxParkingConfig(StagedTaskConfig):
    """``stage``: ``kinematic`` (the kinematic surrogate from the flag, cheap on a CPU) or ``mjx``
    (closed loop with the MJX street); ``scenes``: training scenes (``mjx``) or surrogate variants
    (``kinematic``) drawn from the experiment's seed."""

    kind: str = "mjx_parking"
    stage: str = "kinematic"
    scenes: int = 4

    STAGES: ClassVar[tuple[str, ...]] = ("kinematic", "mjx")
