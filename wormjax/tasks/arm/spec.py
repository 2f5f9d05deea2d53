"""The MJX arm task's registry entries: ``mjx_arm`` (its config: :mod:`wormjax.tasks.arm.config`)
and its calibration stage, ``mjx_arm_calibration`` (:mod:`wormjax.tasks.arm.calibration`)."""

from __future__ import annotations

from typing import Any

from wormjax.tasks.arm.calibration import ArmCalibrationConfig
from wormjax.tasks.arm.calibration import report as calibration_report
from wormjax.tasks.arm.config import ArmTaskConfig
from wormjax.tasks.base import TaskSpec, load_params_vector

__all__ = ["SPEC", "CALIBRATION_SPEC"]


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


def calibrate(config: Any, run_dir, resume: bool) -> dict[str, Any]:
    """:func:`wormjax.tasks.arm.calibration.run_calibration`."""
    from wormjax.tasks.arm.calibration import run_calibration

    return run_calibration(config, run_dir, resume=resume)


CALIBRATION_SPEC = TaskSpec(
    name="mjx_arm_calibration",
    summary="the arm's calibration stage: the hold weight and t_at_b's gain on a C-engine grid",
    config=ArmCalibrationConfig,
    run=calibrate,
    report=calibration_report,
)
