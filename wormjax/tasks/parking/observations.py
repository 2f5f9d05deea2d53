"""The MJX street's observation vector (``EnvState.obs``): its names in order, and where a name is."""

from __future__ import annotations

from wormjax.envs.observations import name_index

__all__ = [
    "LIDAR",
    "SONAR",
    "OBS_NAMES",
    "OBS_SIZE",
    "SONAR_OBS",
    "FROM_FLAG_OBS",
    "obs_index",
]

LIDAR = tuple(f"lidar_{i}" for i in range(7))
"""The rangefinder sensors of the side LIDAR, in the MJCF."""
SONAR = ("sonar_rear_left", "sonar_rear_right")
"""The rear sonar sensors, in the MJCF."""
OBS_NAMES = (
    ("x_m", "y_m", "heading_rad")
    + tuple(f"{n}_m" for n in LIDAR + SONAR)
    + ("lidar_filtered_m", "spot_flag", "x_from_flag_m", "y_from_flag_m", "heading_from_flag_rad")
)
"""Names of the 17 observations, in order: pose from the start (m, m, rad), the seven LIDAR and two
sonar ranges (m), the filtered side range (m), the spot flag (0/1) and the pose from the flag."""
OBS_SIZE = len(OBS_NAMES)
SONAR_OBS = tuple(f"{n}_m" for n in SONAR)
"""The sonar ranges' observation names."""
FROM_FLAG_OBS = ("x_from_flag_m", "y_from_flag_m", "heading_from_flag_rad")
"""The pose relative to where the spot was flagged (m, m, rad)."""


def obs_index(wanted: str | tuple[str, ...]):
    """Where the observations ``wanted`` are in ``EnvState.obs`` (:func:`wormjax.envs.observations.name_index`)."""
    return name_index(OBS_NAMES, wanted)
