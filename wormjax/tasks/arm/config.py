"""The ``[task]`` config of ``kind = "mjx_arm"`` (its registry entry: :mod:`wormjax.tasks.arm.spec`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from wormjax.tasks.base import StagedTaskConfig

__all__ = ["ArmTaskConfig"]


@dataclass(frozen=True)
class ArmTaskConfig(StagedTaskConfig):
    """``stage``: ``motor``, ``triggers``, ``kinematic`` or ``mjx`` (the hierarchical training of
    :mod:`wormjax.tasks.arm.task`); ``scenes``: training scenes drawn from the seed;
    ``action_mode``: what the motor neurons command, ``"joint"`` (the 7 joints' and the finger's
    velocities, the paper's interface; the only mode); ``workspace_m``: the side of the squares A
    and B are drawn from, m (0.1 to 0.3). A stage starts from ``init_params`` (``init = "params"``:
    the previous stage's folder) and keeps the entries it does not train."""

    kind: str = "mjx_arm"
    stage: str = "motor"
    scenes: int = 32
    action_mode: str = "joint"
    workspace_m: float = 0.1

    STAGES: ClassVar[tuple[str, ...]] = ("motor", "triggers", "kinematic", "mjx")
    ACTION_MODES: ClassVar[tuple[str, ...]] = ("joint",)

    def problems(self) -> list[tuple[str, str]]:
        out = super().problems()
        if self.action_mode not in self.ACTION_MODES:
            out.append(
                (
                    "action_mode",
                    f"is {self.action_mode!r}; the arm's motor neurons command the joints: "
                    f"{', '.join(self.ACTION_MODES)}",
                )
            )
        if not 0.0 < self.workspace_m <= 0.3:
            out.append(("workspace_m", f"must be in (0, 0.3] m, got {self.workspace_m}"))
        return out
