"""The rover's sensors: a side LIDAR beam, two pairs of rear sonars, wheel encoders and a
yaw-rate gyro, with their noise, and the odometry the controller navigates by.

Ranges are cast in the street's plane against the scene's boxes
(:mod:`wormjax.tasks.rover.geometry`),
the same function of the true pose for MJX and the C engine; each reading gets Gaussian noise
(sigma ``range_noise_m`` + ``range_noise_frac`` x range) and is lost (reads its maximum range,
as a missing echo does) with probability ``dropout``. The noise of tick t comes from the scene's
``noise_key`` folded with t: the same scene reads the same noise in every simulator.

Odometry (:func:`odometry_step`): the distance from the wheel encoders (each side's mean wheel
angle, times the wheel radius, times that side's scale error), the heading from the integrated
yaw-rate gyro (true rate + bias + noise) while a wheel turns (a standing rover holds its heading,
:data:`STANDING_M_PER_S`). It never sees the simulator's pose; over a manoeuvre it drifts with the
encoder error, the gyro bias and the wheels' skid.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from wormjax.tasks.rover.geometry import ray_boxes
from wormjax.tasks.rover.robot import WHEEL_RADIUS_M
from wormjax.tasks.rover.street import ROBOT_HALF_WIDTH_M, SceneRanges

__all__ = [
    "LIDAR_MAX_M",
    "SONAR_MAX_M",
    "Beam",
    "LIDAR",
    "SONARS",
    "beam_world",
    "read_ranges",
    "STANDING_M_PER_S",
    "Odometry",
    "odometry_start",
    "odometry_step",
]

LIDAR_MAX_M = 4.0
"""The side LIDAR beam's maximum range, m."""
SONAR_MAX_M = 3.0
"""The sonars' maximum range, m (the P3-AT's sonars: 0.15-5 m; 3 m is plenty here)."""


@dataclass(frozen=True)
class Beam:
    """A range sensor fixed on the chassis: origin (x, y) in the rover's frame, m; direction
    (rad, from the rover's heading); maximum range, m."""

    origin: tuple[float, float]
    angle_rad: float
    max_m: float


LIDAR = Beam((0.0, -ROBOT_HALF_WIDTH_M), -jnp.pi / 2, LIDAR_MAX_M)
"""The LIDAR's beam looking right, square to the rover, from the middle of its right side."""
_REAR_RING_MM = ((-241.0, 27.0, 10.0), (-223.0, 79.0, 30.0))
"""The P3-AT's rear transducers used, x and y (left side), mm, and how far outward of straight
back each looks, deg: ARIA's robot parameter file ``p3at.p`` (``SonarUnit 12`` and ``13``,
mirrored as ``11`` and ``10``)."""
SONARS = tuple(
    Beam((x_mm / 1e3, side * y_mm / 1e3), jnp.pi - side * float(np.deg2rad(a)), SONAR_MAX_M)
    for side in (1.0, -1.0)
    for x_mm, y_mm, a in _REAR_RING_MM
)
"""The rear sonars: on each side of the rear, the 10 deg and the 30 deg transducer of the P3-AT's
rear ring, where the robot has them (:data:`_REAR_RING_MM`; the ring also has +-50 and +-90 deg
ones, which look at the parked cars beside the spot and are not used). Left pair first. Until
2026-12-18 both sat at the rear corners' 0.2 m from the centre line, looking outward: a 0.3 m
obstacle straight behind lay between their beams, unseen (the test
``test_the_rear_sonars_see_a_narrow_obstacle_straight_behind`` fails with them)."""


def beam_world(beam: Beam, pose: jax.Array) -> tuple[jax.Array, jax.Array]:
    """The beam's origin (2,) and unit direction (2,) in the street frame at ``pose``."""
    c, s = jnp.cos(pose[2]), jnp.sin(pose[2])
    ox, oy = beam.origin
    origin = pose[:2] + jnp.stack([c * ox - s * oy, s * ox + c * oy])
    a = pose[2] + beam.angle_rad
    return origin, jnp.stack([jnp.cos(a), jnp.sin(a)])


