"""Controllers built from design operators for the simulated robots."""

from wormjax.controllers.parking import (
    ParkingController,
    controller_init,
    controller_sizes,
    controller_step,
    make_controller,
    parking_circuit,
)

__all__ = [
    "ParkingController",
    "controller_init",
    "controller_sizes",
    "controller_step",
    "make_controller",
    "parking_circuit",
]
