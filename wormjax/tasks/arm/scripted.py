"""The scripted pick-and-place of the joint-space arm: the reference manoeuvre as a policy that sees
only the observations (:data:`wormjax.tasks.arm.env.OBS_NAMES`).

On its first tick it takes the cube's position and yaw from the camera (with the scene's bias and
noise, as any controller gets them) as A; B is the marker's reading of the tick. It then follows the
timeline of :mod:`wormjax.tasks.arm.kinematics` (above A, at A, close, lift, above B, at B, open,
lift): each tick it commands every joint toward the joint angles of the reference grip point a
moment ahead, from the offline closed-form inverse kinematics (the hand pointing down, the wrist
roll turned to the cube's yaw), and the gripper toward the phase's opening. It is the reference the
trained controllers are compared with and the check that the physics and the scenes allow the task;
it is not a neural controller.
"""

from __future__ import annotations

import jax.numpy as jnp

from wormjax.rollout import Policy
from wormjax.tasks.arm.env import JOINTS, fold_yaw, obs_index
from wormjax.tasks.arm.kinematics import TIMELINE, ArmConfig, grip_ik, phase_at, reference_grip
from wormjax.tasks.arm.scenes import CUBE_HALF_M

__all__ = ["LOOKAHEAD_S", "GAIN_PER_S", "scripted_policy"]

LOOKAHEAD_S = 0.1
"""How far ahead on the reference the joints are steered, s."""
GAIN_PER_S = 4.0
"""Joint command per unit of joint-angle error, 1/s."""

_AT_Q = obs_index(tuple(f"q_{j}" for j in JOINTS))
_AT_OPENING = obs_index("gripper_opening")
_AT_OBJECT = obs_index(("object_x", "object_y"))
_AT_YAW = obs_index("object_yaw")
_AT_B = obs_index(("b_x", "b_y"))
_AT_TIME = obs_index("time")


def scripted_policy(
    config: ArmConfig | None = None,
    grasp_height_m: float | None = None,
    release_height_m: float = 0.0,
) -> Policy:
    """The scripted manoeuvre (module docstring) as a :class:`~wormjax.rollout.Policy`; its state
    is ``(started, A (3,), yaw)``. ``grasp_height_m`` puts the grip point at A that far above the
    cube's centre (negative: below it) in place of the reference's ``-config.grasp_below_m``, m:
    the grasp tolerance benchmark's vertical offset; ``release_height_m`` sets the cube down at B
    that much higher, m (the fingers open with the cube above the table: the release benchmark's
    drop)."""
    cfg = ArmConfig() if config is None else config
    opening = jnp.array([p[3] for p in TIMELINE])
    z = jnp.array([CUBE_HALF_M + release_height_m], jnp.float32)
    lift = 0.0 if grasp_height_m is None else grasp_height_m + cfg.grasp_below_m
    z_a = jnp.array([CUBE_HALF_M + lift], jnp.float32)

    def init():
        return (jnp.zeros((), bool), jnp.zeros((3,), jnp.float32), jnp.zeros((), jnp.float32))

    def step(c, obs):
        started, a, yaw = c
        a = jnp.where(started, a, jnp.concatenate([obs[_AT_OBJECT], z_a]))
        yaw = jnp.where(started, yaw, obs[_AT_YAW])
        b = jnp.concatenate([obs[_AT_B], z])
        time_s = obs[_AT_TIME]
        q_goal = grip_ik(reference_grip(cfg, a, b, time_s + LOOKAHEAD_S))
        q_goal = q_goal.at[6].set(q_goal[0] - fold_yaw(yaw))
        phase = phase_at(time_s)
        q = obs[_AT_Q]
        action = GAIN_PER_S * jnp.concatenate(
            [q_goal - q, (opening[phase] - obs[_AT_OPENING])[None]]
        )
        return (jnp.ones((), bool), a, yaw), action

    return Policy(init=init, step=step)
