"""The spot locator's signal processing: the side LIDAR through a rank-order FIR filter, the gap
edges, and the spot's target pose estimated in the odometry frame.

The filter (after Moshchuk and Chen, "Spot locator for autonomous parking", 2009, the paper's
[53]) is the median of the last :data:`WINDOW` readings, which removes single dropouts and noise
spikes and delays both edges by the same two samples. A gap opens where the filtered range jumps
:data:`OPEN_JUMP_M` above the range of the car before it and closes where it falls back below
that. The near edge point is the last reading on the row's line before the gap; the far one is
read :data:`SETTLE_TICKS` ticks after the close, when the beam, which sweeps down the next car's
rear face while the rover is not parallel to the row, is on the car's side, and moved back by the
rover's travel since the close. Both are in the odometry frame.
A gap at least :data:`MIN_SPOT_M` long is a spot: the ``found`` flag rises (the spot-locator
circuit's pulse) and the target pose is estimated from the two edge points: the row's direction is
the line through them, the target its midpoint moved :data:`~wormjax.tasks.rover.street.BAND_M` / 2
into the band. Shorter gaps (between the other parked cars) are ignored and the search goes on.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp

from wormjax.tasks.rover.sensors import LIDAR, beam_world
from wormjax.tasks.rover.street import BAND_M, ROBOT_LENGTH_M

__all__ = [
    "WINDOW",
    "OPEN_JUMP_M",
    "MIN_SPOT_M",
    "Locator",
    "locator_start",
    "locator_step",
    "to_target_frame",
]

WINDOW = 5
"""Readings in the median (rank-order FIR) filter."""
OPEN_JUMP_M = 0.3
"""Rise of the filtered range above the car's that opens a gap, m (the band is 0.5 m deeper)."""
CLOSE_JUMP_M = 0.05
"""Filtered range above the car's at which a gap has closed again, m (about 3 sigma of the
noise)."""
SETTLE_TICKS = 12
"""Ticks after a gap closes that its far edge is read (about 5 cm at the search speed)."""
MAX_RISE_M = 0.005
"""Most the car range follows a farther reading in one tick, m (a drift away from the row)."""
MIN_SPOT_M = 1.5 * ROBOT_LENGTH_M
"""Shortest gap flagged as a spot, m (the other cars' gaps are at most 0.45 m)."""


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class Locator:
    """The locator's state.

    Attributes:
        window: The last :data:`WINDOW` raw ranges, m (newest last).
        origins: The LIDAR's origin (odometry frame) at those readings, (WINDOW, 2), m.
        directions: The beam's direction at those readings, (WINDOW, 2).
        filtered: The last filtered range, m.
        car_range: The filtered range while beside a car (the reference of the jump), m.
        open: Whether a gap is open now.
        row_point: The last reading on the row's edge line (within ``CLOSE_JUMP_M`` of the car
            range) in the odometry frame, m: the near edge point when a gap opens.
        edge: The gap's near edge point (odometry frame), m.
        closing: Ticks since the gap closed (-1: not closing).
        close_origin: The beam's origin when it closed (odometry frame), m.
        found: Whether a spot has been flagged (sticky).
        target: The estimated target pose (x, y, heading) in the odometry frame.
        ready: Whether the window has filled.
    """

    window: jax.Array
    origins: jax.Array
    directions: jax.Array
    filtered: jax.Array
    car_range: jax.Array
    open: jax.Array
    row_point: jax.Array
    edge: jax.Array
    closing: jax.Array
    close_origin: jax.Array
    found: jax.Array
    target: jax.Array
    ready: jax.Array


