"""The paper's Eq. 2 trajectory cost, as plain functions.

    R = sum over reference points i of (x_i - x)^2 + (y_i - y)^2 [+ (theta_i - theta)^2]

with (x, y, theta) the rover's (held) pose at the point's time; the heading term only where the point
has a heading. :func:`point_cost` is one term (the closed loop adds it as it goes, so a rollout needs no
trajectory memory); :func:`trajectory_cost` sums the terms of the poses a rollout recorded at the
points, in point order, giving the same float32 result.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from wormjax.tasks.legacy_parking.trace import ReferenceTrace

__all__ = ["point_cost", "trajectory_cost"]


def point_cost(
    pose: jax.Array, point_xy_m: jax.Array, point_theta_rad: jax.Array, has_theta: jax.Array
) -> jax.Array:
    """One Eq. 2 term: squared error of ``pose`` (x m, y m, theta rad; shape (3, *batch)) to a
    reference point; shape (*batch,)."""
    err_x = point_xy_m[0] - pose[0]
    err_y = point_xy_m[1] - pose[1]
    err_theta = jnp.where(has_theta, point_theta_rad - pose[2], 0.0)
    return err_x * err_x + err_y * err_y + err_theta * err_theta


def trajectory_cost(poses_at_points: jax.Array, trace: ReferenceTrace) -> jax.Array:
    """Eq. 2 over a rollout: ``poses_at_points`` are the held poses at the steps that scored each
    reference point, shape (points, 3, *batch); returns shape (*batch,)."""
    dtype = poses_at_points.dtype
    total = jnp.zeros(poses_at_points.shape[2:], dtype)
    for i in range(trace.n_points):
        total = total + point_cost(
            poses_at_points[i],
            jnp.asarray(trace.xy_m[i], dtype),
            jnp.asarray(trace.theta_rad[i], dtype),
            bool(trace.has_theta[i]),
        )
    return total
