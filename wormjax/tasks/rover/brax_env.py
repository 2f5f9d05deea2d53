"""The rover's parking street behind Brax's environment interface (``brax.envs.base.Env``), so
Brax's wrappers and training agents (ES, ARS) run on it unchanged.

Every reset draws a training scene from its key (:data:`~wormjax.tasks.rover.street.TRAIN_RANGES`)
and starts a whole episode (search, then parking) in MJX. ``State.pipeline_state`` is the whole
:class:`~wormjax.tasks.rover.env.EnvState`. Brax's actions are in [-1, 1], scaled to (v, w) =
(``V_SCALE_MPS`` a0, ``W_SCALE_RADPS`` a1). The running cost is
:func:`~wormjax.tasks.rover.task.episode_cost` of the state, so an episode's return is the cost of
its start minus the cost of its end: maximising it minimises the training cost the memetic search
uses.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp

from wormjax.envs.brax_env import FunctionalBraxEnv
from wormjax.rollout import Simulator
from wormjax.tasks.rover import env as rv
from wormjax.tasks.rover.street import TRAIN_RANGES, SceneRanges, draw_scene
from wormjax.tasks.rover.task import episode_cost

__all__ = ["V_SCALE_MPS", "W_SCALE_RADPS", "command_from_action", "action_from_command",
           "BraxRoverEnv"]  # fmt: skip

V_SCALE_MPS = 0.5
"""Forward speed of a Brax action of 1, m/s (the circuit's motor full scale)."""
W_SCALE_RADPS = 1.2
"""Yaw rate of a Brax action of 1, rad/s."""


def command_from_action(action: jax.Array) -> jax.Array:
    """A Brax action (2,) in [-1, 1] (clipped) -> the rover command (v m/s, w rad/s)."""
    a = jnp.clip(action[:2], -1.0, 1.0)
    return jnp.stack([V_SCALE_MPS * a[0], W_SCALE_RADPS * a[1]])


def action_from_command(command: jax.Array) -> jax.Array:
    """The inverse of :func:`command_from_action` on its range: (v m/s, w rad/s) -> action (2,)."""
    return command / jnp.array([V_SCALE_MPS, W_SCALE_RADPS], command.dtype)


class BraxRoverEnv(FunctionalBraxEnv):
    """Brax ``Env`` over the rover's street in MJX (module docstring).

    Args:
        ranges: What the scenes of a reset are drawn from.
    """

    def __init__(self, ranges: SceneRanges = TRAIN_RANGES) -> None:
        self.env = rv.make_env(ranges)
        self.ranges = ranges
        street = Simulator(
            lambda key: rv.reset(self.env, draw_scene(key, ranges, rv.CTRL_DT_S)),
            functools.partial(rv.step, self.env),
            metrics=rv.episode_metrics,
        )
        super().__init__(street, rv.OBS_SIZE, 2, action=command_from_action, cost=episode_cost)
