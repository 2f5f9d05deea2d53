"""Pick-and-place with the 7-joint arm (issue 19, paper Sec. VIII): the joint-space environment, on
MJX or MuJoCo's C engine, as pure functions over an explicit state.

The model is ``robots/cyton_arm/arm.xml`` (a Cyton Epsilon 300-like arm, a two-finger gripper with
pad spheres, a 3 cm cube on the table plane; its header has the contact and solver settings). A
scene (:class:`~wormjax.tasks.arm.scenes.ArmScene`) places the cube at A with its yaw, names the
place B, and sets the cube's mass, the contacts' friction and the sensors' biases.

Actions (8,): velocity commands of the 7 joints (rad/s) and of the gripper (m/s of each finger's
travel), clipped to ``max_joint_speed_radps`` / ``max_gripper_speed_mps`` and integrated into the
position actuators' targets (kept within their ranges), as a servo arm is driven. There is no
inverse kinematics here: the controller commands the joints.

Observations (:data:`OBS_NAMES`, by name through :func:`obs_index`): the 7 joint angles (rad) and
the finger travel (m) from the joint sensors; the cube's centre (m) and yaw (rad, folded into
[-45, 45) degrees: a cube looks the same turned by 90 degrees) as a camera over the table gives
them, and the place B (x, y, m) as a table marker gives it, each with the scene's bias and Gaussian
noise a tick, and the same two readings in polar form about the shoulder's vertical axis (range m,
bearing rad: ``object_range``, ``object_bearing``, ``b_range``, ``b_bearing``, computed from the
noisy readings, so they carry the same errors); ``grasped`` (1 when both fingers touch the cube: a pad of each, the contact sensors); the time since
reset (s). The true grip point and cube are kept in the state for the cost and the verdict only.

The same task code runs on both simulators (:mod:`wormjax.envs.mujoco_engine`): :func:`start_state`,
:func:`control` and :func:`advance` see the physics as a :class:`~wormjax.envs.mujoco_engine.Physics`
(qpos, qvel, sensordata, time); MJX steps it in :func:`step`, the C engine in
:func:`host_simulator`'s rollout.

Reference and cost (:mod:`wormjax.tasks.arm.kinematics`): the scripted manoeuvre is a timeline of
grip-point waypoints (above A, at A, close, lift, above B, at B, open, lift); the cost adds, every
``reference_stride`` ticks, the squared distance (m^2) of the true grip point to the reference path
and of the cube to where the reference carries it. Success (:func:`episode_metrics`): at the end
the cube rests within ``success_radius_m`` of B on the table and the gripper has let go.
:func:`wormjax.tasks.arm.scripted.scripted_policy` drives the timeline through offline inverse
kinematics from the observations: the reference, and the check that the physics can do the task.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import mjx

from wormjax.envs.mjcf import robots_dir
from wormjax.envs.mujoco_engine import HostSimulator, Physics, physics_of
from wormjax.envs.observations import name_index
from wormjax.tasks.arm.kinematics import (
    OPEN_M,
    ArmConfig,
    action_limits,
    grip_ik,
    place_metrics,
    trajectory_cost_term,
)
from wormjax.tasks.arm.scenes import TRAIN_RANGES, ArmScene, ArmSceneRanges

__all__ = [
    "JOINTS",
    "OBS_NAMES",
    "OBS_SIZE",
    "ACTION_SIZE",
    "ArmEnv",
    "EnvState",
    "obs_index",
    "arm_model_path",
    "load_model",
    "make_env",
    "scene_model",
    "scene_models",
    "start_qpos",
    "start_state",
    "control",
    "advance",
    "reset",
    "step",
    "host_simulator",
    "episode_metrics",
    "episode_ticks",
    "fold_yaw",
    "sensed",
    "home_target",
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
    "object_x",
    "object_y",
    "object_z",
    "object_yaw",
    "b_x",
    "b_y",
    "object_range",
    "object_bearing",
    "b_range",
    "b_bearing",
    "grasped",
    "time",
)
OBS_SIZE = len(OBS_NAMES)
ACTION_SIZE = 8
"""7 joint velocities (rad/s) and the gripper's (m/s)."""
_FRICTION_GEOMS = (
    "table",
    "object",
    *(f"finger_{s}_pad_{h}" for s in ("left", "right") for h in ("low", "high")),
    *(f"object_corner_{i}" for i in range(8)),
)
"""Geoms whose sliding friction a scene scales (every geom that collides)."""


