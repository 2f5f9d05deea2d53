"""The parking street as an environment: the skid-steer P3-AT (MJX or MuJoCo's C engine) among
the scene's parked cars, with its sensors, odometry, spot locator and actuator latency.

One control tick (:data:`CTRL_DT_S`) is one physics step of ``robots/p3at_skid`` (its timestep).
The physics is the bare robot on a floor: the cars, the curb and the avoidance obstacle are the
scene's boxes (:mod:`wormjax.tasks.rover.street`), not MuJoCo geoms; the chassis footprint's
separation from them (:func:`wormjax.tasks.rover.geometry.separation`) is tested every tick, and
the first tick it reaches 0 is a contact: the episode has failed, and its state is frozen (as a
failed episode is scored and judged no further, the contact's own physics does not matter). The
physics a scene sees is the model with the scene's wheel-ground friction and chassis mass
(:func:`scene_model`, :func:`scene_models`).

Everything but the physics step is shared by both simulators: :func:`start_state`,
:func:`control` (the latency queue and the skid-steer wheel map, no kinematic correction) and
:func:`advance` (true pose, contact, sensors, odometry, locator, observations) are functions of a
:class:`~wormjax.envs.mujoco_engine.Physics` pytree and the task state; :func:`step` adds the MJX
step and :func:`host_simulator` hands the same functions to
:func:`~wormjax.envs.mujoco_engine.host_rollout`.

The controller sees only :data:`OBS_NAMES` (read them by name, :func:`obs_index`): the three
noisy ranges, the filtered LIDAR range, the spot flag, the odometry pose in the estimated target's
frame (0 before the flag) and the encoder speed. The simulator's true pose is kept for the
metrics (:func:`episode_metrics`) only.

An avoidance scene (``obstacle_after_ticks`` >= 0) places a 0.3 x 0.3 m box
:data:`OBSTACLE_BEHIND_M` behind the rover's rear at the first tick, that many ticks or more after
it first reverses once the spot is flagged (:data:`REVERSING_MPS`), at which it backs up fast
(:data:`BACKING_MPS`) and straight (:data:`STRAIGHT_RADPS`), so that the box is in its path, and
the box is in free space (:func:`in_free_space`); if ``obstacle_removed_after_ticks`` >= 0, it
takes it away that many ticks after it appeared.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import mjx

from wormjax.envs.mujoco_engine import HostSimulator, Physics, physics_of
from wormjax.envs.observations import name_index
from wormjax.tasks.rover import robot
from wormjax.tasks.rover.geometry import corners, separation
from wormjax.tasks.rover.locator import Locator, locator_start, locator_step, to_target_frame
from wormjax.tasks.rover.sensors import Odometry, odometry_start, odometry_step, read_ranges
from wormjax.tasks.rover.street import (
    ROBOT_HALF_LENGTH_M,
    Scene,
    SceneRanges,
    footprint,
    obstacles,
)

__all__ = [
    "CTRL_DT_S",
    "MAX_LATENCY_TICKS",
    "OBSTACLE_BEHIND_M",
    "REVERSING_MPS",
    "BACKING_MPS",
    "STRAIGHT_RADPS",
    "OBSTACLE_FREE_M",
    "in_free_space",
    "OBS_NAMES",
    "OBS_SIZE",
    "obs_index",
    "RoverEnv",
    "EnvState",
    "make_env",
    "scene_model",
    "scene_models",
    "true_pose",
    "start_state",
    "control",
    "advance",
    "reset",
    "step",
    "host_simulator",
    "start_qpos",
    "success",
    "episode_metrics",
]

CTRL_DT_S = 0.01
"""Control tick, s (one physics step of the robot's MJCF)."""
MAX_LATENCY_TICKS = 16
"""Length of the actuator-latency queue (latencies up to 0.15 s = 15 ticks)."""
OBSTACLE_BEHIND_M = 0.45
"""How far behind the rover's rear an avoidance obstacle appears, m."""
REVERSING_MPS = 0.02
"""Encoder speed below minus which the rover counts as reversing, m/s: an avoidance obstacle's
appearance is counted from the first such tick after the flag (``EnvState.reverse_tick``)."""
BACKING_MPS = 0.2
"""Encoder speed below minus which a rover backs up fast enough for an avoidance obstacle to
appear behind it, m/s (``back_in`` reverses at 0.25 m/s; ``pull_up`` backs up at 0.1 and ``arc_in``
pivots at 0.15)."""
STRAIGHT_RADPS = 0.25
"""True yaw rate below which a rover backing up counts as reversing straight, rad/s: an avoidance
obstacle appears only then (``EnvState.appear_tick``), straight behind it being the path it
reverses on; ``arc_in`` pivots at 0.8 rad/s. Counted from the first reversing tick alone (until
2026-12-18), it appeared in ``arc_in`` in 186 of 200 avoidance scenes of development seeds
901-904 (the rest in ``pull_up``), straight behind a rover whose rear then swung away from it or
into it: with the rear sonars where the P3-AT has them, 36-48 % of those scenes collided
(``experiments/results/rover_design/analysis/avoidance_path_ring_first_reverse.txt``; with the
sonars at the corners, where they were, the rover passed 3.2 cm from an obstacle beside its path,
``avoidance_path_before.txt``). With the fast, straight rule it appears in ``back_in`` in 199 of
those 200 scenes, and in none of them closer than 5.9 cm (``avoidance_path.txt``)."""
OBSTACLE_FREE_M = 0.05
"""How far an avoidance obstacle must be from every car and the curb where it appears, m: it
appears in free space, not inside the curb or a car. On development seeds 901-904 it keeps the
obstacle out of one scene of 200 (seed 903, where the box would have come within 5 cm of the
curb) and changes nothing else (``avoidance_path.txt`` against ``avoidance_path_no_free.txt``)."""
_OBSTACLE_HALF_M = 0.15
_FAR = 1.0e3

OBS_NAMES = (
    "lidar_m",
    "sonar_left_m",
    "sonar_right_m",
    "lidar_filtered_m",
    "spot_found",
    "x_m",
    "y_m",
    "theta_rad",
    "speed_mps",
)
"""The controller's observations: raw side-LIDAR and rear-sonar ranges (m), the filtered LIDAR
range (m), the spot flag (0/1), the odometry pose in the estimated target's frame (x along the
row, y to the left, m; heading rad; 0 before the flag) and the encoder speed (m/s)."""
OBS_SIZE = len(OBS_NAMES)


def obs_index(wanted):
    """Where the observations ``wanted`` are (:func:`wormjax.envs.observations.name_index`)."""
    return name_index(OBS_NAMES, wanted)


@jax.tree_util.register_dataclass
@dataclass(frozen=True, eq=False)
class RoverEnv:
    """The MJX model and the static facts the task functions need.

    Attributes:
        model: The MJX model of ``robots/p3at_skid/scene.xml``.
        ranges: The scene ranges (for the sensor noise levels).
        wheel_qpos: qpos addresses of the wheels in ``robot.ACTUATOR_ORDER``.
        yaw_dof: The free joint's angular-velocity-about-z dof.
        friction_geoms: Geoms whose friction the scene scales (wheels and floor).
        chassis_body: The chassis body.
        obstacle_after_ticks: Ticks after the rover first reverses once the spot is flagged
            that an avoidance obstacle appears (-1: none).
        obstacle_removed_after_ticks: Ticks after it appears that it is removed (-1: never).
    """

    model: mjx.Model
    ranges: SceneRanges = dataclasses.field(metadata=dict(static=True))
    wheel_qpos: tuple[int, ...] = dataclasses.field(metadata=dict(static=True))
    yaw_dof: int = dataclasses.field(metadata=dict(static=True))
    friction_geoms: tuple[int, ...] = dataclasses.field(metadata=dict(static=True))
    chassis_body: int = dataclasses.field(metadata=dict(static=True))
    obstacle_after_ticks: int = dataclasses.field(default=-1, metadata=dict(static=True))
    obstacle_removed_after_ticks: int = dataclasses.field(default=-1, metadata=dict(static=True))


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class EnvState:
    """One episode's state (a pytree; vmap for batches).

    Attributes:
        data: The MJX state (None under the C engine, which holds the physics itself).
        scene: The scene.
        t: Control ticks so far.
        pose: The true planar pose (x, y, heading) in the street frame (metrics only).
        odo: The odometry.
        loc: The spot locator.
        queue: The actuator-latency queue of (v, w) commands, (MAX_LATENCY_TICKS, 2).
        obs: The observations (:data:`OBS_NAMES`).
        clearance_m: The smallest footprint-obstacle separation so far (the cars, the curb and the
            avoidance obstacle), m.
        obstacle_clearance_m: The smallest separation from the avoidance obstacle alone while it
            is there, m (:data:`_FAR` scale when it never was).
        contact: Whether the footprint has touched an obstacle (sticky; the episode failed).
        flag_tick: The tick the spot was flagged (-1 before).
        reverse_tick: The first tick from the flag on at which the rover reversed (encoder speed
            below ``-REVERSING_MPS``; -1 before).
        appear_tick: The tick the avoidance obstacle appeared (-1 before, and in parking scenes).
        obstacle: The avoidance obstacle's box (far away when absent), (5,).
        stopped: Whether the rover has stopped for an obstacle (avoidance scenes; sticky).
    """

    data: mjx.Data | None
    scene: Scene
    t: jax.Array
    pose: jax.Array
    odo: Odometry
    loc: Locator
    queue: jax.Array
    obs: jax.Array
    clearance_m: jax.Array
    obstacle_clearance_m: jax.Array
    contact: jax.Array
    flag_tick: jax.Array
    reverse_tick: jax.Array
    appear_tick: jax.Array
    obstacle: jax.Array
    stopped: jax.Array


def make_env(
    ranges: SceneRanges,
    obstacle_after_ticks: int = -1,
    obstacle_removed_after_ticks: int = -1,
    model: mujoco.MjModel | None = None,
) -> RoverEnv:
    """The environment of ``robots/p3at_skid/scene.xml`` (or ``model``), put on the device."""
    m = model if model is not None else robot.load_model()
    if abs(m.opt.timestep - CTRL_DT_S) > 1e-12:
        raise ValueError(f"the rover's MJCF timestep must be {CTRL_DT_S} s, got {m.opt.timestep}")
    wheels = tuple(int(m.joint(n).qposadr[0]) for n in robot.ACTUATOR_ORDER)
    geoms = tuple(int(m.geom(n).id) for n in (*robot.ACTUATOR_ORDER, "floor"))
    return RoverEnv(
        model=mjx.put_model(m),
        ranges=ranges,
        wheel_qpos=wheels,
        yaw_dof=int(m.joint("root").dofadr[0]) + 5,
        friction_geoms=geoms,
        chassis_body=int(m.body("chassis").id),
        obstacle_after_ticks=int(obstacle_after_ticks),
        obstacle_removed_after_ticks=int(obstacle_removed_after_ticks),
    )


def scene_model(env: RoverEnv, scene: Scene) -> mjx.Model:
    """The MJX model of ``scene``: wheel and floor friction times ``scene.friction``, the chassis
    mass and inertia times ``scene.mass`` (MuJoCo's derived constants such as ``dof_invweight0``
    keep their nominal values, in both simulators alike)."""
    m = env.model
    g = jnp.asarray(env.friction_geoms)
    b = env.chassis_body
    return m.replace(
        geom_friction=m.geom_friction.at[g, 0].multiply(scene.friction),
        body_mass=m.body_mass.at[b].multiply(scene.mass),
        body_inertia=m.body_inertia.at[b].multiply(scene.mass),
    )


def scene_models(env: RoverEnv, scenes: Scene, base: mujoco.MjModel | None = None) -> list:
    """One ``mujoco.MjModel`` a scene for the C engine, as :func:`scene_model` changes it."""
    base = base if base is not None else robot.load_model()
    friction = np.asarray(scenes.friction, np.float64)
    mass = np.asarray(scenes.mass, np.float64)
    out = []
    for f, k in zip(friction, mass, strict=True):
        m = base.__copy__()
        m.geom_friction[list(env.friction_geoms), 0] *= f
        m.body_mass[env.chassis_body] *= k
        m.body_inertia[env.chassis_body] *= k
        out.append(m)
    return out


def true_pose(physics: Physics) -> jax.Array:
    """The chassis' planar pose (x, y, heading) from the physics, float32."""
    return robot.pose(physics.qpos.astype(jnp.float32), jnp)


def _wheels(env: RoverEnv, physics: Physics) -> jax.Array:
    q = physics.qpos[jnp.asarray(env.wheel_qpos)].astype(jnp.float32)
    return jnp.stack([q[:2].mean(), q[2:].mean()])


def _obstacle_box(pose):
    back = pose[2] + jnp.pi
    d = ROBOT_HALF_LENGTH_M + OBSTACLE_BEHIND_M + _OBSTACLE_HALF_M
    return jnp.stack(
        [
            pose[0] + d * jnp.cos(back),
            pose[1] + d * jnp.sin(back),
            jnp.float32(0.0),
            jnp.float32(_OBSTACLE_HALF_M),
            jnp.float32(_OBSTACLE_HALF_M),
        ]
    )


def in_free_space(scene: Scene, box: jax.Array) -> jax.Array:
    """Whether ``box`` (5,) is more than :data:`OBSTACLE_FREE_M` from every car and the curb of
    ``scene``: where an avoidance obstacle may appear."""
    return jax.vmap(lambda b: separation(box, b))(obstacles(scene)).min() > OBSTACLE_FREE_M


def _observations(loc: Locator, odo: Odometry, ranges_m: jax.Array) -> jax.Array:
    rel = jnp.where(loc.found, to_target_frame(odo.pose, loc.target), 0.0)
    return jnp.concatenate(
        [
            ranges_m,
            loc.filtered[None],
            loc.found.astype(jnp.float32)[None],
            rel,
            odo.speed_mps[None],
        ]
    ).astype(jnp.float32)


def _clearance(scene: Scene, obstacle: jax.Array, pose: jax.Array) -> tuple[jax.Array, jax.Array]:
    """The footprint's separation at ``pose`` from the nearest box (the cars, the curb, the
    avoidance obstacle) and from the avoidance obstacle alone (the last box), m."""
    box = footprint(pose)
    seps = jax.vmap(lambda b: separation(box, b))(obstacles(scene, obstacle))
    return seps.min(), seps[-1]


def start_state(
    env: RoverEnv, scene: Scene, physics: Physics, data: mjx.Data | None = None
) -> EnvState:
    """The task state at the start of ``scene`` whose physics is ``physics``."""
    pose = true_pose(physics)
    obstacle = jnp.asarray([_FAR, _FAR, 0.0, _OBSTACLE_HALF_M, _OBSTACLE_HALF_M], jnp.float32)
    key = jax.random.fold_in(scene.noise_key, 0)
    ranges_m = read_ranges(pose, obstacles(scene, obstacle), key, env.ranges)
    odo = odometry_start(_wheels(env, physics))
    loc = locator_start(ranges_m[0], odo.pose)
    clearance, to_obstacle = _clearance(scene, obstacle, pose)
    return EnvState(
        data=data,
        scene=scene,
        t=jnp.zeros((), jnp.int32),
        pose=pose,
        odo=odo,
        loc=loc,
        queue=jnp.zeros((MAX_LATENCY_TICKS, 2), jnp.float32),
        obs=_observations(loc, odo, ranges_m),
        clearance_m=clearance,
        obstacle_clearance_m=to_obstacle,
        contact=clearance <= 0.0,
        flag_tick=jnp.full((), -1, jnp.int32),
        reverse_tick=jnp.full((), -1, jnp.int32),
        appear_tick=jnp.full((), -1, jnp.int32),
        obstacle=obstacle,
        stopped=jnp.zeros((), bool),
    )


def control(state: EnvState, action: jax.Array) -> tuple[EnvState, jax.Array]:
    """Take ``action`` = (v m/s, w rad/s) into the latency queue and return the wheel speeds the
    actuators get this tick (rad/s, ``robot.ACTUATOR_ORDER``): the command of
    ``scene.latency_ticks`` ticks ago (0 before the first), through :func:`robot.wheel_speeds`
    (the real track, no correction), clipped to the servos' range."""
    slot = state.t % MAX_LATENCY_TICKS
    queue = state.queue.at[slot].set(action.astype(jnp.float32))
    lag = state.scene.latency_ticks
    applied = jnp.where(state.t >= lag, queue[(state.t - lag) % MAX_LATENCY_TICKS], 0.0)
    wheels = robot.wheel_speeds(applied[0], applied[1])
    limit = robot.MAX_SPEED_MPS / robot.WHEEL_RADIUS_M
    return dataclasses.replace(state, queue=queue), jnp.clip(wheels, -limit, limit)


def advance(
    env: RoverEnv, state: EnvState, physics: Physics, data: mjx.Data | None = None
) -> EnvState:
    """The task's bookkeeping of one tick whose physics ended at ``physics`` (frozen already if
    ``state.contact``): true pose, obstacle, contact, sensors, odometry, locator, observations."""
    t = state.t + 1
    scene = state.scene
    pose = true_pose(physics)  # (a failed episode's whole state is frozen below)
    yaw_rate = physics.qvel[env.yaw_dof].astype(jnp.float32)
    obstacle, appear_tick = state.obstacle, state.appear_tick
    if env.obstacle_after_ticks >= 0:
        since_reverse = jnp.where(state.reverse_tick >= 0, t - state.reverse_tick, -1)
        backing = state.odo.speed_mps < -BACKING_MPS
        straight_back = backing & (jnp.abs(yaw_rate) < STRAIGHT_RADPS)
        box = _obstacle_box(pose)
        appear = (appear_tick < 0) & (since_reverse >= env.obstacle_after_ticks) & straight_back
        appear = appear & in_free_space(scene, box)
        appear_tick = jnp.where(appear, t, appear_tick)
        obstacle = jnp.where(appear, box, obstacle)
        if env.obstacle_removed_after_ticks >= 0:
            gone = (appear_tick >= 0) & (t - appear_tick == env.obstacle_removed_after_ticks)
            obstacle = jnp.where(gone, obstacle.at[:2].set(_FAR), obstacle)
    nearest, to_obstacle = _clearance(scene, obstacle, pose)
    clearance = jnp.minimum(state.clearance_m, nearest)
    to_obstacle = jnp.minimum(state.obstacle_clearance_m, to_obstacle)
    contact = state.contact | (clearance <= 0.0)
    keys = jax.random.split(jax.random.fold_in(scene.noise_key, t))
    ranges_m = read_ranges(pose, obstacles(scene, obstacle), keys[0], env.ranges)
    odo = odometry_step(
        state.odo,
        _wheels(env, physics),
        yaw_rate,
        scene.encoder_scale,
        scene.gyro_bias_radps,
        keys[1],
        CTRL_DT_S,
        env.ranges,
    )
    loc = locator_step(state.loc, ranges_m[0], odo.pose)
    flag_tick = jnp.where((state.flag_tick < 0) & loc.found, t, state.flag_tick)
    reversing = (flag_tick >= 0) & (odo.speed_mps < -REVERSING_MPS)
    reverse_tick = jnp.where((state.reverse_tick < 0) & reversing, t, state.reverse_tick)
    obstacle_near = obstacle[0] < _FAR / 2
    stopped = state.stopped | (obstacle_near & (jnp.abs(odo.speed_mps) < 0.01))
    new = EnvState(
        data=data,
        scene=scene,
        t=t,
        pose=pose,
        odo=odo,
        loc=loc,
        queue=state.queue,
        obs=_observations(loc, odo, ranges_m),
        clearance_m=clearance,
        obstacle_clearance_m=to_obstacle,
        contact=contact,
        flag_tick=flag_tick,
        reverse_tick=reverse_tick,
        appear_tick=appear_tick,
        obstacle=obstacle,
        stopped=stopped,
    )
    # a failed episode changes no more (its tick still counts)
    frozen = jax.tree.map(lambda old, n: jnp.where(state.contact, old, n), state, new)
    return dataclasses.replace(frozen, t=t, data=data)


# ---- MJX -------------------------------------------------------------------------------------
def start_qpos(env: RoverEnv, scene: Scene) -> jax.Array:
    """The rover's start qpos of ``scene``: the chassis at the start pose, resting on its
    wheels, the wheels at angle 0."""
    q = jnp.zeros((env.model.nq,), jnp.float32)
    q = q.at[0:3].set(
        jnp.stack([scene.start[0], scene.start[1], jnp.float32(robot.WHEEL_RADIUS_M)])
    )
    return q.at[3:7].set(robot.yaw_quat(scene.start[2], jnp))


def reset(env: RoverEnv, scene: Scene) -> EnvState:
    """A new episode of ``scene`` in MJX."""
    model = scene_model(env, scene)
    data = mjx.make_data(model)
    data = data.replace(qpos=start_qpos(env, scene).astype(data.qpos.dtype))
    data = mjx.forward(model, data)
    return start_state(env, scene, physics_of(data), data)


def step(env: RoverEnv, state: EnvState, action: jax.Array) -> EnvState:
    """One control tick in MJX: :func:`control`, one physics step, :func:`advance`; a failed
    episode's physics stays frozen."""
    state, ctrl = control(state, action)
    data = state.data.replace(ctrl=ctrl.astype(state.data.ctrl.dtype))
    data = mjx.step(scene_model(env, state.scene), data)
    data = jax.tree.map(lambda old, new: jnp.where(state.contact, old, new), state.data, data)
    return advance(env, state, physics_of(data), data)


# ---- MuJoCo's C engine -------------------------------------------------------------------------
def host_simulator(env: RoverEnv) -> HostSimulator:
    """The street on MuJoCo's C engine (:mod:`wormjax.envs.mujoco_engine`): the same MJCF, one
    physics step a tick and the shared :func:`start_state`, :func:`control`, :func:`advance` and
    contact freeze as the MJX :func:`step`. Its ``init`` takes each scene's :class:`Scene` as
    ``host_rollout``'s ``init_args``; run it with :func:`scene_models` as ``models``."""
    return HostSimulator(
        model=robot.load_model(),
        nstep=1,
        init=lambda physics, scene: start_state(env, scene, physics),
        control=control,
        update=lambda state, physics: advance(env, state, physics),
        hold=lambda state: state.contact,
        metrics=episode_metrics,
    )


# ---- judging ---------------------------------------------------------------------------------
def success(state: EnvState) -> dict[str, jax.Array]:
    """The parking verdict of a final state: position and heading errors to the spot's target
    (true pose), whether all four corners are in the spot (between the neighbouring cars, on the
    street side of the curb and inside the row's edge), contact, and ``parked`` (errors < 0.10 m
    and 10 deg, corners in, no contact)."""
    scene = state.scene
    rel = to_target_frame(state.pose, scene.target)
    c = corners(footprint(state.pose))
    x_lo, x_hi, y_lo, y_hi = scene.spot[0], scene.spot[1], scene.spot[2], scene.spot[3]
    inside = jnp.all((c[:, 0] > x_lo) & (c[:, 0] < x_hi) & (c[:, 1] > y_lo) & (c[:, 1] < y_hi))
    pos = jnp.linalg.norm(rel[:2])
    head = jnp.rad2deg(jnp.abs(rel[2]))
    parked = (pos < 0.10) & (head < 10.0) & inside & ~state.contact
    return {
        "position_error_m": pos,
        "heading_error_deg": head,
        "corners_in_spot": inside,
        "contact": state.contact,
        "parked": parked,
    }


def episode_metrics(state: EnvState) -> dict[str, jax.Array]:
    """:func:`success` plus ``flagged``, ``min_clearance_m`` (to the cars, the curb and the
    avoidance obstacle), ``min_obstacle_clearance_m`` (to the avoidance obstacle alone),
    ``stopped`` and the odometry's final error to the true pose (``odometry_error_m``, in the start
    frame)."""
    s = state.scene
    c, sn = jnp.cos(s.start[2]), jnp.sin(s.start[2])
    d = state.pose[:2] - s.start[:2]
    true_in_start = jnp.stack([c * d[0] + sn * d[1], -sn * d[0] + c * d[1]])
    return {
        **success(state),
        "flagged": state.flag_tick >= 0,
        "min_clearance_m": state.clearance_m,
        "min_obstacle_clearance_m": state.obstacle_clearance_m,
        "stopped": state.stopped,
        "odometry_error_m": jnp.linalg.norm(state.odo.pose[:2] - true_in_start),
    }
