"""Circuit controllers: a compiled circuit with its sensor encoding and motor read-out
(:mod:`wormjax.controllers.base`). Each task builds its own controller in its package under
:mod:`wormjax.tasks`."""

from wormjax.controllers.base import (
    CircuitController,
    build_controller,
    circuit_policy,
    controller_init,
    controller_step,
)

__all__ = [
    "CircuitController",
    "build_controller",
    "circuit_policy",
    "controller_init",
    "controller_step",
]
