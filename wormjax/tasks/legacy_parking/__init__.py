"""The authors' legacy parking task: kinematic rover, park binding, closed loop and Eq. 2 cost."""

from wormjax.tasks.legacy_parking.binding import (
    PARK_BINDING,
    PARK_SENSOR_MAP,
    ParkBinding,
    bind_park,
    park_binding_problems,
)
from wormjax.tasks.legacy_parking.cost import point_cost, trajectory_cost
from wormjax.tasks.legacy_parking.loop import (
    TRAJECTORY_COLUMNS,
    LTCParkPolicy,
    ParkCarry,
    park_closed_loop,
    park_open_loop,
    park_rollout,
    park_table,
)
from wormjax.tasks.legacy_parking.rover import (
    ACCEL_V_MPS2,
    ACCEL_W_RADPS2,
    RoverState,
    rover_init,
    rover_step,
)
from wormjax.tasks.legacy_parking.schedule import DT_S, ParkSchedule, park_schedule
from wormjax.tasks.legacy_parking.trace import ReferenceTrace, parse_trace, read_trace

__all__ = [
    "ACCEL_V_MPS2",
    "ACCEL_W_RADPS2",
    "DT_S",
    "PARK_BINDING",
    "PARK_SENSOR_MAP",
    "TRAJECTORY_COLUMNS",
    "ParkBinding",
    "LTCParkPolicy",
    "ParkCarry",
    "park_closed_loop",
    "park_open_loop",
    "ParkSchedule",
    "ReferenceTrace",
    "RoverState",
    "bind_park",
    "park_binding_problems",
    "park_rollout",
    "park_schedule",
    "park_table",
    "point_cost",
    "trajectory_cost",
    "parse_trace",
    "read_trace",
    "rover_init",
    "rover_step",
]
