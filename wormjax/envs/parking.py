"""The MJX parking street as a pure functional environment (issue 5, work in progress).

``reset(task, key) -> EnvState`` and ``step(task, state, action) -> EnvState`` over ``mjx.Data``; both
act on one scene and are vmap-able over scenes and particles. Each reset draws a scene: the free spot's
position along the street (all cars and the obstacle shifted together) and the gap between the cars on
either side of the spot. The scene lives in the state (``EnvState.body_pos``), so one compiled step
serves every scene.

Observations (``EnvState.obs``): pose relative to the start (x m, y m, heading rad), the 7 LIDAR ranges
and the 2 rear sonar ranges (m; the sensors' cutoff where nothing is hit). Collisions are counted with a
2-D separating-axis test between the chassis rectangle and the cars' and obstacle's rectangles.
Not yet here: the FIR spot filter, the Eq. 2 cost against a reference manoeuvre, the Brax interface.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
from mujoco import mjx

from wormjax.envs.p3at import load_street_model, wheel_speeds

__all__ = ["ParkingConfig", "ParkingTask", "EnvState", "make_task", "reset", "step"]

_CARS = ("car_0", "car_1", "car_2", "car_3")
_LIDAR = tuple(f"lidar_{i}" for i in range(7))
_SONAR = ("sonar_rear_left", "sonar_rear_right")


@dataclass(frozen=True)
class ParkingConfig:
    """Static settings.

    Attributes:
        ctrl_dt_s: Control period (one network tick), s.
        spot_shift_m: The spot (cars and obstacle together) is shifted along x by U(-s, s), m.
        gap_extra_m: The cars after the spot move further by U(0, g), widening the spot, m.
        sensor_cutoff_m: Range reported when a ray hits nothing, m.
    """

    ctrl_dt_s: float = 0.01
    spot_shift_m: float = 0.3
    gap_extra_m: float = 0.2
    sensor_cutoff_m: float = 3.0


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class ParkingTask:
    """The MJX model (data) and static indices and sizes."""

    model: mjx.Model
    default_body_pos: jax.Array
    obstacle_half_m: jax.Array  # (5, 2): half sizes of the 4 cars and the obstacle in x, y
    config: ParkingConfig = dataclasses.field(metadata=dict(static=True))
    car_bodies: tuple[int, ...] = dataclasses.field(metadata=dict(static=True))
    after_spot_bodies: tuple[int, ...] = dataclasses.field(metadata=dict(static=True))
    sensor_adr: tuple[int, ...] = dataclasses.field(metadata=dict(static=True))
    chassis_half_m: tuple[float, float] = dataclasses.field(metadata=dict(static=True))
    substeps: int = dataclasses.field(metadata=dict(static=True))


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class EnvState:
    """State of one scene.

    Attributes:
        data: The MJX simulation state.
        body_pos: This scene's body positions (cars and obstacle moved), shape (bodies, 3).
        obs: Observations (module docstring), shape (12,).
        collisions: Control ticks spent in collision so far.
        t: Control ticks so far.
    """

    data: mjx.Data
    body_pos: jax.Array
    obs: jax.Array
    collisions: jax.Array
    t: jax.Array


def make_task(config: ParkingConfig = ParkingConfig()) -> ParkingTask:
    """The parking street, put on the device."""
    m = load_street_model()
    substeps = int(round(config.ctrl_dt_s / m.opt.timestep))
    if substeps < 1 or abs(substeps * m.opt.timestep - config.ctrl_dt_s) > 1e-9:
        raise ValueError(
            f"ctrl_dt_s {config.ctrl_dt_s} is not a multiple of the {m.opt.timestep} s timestep"
        )
    bodies = [m.body(n).id for n in _CARS + ("obstacle",)]
    half = np.array([m.geom_size[m.body_geomadr[b]][:2] for b in bodies], np.float32)
    chassis = m.geom("chassis").size
    return ParkingTask(
        model=mjx.put_model(m),
        default_body_pos=jnp.asarray(m.body_pos, jnp.float32),
        obstacle_half_m=jnp.asarray(half),
        config=config,
        car_bodies=tuple(bodies),
        after_spot_bodies=(m.body("car_2").id, m.body("car_3").id),
        sensor_adr=tuple(int(m.sensor(n).adr[0]) for n in _LIDAR + _SONAR),
        chassis_half_m=(float(chassis[0]), float(chassis[1])),
        substeps=substeps,
    )


def _pose(data: mjx.Data) -> jax.Array:
    w, x, y, z = data.qpos[3], data.qpos[4], data.qpos[5], data.qpos[6]
    yaw = jnp.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return jnp.stack([data.qpos[0], data.qpos[1], yaw])


def _observe(task: ParkingTask, data: mjx.Data) -> jax.Array:
    ranges = data.sensordata[jnp.asarray(task.sensor_adr)]
    ranges = jnp.where(ranges < 0, task.config.sensor_cutoff_m, ranges)
    return jnp.concatenate([_pose(data), ranges])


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


def _in_collision(task: ParkingTask, data: mjx.Data, body_pos: jax.Array) -> jax.Array:
    pose = _pose(data)
    centers = body_pos[jnp.asarray(task.car_bodies), :2]
    hits = jax.vmap(
        lambda bc, bh: _overlap(pose[:2], pose[2], jnp.asarray(task.chassis_half_m), bc, bh)
    )(centers, task.obstacle_half_m)
    return jnp.any(hits)


def reset(task: ParkingTask, key: jax.Array) -> EnvState:
    """A new scene (spot shift and gap drawn from ``key``), the rover at rest at the origin."""
    key_shift, key_gap = jax.random.split(key)
    cfg = task.config
    shift = jax.random.uniform(key_shift, (), minval=-cfg.spot_shift_m, maxval=cfg.spot_shift_m)
    gap = jax.random.uniform(key_gap, (), minval=0.0, maxval=cfg.gap_extra_m)
    body_pos = task.default_body_pos.at[jnp.asarray(task.car_bodies), 0].add(shift)
    body_pos = body_pos.at[jnp.asarray(task.after_spot_bodies), 0].add(gap)
    model = task.model.replace(body_pos=body_pos)
    data = mjx.forward(model, mjx.make_data(model))
    return EnvState(
        data, body_pos, _observe(task, data), jnp.zeros((), jnp.int32), jnp.zeros((), jnp.int32)
    )


def step(task: ParkingTask, state: EnvState, action: jax.Array) -> EnvState:
    """One control tick: ``action`` = (linear m/s, angular rad/s) -> wheel speeds -> physics substeps."""
    model = task.model.replace(body_pos=state.body_pos)
    data = state.data.replace(ctrl=wheel_speeds(action[0], action[1]).astype(state.data.ctrl.dtype))
    data = jax.lax.fori_loop(0, task.substeps, lambda _, d: mjx.step(model, d), data)
    hit = _in_collision(task, data, state.body_pos)
    return EnvState(
        data,
        state.body_pos,
        _observe(task, data),
        state.collisions + hit.astype(jnp.int32),
        state.t + 1,
    )