def obs_index(wanted):
    """Where the observations ``wanted`` are (:func:`wormjax.envs.observations.name_index`)."""
    return name_index(OBS_NAMES, wanted)


def arm_model_path():
    return robots_dir() / "cyton_arm" / "arm.xml"


def load_model() -> mujoco.MjModel:
    """The arm, the table and the cube (plain MuJoCo)."""
    return mujoco.MjModel.from_xml_path(str(arm_model_path()))


@jax.tree_util.register_dataclass
@dataclass(frozen=True, eq=False)
class ArmEnv:
    """The MJX model and the static facts the task functions need.

    Attributes:
        model: The MJX model.
        ctrl_low, ctrl_high: Actuator target ranges, shape (8,).
        config: Settings (control period, speed limits, reference timing, success radius).
        ranges: The scene ranges (for the sensor noise levels).
        sensors: Sensor name -> (address, size) in ``sensordata``.
        object_qpos: First qpos entry of the cube's free joint.
        object_dof: First dof of the cube's free joint (six dofs).
        object_body: The cube's body.
        friction_geoms: Geoms whose friction a scene scales.
        substeps: Physics steps a control tick.
    """

    model: mjx.Model
    ctrl_low: jax.Array
    ctrl_high: jax.Array
    config: ArmConfig = dataclasses.field(metadata=dict(static=True))
    ranges: ArmSceneRanges = dataclasses.field(metadata=dict(static=True))
    sensors: tuple[tuple[str, int, int], ...] = dataclasses.field(metadata=dict(static=True))
    object_qpos: int = dataclasses.field(metadata=dict(static=True))
    object_dof: int = dataclasses.field(metadata=dict(static=True))
    object_body: int = dataclasses.field(metadata=dict(static=True))
    friction_geoms: tuple[int, ...] = dataclasses.field(metadata=dict(static=True))
    substeps: int = dataclasses.field(metadata=dict(static=True))

    def sensor(self, sensordata: jax.Array, name: str) -> jax.Array:
        """The reading of sensor ``name`` (shape (size,))."""
        for n, adr, size in self.sensors:
            if n == name:
                return sensordata[adr : adr + size]
        raise KeyError(f"the arm's model has no sensor {name!r}")


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class EnvState:
    """One episode's state (a pytree; vmap for batches).

    Attributes:
        data: The MJX state (None under the C engine, which holds the physics itself).
        scene: The scene.
        t: Control ticks so far.
        target: Actuator targets (7 joints rad, gripper m), shape (8,).
        obs: Observations (:data:`OBS_NAMES`).
        grip: The true grip point (3,), m (cost and verdict only).
        obj: The cube's true centre (3,), m (cost and verdict only).
        held: Whether both fingers touch the cube.
        cost: Trajectory cost so far, m^2.
    """

    data: mjx.Data | None
    scene: ArmScene
    t: jax.Array
    target: jax.Array
    obs: jax.Array
    grip: jax.Array
    obj: jax.Array
    held: jax.Array
    cost: jax.Array


