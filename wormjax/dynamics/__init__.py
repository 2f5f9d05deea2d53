"""Pure-JAX dynamics of LTC circuits (Eq. 1 of the paper)."""

from wormjax.dynamics.fused import fused_simulate
from wormjax.dynamics.ltc import (
    AGGREGATIONS,
    SIGMOIDS,
    SOLVERS,
    Solver,
    clamp_constants,
    force_inputs,
    ltc_step,
    reset_potentials,
    shared_sigmoid_problems,
    sigmoid_conductance,
    simulate,
    vector_field,
)

__all__ = [
    "AGGREGATIONS",
    "SIGMOIDS",
    "SOLVERS",
    "Solver",
    "clamp_constants",
    "force_inputs",
    "fused_simulate",
    "ltc_step",
    "reset_potentials",
    "shared_sigmoid_problems",
    "sigmoid_conductance",
    "simulate",
    "vector_field",
]
