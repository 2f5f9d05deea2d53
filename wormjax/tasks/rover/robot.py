"""The skid-steer Pioneer 3-AT of ``robots/p3at_skid``: model loading, command map, pose helpers.

The turn comes only from the wheels' friction on the ground: :func:`wheel_speeds` maps a command
(v m/s, w rad/s) to wheel speeds with the REAL track :data:`TRACK_M` and no correction factor, so
the yaw rate reached is lower than the commanded one (skid); ``benchmarks/p3at_conditioning.py``
measures by how much (see ``docs/rover.md``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wormjax.envs.mjcf import robots_dir

__all__ = [
    "WHEEL_RADIUS_M",
    "TRACK_M",
    "WHEEL_BASE_M",
    "BODY_SIZE_M",
    "MASS_KG",
    "MAX_SPEED_MPS",
    "MAX_YAW_RATE_RADPS",
    "ACTUATOR_ORDER",
    "p3at_xml_path",
    "scene_xml_path",
    "load_model",
    "wheel_speeds",
    "heading_rad",
    "pose",
    "yaw_quat",
]

WHEEL_RADIUS_M = 0.1075
"""Wheel radius: the datasheet's 215 mm wheels."""
TRACK_M = 0.40
"""Distance between the left and right wheel centres, m (datasheet drawings)."""
WHEEL_BASE_M = 0.268
"""Distance between the front and rear axles, m."""
BODY_SIZE_M = (0.508, 0.497, 0.277)
"""Datasheet body size, length x width x height, m (the chassis collision box has this footprint)."""
MASS_KG = 12.0
"""Datasheet mass, kg."""
MAX_SPEED_MPS = 0.7
"""Datasheet top speed, m/s."""
MAX_YAW_RATE_RADPS = float(np.deg2rad(140.0))
"""Datasheet top rotation speed, 140 deg/s."""
ACTUATOR_ORDER = ("wheel_front_left", "wheel_rear_left", "wheel_front_right", "wheel_rear_right")
"""The model's actuators (wheel velocity servos, rad/s), in order."""


def p3at_xml_path() -> Path:
    """The robot alone (``robots/p3at_skid/p3at.xml``)."""
    return robots_dir() / "p3at_skid" / "p3at.xml"


def scene_xml_path() -> Path:
    """The robot on an open floor (``robots/p3at_skid/scene.xml``)."""
    return robots_dir() / "p3at_skid" / "scene.xml"


def load_model(path: str | Path | None = None):
    """A ``mujoco.MjModel`` of the robot on an open floor (or of the MJCF at ``path``)."""
    import mujoco

    return mujoco.MjModel.from_xml_path(str(path if path is not None else scene_xml_path()))


def _xp(*arrays):
    for a in arrays:
        if not isinstance(a, (int, float, np.ndarray, np.generic)):
            import jax.numpy as jnp

            return jnp
    return np


def wheel_speeds(v_mps, w_radps, track_m: float = TRACK_M):
    """Skid-steer command map: (forward m/s, yaw rate rad/s, + = left turn) -> wheel angular
    speeds (rad/s) in :data:`ACTUATOR_ORDER`, with the real track and no correction factor:
    ``left = (v - w * track / 2) / r``, ``right = (v + w * track / 2) / r``. NumPy or JAX arrays;
    the last axis of the result is the 4 wheels."""
    xp = _xp(v_mps, w_radps)
    left = (v_mps - w_radps * track_m / 2) / WHEEL_RADIUS_M
    right = (v_mps + w_radps * track_m / 2) / WHEEL_RADIUS_M
    return xp.stack([left, left, right, right], axis=-1)


def heading_rad(qpos, xp=None):
    """Heading (yaw about +z, rad, in (-pi, pi]) from the free joint's ``qpos`` (x, y, z, then the
    quaternion w, x, y, z; extra trailing entries are ignored; leading batch axes allowed)."""
    xp = xp or _xp(qpos)
    w, x, y, z = qpos[..., 3], qpos[..., 4], qpos[..., 5], qpos[..., 6]
    return xp.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def pose(qpos, xp=None):
    """Planar pose (x m, y m, heading rad) from ``qpos``; the last axis of the result is 3."""
    xp = xp or _xp(qpos)
    return xp.stack([qpos[..., 0], qpos[..., 1], heading_rad(qpos, xp)], axis=-1)


def yaw_quat(theta, xp=None):
    """Quaternion (w, x, y, z) of a rotation by ``theta`` about +z (for setting start poses)."""
    xp = xp or _xp(theta)
    zero = xp.zeros_like(theta)
    return xp.stack([xp.cos(theta / 2), zero, zero, xp.sin(theta / 2)], axis=-1)
