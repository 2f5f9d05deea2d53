"""The arm's observation vector (``ArmState.obs``): its names in order, and where a name is."""

from __future__ import annotations

from wormjax.envs.observations import name_index
from wormjax.tasks.arm.env import JOINTS

__all__ = [
    "JOINTS",
    "OBS_NAMES",
    "OBS_SIZE",
    "obs_index",
    "GRIP",
    "OBJECT",
    "PLACE_A",
    "PLACE_B",
    "AT_GRIP",
    "AT_OBJECT",
    "AT_PLACE_A",
    "AT_PLACE_B",
    "AT_GRASPED",
    "AT_TIME",
    "AT_OPENING",
]

OBS_NAMES = (
    *(f"q_{j}" for j in JOINTS),
    "gripper_opening",
    "grip_x",
    "grip_y",
    "grip_z",
    "object_x",
    "object_y",
    "object_z",
    "a_x",
    "a_y",
    "a_z",
    "b_x",
    "b_y",
    "b_z",
    "grasped",
    "time",
)
OBS_SIZE = len(OBS_NAMES)
GRIP = ("grip_x", "grip_y", "grip_z")
"""The grip point (m)."""
OBJECT = ("object_x", "object_y", "object_z")
"""The cube's centre (m)."""
PLACE_A = ("a_x", "a_y", "a_z")
"""Where the cube starts (m)."""
PLACE_B = ("b_x", "b_y", "b_z")
"""Where it is to be placed (m)."""


def obs_index(wanted: str | tuple[str, ...]):
    """Where the observations ``wanted`` are (:func:`wormjax.envs.observations.name_index`)."""
    return name_index(OBS_NAMES, wanted)


AT_GRIP, AT_OBJECT = obs_index(GRIP), obs_index(OBJECT)
AT_PLACE_A, AT_PLACE_B = obs_index(PLACE_A), obs_index(PLACE_B)
AT_GRASPED, AT_TIME, AT_OPENING = (
    obs_index("grasped"),
    obs_index("time"),
    obs_index("gripper_opening"),
)
"""Where the grip point, the cube, A and B (slices), the grasp flag, the time (s) and the gripper
opening (m) are."""
