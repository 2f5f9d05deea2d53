"""The ``[task]`` config of ``kind = "mjx_arm"`` (its registry entry: :mod:`wormjax.tasks.arm.spec`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from wormjax.tasks.base import StagedTaskConfig

__all__ = ["ArmTaskConfig"]


@dataclass(frozen=True)
class ArmTaskConfig(StagedTaskConfig):
    """``stage``: ``triggers``, ``commands``, ``motor``, ``kinematic`` or ``mjx`` (the hierarchical
    training of :mod:`wormjax.tasks.arm.task`); ``scenes``: training scenes drawn from the seed. A
    stage starts from ``init_params`` (``init = "params"``: the previous stage's folder) and keeps
    the entries it does not train."""

    kind: str = "mjx_arm"
    stage: str = "kinematic"
    scenes: int = 4

    STAGES: ClassVar[tuple[str, ...]] = ("triggers", "commands", "motor", "kinematic", "mjx")
