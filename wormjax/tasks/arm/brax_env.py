"""The MJX pick-and-place arm behind Brax's environment interface (``brax.envs.base.Env``), so Brax's
wrappers and training agents (ES, ARS, PPO) run on it unchanged.

``State.pipeline_state`` is the whole :class:`wormjax.tasks.arm.env.EnvState`; a reset draws the
scene from its key (:func:`wormjax.tasks.arm.scenes.draw_scene`, the environment's ranges).
Actions are in [-1, 1] (what Brax's policies emit), scaled to the joint and finger speed limits.
The reward of a step is minus the increase of the cost, so an episode's return is minus the cost
:mod:`wormjax.tasks.arm.env` scores (:class:`wormjax.envs.brax_env.FunctionalBraxEnv`); episodes end
by Brax's ``EpisodeWrapper`` (``episode_length``, e.g. :func:`wormjax.tasks.arm.env.episode_ticks`).
"""

from __future__ import annotations

import functools

import jax.numpy as jnp

from wormjax.envs.brax_env import FunctionalBraxEnv
from wormjax.rollout import Simulator
from wormjax.tasks.arm import env as E
from wormjax.tasks.arm.kinematics import action_limits
from wormjax.tasks.arm.scenes import draw_scene

__all__ = ["BraxArmEnv"]


class BraxArmEnv(FunctionalBraxEnv):
    """Brax ``Env`` over the MJX pick-and-place task (module docstring); ``env``: the
    environment (default :func:`wormjax.tasks.arm.env.make_env`)."""

    def __init__(self, env: E.ArmEnv | None = None) -> None:
        self.env = E.make_env() if env is None else env
        scale = action_limits(self.env.config)
        super().__init__(
            Simulator(
                lambda key: E.reset(self.env, draw_scene(key, self.env.ranges)),
                functools.partial(E.step, self.env),
                metrics=functools.partial(E.episode_metrics, self.env),
            ),
            E.OBS_SIZE,
            E.ACTION_SIZE,
            action=lambda a: scale * jnp.clip(a, -1.0, 1.0),
        )
