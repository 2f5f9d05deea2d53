"""The MJX pick-and-place arm behind Brax's environment interface (``brax.envs.base.Env``), so Brax's
wrappers and training agents (ES, ARS, PPO) run on it unchanged.

``State.pipeline_state`` is the whole :class:`wormjax.tasks.arm.grip_env.ArmState`. Actions are in [-1, 1]
(what Brax's policies emit), scaled to the speed limits of the config's action mode. The reward
of a step is minus the increase of the cost, so an episode's return is minus the cost
:mod:`wormjax.tasks.arm.grip_env` scores (:class:`wormjax.envs.brax_env.FunctionalBraxEnv`); episodes end by
Brax's ``EpisodeWrapper`` (``episode_length``, e.g. :func:`wormjax.tasks.arm.grip_env.episode_ticks`).
"""

from __future__ import annotations

import functools

import jax.numpy as jnp

from wormjax.envs.brax_env import FunctionalBraxEnv
from wormjax.rollout import Simulator
from wormjax.tasks.arm.grip_env import (
    ACTION_SIZES,
    OBS_SIZE,
    ArmConfig,
    episode_metrics,
    make_task,
    reset,
    step,
)
from wormjax.tasks.arm.kinematics import action_limits

__all__ = ["BraxArmEnv"]


class BraxArmEnv(FunctionalBraxEnv):
    """Brax ``Env`` over the MJX pick-and-place task (module docstring)."""

    def __init__(self, config: ArmConfig | None = None, **kwargs) -> None:
        config = ArmConfig() if config is None else config
        if kwargs:
            config = ArmConfig(**{**config.__dict__, **kwargs})
        self.task = make_task(config)
        scale = action_limits(config)
        super().__init__(
            Simulator(
                functools.partial(reset, self.task),
                functools.partial(step, self.task),
                metrics=functools.partial(episode_metrics, self.task),
            ),
            OBS_SIZE,
            ACTION_SIZES[config.action_mode],
            action=lambda a: scale * jnp.clip(a, -1.0, 1.0),
        )
