"""A circuit compiled with a robot interface: how observations force its input neurons and how its
motor neurons become actions. One concept for every controller (the rover's, the arm's).

* Inputs: each input neuron (sensory or pulse) is forced to ``gain * min(value, clip) + offset`` mV,
  where ``value`` is entry ``index`` of the sensor vector; the sensor vector is the observation
  vector itself, or ``sensors(obs)`` where the controller has a sensor function (e.g. the arm's
  positive and negative parts of its position errors).
* Outputs: each motor neuron drives one action channel through the authors' bounded affine map;
  channels of one action add (antagonistic pairs: one with sign +1, one with -1).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import jax
import jax.numpy as jnp

from wormjax.circuit.circuit import Circuit
from wormjax.circuit.compiled import (
    CircuitParams,
    CircuitStructure,
    compile_circuit,
    trainable_mask,
)
from wormjax.dynamics.ltc import Solver, ltc_step, reset_potentials
from wormjax.dynamics.maps import MotorChannel, MotorMap, decode_motors
from wormjax.rollout import Policy

__all__ = [
    "CircuitController",
    "build_controller",
    "controller_init",
    "controller_step",
    "circuit_policy",
]


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class CircuitController:
    """A compiled controller.

    Attributes:
        params: Compiled parameters (the template the trainable vector is written into).
        mask: Which entries of ``params`` are trainable.
        structure: Static wiring.
        circuit: The circuit (static, for drawing and saving).
        input_obs, input_gain, input_offset, input_clip: Per input neuron (``structure.inputs``
            order): sensor index, gain (mV per unit), offset (mV), clip of the sensor value.
        motor_map: Motor neurons -> actions.
        dt_s: Network tick, s (the environment's control period).
        solver: The LTC solver.
        sensors: ``obs -> sensor vector``, or None (the observations themselves).
    """

    params: CircuitParams
    mask: CircuitParams
    structure: CircuitStructure = dataclasses.field(metadata=dict(static=True))
    circuit: Circuit = dataclasses.field(metadata=dict(static=True))
    input_obs: tuple[int, ...] = dataclasses.field(metadata=dict(static=True))
    input_gain: tuple[float, ...] = dataclasses.field(metadata=dict(static=True))
    input_offset: tuple[float, ...] = dataclasses.field(metadata=dict(static=True))
    input_clip: tuple[float, ...] = dataclasses.field(metadata=dict(static=True))
    motor_map: MotorMap = dataclasses.field(metadata=dict(static=True))
    dt_s: float = dataclasses.field(default=0.01, metadata=dict(static=True))
    solver: Solver = dataclasses.field(default=Solver(), metadata=dict(static=True))
    sensors: Callable | None = dataclasses.field(default=None, metadata=dict(static=True))


def build_controller(
    circuit: Circuit,
    encoding: Mapping[str, tuple[int, float, float, float]],
    motor_ranges: Mapping[str, tuple[int, float, float, float, float]],
    n_actions: int,
    *,
    dt_s: float = 0.01,
    solver: Solver = Solver(),
    sensors: Callable | None = None,
) -> CircuitController:
    """Compile ``circuit`` with an interface.

    Args:
        circuit: The network.
        encoding: Input neuron name -> (sensor index, gain mV per unit, offset mV, clip).
        motor_ranges: Motor neuron name -> (action index, sign, V low mV, V high mV, output at V
            high); the output is 0 at V low.
        n_actions: Length of the action vector.
        dt_s: Network tick, s.
        solver: The LTC solver.
        sensors: ``obs -> sensor vector`` (default: the observations).

    Raises:
        ValueError: If an input neuron has no encoding or a motor neuron no read-out (naming it).
    """
    structure, params = compile_circuit(circuit)
    names = structure.names

    def lookup(neurons, table, what):
        missing = [names[i] for i in neurons if names[i] not in table]
        if missing:
            raise ValueError(f"{circuit.name}: {what} {missing[0]!r}; known: {sorted(table)}")
        return [table[names[i]] for i in neurons]

    enc = lookup(structure.inputs, encoding, "no encoding for input neuron")
    channels = [
        MotorChannel.bounded_affine(i, action, lo, hi, 0.0, out, sign)
        for i, (action, sign, lo, hi, out) in zip(
            structure.motor, lookup(structure.motor, motor_ranges, "no read-out for motor neuron")
        )
    ]
    return CircuitController(
        params=params,
        mask=trainable_mask(circuit),
        structure=structure,
        circuit=circuit,
        input_obs=tuple(int(e[0]) for e in enc),
        input_gain=tuple(float(e[1]) for e in enc),
        input_offset=tuple(float(e[2]) for e in enc),
        input_clip=tuple(float(e[3]) for e in enc),
        motor_map=MotorMap(tuple(channels), n_actions),
        dt_s=float(dt_s),
        solver=solver,
        sensors=sensors,
    )


def controller_init(controller: CircuitController, params: CircuitParams) -> jax.Array:
    """Reset potentials, mV, shape (neurons,)."""
    return reset_potentials(controller.structure, params)


def controller_step(
    controller: CircuitController, params: CircuitParams, v_mv: jax.Array, obs: jax.Array
) -> tuple[jax.Array, jax.Array]:
    """One network tick: (potentials (neurons,) mV, observations) -> (potentials, actions
    (n_actions,))."""
    values = obs if controller.sensors is None else controller.sensors(obs)
    values = jnp.minimum(
        values[jnp.asarray(controller.input_obs)], jnp.asarray(controller.input_clip)
    )
    inputs = jnp.asarray(controller.input_gain) * values + jnp.asarray(controller.input_offset)
    v_mv = ltc_step(
        controller.structure,
        params,
        v_mv,
        inputs.astype(v_mv.dtype),
        controller.dt_s,
        controller.solver,
    )
    return v_mv, decode_motors(controller.motor_map, v_mv)


def circuit_policy(
    controller: CircuitController, params: CircuitParams, v0_mv: jax.Array | None = None
) -> Policy:
    """The controller with parameters ``params`` as a :class:`wormjax.rollout.Policy`: its state
    the potentials (mV), starting at ``v0_mv`` (default :func:`controller_init`)."""
    return Policy(
        init=lambda: controller_init(controller, params) if v0_mv is None else v0_mv,
        step=lambda v, obs: controller_step(controller, params, v, obs),
    )
