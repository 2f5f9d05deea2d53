"""The street of the rover's parking task: a row of parked cars beside a curb, and the scene
distributions it is drawn from.

Frame (m, rad): x along the street (the rover searches toward +x), y to the left; the parked row
is on the rover's right: its street-side edge is the line y = 0, the cars occupy
y in [-CAR_WIDTH_M, 0] and the curb's face is at y = -BAND_M (:data:`CURB_GAP_M` behind the cars).
The row is :data:`N_CARS` cars: two behind the free spot, two ahead of it. The spot's target pose
is its centre in x, the middle of the band in y (y = -BAND_M / 2), heading 0 (parallel to the
street, facing +x); the rover starts on the street beside the row, before the spot.

Scale: the rover is the 0.508 x 0.497 m Pioneer 3-AT, the cars are 1.0 x 0.5 m boxes (a car at
about 1:4.5). Spot lengths are in units of the rover's length: :data:`SPOT_FACTOR` (1.8-2.3 L).
The issue asked for 1.3-1.8 L; a near-square skid-steer robot cannot reverse-park in a spot that
short in one manoeuvre without touching a car: ``benchmarks/parking_geometry.py`` searches the
reverse-S paths (arc, diagonal, arc over a grid of turn radii and angles) and finds none below
1.8 L that keeps 2 cm from the cars and the curb (1.7 L: 2 mm at best; 1.3 L: every path overlaps
a car by 10 cm or more; docs/rover.md, "Spot length").

A scene (:class:`Scene`) holds everything that varies: the street's geometry, the start pose, the
robot's physics (wheel-ground friction and chassis mass factors), its actuator latency, the
odometry's errors (wheel-encoder scale, gyro bias) and a key for the per-tick sensor noise.
:func:`draw_scenes` draws them from a :class:`SceneRanges`; :data:`TRAIN_RANGES` and
:data:`TEST_RANGES` are the training and test distributions (the test one is as wide on every
axis), drawn on different key streams of the same seed (:func:`scene_key`).
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from wormjax.tasks.rover.robot import BODY_SIZE_M
from wormjax.tasks.scenes import Ranges, scene_key

__all__ = [
    "ROBOT_LENGTH_M",
    "ROBOT_HALF_LENGTH_M",
    "ROBOT_HALF_WIDTH_M",
    "CAR_LENGTH_M",
    "CAR_WIDTH_M",
    "CURB_GAP_M",
    "BAND_M",
    "N_CARS",
    "SceneRanges",
    "TRAIN_RANGES",
    "TEST_RANGES",
    "Scene",
    "scene_key",
    "draw_scene",
    "draw_scenes",
    "obstacles",
    "footprint",
    "spot_box",
]

ROBOT_LENGTH_M = BODY_SIZE_M[0]
ROBOT_HALF_LENGTH_M = BODY_SIZE_M[0] / 2
ROBOT_HALF_WIDTH_M = BODY_SIZE_M[1] / 2
CAR_LENGTH_M = 1.0
CAR_WIDTH_M = 0.5
CURB_GAP_M = 0.3
"""Distance from the cars' curb-side edge to the curb's face, m."""
BAND_M = CAR_WIDTH_M + CURB_GAP_M
"""Depth of the parking band from the row's street-side edge to the curb's face, m."""
N_CARS = 4
_CURB_WIDTH_M = 0.3
_FAR_M = 1.0e3


@dataclass(frozen=True)
class SceneRanges(Ranges):
    """Uniform ranges (low, high) a scene is drawn from (checked when made: ValueError naming the
    field for a reversed or non-finite range, negative noise or a dropout of 1 or more).

    Attributes:
        start_to_spot_m: From the rover's start centre to the spot's near end, along the street.
        lateral_gap_m: From the rover's right side to the row's edge at the start.
        heading_deg: Start heading, deg.
        spot_factor: Spot length in rover lengths (:data:`ROBOT_LENGTH_M`).
        car_gap_m: Gaps between the other parked cars (shorter than any spot).
        friction: Factor on the wheel-ground friction (1.0 nominal).
        mass: Factor on the chassis mass and inertia.
        latency_s: Actuator latency (command to wheels), s; rounded to whole ticks.
        encoder_scale: Scale error of each side's wheel encoders (1 + e).
        gyro_bias_degps: Bias of the yaw-rate sensor, deg/s.
        range_noise_m: Range noise sigma, m, plus ``range_noise_frac`` of the range.
        range_noise_frac: Relative range noise sigma.
        dropout: Probability that a range reading is lost (reads the maximum range).
        gyro_noise_degps: Yaw-rate sensor noise sigma per tick, deg/s.
    """

    start_to_spot_m: tuple[float, float] = (0.3, 1.3)
    lateral_gap_m: tuple[float, float] = (0.3, 0.6)
    heading_deg: tuple[float, float] = (-5.0, 5.0)
    spot_factor: tuple[float, float] = (1.8, 2.3)
    car_gap_m: tuple[float, float] = (0.25, 0.45)
    friction: tuple[float, float] = (0.8, 1.2)
    mass: tuple[float, float] = (0.85, 1.15)
    latency_s: tuple[float, float] = (0.0, 0.15)
    encoder_scale: tuple[float, float] = (-0.02, 0.02)
    gyro_bias_degps: tuple[float, float] = (-0.5, 0.5)
    range_noise_m: float = 0.01
    range_noise_frac: float = 0.01
    dropout: float = 0.01
    gyro_noise_degps: float = 0.5

    POSITIVE = ("spot_factor", "friction", "mass")

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.dropout >= 1:
            raise ValueError(f"SceneRanges.dropout must be below 1, got {self.dropout!r}")
        if self.latency_s[0] < 0:
            raise ValueError(f"SceneRanges.latency_s must be >= 0, got {self.latency_s!r}")


TRAIN_RANGES = SceneRanges()
"""The training distribution."""
TEST_RANGES = SceneRanges()
"""The test distribution (as wide as the training one on every axis, drawn on another stream)."""


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class Scene:
    """Everything that varies between scenes (a pytree of arrays; batch axes lead when batched).

    Attributes:
        cars: The parked cars, (N_CARS, 5) axis-aligned boxes (cx, cy, 0, half_length, half_width).
        curb: The curb, (5,) box.
        spot: The spot's box (x_lo, x_hi, y_lo = curb face, y_hi = row edge), m.
        target: The target pose (x, y, heading), m, m, rad.
        start: The start pose (x, y, heading).
        friction: Wheel-ground friction factor.
        mass: Chassis mass and inertia factor.
        latency_ticks: Actuator latency in control ticks (int32).
        encoder_scale: (left, right) encoder scale factors.
        gyro_bias_radps: Yaw-rate sensor bias, rad/s.
        noise_key: Key of the per-tick sensor noise (folded with the tick).
    """

    cars: jax.Array
    curb: jax.Array
    spot: jax.Array
    target: jax.Array
    start: jax.Array
    friction: jax.Array
    mass: jax.Array
    latency_ticks: jax.Array
    encoder_scale: jax.Array
    gyro_bias_radps: jax.Array
    noise_key: jax.Array


def _box(x_lo, x_hi, y_lo, y_hi) -> jax.Array:
    return jnp.stack(
        [
            (x_lo + x_hi) / 2,
            (y_lo + y_hi) / 2,
            jnp.zeros_like(x_lo),
            (x_hi - x_lo) / 2,
            (y_hi - y_lo) / 2,
        ]
    )


def draw_scene(key: jax.Array, ranges: SceneRanges, ctrl_dt_s: float) -> Scene:
    """One scene drawn from ``ranges`` (uniform on each range); ``ctrl_dt_s`` rounds the latency
    to control ticks."""
    k = jax.random.split(key, 12)

    def u(i, lo_hi, shape=()):
        lo, hi = lo_hi
        return jax.random.uniform(k[i], shape, jnp.float32, lo, hi)

    gap_lo = u(0, ranges.start_to_spot_m)
    spot_len = u(1, ranges.spot_factor) * ROBOT_LENGTH_M
    gap_hi = gap_lo + spot_len
    others = u(2, ranges.car_gap_m, (2,))
    y_lo, y_hi = jnp.float32(-CAR_WIDTH_M), jnp.float32(0.0)
    c1 = _box(gap_lo - CAR_LENGTH_M, gap_lo, y_lo, y_hi)
    c0 = _box(gap_lo - 2 * CAR_LENGTH_M - others[0], gap_lo - CAR_LENGTH_M - others[0], y_lo, y_hi)
    c2 = _box(gap_hi, gap_hi + CAR_LENGTH_M, y_lo, y_hi)
    c3 = _box(gap_hi + CAR_LENGTH_M + others[1], gap_hi + 2 * CAR_LENGTH_M + others[1], y_lo, y_hi)
    curb = _box(
        jnp.float32(-_FAR_M),
        jnp.float32(_FAR_M),
        jnp.float32(-BAND_M - _CURB_WIDTH_M),
        jnp.float32(-BAND_M),
    )
    start = jnp.stack(
        [
            jnp.float32(0.0),
            u(3, ranges.lateral_gap_m) + ROBOT_HALF_WIDTH_M,
            jnp.deg2rad(u(4, ranges.heading_deg)),
        ]
    )
    latency = jnp.round(u(5, ranges.latency_s) / ctrl_dt_s).astype(jnp.int32)
    return Scene(
        cars=jnp.stack([c0, c1, c2, c3]),
        curb=curb,
        spot=jnp.stack([gap_lo, gap_hi, jnp.float32(-BAND_M), y_hi]),
        target=jnp.stack([(gap_lo + gap_hi) / 2, jnp.float32(-BAND_M / 2), jnp.float32(0.0)]),
        start=start,
        friction=u(6, ranges.friction),
        mass=u(7, ranges.mass),
        latency_ticks=latency,
        encoder_scale=1.0 + u(8, ranges.encoder_scale, (2,)),
        gyro_bias_radps=jnp.deg2rad(u(9, ranges.gyro_bias_degps)),
        noise_key=k[10],
    )


def draw_scenes(key: jax.Array, n: int, ranges: SceneRanges, ctrl_dt_s: float) -> Scene:
    """``n`` scenes (a batched :class:`Scene`) drawn i.i.d. from ``ranges`` with ``key``."""
    if n < 1:
        raise ValueError(f"the number of scenes must be >= 1, got {n}")
    return jax.vmap(lambda kk: draw_scene(kk, ranges, ctrl_dt_s))(jax.random.split(key, n))


def obstacles(scene: Scene, extra: jax.Array | None = None) -> jax.Array:
    """The scene's obstacle boxes (N_CARS + 1 [+ 1], 5): the cars, the curb [, ``extra``]."""
    boxes = [scene.cars, scene.curb[None]]
    if extra is not None:
        boxes.append(extra[None])
    return jnp.concatenate(boxes)


def footprint(pose: jax.Array) -> jax.Array:
    """The rover's footprint box (5,) at ``pose`` (x, y, heading)."""
    return jnp.stack(
        [
            pose[0],
            pose[1],
            pose[2],
            jnp.float32(ROBOT_HALF_LENGTH_M),
            jnp.float32(ROBOT_HALF_WIDTH_M),
        ]
    )


def spot_box(scene: Scene) -> np.ndarray:
    """The spot as (x_lo, x_hi, y_lo, y_hi), m (for figures)."""
    return np.asarray(scene.spot)