def make_env(
    config: ArmConfig | None = None,
    ranges: ArmSceneRanges = TRAIN_RANGES,
    model: mujoco.MjModel | None = None,
) -> ArmEnv:
    """The environment of ``robots/cyton_arm/arm.xml`` (or ``model``), put on the device.

    Raises:
        ValueError: ``config.ctrl_dt_s`` is not a whole number of the model's timesteps.
    """
    config = ArmConfig() if config is None else config
    m = load_model() if model is None else model
    substeps = int(round(config.ctrl_dt_s / m.opt.timestep))
    if substeps < 1 or abs(substeps * m.opt.timestep - config.ctrl_dt_s) > 1e-9:
        raise ValueError(
            f"ctrl_dt_s {config.ctrl_dt_s} is not a multiple of the {m.opt.timestep} s timestep"
        )
    sensors = tuple(
        (m.sensor(i).name, int(m.sensor_adr[i]), int(m.sensor_dim[i])) for i in range(m.nsensor)
    )
    return ArmEnv(
        model=mjx.put_model(m),
        ctrl_low=jnp.asarray(m.actuator_ctrlrange[:, 0], jnp.float32),
        ctrl_high=jnp.asarray(m.actuator_ctrlrange[:, 1], jnp.float32),
        config=config,
        ranges=ranges,
        sensors=sensors,
        object_qpos=int(m.jnt_qposadr[m.joint("object").id]),
        object_dof=int(m.jnt_dofadr[m.joint("object").id]),
        object_body=int(m.body("object").id),
        friction_geoms=tuple(int(m.geom(n).id) for n in _FRICTION_GEOMS),
        substeps=substeps,
    )


def episode_ticks(env: ArmEnv) -> int:
    """Control ticks of an episode."""
    return int(round(env.config.episode_s / env.config.ctrl_dt_s))


# ---- the scene's physics ----------------------------------------------------------------------
def scene_model(env: ArmEnv, scene: ArmScene) -> mjx.Model:
    """The MJX model of ``scene``: the cube's mass and inertia times ``scene.mass``, with the
    constants derived from them as ``mj_setConst`` recomputes them (the cube is a tree of its
    own, so its subtree mass and ``dof_M0`` scale with the mass, its ``body_invweight0`` and
    ``dof_invweight0`` inversely; the world's subtree mass gains the difference), and the sliding
    friction of every colliding geom times ``scene.friction``. :func:`scene_models` gives the C
    engine the same model (tested)."""
    m = env.model
    g = jnp.asarray(env.friction_geoms)
    b = env.object_body
    dofs = slice(env.object_dof, env.object_dof + 6)
    k = scene.mass
    return m.replace(
        geom_friction=m.geom_friction.at[g, 0].multiply(scene.friction),
        body_mass=m.body_mass.at[b].multiply(k),
        body_inertia=m.body_inertia.at[b].multiply(k),
        body_subtreemass=m.body_subtreemass.at[b].multiply(k).at[0].add((k - 1) * m.body_mass[b]),
        body_invweight0=m.body_invweight0.at[b].divide(k),
        dof_invweight0=m.dof_invweight0.at[dofs].divide(k),
        dof_M0=m.dof_M0.at[dofs].multiply(k),
    )


def scene_models(env: ArmEnv, scenes: ArmScene, base: mujoco.MjModel | None = None) -> list:
    """One plain ``mujoco.MjModel`` a scene of the batched ``scenes`` (as :func:`scene_model`),
    for the C engine: the mass, inertia and friction scaled, then ``mj_setConst`` (a stale
    ``body_subtreemass`` makes ``implicitfast``'s free-body terms blow the cube up once it
    tumbles; benchmarks/arm_contact_stability.py)."""
    base = load_model() if base is None else base
    out = []
    for f, k in zip(np.asarray(scenes.friction), np.asarray(scenes.mass), strict=True):
        m = base.__copy__()
        m.geom_friction[list(env.friction_geoms), 0] *= float(f)
        m.body_mass[env.object_body] *= float(k)
        m.body_inertia[env.object_body] *= float(k)
        mujoco.mj_setConst(m, mujoco.MjData(m))
        out.append(m)
    return out


def home_target(config: ArmConfig) -> jax.Array:
    """The actuator targets at rest: the grip point at ``home_m`` pointing down, the gripper
    open, shape (8,)."""
    return jnp.concatenate([grip_ik(jnp.asarray(config.home_m, jnp.float32)), jnp.array([OPEN_M])])