def locator_start(first_range: jax.Array, odo_pose: jax.Array) -> Locator:
    """The locator before its first reading is filtered: the window full of ``first_range``."""
    origin, direction = beam_world(LIDAR, odo_pose)
    r = first_range.astype(jnp.float32)
    return Locator(
        window=jnp.full((WINDOW,), r),
        origins=jnp.tile(origin, (WINDOW, 1)),
        directions=jnp.tile(direction, (WINDOW, 1)),
        filtered=r,
        car_range=r,
        open=jnp.zeros((), bool),
        row_point=origin + r * direction,
        edge=jnp.zeros((2,), jnp.float32),
        closing=jnp.full((), -1, jnp.int32),
        close_origin=jnp.zeros((2,), jnp.float32),
        found=jnp.zeros((), bool),
        target=jnp.zeros((3,), jnp.float32),
        ready=jnp.zeros((), jnp.int32),
    )


def locator_step(loc: Locator, reading: jax.Array, odo_pose: jax.Array) -> Locator:
    """One reading of the side LIDAR (m) at the odometry pose ``odo_pose``."""
    origin, direction = beam_world(LIDAR, odo_pose)
    window = jnp.concatenate([loc.window[1:], reading[None].astype(jnp.float32)])
    origins = jnp.concatenate([loc.origins[1:], origin[None]])
    directions = jnp.concatenate([loc.directions[1:], direction[None]])
    filtered = jnp.median(window)
    ready = jnp.minimum(loc.ready + 1, WINDOW)
    live = (ready >= WINDOW) & ~loc.found
    mid = WINDOW // 2  # the median's delay: the sample the filtered value stands for
    rises = live & ~loc.open & (filtered > loc.car_range + OPEN_JUMP_M)
    falls = live & loc.open & (loc.closing < 0) & (filtered < loc.car_range + OPEN_JUMP_M)
    point = origins[mid] + filtered * directions[mid]
    on_row = filtered < loc.car_range + CLOSE_JUMP_M
    closing = jnp.where(falls, 0, jnp.where(loc.closing >= 0, loc.closing + 1, -1))
    close_origin = jnp.where(falls, origins[mid], loc.close_origin)
    settled = live & (closing == SETTLE_TICKS)
    far = point - (origins[mid] - close_origin)
    edge = jnp.where(rises, loc.row_point, loc.edge)
    length = jnp.linalg.norm(far - edge)
    found = loc.found | (settled & (length >= MIN_SPOT_M))
    row = jnp.arctan2(far[1] - edge[1], far[0] - edge[0])
    centre = 0.5 * (edge + far)
    inward = jnp.stack([jnp.sin(row), -jnp.cos(row)]) * (BAND_M / 2)
    target = jnp.where(
        found & ~loc.found, jnp.concatenate([centre + inward, row[None]]), loc.target
    )
    is_open = jnp.where(rises, True, jnp.where(settled, False, loc.open))
    closing = jnp.where(settled, -1, closing)
    # the car range follows a nearer car at once, a farther one slowly (MAX_RISE_M a reading):
    # the gap's own edge, swept gradually by a beam at an angle, is never taken for a car
    followed = jnp.minimum(filtered, loc.car_range + MAX_RISE_M)
    car_range = jnp.where(~is_open & live, followed, loc.car_range)
    row_point = jnp.where(~is_open & on_row, point, loc.row_point)
    return Locator(
        window=window,
        origins=origins,
        directions=directions,
        filtered=filtered,
        car_range=car_range,
        open=is_open,
        row_point=row_point,
        edge=edge,
        closing=closing,
        close_origin=close_origin,
        found=found,
        target=target,
        ready=ready,
    )


def to_target_frame(pose: jax.Array, target: jax.Array) -> jax.Array:
    """``pose`` (x, y, heading) expressed in the frame of ``target`` (x forward along the row,
    y to the left, heading relative; wrapped to (-pi, pi])."""
    d = pose[:2] - target[:2]
    c, s = jnp.cos(target[2]), jnp.sin(target[2])
    dth = jnp.arctan2(jnp.sin(pose[2] - target[2]), jnp.cos(pose[2] - target[2]))
    return jnp.stack([c * d[0] + s * d[1], -s * d[0] + c * d[1], dth])
