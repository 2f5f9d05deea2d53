"""A kinematic surrogate of the joint-space pick-and-place (:mod:`wormjax.tasks.arm.env`): pure JAX on
small arrays, differentiable, for training the controller's parts on a CPU in minutes.

The joints are their integrated targets (perfect position tracking; the MJX arm's position actuators
lag them by tens of milliseconds), the grip point their forward kinematics
(:func:`~wormjax.tasks.arm.kinematics.grip_fk`). The cube stays where it is until the gripper closes
on it (the finger travel passing below :data:`GRASP_OPENING_M` with the grip point within
:data:`GRASP_ALONG_M` / :data:`GRASP_ACROSS_M` of the cube's centre along / across the cube's axis
the fingers close on, and from :data:`GRASP_BELOW_M` below its centre to :data:`GRASP_ABOVE_M` above
it vertically: fingers already closed do not pick it up), then moves with the grip point (keeping
its offset from it), and drops onto the table below the grip point when the gripper opens; its yaw
stays the scene's. Observations are the environment's (:func:`~wormjax.tasks.arm.env.sensed`: the
same bias and noise), so a controller sees the same inputs in both; cost and success are the
environment's functions.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import jax
import jax.numpy as jnp

from wormjax.rollout import Policy, Rollout, Simulator, rollout
from wormjax.tasks.arm import env as E
from wormjax.tasks.arm.kinematics import OPEN_M, grip_fk, place_metrics, trajectory_cost_term
from wormjax.tasks.arm.scenes import CUBE_HALF_M, ArmScene

__all__ = [
    "GRASP_OPENING_M",
    "GRASP_ALONG_M",
    "GRASP_ACROSS_M",
    "GRASP_ABOVE_M",
    "GRASP_BELOW_M",
    "SurrogateState",
    "surrogate_reset",
    "surrogate_step",
    "surrogate_metrics",
    "surrogate_episode",
    "in_grasp_region",
]

GRASP_OPENING_M = 0.016
"""Finger travel below which the fingers hold a 3 cm cube (the pads touch it at 0.015), m."""
GRASP_ALONG_M = 0.015
"""Largest distance of the grip point from the cube's centre along the cube's x axis (its yaw
folded to +-45 degrees, the axis the aligned fingers close along) at which closing grasps it, m.
Measured on MuJoCo's C engine: the scripted pick-and-place, sensing exactly, aimed 15 mm off along
it placed 8 of 8 scenes, 20 mm off 0 of 8 (``benchmarks/arm_grasp_tolerance.py``, the second line of
``experiments/results/mjx_arm/grasp_tolerance.jsonl``, closing at the cube's centre; the same with
the reference's grasp 4 mm below it, the fourth line)."""
GRASP_ACROSS_M = 0.008
"""The same across that axis, m: aimed 8 mm off across it the scripted pick-and-place placed 8 of 8,
10 mm off 2 of 8, 12 mm off 0 of 8 (the same record). A 2 cm radius taught the fine-tuning to grasp
from 2 cm off, which fails on the C engine (``docs/mjx_arm.md``)."""
GRASP_ABOVE_M = 0.003
"""Highest the grip point may be above the cube's centre when the fingers close and still grasp it,
m. Measured on MuJoCo's C engine: the scripted pick-and-place, sensing exactly, closing 3 mm above
the centre placed 8 of 8 scenes, 5 mm above 3 of 8, 8 mm above 1 of 8 (the pads, 2 and 14 mm above
the finger tips, then pinch the cube near its top edge; it creeps down and out of the grip in the
carry) (``benchmarks/arm_grasp_tolerance.py --axes height``, the third line of
``experiments/results/mjx_arm/grasp_tolerance.jsonl``). A symmetric 10 mm let the fine-tuning learn
grasps 8-15 mm above the centre, which dropped the cube in a third of the C engine's episodes."""
GRASP_BELOW_M = 0.012
"""Lowest the grip point may be below the cube's centre when the fingers close and still grasp it,
m (the same record: 8 of 8 placed at every offset from 12 mm below, 3 mm above the table, to 3 mm
above the centre)."""


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class SurrogateState:
    """The surrogate's state (a pytree; vmap for batches).

    Attributes:
        scene: The scene.
        target: Joint and gripper targets, which the joints follow exactly (8,).
        obj: The cube's centre (3,), m. held: Whether the gripper holds it.
        offset: The cube's centre from the grip point while held (3,), m (as it was grasped).
        grip: The grip point (3,), m.
        obs: Observations (:data:`wormjax.tasks.arm.env.OBS_NAMES`).
        cost: Trajectory cost so far (m^2). t: Ticks.
    """

    scene: ArmScene
    target: jax.Array
    obj: jax.Array
    held: jax.Array
    offset: jax.Array
    grip: jax.Array
    obs: jax.Array
    cost: jax.Array
    t: jax.Array


def _observe(env: E.ArmEnv, s: SurrogateState) -> jax.Array:
    opening = jnp.minimum(s.target[7:8], OPEN_M)
    opening = jnp.where(s.held, jnp.maximum(opening, CUBE_HALF_M), jnp.maximum(opening, 0.0))
    return E.sensed(
        env.config, env.ranges, s.scene, s.target[:7], opening, s.obj, s.scene.yaw, s.held, s.t
    )


def surrogate_reset(env: E.ArmEnv, scene: ArmScene) -> SurrogateState:
    """The start of ``scene``: the arm at rest, the cube at A."""
    target = E.home_target(env.config)
    s = SurrogateState(
        scene=scene,
        target=target,
        obj=scene.place_a.astype(jnp.float32),
        held=jnp.zeros((), bool),
        offset=jnp.zeros((3,), jnp.float32),
        grip=grip_fk(target[:7]),
        obs=jnp.zeros((E.OBS_SIZE,), jnp.float32),
        cost=jnp.zeros((), jnp.float32),
        t=jnp.zeros((), jnp.int32),
    )
    return dataclasses.replace(s, obs=_observe(env, s))


def in_grasp_region(grip: jax.Array, obj: jax.Array, yaw: jax.Array) -> jax.Array:
    """Whether fingers closing with the grip point at ``grip`` (3,) m pick up the cube at ``obj``
        (3,) m of yaw ``yaw`` rad: within :data:`GRASP_ALONG_M` / :data:`GRASP_ACROSS_M` along / across
        its folded x axis, and from :data:`GRASP_BELOW_M` below its centre to :data:`GRASP_ABOVE_M`
    above it."""
    off = grip - obj
    yaw = E.fold_yaw(yaw)
    along = jnp.cos(yaw) * off[0] + jnp.sin(yaw) * off[1]
    across = -jnp.sin(yaw) * off[0] + jnp.cos(yaw) * off[1]
    return (
        (jnp.abs(along) < GRASP_ALONG_M)
        & (jnp.abs(across) < GRASP_ACROSS_M)
        & (off[2] > -GRASP_BELOW_M)
        & (off[2] < GRASP_ABOVE_M)
    )


def surrogate_step(env: E.ArmEnv, s: SurrogateState, action: jax.Array) -> SurrogateState:
    """One tick of joint commands (:data:`~wormjax.tasks.arm.env.ACTION_SIZE`,), integrated and
    clipped as :func:`wormjax.tasks.arm.env.control` does."""
    before = s.target[7]
    s, target = E.control(env, s, action)
    grip = grip_fk(target[:7])
    closed = target[7] < GRASP_OPENING_M
    closing = closed & (before >= GRASP_OPENING_M)  # the fingers pass the cube's width now
    near = in_grasp_region(grip, s.obj, s.scene.yaw)
    grasped = closing & near & ~s.held
    held = jnp.where(s.held, closed, grasped)
    dropped = s.held & ~held
    offset = jnp.where(grasped, s.obj - grip, s.offset)
    obj = jnp.where(held, grip + offset, s.obj)
    obj = jnp.where(dropped, jnp.concatenate([grip[:2], jnp.array([CUBE_HALF_M])]), obj)
    t = s.t + 1
    sc = s.scene
    term = trajectory_cost_term(env.config, sc.place_a, sc.place_b, t, grip, obj)
    s = dataclasses.replace(s, target=target, obj=obj, held=held, offset=offset, grip=grip, t=t)
    return dataclasses.replace(s, obs=_observe(env, s), cost=(s.cost + term).astype(jnp.float32))


def surrogate_metrics(env: E.ArmEnv, s: SurrogateState) -> dict[str, jax.Array]:
    """As :func:`wormjax.tasks.arm.env.episode_metrics`."""
    return place_metrics(env.config, s.obj, s.scene.place_b, s.held, s.cost)


def surrogate_episode(
    env: E.ArmEnv, policy: Policy, scene: ArmScene, ticks: int | None = None, **kwargs
) -> Rollout:
    """``policy`` driving the surrogate from the start of ``scene`` for ``ticks`` ticks (default
    the episode, :func:`~wormjax.tasks.arm.env.episode_ticks`); ``kwargs`` (``score``,
    ``record``) go to :func:`wormjax.rollout.rollout`."""
    sim = Simulator(reset=None, step=functools.partial(surrogate_step, env))
    ticks = E.episode_ticks(env) if ticks is None else ticks
    return rollout(sim, policy, surrogate_reset(env, scene), ticks, **kwargs)
