"""Pick-and-place with the 7-joint arm in MJX (issue 6, paper Sec. VIII): pure ``reset``/``step``.

The model is ``robots/cyton_arm/arm.xml`` (a Cyton Epsilon 300-like arm, a two-finger gripper, a 3 cm
cube on the table plane). A scene draws the cube's start A and the place B uniformly from
``ArmConfig.a_box`` / ``b_box`` (x, y ranges, m). One control tick is ``ctrl_dt_s``.

Actions (``ArmConfig.action_mode``), integrated into the position actuators' targets (kept within
the actuators' ranges), as a servo arm is driven:

* ``"joint"``: 8 velocity commands, the 7 joints (rad/s) and the gripper (m/s of each finger's
  opening), clipped to ``max_joint_speed_radps`` / ``max_gripper_speed_mps``;
* ``"grip"``: 4 commands, the grip point's velocity (x, y, z m/s, clipped to
  ``max_grip_speed_mps``) and the gripper's; the environment integrates the grip point's target
  (kept in ``workspace_box``) and sets the joint targets from the closed-form inverse kinematics
  :func:`grip_ik` (the hand pointing down): resolved-rate control, the interface of the circuit.

Observations (``OBS_SIZE`` = 22, :data:`OBS_NAMES`): the 7 joint angles (rad), the gripper opening
(m per finger), the grip point (between the finger tips, m), the cube's centre (m), A and B (m), the
grasp flag (1 when both fingers touch the cube) and the time since reset (s).

Reference and cost: the scripted manoeuvre is a timeline of grip-point waypoints (above A, at A,
close, lift, above B, at B, open, lift: :data:`TIMELINE`), its joint targets from the closed-form
inverse kinematics :func:`grip_ik` (shoulder yaw, wrist yaw and roll at 0, the hand pointing down).
The cost adds, every ``reference_stride`` ticks, the squared distance (m^2) of the grip point to the
reference path (:func:`reference_grip`) and of the cube to where the reference carries it
(:func:`reference_object`). Success (:func:`episode_metrics`): at the end the cube rests within
``success_radius_m`` of B on the table and the gripper has let go.

:func:`scripted_action` drives the timeline in joint space: an open-loop controller of the scene
(it knows A and B), used as the reference and in the tests.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import mujoco
from mujoco import mjx

from wormjax.envs.mjcf import robots_dir

__all__ = [
    "ArmConfig",
    "ArmTask",
    "ArmState",
    "OBS_NAMES",
    "OBS_SIZE",
    "ACTION_MODES",
    "ACTION_SIZES",
    "TIMELINE",
    "arm_model_path",
    "load_arm_model",
    "make_task",
    "grip_ik",
    "reset",
    "reset_scene",
    "step",
    "reference_grip",
    "reference_object",
    "scripted_action",
    "scripted_command",
    "phase_index",
    "draw_places",
    "trajectory_cost_term",
    "episode_metrics",
    "place_metrics",
    "episode_ticks",
    "episode_ticks_for",
    "observation",
    "action_limits",
    "integrate_grip_command",
]

JOINTS = (
    "shoulder_roll",
    "shoulder_pitch",
    "shoulder_yaw",
    "elbow_pitch",
    "wrist_yaw",
    "wrist_pitch",
    "wrist_roll",
)
OBS_NAMES = (
    *(f"q_{j}" for j in JOINTS),
    "gripper_opening",
    "grip_x",
    "grip_y",
    "grip_z",
    "object_x",
    "object_y",
    "object_z",
    "a_x",
    "a_y",
    "a_z",
    "b_x",
    "b_y",
    "b_z",
    "grasped",
    "time",
)
OBS_SIZE = len(OBS_NAMES)
ACTION_MODES = ("joint", "grip")
ACTION_SIZES = {"joint": 8, "grip": 4}

# Geometry of the model (robots/cyton_arm/arm.xml), m: shoulder pitch axis height, upper arm, forearm,
# wrist pitch axis to the grip point.
SHOULDER_Z_M = 0.12
UPPER_ARM_M = 0.2
FOREARM_M = 0.2
WRIST_TO_GRIP_M = 0.10
CUBE_HALF_M = 0.015
OPEN_M = 0.03  # finger travel when open (the joint range)
CLOSE_M = -0.005  # the gripper's target when closed: squeezes a 3 cm cube (fingers stop at 0.013)

# The scripted manoeuvre: (phase name, end time s, grip waypoint, gripper target).
# Waypoints: "home", "above_a", "at_a", "above_b", "at_b".
TIMELINE = (
    ("reach_a", 2.0, "above_a", OPEN_M),
    ("descend_a", 3.2, "at_a", OPEN_M),
    ("grasp", 4.0, "at_a", CLOSE_M),
    ("lift_a", 5.0, "above_a", CLOSE_M),
    ("carry", 7.0, "above_b", CLOSE_M),
    ("descend_b", 8.2, "at_b", CLOSE_M),
    ("release", 9.0, "at_b", OPEN_M),
    ("retreat", 10.0, "above_b", OPEN_M),
)
_WAYPOINTS = ("home", "above_a", "at_a", "above_b", "at_b")


def arm_model_path():
    return robots_dir() / "cyton_arm" / "arm.xml"


def load_arm_model() -> mujoco.MjModel:
    """The arm, the table and the cube (plain MuJoCo)."""
    return mujoco.MjModel.from_xml_path(str(arm_model_path()))


@dataclass(frozen=True)
class ArmConfig:
    """Static settings of the pick-and-place task.

    Attributes:
        ctrl_dt_s: Control period, s (a multiple of the model's 5 ms timestep).
        a_box: Cube start A: ((x lo, x hi), (y lo, y hi)), m.
        b_box: Place B: ((x lo, x hi), (y lo, y hi)), m.
        hover_m: Height of the grip point above the cube's centre when approaching, m.
        home_m: Grip point at rest (x, y, z), m.
        max_joint_speed_radps: Joint velocity command limit, rad/s.
        max_gripper_speed_mps: Finger velocity command limit, m/s.
        action_mode: ``"joint"`` (8 joint and gripper velocities) or ``"grip"`` (grip-point
            velocity (3,) and gripper velocity).
        max_grip_speed_mps: Grip-point velocity command limit per axis, m/s (``"grip"`` mode).
        workspace_box: Bounds of the grip-point target ((x lo, x hi), (y lo, y hi), (z lo, z hi)), m.
        reference_stride: Ticks between scored reference points.
        success_radius_m: Cube centre to B (horizontal) at the end, m.
        episode_s: Episode length, s.
    """

    ctrl_dt_s: float = 0.01
    a_box: tuple = ((0.24, 0.34), (0.05, 0.2))
    b_box: tuple = ((0.2, 0.32), (-0.22, -0.08))
    hover_m: float = 0.08
    home_m: tuple = (0.2, 0.0, 0.2)
    max_joint_speed_radps: float = 1.5
    max_gripper_speed_mps: float = 0.06
    action_mode: str = "joint"
    max_grip_speed_mps: float = 0.15
    workspace_box: tuple = ((0.12, 0.42), (-0.3, 0.3), (0.01, 0.3))
    reference_stride: int = 10
    success_radius_m: float = 0.03
    episode_s: float = 11.0

    def __post_init__(self) -> None:
        if self.action_mode not in ACTION_MODES:
            raise ValueError(
                f"ArmConfig.action_mode must be one of {ACTION_MODES}, got {self.action_mode!r}"
            )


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


def make_task(config: ArmConfig = ArmConfig()) -> ArmTask:
    """The arm task, put on the device."""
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


# ---- kinematics ---------------------------------------------------------------------------------
def grip_ik(grip_m: jax.Array) -> jax.Array:
    """Joint angles (7,) rad that put the grip point at ``grip_m`` (x, y, z) with the hand pointing
    straight down, closed form: shoulder roll to the azimuth, then the planar shoulder-pitch /
    elbow-pitch / wrist-pitch chain (elbow bent forward); shoulder yaw, wrist yaw and roll 0. Points
    out of reach are clamped to the reachable boundary."""
    x, y, z = grip_m[0], grip_m[1], grip_m[2]
    roll = jnp.arctan2(y, x)
    r = jnp.hypot(x, y)
    # the wrist pitch axis sits WRIST_TO_GRIP_M above the grip point
    pr, pz = r, z + WRIST_TO_GRIP_M - SHOULDER_Z_M
    d2 = pr**2 + pz**2
    cos_elbow = (d2 - UPPER_ARM_M**2 - FOREARM_M**2) / (2 * UPPER_ARM_M * FOREARM_M)
    elbow = jnp.arccos(jnp.clip(cos_elbow, -1.0, 1.0))
    # angles from the vertical, positive toward the target (pitch about y tilts +z toward +x)
    shoulder = jnp.arctan2(pr, pz) - jnp.arctan2(
        FOREARM_M * jnp.sin(elbow), UPPER_ARM_M + FOREARM_M * jnp.cos(elbow)
    )
    wrist = jnp.pi - shoulder - elbow
    zero = jnp.zeros_like(roll)
    return jnp.stack([roll, shoulder, zero, elbow, zero, wrist, zero])


def _waypoints(config: ArmConfig, place_a, place_b) -> jax.Array:
    """Grip-point waypoints, shape (5, 3) in :data:`_WAYPOINTS` order."""
    up = jnp.array([0.0, 0.0, config.hover_m])
    return jnp.stack(
        [jnp.asarray(config.home_m, jnp.float32), place_a + up, place_a, place_b + up, place_b]
    )


def _phase(time_s: jax.Array) -> jax.Array:
    ends = jnp.array([p[1] for p in TIMELINE])
    return jnp.minimum(jnp.sum(time_s >= ends), len(TIMELINE) - 1)


def _segments(config: ArmConfig, place_a, place_b):
    """Per phase: (start waypoint, end waypoint) positions (phases, 2, 3), start and end times."""
    wp = _waypoints(config, place_a, place_b)
    index = {n: i for i, n in enumerate(_WAYPOINTS)}
    ends = [index[p[2]] for p in TIMELINE]
    starts = [index["home"]] + ends[:-1]
    t_end = jnp.array([p[1] for p in TIMELINE])
    t_start = jnp.concatenate([jnp.zeros((1,)), t_end[:-1]])
    return wp[jnp.array(starts)], wp[jnp.array(ends)], t_start, t_end


def reference_grip(config: ArmConfig, place_a, place_b, time_s) -> jax.Array:
    """The reference grip point at ``time_s`` (3,), m: each phase moves linearly from the previous
    waypoint to its own (smoothstep in time), then holds after the timeline's end."""
    start, end, t0, t1 = _segments(config, place_a, place_b)
    k = _phase(time_s)
    s = jnp.clip((time_s - t0[k]) / (t1[k] - t0[k]), 0.0, 1.0)
    s = s * s * (3 - 2 * s)
    return start[k] + s * (end[k] - start[k])


def reference_object(config: ArmConfig, place_a, place_b, time_s) -> jax.Array:
    """Where the reference has the cube's centre at ``time_s`` (3,), m: at A until the lift, then
    with the grip point (the cube's centre is the grip point), at B from the release on."""
    grip = reference_grip(config, place_a, place_b, time_s)
    lift = TIMELINE[2][1]
    release = TIMELINE[5][1]
    carried = (time_s >= lift) & (time_s < release)
    return jnp.where(time_s < lift, place_a, jnp.where(carried, grip, place_b))


# ---- environment --------------------------------------------------------------------------------
def _contact(data: mjx.Data):
    return data._impl.contact if hasattr(data, "_impl") else data.contact


def _touching(task: ArmTask, data: mjx.Data, geom: int) -> jax.Array:
    c = _contact(data)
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


def action_limits(config: ArmConfig) -> jax.Array:
    """Per-entry limits of the config's action mode: ``"joint"`` (8,) rad/s and m/s, ``"grip"``
    (4,) m/s."""
    if config.action_mode == "joint":
        return jnp.array([config.max_joint_speed_radps] * 7 + [config.max_gripper_speed_mps])
    return jnp.array([config.max_grip_speed_mps] * 3 + [config.max_gripper_speed_mps])


def integrate_grip_command(config: ArmConfig, grip, gripper, action):
    """One tick of a ``"grip"``-mode command (4,), clipped to :func:`action_limits`: the grip-point
    target (3,) m, kept in ``workspace_box``, and the finger travel target, kept in
    [``CLOSE_M``, ``OPEN_M``]."""
    box = jnp.asarray(config.workspace_box, jnp.float32)
    v = jnp.clip(action, -action_limits(config), action_limits(config))
    grip = jnp.clip(grip + config.ctrl_dt_s * v[:3], box[:, 0], box[:, 1])
    return grip, jnp.clip(gripper + config.ctrl_dt_s * v[3], CLOSE_M, OPEN_M)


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
    term = trajectory_cost_term(cfg, state.place_a, state.place_b, t, obs[8:11], obs[11:14])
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


def scripted_command(
    config: ArmConfig,
    t: jax.Array,
    place_a: jax.Array,
    place_b: jax.Array,
    grip_target: jax.Array,
    gripper_target: jax.Array,
    gain_per_s: float = 4.0,
) -> jax.Array:
    """The scripted manoeuvre's ``"grip"``-mode command (4,) at tick ``t``: toward the reference grip
    point a moment ahead, and the phase's gripper target."""
    time_s = t * config.ctrl_dt_s
    grip = reference_grip(config, place_a, place_b, time_s + 0.1)
    gripper = jnp.array([p[3] for p in TIMELINE])[_phase(time_s)] - gripper_target
    return gain_per_s * jnp.concatenate([grip - grip_target, gripper[None]])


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


def phase_index(config: ArmConfig, t: jax.Array) -> jax.Array:
    """The :data:`TIMELINE` phase of tick ``t`` (0 .. len - 1; the last after the timeline)."""
    return _phase(t * config.ctrl_dt_s)


def draw_places(config: ArmConfig, key: jax.Array) -> tuple[jax.Array, jax.Array]:
    """A scene's A and B (cube centres (3,), m), uniform in ``a_box`` / ``b_box``."""
    ka, kb = jax.random.split(key)

    def draw(k, box):
        lo = jnp.array([box[0][0], box[1][0]])
        hi = jnp.array([box[0][1], box[1][1]])
        xy = jax.random.uniform(k, (2,), minval=lo, maxval=hi)
        return jnp.concatenate([xy, jnp.array([CUBE_HALF_M])])

    return draw(ka, config.a_box), draw(kb, config.b_box)


def trajectory_cost_term(config: ArmConfig, place_a, place_b, t, grip, obj) -> jax.Array:
    """The cost added at tick ``t`` (every ``reference_stride`` ticks, else 0), m^2: squared
    distances of the grip point and the cube to the reference's."""
    time_s = t * config.ctrl_dt_s
    grip_err = grip - reference_grip(config, place_a, place_b, time_s)
    obj_err = obj - reference_object(config, place_a, place_b, time_s)
    due = t % config.reference_stride == 0
    return jnp.where(due, jnp.sum(grip_err**2) + jnp.sum(obj_err**2), 0.0)


def place_metrics(config: ArmConfig, obj, place_b, held, cost) -> dict[str, jax.Array]:
    """Final-state figures from the cube's centre ``obj`` (3,), the place ``place_b``, whether the
    gripper still ``held`` it and the ``cost``: ``place_error_m`` (horizontal), ``height_m``,
    ``grasped``, ``success`` (within ``success_radius_m`` of B, resting on the table, let go),
    ``cost``."""
    error = jnp.linalg.norm(obj[:2] - place_b[:2])
    resting = obj[2] < CUBE_HALF_M + 0.005
    return {
        "place_error_m": error,
        "height_m": obj[2],
        "grasped": held,
        "success": (error < config.success_radius_m) & resting & ~held,
        "cost": cost,
    }


def episode_metrics(task: ArmTask, state: ArmState) -> dict[str, jax.Array]:
    """Final-state figures of an episode (:func:`place_metrics`)."""
    return place_metrics(
        task.config, state.obs[11:14], state.place_b, state.obs[20] > 0.5, state.cost
    )
