"""The MJX parking street as a pure functional environment (paper Sec. VII, issue 5).

``reset(task, key) -> EnvState`` and ``step(task, state, action) -> EnvState`` over ``mjx.Data``; both
act on one scene and are vmap-able over scenes and particles. Each reset draws a scene: the free spot's
position along the street (all cars and the obstacle shifted together) and the gap between the cars on
either side of the spot. The scene lives in the state (``EnvState.body_pos``), so one compiled step
serves every scene.

The spot detector runs in the environment: the straight-right LIDAR ray (``lidar_0``) goes through the
rank-order FIR filter of :mod:`wormjax.tasks.parking.spot_filter`; the first tick whose filtered range reaches
``spot_depth_m`` is the **spot flag** (it latches). The parking manoeuvre is scored from that tick on:
the Eq. 2 cost adds, every ``reference_stride`` ticks, the squared error of the pose relative to the
pose at the flag against the reference manoeuvre (:mod:`wormjax.tasks.parking.reference`; after its
end, against its last pose: the rover must stay parked), plus ``collision_cost`` per tick in
collision. A rollout therefore carries only its running cost.

Observations (``EnvState.obs``, shape (17,), see :data:`OBS_NAMES`): pose relative to the start (x m,
y m, heading rad), the 7 LIDAR and 2 rear sonar ranges (m; ``sensor_cutoff_m`` where nothing is hit),
the filtered LIDAR range (m), the spot flag (0/1), and the pose relative to the pose at the flag (m,
m, rad; zeros before the flag).

Scenes (``ParkingConfig.scene``): ``"parking"`` (the street, an obstacle along the kerb behind the spot)
or ``"avoidance"`` (the same obstacle moved into the back of the spot, across the rover's reversing
path: the collision-avoidance test; the rover must stop before it). ``start_at_spot`` starts the rover where the flag fires, at rest and flagged
(the trajectory circuit's training stage; it skips the search drive).

The success target of a scene (:func:`target_pose`) is the pose the reference manoeuvre ends in:
``target_offset_m`` ahead of the rear car's front bumper, on the parked cars' centre line, heading 0.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
from mujoco import mjx

from wormjax.tasks.legacy_parking.cost import point_cost
from wormjax.tasks.parking.observations import LIDAR, OBS_NAMES, SONAR, obs_index
from wormjax.tasks.parking.p3at import heading_rad, load_street_model, wheel_speeds
from wormjax.tasks.parking.spot_filter import filter_update

__all__ = [
    "OBS_NAMES",
    "obs_index",
    "SCENES",
    "ParkingConfig",
    "ParkingTask",
    "EnvState",
    "make_task",
    "reset",
    "reset_scene",
    "step",
    "target_pose",
    "episode_metrics",
    "relative_pose",
    "parked",
    "POSITION_TOLERANCE_M",
    "HEADING_TOLERANCE_DEG",
]

_CARS = ("car_0", "car_1", "car_2", "car_3")
SCENES = ("parking", "avoidance")


@dataclass(frozen=True)
class ParkingConfig:
    """Static settings.

    Attributes:
        ctrl_dt_s: Control period (one network tick), s; a multiple of the model's 5 ms timestep.
        spot_shift_m: The spot (cars and obstacle together) is shifted along x by U(-s, s), m.
        gap_extra_m: The cars after the spot move further by U(0, g), widening the spot, m.
        sensor_cutoff_m: Range reported when a ray hits nothing, m.
        lidar_window: Length of the spot filter's window, ticks (200 ticks at 0.3 m/s: 0.6 m).
        spot_depth_m: Filtered side range that flags a spot, m (cars read 0.55 m, the spot 1.25 m,
            the avoidance scene's obstacle in the spot 0.9 m).
        search_timeout_ticks: If no spot is flagged by this tick, the flag is raised anyway (the
            rover is then scored from where it is, so a controller that never finds the spot pays).
        reference_stride: Ticks between scored reference points.
        collision_cost: Cost added per tick in collision.
        target_offset_m: Parked centre, ahead of the rear car's front bumper, m.
        scene: ``"parking"`` or ``"avoidance"`` (module docstring).
        start_at_spot: Start at rest where the flag fires, already flagged.
        flag_distance_m: With ``start_at_spot``: start this far past the rear car's front bumper, m
            (where a 0.3 m/s search with the default filter flags).
    """

    ctrl_dt_s: float = 0.01
    spot_shift_m: float = 0.3
    gap_extra_m: float = 0.2
    sensor_cutoff_m: float = 3.0
    lidar_window: int = 200
    spot_depth_m: float = 0.8
    search_timeout_ticks: int = 900
    reference_stride: int = 10
    collision_cost: float = 1.0
    target_offset_m: float = 0.4
    scene: str = "parking"
    start_at_spot: bool = False
    flag_distance_m: float = 0.597

    def __post_init__(self) -> None:
        if self.scene not in SCENES:
            raise ValueError(f"ParkingConfig.scene must be one of {SCENES}, got {self.scene!r}")
        if self.lidar_window < 1 or self.reference_stride < 1:
            raise ValueError("ParkingConfig: lidar_window and reference_stride must be >= 1")


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class ParkingTask:
    """The MJX model, the reference manoeuvre, and static indices and sizes.

    Attributes:
        model: The MJX model of the street.
        default_body_pos: Body positions of the default scene, shape (bodies, 3), m.
        obstacle_half_m: Half sizes (x, y) of the 4 cars and the obstacle, shape (5, 2), m.
        reference: Reference poses relative to the flag pose, one every ``reference_stride`` ticks,
            shape (points, 3) (m, m, rad).
    """

    model: mjx.Model
    default_body_pos: jax.Array
    obstacle_half_m: jax.Array
    reference: jax.Array
    config: ParkingConfig = dataclasses.field(metadata=dict(static=True))
    car_bodies: tuple[int, ...] = dataclasses.field(metadata=dict(static=True))
    after_spot_bodies: tuple[int, ...] = dataclasses.field(metadata=dict(static=True))
    rear_car_body: int = dataclasses.field(metadata=dict(static=True))
    obstacle_body: int = dataclasses.field(metadata=dict(static=True))
    sensor_adr: tuple[int, ...] = dataclasses.field(metadata=dict(static=True))
    chassis_half_m: tuple[float, float] = dataclasses.field(metadata=dict(static=True))
    substeps: int = dataclasses.field(metadata=dict(static=True))

    @property
    def n_reference_points(self) -> int:
        return int(self.reference.shape[0])


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class EnvState:
    """State of one scene.

    Attributes:
        data: The MJX simulation state.
        body_pos: This scene's body positions (cars and obstacle moved), shape (bodies, 3), m.
        obs: Observations (:data:`OBS_NAMES`), shape (17,).
        lidar_history: The spot filter's window of side ranges, shape (lidar_window,), m.
        flag_tick: Tick at which the spot was flagged, -1 before.
        flag_pose: Pose (x m, y m, heading rad) at the flag, shape (3,).
        cost: Running Eq. 2 cost (plus collision cost).
        collisions: Control ticks spent in collision so far.
        t: Control ticks so far.
    """

    data: mjx.Data
    body_pos: jax.Array
    obs: jax.Array
    lidar_history: jax.Array
    flag_tick: jax.Array
    flag_pose: jax.Array
    cost: jax.Array
    collisions: jax.Array
    t: jax.Array


def make_task(config: ParkingConfig | None = None, reference=None) -> ParkingTask:
    """The parking street, put on the device.

    Args:
        config: Static settings (default ``ParkingConfig()``).
        reference: Reference poses relative to the flag pose, shape (points, 3); default: the
            shipped reference manoeuvre (:func:`wormjax.tasks.parking.reference.load_reference`)
            sampled every ``config.reference_stride`` ticks.
    """
    config = ParkingConfig() if config is None else config
    m = load_street_model()
    substeps = int(round(config.ctrl_dt_s / m.opt.timestep))
    if substeps < 1 or abs(substeps * m.opt.timestep - config.ctrl_dt_s) > 1e-9:
        raise ValueError(
            f"ctrl_dt_s {config.ctrl_dt_s} is not a multiple of the {m.opt.timestep} s timestep"
        )
    if reference is None:
        from wormjax.tasks.parking.reference import load_reference

        reference = load_reference()[:: config.reference_stride]
    reference = np.asarray(reference, np.float32)
    if reference.ndim != 2 or reference.shape[1] != 3:
        raise ValueError(f"reference must have shape (points, 3), got {reference.shape}")
    bodies = [m.body(n).id for n in _CARS + ("obstacle",)]
    half = np.array([m.geom_size[m.body_geomadr[b]][:2] for b in bodies], np.float32)
    chassis = m.geom("chassis").size
    return ParkingTask(
        model=mjx.put_model(m),
        default_body_pos=jnp.asarray(m.body_pos, jnp.float32),
        obstacle_half_m=jnp.asarray(half),
        reference=jnp.asarray(reference),
        config=config,
        car_bodies=tuple(bodies),
        after_spot_bodies=(m.body("car_2").id, m.body("car_3").id),
        rear_car_body=m.body("car_1").id,
        obstacle_body=m.body("obstacle").id,
        sensor_adr=tuple(int(m.sensor(n).adr[0]) for n in LIDAR + SONAR),
        chassis_half_m=(float(chassis[0]), float(chassis[1])),
        substeps=substeps,
    )


def _pose(data: mjx.Data) -> jax.Array:
    return jnp.stack([data.qpos[0], data.qpos[1], heading_rad(data.qpos, jnp)])


def _ranges(task: ParkingTask, data: mjx.Data) -> jax.Array:
    ranges = data.sensordata[jnp.asarray(task.sensor_adr)]
    return jnp.where(ranges < 0, task.config.sensor_cutoff_m, ranges)


def relative_pose(pose: jax.Array, origin: jax.Array) -> jax.Array:
    """``pose - origin`` with the heading difference wrapped to (-pi, pi]."""
    d = pose - origin
    return d.at[2].set(jnp.arctan2(jnp.sin(d[2]), jnp.cos(d[2])))


def _observe(pose, ranges, filtered, flag_tick, flag_pose) -> jax.Array:
    flagged = flag_tick >= 0
    from_flag = jnp.where(flagged, relative_pose(pose, flag_pose), 0.0)
    return jnp.concatenate(
        [pose, ranges, filtered[None], flagged.astype(pose.dtype)[None], from_flag]
    )


def _overlap(center, yaw, half, box_center, box_half) -> jax.Array:
    """Separating-axis test of an oriented rectangle against an axis-aligned one (2-D)."""
    c, s = jnp.cos(yaw), jnp.sin(yaw)
    axes = jnp.array([[1.0, 0.0], [0.0, 1.0], [c, s], [-s, c]])
    ux, uy = jnp.array([c, s]), jnp.array([-s, c])
    d = box_center - center

    def separated(a):
        r_rover = half[0] * jnp.abs(a @ ux) + half[1] * jnp.abs(a @ uy)
        r_box = box_half[0] * jnp.abs(a[0]) + box_half[1] * jnp.abs(a[1])
        return jnp.abs(a @ d) > r_rover + r_box

    return ~jnp.any(jax.vmap(separated)(axes))


def _in_collision(task: ParkingTask, pose: jax.Array, body_pos: jax.Array) -> jax.Array:
    centers = body_pos[jnp.asarray(task.car_bodies), :2]
    hits = jax.vmap(
        lambda bc, bh: _overlap(pose[:2], pose[2], jnp.asarray(task.chassis_half_m), bc, bh)
    )(centers, task.obstacle_half_m)
    return jnp.any(hits)


def _spot_start_x(task: ParkingTask, body_pos: jax.Array) -> jax.Array:
    """x of the rear car's front bumper (where the free spot begins), m."""
    i = task.car_bodies.index(task.rear_car_body)
    return body_pos[task.rear_car_body, 0] + task.obstacle_half_m[i, 0]


def target_pose(task: ParkingTask, state: EnvState) -> jax.Array:
    """The scene's parked pose (x m, y m, heading rad), shape (3,)."""
    x = _spot_start_x(task, state.body_pos) + task.config.target_offset_m
    y = state.body_pos[task.rear_car_body, 1]
    return jnp.stack([x, y, jnp.zeros_like(x)])


def reset(task: ParkingTask, key: jax.Array) -> EnvState:
    """A new scene (spot shift and gap drawn from ``key``); see :func:`reset_scene`."""
    key_shift, key_gap = jax.random.split(key)
    cfg = task.config
    shift = jax.random.uniform(key_shift, (), minval=-cfg.spot_shift_m, maxval=cfg.spot_shift_m)
    gap = jax.random.uniform(key_gap, (), minval=0.0, maxval=cfg.gap_extra_m)
    return reset_scene(task, shift, gap)


def reset_scene(task: ParkingTask, spot_shift_m, gap_extra_m) -> EnvState:
    """The scene with the spot shifted by ``spot_shift_m`` and widened by ``gap_extra_m`` (m), the
    rover at rest heading +x: at the origin, or with ``start_at_spot`` where the flag fires."""
    cfg = task.config
    body_pos = task.default_body_pos.at[jnp.asarray(task.car_bodies), 0].add(spot_shift_m)
    body_pos = body_pos.at[jnp.asarray(task.after_spot_bodies), 0].add(gap_extra_m)
    if cfg.scene == "avoidance":
        # the obstacle moves from the kerb into the back of the spot, across the reversing path
        # (0.9 m from the LIDAR: the spot is still flagged)
        body_pos = body_pos.at[task.obstacle_body, 1].set(body_pos[task.rear_car_body, 1] - 0.15)
    model = task.model.replace(body_pos=body_pos)
    data = mjx.make_data(model)
    if cfg.start_at_spot:
        data = data.replace(
            qpos=data.qpos.at[0].set(_spot_start_x(task, body_pos) + cfg.flag_distance_m)
        )
    data = mjx.forward(model, data)
    pose = _pose(data)
    ranges = _ranges(task, data)
    if cfg.start_at_spot:
        history = jnp.full((cfg.lidar_window,), ranges[0], jnp.float32)
        flag_tick = jnp.zeros((), jnp.int32)
    else:
        history = jnp.zeros((cfg.lidar_window,), jnp.float32)
        flag_tick = jnp.full((), -1, jnp.int32)
    filtered = jnp.min(history)
    zero = jnp.zeros((), jnp.float32)
    return EnvState(
        data=data,
        body_pos=body_pos,
        obs=_observe(pose, ranges, filtered, flag_tick, pose),
        lidar_history=history,
        flag_tick=flag_tick,
        flag_pose=pose,
        cost=zero,
        collisions=jnp.zeros((), jnp.int32),
        t=jnp.zeros((), jnp.int32),
    )


def step(task: ParkingTask, state: EnvState, action: jax.Array) -> EnvState:
    """One control tick: ``action`` = (linear m/s, angular rad/s) -> wheel speeds -> physics
    substeps -> sensors, spot filter, flag, cost."""
    cfg = task.config
    model = task.model.replace(body_pos=state.body_pos)
    data = state.data.replace(ctrl=wheel_speeds(action[0], action[1]).astype(state.data.ctrl.dtype))
    data = jax.lax.fori_loop(0, task.substeps, lambda _, d: mjx.step(model, d), data)
    t = state.t + 1
    pose = _pose(data)
    ranges = _ranges(task, data)
    history, filtered = filter_update(state.lidar_history, ranges[0])
    new_flag = (state.flag_tick < 0) & (
        (filtered >= cfg.spot_depth_m) | (t >= cfg.search_timeout_ticks)
    )
    flag_tick = jnp.where(new_flag, t, state.flag_tick)
    flag_pose = jnp.where(new_flag, pose, state.flag_pose)
    # Eq. 2: one reference point every `reference_stride` ticks after the flag
    since = t - flag_tick
    index = since // cfg.reference_stride
    due = (flag_tick >= 0) & (since % cfg.reference_stride == 0)
    ref = task.reference[jnp.clip(index, 0, task.n_reference_points - 1)]
    term = point_cost(relative_pose(pose, flag_pose), ref[:2], ref[2], True)
    hit = _in_collision(task, pose, state.body_pos)
    cost = state.cost + jnp.where(due, term, 0.0) + cfg.collision_cost * hit
    return EnvState(
        data=data,
        body_pos=state.body_pos,
        obs=_observe(pose, ranges, filtered, flag_tick, flag_pose),
        lidar_history=history,
        flag_tick=flag_tick,
        flag_pose=flag_pose,
        cost=cost.astype(state.cost.dtype),
        collisions=state.collisions + hit.astype(jnp.int32),
        t=t,
    )


POSITION_TOLERANCE_M = 0.10
"""A scene counts as parked within this final position error, m (issue 5)."""
HEADING_TOLERANCE_DEG = 10.0
"""... and within this final heading error, deg."""


def parked(metrics: dict) -> jax.Array:
    """Whether episodes parked: final position error < ``POSITION_TOLERANCE_M``, heading error <
    ``HEADING_TOLERANCE_DEG`` and, where the metrics have ``collided``, no collision (arrays of the
    :func:`episode_metrics` keys; any batch shape)."""
    ok = (metrics["position_error_m"] < POSITION_TOLERANCE_M) & (
        metrics["heading_error_deg"] < HEADING_TOLERANCE_DEG
    )
    return ok & ~metrics["collided"] if "collided" in metrics else ok


def episode_metrics(task: ParkingTask, state: EnvState) -> dict[str, jax.Array]:
    """Final-state figures of an episode: ``position_error_m``, ``heading_error_deg`` (to
    :func:`target_pose`), ``collided`` (any tick in collision), ``flagged`` (the spot was found
    before the timeout), ``cost``. Scalars; vmap for batches."""
    error = relative_pose(_pose(state.data), target_pose(task, state))
    return {
        "position_error_m": jnp.linalg.norm(error[:2]),
        "heading_error_deg": jnp.abs(jnp.degrees(error[2])),
        "collided": state.collisions > 0,
        "flagged": (state.flag_tick >= 0) & (state.flag_tick < task.config.search_timeout_ticks),
        "cost": state.cost,
    }