def read_ranges(
    pose: jax.Array, boxes: jax.Array, key: jax.Array, ranges: SceneRanges
) -> jax.Array:
    """Noisy readings (lidar, sonar_left, sonar_right), m, at the true ``pose`` against
    ``boxes``; ``key`` this tick's noise key. Each sonar side reads the nearer of its pair (a lost
    echo of one of them does not hide the other's)."""
    beams = (LIDAR, *SONARS)
    true = jnp.stack([ray_boxes(*beam_world(b, pose), boxes, b.max_m) for b in beams])
    k_noise, k_drop = jax.random.split(key)
    sigma = ranges.range_noise_m + ranges.range_noise_frac * true
    noisy = true + sigma * jax.random.normal(k_noise, true.shape, true.dtype)
    max_m = jnp.asarray([b.max_m for b in beams], true.dtype)
    lost = jax.random.uniform(k_drop, true.shape) < ranges.dropout
    read = jnp.where(lost, max_m, jnp.clip(noisy, 0.0, max_m))
    half = len(SONARS) // 2
    return jnp.stack([read[0], read[1 : 1 + half].min(), read[1 + half :].min()])


STANDING_M_PER_S = 0.002
"""Wheel surface speed below which a side counts as standing still, m/s (0.02 mm a 10 ms tick):
while neither side turns, the odometry holds its heading instead of integrating the gyro, the
zero-velocity update of dead reckoning. Without it the gyro's bias (up to 0.5 deg/s) turned the
estimate of a rover waiting 5 s for the avoidance obstacle, and after the obstacle went it parked
in 0.92 / 0.88 / 0.96 / 1.0 of the scenes of development seeds 901-904, one of them touching a
car, against 1.0 on all four with it
(``experiments/results/rover_design/analysis/avoidance_path_no_zupt.txt``,
``avoidance_path.txt``)."""


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class Odometry:
    """Dead reckoning: ``pose`` (x, y, heading) in the start frame (the rover's start pose is
    (0, 0, 0) in it), m, m, rad; ``wheels`` the last (left, right) mean wheel angles, rad;
    ``speed_mps`` the last tick's encoder speed."""

    pose: jax.Array
    wheels: jax.Array
    speed_mps: jax.Array


def odometry_start(wheels: jax.Array) -> Odometry:
    """Odometry at the start: pose 0, the wheels' start angles."""
    z = jnp.zeros((), jnp.float32)
    return Odometry(jnp.zeros((3,), jnp.float32), wheels.astype(jnp.float32), z)


def odometry_step(
    odo: Odometry,
    wheels: jax.Array,
    yaw_rate_radps: jax.Array,
    encoder_scale: jax.Array,
    gyro_bias_radps: jax.Array,
    key: jax.Array,
    dt_s: float,
    ranges: SceneRanges,
) -> Odometry:
    """One tick of dead reckoning from the (left, right) mean wheel angles (rad) and the true yaw
    rate (rad/s), with the scene's encoder scale and gyro bias and this tick's gyro noise; the
    heading holds while both sides stand (:data:`STANDING_M_PER_S`)."""
    wheels = wheels.astype(jnp.float32)
    d_side = (wheels - odo.wheels) * WHEEL_RADIUS_M * encoder_scale
    ds = d_side.mean()
    noise = jnp.deg2rad(ranges.gyro_noise_degps) * jax.random.normal(key, ())
    # a standing rover (no wheel moved this tick) does not turn: its gyro's bias is not integrated
    moving = jnp.abs(d_side).max() > STANDING_M_PER_S * dt_s
    omega = jnp.where(moving, yaw_rate_radps + gyro_bias_radps + noise, 0.0)
    heading = odo.pose[2] + omega * dt_s
    mid = odo.pose[2] + 0.5 * omega * dt_s
    pose = jnp.stack([odo.pose[0] + ds * jnp.cos(mid), odo.pose[1] + ds * jnp.sin(mid), heading])
    return Odometry(pose, wheels, ds / dt_s)
