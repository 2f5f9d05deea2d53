"""The grip-point arm environment of issue 6 (paper Sec. VIII) in MJX: pure ``reset``/``step``.

Transitional: it serves the grip-mode controller shipped in ``experiments/results/mjx_arm`` until the
joint-space controller of issue 19 replaces it (:mod:`wormjax.tasks.arm.env` is the new environment);
then this module, the surrogate and the grip mode go. The model is
``robots/cyton_arm/arm_box_contacts.xml`` (a Cyton Epsilon 300-like arm, a two-finger gripper with box
fingers, a 3 cm cube on the table plane). A scene draws the cube's start A and the place B uniformly from
``ArmConfig.a_box`` / ``b_box`` (x, y ranges, m). One control tick is ``ctrl_dt_s``.

Actions (``ArmConfig.action_mode``), integrated into the position actuators' targets (kept within
the actuators' ranges), as a servo arm is driven:

* ``"joint"``: 8 velocity commands, the 7 joints (rad/s) and the gripper (m/s of each finger's
  opening), clipped to ``max_joint_speed_radps`` / ``max_gripper_speed_mps``;
* ``"grip"``: 4 commands, the grip point's velocity (x, y, z m/s, clipped to
  ``max_grip_speed_mps``) and the gripper's; the environment integrates the grip point's target
  (kept in ``workspace_box``) and sets the joint targets from the closed-form inverse kinematics
  :func:`~wormjax.tasks.arm.kinematics.grip_ik` (the hand pointing down): resolved-rate control,
  the interface of the circuit.

Observations (``OBS_SIZE`` = 22, :data:`OBS_NAMES`): the 7 joint angles (rad), the gripper opening
(m per finger), the grip point (between the finger tips, m), the cube's centre (m), A and B (m), the
grasp flag (1 when both fingers touch the cube) and the time since reset (s).

Reference and cost (:mod:`wormjax.tasks.arm.kinematics`, pure JAX): the scripted manoeuvre is a
timeline of grip-point waypoints (above A, at A, close, lift, above B, at B, open, lift:
:data:`~wormjax.tasks.arm.kinematics.TIMELINE`), its joint targets from the closed-form inverse
kinematics. The cost adds, every ``reference_stride`` ticks, the squared distance (m^2) of the grip
point to the reference path and of the cube to where the reference carries it
(:func:`~wormjax.tasks.arm.kinematics.trajectory_cost_term`). Success (:func:`episode_metrics`): at
the end the cube rests within ``success_radius_m`` of B on the table and the gripper has let go.

:func:`scripted_action` drives the timeline in the config's action mode: an open-loop controller of
the scene (it knows A and B), used as the reference and in the tests.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import mujoco
from mujoco import mjx

from wormjax.envs.mjcf import robots_dir
from wormjax.tasks.arm.kinematics import (
    ACTION_MODES,
    OPEN_M,
    ArmConfig,
    action_limits,
    draw_places,
    grip_ik,
    integrate_grip_command,
    place_metrics,
    reference_grip,
    scripted_command,
    trajectory_cost_term,
)
from wormjax.tasks.arm.observations import (
    AT_GRASPED,
    AT_GRIP,
    AT_OBJECT,
    JOINTS,
    OBS_NAMES,
    OBS_SIZE,
)

__all__ = [
    "ArmConfig",
    "ArmTask",
    "ArmState",
    "OBS_NAMES",
    "OBS_SIZE",
    "ACTION_MODES",
    "ACTION_SIZES",
    "JOINTS",
    "arm_model_path",
    "load_arm_model",
    "make_task",
    "reset",
    "reset_scene",
    "step",
    "scripted_action",
    "episode_metrics",
    "episode_ticks",
    "episode_ticks_for",
    "observation",
]


ACTION_SIZES = {"joint": 8, "grip": 4}


def arm_model_path():
    return robots_dir() / "cyton_arm" / "arm_box_contacts.xml"


def load_arm_model() -> mujoco.MjModel:
    """The arm, the table and the cube (plain MuJoCo)."""
    return mujoco.MjModel.from_xml_path(str(arm_model_path()))


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class ArmTask:
    """The MJX model and static indices.

    Attributes:
        model: The MJX model.
        config: Settings.
        ctrl_low, ctrl_high: Actuator target ranges, shape (8,).
        object_qpos_adr: First qpos entry of the cube's free joint.
        finger_geoms: Geom ids of the two fingers; object_geom: the cube's.
        grip_site: Site id of the grip point.
        substeps: Physics steps a control tick.
    """

    model: mjx.Model
    ctrl_low: jax.Array
    ctrl_high: jax.Array
    config: ArmConfig = dataclasses.field(metadata=dict(static=True))
    object_qpos_adr: int = dataclasses.field(metadata=dict(static=True))
    finger_geoms: tuple[int, int] = dataclasses.field(metadata=dict(static=True))
    object_geom: int = dataclasses.field(metadata=dict(static=True))
    grip_site: int = dataclasses.field(metadata=dict(static=True))
    substeps: int = dataclasses.field(metadata=dict(static=True))


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class ArmState:
    """One scene's state (a pytree; vmap for batches).

    Attributes:
        data: MJX data.
        target: Actuator targets (7 joints rad, gripper m), shape (8,).
        grip_target: The grip point's target (``"grip"`` mode), shape (3,), m.
        place_a, place_b: Cube start and place (cube centre), shape (3,), m.
        obs: Observations, shape (OBS_SIZE,).
        cost: Cost so far (m^2).
        t: Control ticks so far.
    """

    data: mjx.Data
    target: jax.Array
    grip_target: jax.Array
    place_a: jax.Array
    place_b: jax.Array
    obs: jax.Array
    cost: jax.Array
    t: jax.Array


def make_task(config: ArmConfig | None = None) -> ArmTask:
    """The arm task, put on the device.

    Args:
        config: Settings (default ``ArmConfig()``).
    """
    config = ArmConfig() if config is None else config
    m = load_arm_model()
    substeps = int(round(config.ctrl_dt_s / m.opt.timestep))
    if substeps < 1 or abs(substeps * m.opt.timestep - config.ctrl_dt_s) > 1e-9:
        raise ValueError(
            f"ctrl_dt_s {config.ctrl_dt_s} is not a multiple of the {m.opt.timestep} s timestep"
        )
    return ArmTask(
        model=mjx.put_model(m),
        ctrl_low=jnp.asarray(m.actuator_ctrlrange[:, 0], jnp.float32),
        ctrl_high=jnp.asarray(m.actuator_ctrlrange[:, 1], jnp.float32),
        config=config,
        object_qpos_adr=int(m.jnt_qposadr[m.joint("object").id]),
        finger_geoms=(m.geom("finger_left").id, m.geom("finger_right").id),
        object_geom=m.geom("object").id,
        grip_site=m.site("grip").id,
        substeps=substeps,
    )


def episode_ticks_for(config: ArmConfig) -> int:
    """Control ticks of an episode of ``config``."""
    return int(round(config.episode_s / config.ctrl_dt_s))


def episode_ticks(task: ArmTask) -> int:
    """Control ticks of an episode."""
    return episode_ticks_for(task.config)


# ---- environment --------------------------------------------------------------------------------
def _touching(task: ArmTask, data: mjx.Data, geom: int) -> jax.Array:
    # mjx.Data has no contact field: the contacts are the implementation's (``Data._impl``), where
    # MJX's own deprecation of ``data.contact`` points.
    c = data._impl.contact
    pair = (c.geom[:, 0] == geom) & (c.geom[:, 1] == task.object_geom) | (c.geom[:, 1] == geom) & (
        c.geom[:, 0] == task.object_geom
    )
    return jnp.any(pair & (c.dist < 1e-4))


def observation(config: ArmConfig, q, gripper, grip, obj, place_a, place_b, grasped, t):
    """The observation vector (:data:`OBS_NAMES`) from the 7 joint angles ``q`` (rad), the finger
    travel ``gripper`` (m), the grip point and the cube's centre (3,) m, the scene, the grasp flag
    and the tick ``t``."""
    return jnp.concatenate(
        [
            q,
            gripper[None],
            grip,
            obj,
            place_a,
            place_b,
            grasped.astype(jnp.float32)[None],
            (t * config.ctrl_dt_s)[None].astype(jnp.float32),
        ]
    )


def _observe(task: ArmTask, data: mjx.Data, place_a, place_b, t) -> jax.Array:
    grasped = _touching(task, data, task.finger_geoms[0]) & _touching(
        task, data, task.finger_geoms[1]
    )
    a = task.object_qpos_adr
    obj = data.qpos[a : a + 3]
    grip = data.site_xpos[task.grip_site]
    return observation(
        task.config, data.qpos[:7], data.qpos[7], grip, obj, place_a, place_b, grasped, t
    )


def reset_scene(task: ArmTask, place_a: jax.Array, place_b: jax.Array) -> ArmState:
    """The scene with the cube at ``place_a`` and the place ``place_b`` (cube centres (3,), m);
    the arm at rest with the grip point at ``home_m``, the gripper open."""
    home_m = jnp.asarray(task.config.home_m, jnp.float32)
    home = jnp.concatenate([grip_ik(home_m), jnp.array([OPEN_M])])
    data = mjx.make_data(task.model)
    a = task.object_qpos_adr
    qpos = data.qpos.at[:8].set(home).at[8].set(OPEN_M).at[a : a + 3].set(place_a)
    qpos = qpos.at[a + 3 : a + 7].set(jnp.array([1.0, 0.0, 0.0, 0.0]))
    data = mjx.forward(task.model, data.replace(qpos=qpos, ctrl=home))
    zero = jnp.zeros((), jnp.float32)
    t = jnp.zeros((), jnp.int32)
    return ArmState(
        data=data,
        target=home,
        grip_target=home_m,
        place_a=place_a,
        place_b=place_b,
        obs=_observe(task, data, place_a, place_b, t),
        cost=zero,
        t=t,
    )


def reset(task: ArmTask, key: jax.Array) -> ArmState:
    """A new scene: A and B uniform in ``a_box`` / ``b_box`` (on the table)."""
    return reset_scene(task, *draw_places(task.config, key))


def _targets(task: ArmTask, state: ArmState, action: jax.Array):
    """(actuator targets (8,), grip-point target (3,)) after one tick of ``action``."""
    cfg = task.config
    if cfg.action_mode == "joint":
        limit = action_limits(cfg)
        target = state.target + cfg.ctrl_dt_s * jnp.clip(action, -limit, limit)
        return jnp.clip(target, task.ctrl_low, task.ctrl_high), state.grip_target
    grip, gripper = integrate_grip_command(cfg, state.grip_target, state.target[7], action)
    target = jnp.concatenate([grip_ik(grip), gripper[None]])
    return jnp.clip(target, task.ctrl_low, task.ctrl_high), grip


def step(task: ArmTask, state: ArmState, action: jax.Array) -> ArmState:
    """One control tick: commands (``ACTION_SIZES[action_mode]``,) -> actuator targets -> physics
    substeps -> observations and the cost."""
    cfg = task.config
    target, grip_target = _targets(task, state, action)
    data = state.data.replace(ctrl=target.astype(state.data.ctrl.dtype))
    data = jax.lax.fori_loop(0, task.substeps, lambda _, d: mjx.step(task.model, d), data)
    t = state.t + 1
    obs = _observe(task, data, state.place_a, state.place_b, t)
    term = trajectory_cost_term(cfg, state.place_a, state.place_b, t, obs[AT_GRIP], obs[AT_OBJECT])
    return ArmState(
        data=data,
        target=target,
        grip_target=grip_target,
        place_a=state.place_a,
        place_b=state.place_b,
        obs=obs,
        cost=(state.cost + term).astype(state.cost.dtype),
        t=t,
    )


def scripted_action(task: ArmTask, state: ArmState, gain_per_s: float = 4.0) -> jax.Array:
    """The scripted manoeuvre (module docstring) as commands of the config's action mode: toward
    the reference grip point a moment ahead (its joint angles in ``"joint"`` mode) and the phase's
    gripper target."""
    cfg = task.config
    grip_mode = scripted_command(
        cfg, state.t, state.place_a, state.place_b, state.grip_target, state.target[7], gain_per_s
    )
    if cfg.action_mode == "grip":
        return grip_mode
    time_s = state.t * cfg.ctrl_dt_s
    q_goal = grip_ik(reference_grip(cfg, state.place_a, state.place_b, time_s + 0.1))
    return jnp.concatenate([gain_per_s * (q_goal - state.target[:7]), grip_mode[3:]])


def episode_metrics(task: ArmTask, state: ArmState) -> dict[str, jax.Array]:
    """Final-state figures of an episode (:func:`place_metrics`)."""
    return place_metrics(
        task.config, state.obs[AT_OBJECT], state.place_b, state.obs[AT_GRASPED] > 0.5, state.cost
    )