def start_qpos(env: ArmEnv, scene: ArmScene) -> jax.Array:
    """The start qpos of ``scene``: the arm at rest (:func:`home_target`, both fingers open), the
    cube at A turned by its yaw."""
    q = jnp.zeros((env.model.nq,), jnp.float32)
    home = home_target(env.config)
    q = q.at[:8].set(home).at[8].set(OPEN_M)
    a = env.object_qpos
    half = scene.yaw / 2
    quat = jnp.stack([jnp.cos(half), 0.0 * half, 0.0 * half, jnp.sin(half)])
    return q.at[a : a + 3].set(scene.place_a).at[a + 3 : a + 7].set(quat)


# ---- sensing ----------------------------------------------------------------------------------
def fold_yaw(yaw: jax.Array) -> jax.Array:
    """A yaw folded into [-pi/4, pi/4) (a cube turned by 90 degrees looks the same), rad."""
    quarter = jnp.pi / 2
    return jnp.mod(yaw + quarter / 2, quarter) - quarter / 2


def _quat_yaw(q: jax.Array) -> jax.Array:
    w, x, y, z = q[0], q[1], q[2], q[3]
    return jnp.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def _range(p: jax.Array) -> jax.Array:
    return jnp.hypot(p[0], p[1])


def _bearing(p: jax.Array) -> jax.Array:
    return jnp.arctan2(p[1], p[0])


def sensed(
    config: ArmConfig,
    ranges: ArmSceneRanges,
    scene: ArmScene,
    q: jax.Array,
    opening: jax.Array,
    obj: jax.Array,
    yaw: jax.Array,
    held: jax.Array,
    t: jax.Array,
) -> jax.Array:
    """The observation vector (:data:`OBS_NAMES`) of the true joint angles ``q`` (7,) rad, finger
    travel ``opening`` (1,) m, cube centre ``obj`` (3,) m and yaw (rad), grasp flag and tick ``t``:
    the camera's and the marker's readings with the scene's bias and the tick's noise (drawn from
    ``scene.noise_key`` and ``t``). Shared by the simulators and the kinematic surrogate."""
    k_a, k_b, k_y = jax.random.split(jax.random.fold_in(scene.noise_key, t), 3)
    seen_a = obj + scene.bias_a + ranges.position_noise_m * jax.random.normal(k_a, (3,))
    noise_b = ranges.position_noise_m * jax.random.normal(k_b, (2,))
    seen_b = scene.place_b[:2] + scene.bias_b + noise_b
    noise_y = ranges.yaw_noise_rad * jax.random.normal(k_y)
    seen_yaw = fold_yaw(fold_yaw(yaw) + scene.bias_yaw + noise_y)
    time_s = (t * config.ctrl_dt_s).astype(jnp.float32)
    flag = held.astype(jnp.float32)[None]
    polar = jnp.stack(
        [f(p) for p in (seen_a, seen_b) for f in (_range, _bearing)]
    )  # about the shoulder's vertical axis, which stands at the origin
    parts = [q, opening, seen_a, seen_yaw[None], seen_b, polar, flag, time_s[None]]
    return jnp.concatenate([jnp.asarray(p, jnp.float32) for p in parts])


def _sense(env: ArmEnv, scene: ArmScene, physics: Physics, t: jax.Array):
    """(observations, true grip point, true cube centre, held) of ``physics`` at tick ``t``."""
    s = physics.sensordata
    q = jnp.concatenate([env.sensor(s, f"q_{j}") for j in JOINTS])
    grip = env.sensor(s, "grip_pos")
    obj = env.sensor(s, "object_pos")
    yaw = _quat_yaw(env.sensor(s, "object_quat"))
    touch = {
        side: (env.sensor(s, f"touch_{side}_low")[0] > 0)
        | (env.sensor(s, f"touch_{side}_high")[0] > 0)
        for side in ("left", "right")
    }
    held = touch["left"] & touch["right"]
    opening = env.sensor(s, "q_gripper")
    obs = sensed(env.config, env.ranges, scene, q, opening, obj, yaw, held, t)
    return obs, grip.astype(jnp.float32), obj.astype(jnp.float32), held


