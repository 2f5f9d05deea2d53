"""The ``[task]`` config of ``kind = "mjx_parking"`` (its registry entry:
:mod:`wormjax.tasks.rover.spec`)."""

from __future__ import annotations

from dataclasses import dataclass

from wormjax.tasks.base import TaskConfig
from wormjax.tasks.rover.episodes import EPISODE_TICKS

__all__ = ["RoverParkingConfig"]


@dataclass(frozen=True)
class RoverParkingConfig(TaskConfig):
    """``scenes``: parking training scenes drawn from the experiment's seed (train stream);
    ``avoidance_scenes``: avoidance training scenes besides them (an even number: half with the
    obstacle taken away; 0: none); ``ticks``: control ticks of a training episode (from the start:
    search, then parking; avoidance episodes run ``AVOIDANCE_REMOVE_TICKS`` longer). The search
    starts from the design's weights (``init = "network"``) unless told otherwise."""

    kind: str = "mjx_parking"
    init: str = "network"
    scenes: int = 8
    avoidance_scenes: int = 0
    ticks: int = EPISODE_TICKS

    def problems(self) -> list[tuple[str, str]]:
        out = super().problems()
        if self.scenes < 1:
            out.append(("scenes", f"must be >= 1, got {self.scenes}"))
        if self.avoidance_scenes < 0 or self.avoidance_scenes % 2:
            out.append(("avoidance_scenes", f"must be even and >= 0, got {self.avoidance_scenes}"))
        if self.ticks < 1:
            out.append(("ticks", f"must be >= 1, got {self.ticks}"))
        return out
