"""The Pioneer 3-AT rover in MuJoCo / MJX: model files and its skid-steer command map.

The MJCF lives in ``robots/p3at/p3at.xml`` (the robot) and ``robots/parking_street/street.xml`` (the
parking scene that includes it); see the comments there for the datasheet figures used. Installed,
they are package data under ``wormjax/robots``; in a source checkout they are read from ``robots/``.

The parking environment (:mod:`wormjax.tasks.parking.env`) builds on this module.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wormjax.envs.mjcf import robots_dir

__all__ = [
    "WHEEL_RADIUS_M",
    "TRACK_M",
    "MAX_SPEED_MPS",
    "EFFECTIVE_TRACK_FACTOR",
    "robots_dir",
    "street_xml_path",
    "p3at_xml_path",
    "load_street_model",
    "wheel_speeds",
    "measure_response",
    "heading_rad",
]

WHEEL_RADIUS_M = 0.1075
"""Wheel radius: the datasheet's 215 mm wheels."""
TRACK_M = 0.40
"""Distance between the left and right wheels, m."""
MAX_SPEED_MPS = 0.7
"""Datasheet top speed, m/s."""
EFFECTIVE_TRACK_FACTOR = 6.0
"""Skid-steer track expansion factor chi (Mandow et al., IROS 2007: the wheels slip sideways, so a
skid-steer base turns as if its track were chi times wider). For the physical Pioneer 3-AT they
measured chi of about 1.5-2; in this MuJoCo model (sphere wheels, friction 0.8, soft contacts) the
measured yaw rate over 3 s of steady turning, as a fraction of the commanded one, was 0.14 at chi = 1
and 0.70-0.95 at chi = 6 for |w| <= 0.6 rad/s, v in [-0.3, 0.3] m/s (see docs/mjx_parking.md)."""


def p3at_xml_path() -> Path:
    return robots_dir() / "p3at" / "p3at.xml"


def street_xml_path() -> Path:
    return robots_dir() / "parking_street" / "street.xml"


def load_street_model():
    """The parking street scene as a ``mujoco.MjModel``."""
    import mujoco

    return mujoco.MjModel.from_xml_path(str(street_xml_path()))


def heading_rad(qpos, xp=np):
    """Heading (yaw about +z, rad) of the rover from its free joint's ``qpos`` (x, y, z, then the
    quaternion w, x, y, z); ``xp`` is the array module (``numpy`` or ``jax.numpy``)."""
    w, x, y, z = qpos[3], qpos[4], qpos[5], qpos[6]
    return xp.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def measure_response(
    v_grid_mps=np.linspace(-0.3, 0.3, 7),
    w_grid_radps=np.linspace(-0.6, 0.6, 9),
    seconds: float = 3.0,
) -> dict[str, np.ndarray]:
    """Steady-state response of the MuJoCo rover to constant (v, w) commands on open floor.

    For each command on the grid, drives for ``seconds`` (plain MuJoCo, the street's cars moved
    away) and measures over the second half the mean forward speed in the body frame (m/s) and the
    yaw rate (rad/s). Returns ``v_mps``, ``w_radps`` (the grids), ``forward_mps`` and ``yaw_radps``
    (shape (len(v), len(w))). The kinematic surrogate of the MJX parking task interpolates this table.
    """
    import mujoco

    m = load_street_model()
    for b in range(1, m.nbody):
        if m.body(b).name.startswith("car") or m.body(b).name == "obstacle":
            m.body_pos[b, 1] -= 50.0
    v_grid, w_grid = np.asarray(v_grid_mps, float), np.asarray(w_grid_radps, float)
    forward = np.zeros((v_grid.size, w_grid.size))
    yaw_rate = np.zeros_like(forward)
    n = int(round(seconds / m.opt.timestep))
    for i, v in enumerate(v_grid):
        for j, w in enumerate(w_grid):
            d = mujoco.MjData(m)
            d.ctrl[:] = wheel_speeds(v, w)
            yaws, xy = [], []
            for _ in range(n):
                mujoco.mj_step(m, d)
                yaws.append(heading_rad(d.qpos))
                xy.append(d.qpos[:2].copy())
            yaws, xy = np.unwrap(yaws)[n // 2 :], np.asarray(xy)[n // 2 :]
            yaw_rate[i, j] = (yaws[-1] - yaws[0]) / (m.opt.timestep * (len(yaws) - 1))
            step = np.diff(xy, axis=0) / m.opt.timestep
            forward[i, j] = np.mean(step[:, 0] * np.cos(yaws[:-1]) + step[:, 1] * np.sin(yaws[:-1]))
    return {"v_mps": v_grid, "w_radps": w_grid, "forward_mps": forward, "yaw_radps": yaw_rate}


def wheel_speeds(v_mps, w_radps, track_factor: float = EFFECTIVE_TRACK_FACTOR):
    """Skid-steer map: (linear m/s, angular rad/s) -> wheel angular speeds, rad/s, in actuator
    order (front left, rear left, front right, rear right), with the effective track
    ``track_factor * TRACK_M`` (:data:`EFFECTIVE_TRACK_FACTOR`). Works on NumPy and JAX arrays."""
    half_track = track_factor * TRACK_M / 2
    left = (v_mps - w_radps * half_track) / WHEEL_RADIUS_M
    right = (v_mps + w_radps * half_track) / WHEEL_RADIUS_M
    xp = np
    try:
        import jax.numpy as jnp

        if not isinstance(v_mps, (int, float, np.ndarray)) or not isinstance(
            w_radps, (int, float, np.ndarray)
        ):
            xp = jnp
    except ImportError:  # pragma: no cover
        pass
    return xp.stack([left, left, right, right], axis=-1)
