"""The kinematic surrogate of the MJX rover on the parking street (issue 5), from the spot flag on.

A unicycle whose forward speed and yaw rate are the MJX rover's measured steady-state response to
the commanded (v, w), bilinearly interpolated from the table ``wormjax/data/p3at_response.npz``
(:func:`wormjax.tasks.parking.p3at.measure_response`: the skid-steer base's yaw rate is a strongly
non-linear function of the command); no obstacles, sonars read their cutoff; scored by the same
Eq. 2 cost against the same reference as :mod:`wormjax.tasks.parking.env`. Pure functions of scalars and
small arrays: vmap for batches. :func:`wormjax.tasks.parking.task.kinematic_rollout` runs the
controller on it, :class:`wormjax.tasks.parking.brax_env.BraxSurrogateParkingEnv` puts it behind Brax's
interface.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from wormjax.tasks.legacy_parking.cost import point_cost
from wormjax.tasks.parking.observations import FROM_FLAG_OBS, OBS_SIZE, SONAR_OBS, obs_index

__all__ = [
    "rover_response",
    "SURROGATE_NOMINAL",
    "surrogate_obs",
    "surrogate_step",
    "surrogate_point_cost",
    "surrogate_variants",
]


def _response_table():
    from importlib import resources

    path = resources.files("wormjax.data").joinpath("p3at_response.npz")
    with resources.as_file(path) as p:
        table = np.load(p)
        return {k: np.asarray(table[k], np.float32) for k in table.files}


_RESPONSE = _response_table()


def rover_response(v_mps: jax.Array, w_radps: jax.Array) -> tuple[jax.Array, jax.Array]:
    """(forward m/s, yaw rate rad/s) of the MJX rover under the command (v, w): bilinear
    interpolation of the measured table, commands clipped to its range."""
    vg, wg = _RESPONSE["v_mps"], _RESPONSE["w_radps"]

    def coord(x, grid):
        x = jnp.clip(x, grid[0], grid[-1])
        return (x - grid[0]) / (grid[1] - grid[0])

    coords = jnp.stack([coord(v_mps, vg), coord(w_radps, wg)])[:, None]
    sample = lambda t: jax.scipy.ndimage.map_coordinates(jnp.asarray(t), coords, order=1)[0]  # noqa: E731
    return sample(_RESPONSE["forward_mps"]), sample(_RESPONSE["yaw_radps"])


SURROGATE_NOMINAL = np.array([1.0, 1.0, 0.0], np.float32)
"""The unperturbed surrogate variant: (yaw-rate factor, speed factor, sideways drift m/rad)."""


def surrogate_obs(pose: jax.Array) -> jax.Array:
    """The 17 observations the surrogate shows at ``pose`` (x m, y m, heading rad from the flag):
    the spot flagged, sonars clear (3 m), pose from the flag in entries 14-16, the rest 0."""
    return (
        jnp.zeros((OBS_SIZE,), pose.dtype)
        .at[obs_index(SONAR_OBS)]
        .set(3.0)
        .at[obs_index("spot_flag")]
        .set(1.0)
        .at[obs_index(FROM_FLAG_OBS)]
        .set(pose)
    )


def surrogate_step(
    pose: jax.Array, action: jax.Array, variant: jax.Array, dt_s: float = 0.01
) -> jax.Array:
    """One ``dt_s`` (s) tick of the surrogate: ``pose`` (3,) under the command ``action`` = (v m/s,
    w rad/s), through the measured response and ``variant`` (:func:`surrogate_variants`)."""
    speed, turn = rover_response(action[0], action[1])
    speed, turn = variant[1] * speed, variant[0] * turn
    side = variant[2] * turn  # m/s sideways (body frame, left positive)
    c, s = jnp.cos(pose[2]), jnp.sin(pose[2])
    return pose + dt_s * jnp.stack([speed * c - side * s, speed * s + side * c, turn])


def surrogate_point_cost(pose: jax.Array, since: jax.Array, reference: jax.Array, stride: int):
    """The Eq. 2 term due ``since`` ticks after the flag (every ``stride`` ticks; after the
    reference's end against its last pose), else 0."""
    n_points = reference.shape[0]
    ref = reference[jnp.clip(since // stride, 0, n_points - 1)]
    return jnp.where(since % stride == 0, point_cost(pose, ref[:2], ref[2], True), 0.0)


def surrogate_variants(n: int, seed: int) -> jax.Array:
    """``n`` kinematic-surrogate variants, shape (n, 3): (1, 1, 0) first, then yaw-rate factors
    U(0.85, 1.15), speed factors U(0.93, 1.07) and sideways drifts U(-0.04, 0.04) m/rad (the spread
    of the MJX rover's response seen across scenes and commands)."""
    key = jax.random.fold_in(jax.random.key(seed), 1)
    lo, hi = jnp.array([0.85, 0.93, -0.04]), jnp.array([1.15, 1.07, 0.04])
    rand = jax.random.uniform(key, (max(n - 1, 0), 3), minval=lo, maxval=hi)
    return jnp.concatenate([jnp.asarray(SURROGATE_NOMINAL)[None], rand])[:n]
