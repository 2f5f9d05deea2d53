"""The MJX arm task's registry entry (its config: :mod:`wormjax.tasks.arm.config`)."""

from __future__ import annotations

from wormjax.tasks.arm.config import ArmTaskConfig
from wormjax.tasks.base import TaskSpec, load_params_vector

__all__ = ["SPEC"]


def build(config: ArmTaskConfig, seed: int):
    """The :class:`~wormjax.tasks.arm.task.MjxArmTask` of ``config`` (its base vector read from
    ``init_params`` when ``init = "params"``).

    Raises:
        ValueError: naming ``task.init_params``, if that vector is not the controller's length.
    """
    from wormjax.tasks.arm.task import MjxArmTask

    base = load_params_vector(config.init_params) if config.init == "params" else None
    try:
        return MjxArmTask.build(
            stage=config.stage,
            scenes=config.scenes,
            seed=seed,
            base=base,
            workspace_m=config.workspace_m,
            weight_noise_std=config.weight_noise_std,
            noise_draws=config.noise_draws,
            grasp_holds=config.grasp_holds,
            place_weight=config.place_weight,
        )
    except ValueError as exc:
        raise ValueError(f"task.init_params {config.init_params}: {exc}") from None


SPEC = TaskSpec(
    name="mjx_arm",
    summary="the arm's joint-space pick-and-place controller, trained hierarchically (Sec. VIII)",
    config=ArmTaskConfig,
    build=build,
    evaluates=True,
    differentiable=True,  # the surrogate stages' costs (the gradient optimiser's stages)
)
