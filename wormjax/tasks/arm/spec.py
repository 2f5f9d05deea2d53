"""The MJX arm task's config (``[task]`` with ``kind = "mjx_arm"``) and registry entry."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from wormjax.tasks.base import StagedTaskConfig, TaskSpec, load_params_vector

__all__ = ["ArmTaskConfig", "SPEC"]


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


def build(config: ArmTaskConfig, seed: int):
    """The :class:`~wormjax.tasks.arm.task.MjxArmTask` of ``config`` (its base vector read from
    ``init_params`` when ``init = "params"``).

    Raises:
        ValueError: naming ``task.init_params``, if that vector is not the controller's length.
    """
    from wormjax.tasks.arm.task import MjxArmTask

    base = load_params_vector(config.init_params) if config.init == "params" else None
    try:
        return MjxArmTask.build(stage=config.stage, scenes=config.scenes, seed=seed, base=base)
    except ValueError as exc:
        raise ValueError(f"task.init_params {config.init_params}: {exc}") from None


SPEC = TaskSpec(
    name="mjx_arm",
    summary="the MJX arm's hierarchical pick-and-place controller, trained in stages (Sec. VIII)",
    config=ArmTaskConfig,
    build=build,
)
