"""A kinematic surrogate of the MJX pick-and-place task in ``"grip"`` action mode (issue 6).

The grip point is its integrated target (perfect tracking), the gripper its integrated target; the
cube stays where it is until the gripper closes on it (opening below :data:`GRASP_OPENING_M` within
:data:`GRASP_RADIUS_M` of the cube's centre), then moves with the grip point, and drops onto the table
below the grip point when the gripper opens again. Same observations (joint angles from the
closed-form IK), the same cost and the same success test as :mod:`wormjax.tasks.arm.grip_env`. Pure JAX on
small arrays: the stage-1 and stage-2 training of the arm controller run on it on a CPU in minutes.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp

from wormjax.tasks.arm.grip_env import ArmConfig, observation
from wormjax.tasks.arm.kinematics import (
    CUBE_HALF_M,
    OPEN_M,
    draw_places,
    grip_ik,
    integrate_grip_command,
    place_metrics,
    trajectory_cost_term,
)

__all__ = [
    "GRASP_OPENING_M",
    "GRASP_RADIUS_M",
    "SurrogateState",
    "surrogate_reset",
    "surrogate_step",
    "surrogate_metrics",
]

GRASP_OPENING_M = 0.014
"""Finger travel below which the fingers hold a 3 cm cube (the MJX fingers stop at 0.013)."""
GRASP_RADIUS_M = 0.02
"""Largest grip-point distance from the cube's centre at which closing grasps it, m."""


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class SurrogateState:
    """The surrogate's state (a pytree; vmap for batches).

    Attributes:
        grip: Grip point (3,), m. gripper: Finger travel, m.
        obj: The cube's centre (3,), m. held: Whether the gripper holds the cube.
        place_a, place_b: The scene (3,), m. obs: Observations (22,), as the MJX task's.
        cost: Cost so far. t: Ticks.
    """

    grip: jax.Array
    gripper: jax.Array
    obj: jax.Array
    held: jax.Array
    place_a: jax.Array
    place_b: jax.Array
    obs: jax.Array
    cost: jax.Array
    t: jax.Array


def _observe(config, grip, gripper, obj, held, place_a, place_b, t):
    return observation(config, grip_ik(grip), gripper, grip, obj, place_a, place_b, held, t)


def surrogate_reset(config: ArmConfig, key: jax.Array) -> SurrogateState:
    """The scene of ``key`` (the same A and B as :func:`wormjax.tasks.arm.grip_env.reset` draws)."""
    place_a, place_b = draw_places(config, key)
    grip = jnp.asarray(config.home_m, jnp.float32)
    gripper = jnp.asarray(OPEN_M, jnp.float32)
    held = jnp.zeros((), bool)
    t = jnp.zeros((), jnp.int32)
    obs = _observe(config, grip, gripper, place_a, held, place_a, place_b, t)
    zero = jnp.zeros((), jnp.float32)
    return SurrogateState(grip, gripper, place_a, held, place_a, place_b, obs, zero, t)


def surrogate_step(config: ArmConfig, s: SurrogateState, action: jax.Array) -> SurrogateState:
    """One tick of a ``"grip"``-mode command (grip velocity (3,) m/s, gripper m/s)."""
    grip, gripper = integrate_grip_command(config, s.grip, s.gripper, action)
    closed = gripper < GRASP_OPENING_M
    near = jnp.linalg.norm(grip - s.obj) < GRASP_RADIUS_M
    held = jnp.where(s.held, closed, closed & near)
    dropped = s.held & ~held
    obj = jnp.where(held, grip, s.obj)
    obj = jnp.where(dropped, jnp.concatenate([grip[:2], jnp.array([CUBE_HALF_M])]), obj)
    t = s.t + 1
    obs = _observe(config, grip, gripper, obj, held, s.place_a, s.place_b, t)
    cost = s.cost + trajectory_cost_term(config, s.place_a, s.place_b, t, grip, obj)
    return SurrogateState(grip, gripper, obj, held, s.place_a, s.place_b, obs, cost, t)


def surrogate_metrics(config: ArmConfig, s: SurrogateState) -> dict[str, jax.Array]:
    """As :func:`wormjax.tasks.arm.grip_env.episode_metrics`."""
    return place_metrics(config, s.obj, s.place_b, s.held, s.cost)
