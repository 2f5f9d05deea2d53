"""The ``[task]`` config of ``kind = "legacy_parking"`` (its registry entry: :mod:`wormjax.tasks.legacy_parking.spec`)."""

from __future__ import annotations

from dataclasses import dataclass

from wormjax.tasks.base import TaskConfig

__all__ = ["LegacyParkingConfig"]


@dataclass(frozen=True)
class LegacyParkingConfig(TaskConfig):
    """``network``: the topology and constants (a shipped name such as ``opt_1``, or a file; its
    weights are what ``init = "network"`` starts from); ``trace``: the reference trajectory
    (default: the authors' ``robot_trace.dat``); ``rollout``: how the population cost runs the
    closed loop, ``"auto"`` (the fused Pallas kernel on a GPU where it fits, else XLA), ``"xla"``
    (the scanned XLA loop, the reference) or ``"pallas_fused"`` (the kernel; through Pallas'
    interpreter off a GPU, slow); ``ticks``: closed-loop ticks (10 ms each) an evaluation, 0 until
    the trace's last point (2,200 for the authors' trace; fewer score only the points reached:
    for quick checks)."""

    kind: str = "legacy_parking"
    network: str = "opt_1"
    trace: str = ""
    rollout: str = "auto"
    ticks: int = 0

    def problems(self) -> list[tuple[str, str]]:
        from wormjax.tasks.legacy_parking.fused import ROLLOUTS

        out = super().problems()
        if self.rollout not in ROLLOUTS:
            out.append(("rollout", f"is {self.rollout!r}; choose one of {', '.join(ROLLOUTS)}"))
        if self.ticks < 0:
            out.append(
                ("ticks", f"must be >= 0 (0: until the trace's last point), got {self.ticks}")
            )
        return out
