"""The MJX pick-and-place arm behind Brax's environment interface (``brax.envs.base.Env``), so Brax's
wrappers and training agents (ES, ARS, PPO) run on it unchanged.

``State.pipeline_state`` is the whole :class:`wormjax.tasks.arm.env.ArmState`. Actions are in [-1, 1]
(what Brax's policies emit), scaled to the speed limits of the config's action mode. The reward
of a step is minus the increase of the cost, so an episode's return is minus the cost
:mod:`wormjax.tasks.arm.env` scores (:class:`wormjax.envs.brax_env.FunctionalBraxEnv`); episodes end by
Brax's ``EpisodeWrapper`` (``episode_length``, e.g. :func:`wormjax.tasks.arm.env.episode_ticks`).
"""

from __future__ import annotations

import jax.numpy as jnp

from wormjax.envs.brax_env import FunctionalBraxEnv
from wormjax.tasks.arm.env import (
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
        self._scale = action_limits(config)

    def _reset(self, key):
        return reset(self.task, key)

    def _step(self, s, action):
        return step(self.task, s, self._scale * jnp.clip(action, -1.0, 1.0))

    def _metrics(self, s) -> dict:
        return episode_metrics(self.task, s)

    @property
    def observation_size(self) -> int:
        return OBS_SIZE

    @property
    def action_size(self) -> int:
        return ACTION_SIZES[self.task.config.action_mode]
