"""The task of an experiment config: built from the registry for the experiment's seed, its
rollout placed for ``experiment.devices``, and a stage's vector taken from a whole trained vector
(what :mod:`wormjax.experiments.runner` and ``wormjax evaluate`` / ``render`` start from)."""

from __future__ import annotations

import jax
import numpy as np

from wormjax import registry
from wormjax.experiments.config import ConfigError, ExperimentConfig
from wormjax.tasks.base import Task

__all__ = ["build_task", "checked_stage_vector", "placed_rollout"]


def checked_stage_vector(task, full: np.ndarray, source: str) -> jax.Array:
    """The task's (stage's) vector from a whole trainable vector ``full`` read from ``source``; a
    task with a ``carry_over(full)`` method (e.g. the arm's, whose design may add synapses to the
    one a vector was trained on) converts it first.

    Raises:
        ConfigError: naming ``source``, if ``full`` is not the controller's length.
    """
    carry_over = getattr(task, "carry_over", None)
    if carry_over is not None:
        try:
            full = carry_over(full)
        except ValueError as exc:
            raise ConfigError(f"{source}: {exc}") from None
    need = np.asarray(task.full_vector(task.initial_vector())).shape
    if full.shape != need:
        raise ConfigError(
            f"{source}: vector of shape {full.shape}; the controller has {need[0]} parameters"
        )
    return task.stage_vector(full)


def build_task(config: ExperimentConfig) -> Task:
    """The task a config names (:func:`wormjax.registry.load`), built for the experiment's seed.

    Raises:
        ConfigError: the task could not be built from the config (the message names the key).
    """
    try:
        return registry.load(config.task, config.experiment.seed)
    except (ValueError, TypeError) as exc:
        raise ConfigError(str(exc)) from None


def placed_rollout(task: Task, config: ExperimentConfig) -> Task:
    """``task`` with a rollout that suits ``experiment.devices``: a task whose population cost is
    a fused kernel (``task.rollout = "pallas_fused"``, e.g. the legacy parking task's) runs it on one
    device (XLA does not split a kernel's batch over devices), so ``"auto"`` falls back to its XLA
    rollout on several.

    Raises:
        ConfigError: ``task.rollout = "pallas_fused"`` asked for with ``experiment.devices`` != 1.
    """
    if getattr(task, "rollout", None) != "pallas_fused" or config.experiment.devices == 1:
        return task
    if getattr(config.task, "rollout", "auto") == "pallas_fused":
        raise ConfigError(
            f"'task.rollout' is 'pallas_fused', which runs on one device; 'experiment.devices' "
            f"is {config.experiment.devices} (set it to 1, or task.rollout to 'auto' or 'xla')"
        )
    return task.with_rollout("xla", f"auto: experiment.devices = {config.experiment.devices}")
