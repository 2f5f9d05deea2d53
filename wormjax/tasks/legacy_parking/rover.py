"""The authors' kinematic rover (their ``RobotDynamics``), as a pure JAX step.

A unicycle whose speeds ramp toward the wanted speeds at a bounded acceleration and never overshoot:

* v moves toward ``v_want`` by ``ACCEL_V_MPS2 * dt``, w toward ``w_want`` by ``ACCEL_W_RADPS2 * dt``;
* then ``x += dt cos(theta) v``, ``y += dt sin(theta) v`` (with the old theta), ``theta += dt w``,
  and theta is wrapped into [-pi/2, pi/2] by adding or subtracting pi (as the authors' code does).

The command delays and the sample-and-hold of the closed loop live in :mod:`wormjax.tasks.legacy_parking.loop`.
All quantities are scalars; batch with ``jax.vmap``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

__all__ = [
    "ACCEL_V_MPS2",
    "ACCEL_W_RADPS2",
    "RoverState",
    "rover_init",
    "ramp_toward",
    "rover_step",
]

ACCEL_V_MPS2 = 0.31
"""Linear acceleration limit of the authors' rover model, m/s^2."""
ACCEL_W_RADPS2 = 1.25
"""Angular acceleration limit of the authors' rover model, rad/s^2."""


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class RoverState:
    """Pose and speeds of the kinematic rover (all scalars).

    Attributes:
        x_m, y_m: Position, m.
        theta_rad: Heading, rad, in [-pi/2, pi/2].
        v_mps: Linear speed, m/s.
        w_radps: Angular speed, rad/s.
        v_want_mps: Speed the rover ramps toward, m/s.
        w_want_radps: Turn rate the rover ramps toward, rad/s.
    """

    x_m: jax.Array
    y_m: jax.Array
    theta_rad: jax.Array
    v_mps: jax.Array
    w_radps: jax.Array
    v_want_mps: jax.Array
    w_want_radps: jax.Array


def rover_init(batch_shape: tuple[int, ...] = (), dtype=None) -> RoverState:
    """The rover at rest at the origin, heading 0 (each field of shape ``batch_shape``)."""
    z = jnp.zeros(batch_shape, dtype or jax.dtypes.canonicalize_dtype(jnp.float64))
    return RoverState(z, z, z, z, z, z, z)


def ramp_toward(value: jax.Array, target: jax.Array, max_change: jax.Array) -> jax.Array:
    """``value`` moved toward ``target`` by at most ``max_change``, never past it."""
    return jnp.where(
        value < target,
        jnp.minimum(value + max_change, target),
        jnp.maximum(value - max_change, target),
    )


def rover_step(state: RoverState, dt: float | jax.Array) -> RoverState:
    """One step of the kinematic rover (speeds ramp first, then the pose moves with the new speeds).

    Args:
        state: Rover state; ``v_want_mps``/``w_want_radps`` already hold the commands in effect.
        dt: Step, s.

    Returns:
        The next state.
    """
    dtype = state.x_m.dtype
    dt = jnp.asarray(dt, dtype)
    v = ramp_toward(state.v_mps, state.v_want_mps, jnp.asarray(ACCEL_V_MPS2, dtype) * dt)
    w = ramp_toward(state.w_radps, state.w_want_radps, jnp.asarray(ACCEL_W_RADPS2, dtype) * dt)
    x = state.x_m + dt * jnp.cos(state.theta_rad) * v
    y = state.y_m + dt * jnp.sin(state.theta_rad) * v
    theta = state.theta_rad + dt * w
    # NumPy constants of the state's dtype (the same values; a kernel compiler gets them folded)
    pi = np.asarray(math.pi, dtype)
    half_pi = pi / np.asarray(2, dtype)
    theta = jnp.where(theta > half_pi, theta - pi, jnp.where(theta < -half_pi, theta + pi, theta))
    return RoverState(x, y, theta, v, w, state.v_want_mps, state.w_want_radps)