def start_state(
    env: ArmEnv, scene: ArmScene, physics: Physics, data: mjx.Data | None = None
) -> EnvState:
    """The task state at the start of ``scene`` whose physics is ``physics``."""
    t = jnp.zeros((), jnp.int32)
    obs, grip, obj, held = _sense(env, scene, physics, t)
    return EnvState(
        data=data,
        scene=scene,
        t=t,
        target=home_target(env.config),
        obs=obs,
        grip=grip,
        obj=obj,
        held=held,
        cost=jnp.zeros((), jnp.float32),
    )


def control(env: ArmEnv, state: EnvState, action: jax.Array) -> tuple[EnvState, jax.Array]:
    """Integrate ``action`` (:data:`ACTION_SIZE` velocities, clipped to the limits) into the
    actuator targets (kept within the actuators' ranges): the new state and the ``ctrl`` (8,)."""
    cfg = env.config
    limit = action_limits(cfg)
    target = state.target + cfg.ctrl_dt_s * jnp.clip(action.astype(jnp.float32), -limit, limit)
    target = jnp.clip(target, env.ctrl_low, env.ctrl_high)
    return dataclasses.replace(state, target=target), target


def advance(
    env: ArmEnv, state: EnvState, physics: Physics, data: mjx.Data | None = None
) -> EnvState:
    """The task's bookkeeping of one tick whose physics ended at ``physics``: observations, the
    truth and the trajectory cost."""
    t = state.t + 1
    obs, grip, obj, held = _sense(env, state.scene, physics, t)
    sc = state.scene
    term = trajectory_cost_term(env.config, sc.place_a, sc.place_b, t, grip, obj)
    return dataclasses.replace(
        state,
        data=data,
        t=t,
        obs=obs,
        grip=grip,
        obj=obj,
        held=held,
        cost=(state.cost + term).astype(jnp.float32),
    )


# ---- MJX ---------------------------------------------------------------------------------------
def reset(env: ArmEnv, scene: ArmScene) -> EnvState:
    """A new episode of ``scene`` in MJX."""
    model = scene_model(env, scene)
    data = mjx.make_data(model)
    qpos = start_qpos(env, scene).astype(data.qpos.dtype)
    data = data.replace(qpos=qpos, ctrl=home_target(env.config).astype(data.ctrl.dtype))
    data = mjx.forward(model, data)
    return start_state(env, scene, physics_of(data), data)


def step(env: ArmEnv, state: EnvState, action: jax.Array) -> EnvState:
    """One control tick in MJX: :func:`control`, ``substeps`` physics steps, :func:`advance`."""
    state, ctrl = control(env, state, action)
    model = scene_model(env, state.scene)
    data = state.data.replace(ctrl=ctrl.astype(state.data.ctrl.dtype))
    data = jax.lax.fori_loop(0, env.substeps, lambda _, d: mjx.step(model, d), data)
    return advance(env, state, physics_of(data), data)


# ---- MuJoCo's C engine -------------------------------------------------------------------------
def host_simulator(env: ArmEnv, model: mujoco.MjModel | None = None) -> HostSimulator:
    """The task on MuJoCo's C engine (:mod:`wormjax.envs.mujoco_engine`): ``model`` (default
    ``robots/cyton_arm/arm.xml``; pass the plain model ``env`` was made from when it is not the
    shipped one), the same substeps a tick and the shared :func:`start_state`, :func:`control` and
    :func:`advance`. Its ``init`` takes each scene's :class:`ArmScene` as ``host_rollout``'s
    ``init_args``; run it with :func:`scene_models` as ``models``."""
    return HostSimulator(
        model=load_model() if model is None else model,
        nstep=env.substeps,
        init=lambda physics, scene: start_state(env, scene, physics),
        control=functools.partial(control, env),
        update=lambda state, physics: advance(env, state, physics),
        metrics=functools.partial(episode_metrics, env),
    )


# ---- judging and the reference ----------------------------------------------------------------
def episode_metrics(env: ArmEnv, state: EnvState) -> dict[str, jax.Array]:
    """Final-state figures (:func:`~wormjax.tasks.arm.kinematics.place_metrics`): the true cube
    against B, whether the fingers still hold it, the cost."""
    return place_metrics(env.config, state.obj, state.scene.place_b, state.held, state.cost)
