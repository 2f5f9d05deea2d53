"""The park binding of the authors' parking networks: which neurons are the sensory, pulse and
motor neurons, and how the held pose becomes sensory potentials (shared/reference/README.md, "The
parking interface")."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wormjax.circuit.circuit import Circuit, Role
from wormjax.circuit.compiled import CircuitStructure
from wormjax.dynamics.maps import MotorChannel, MotorMap, SensorMap

__all__ = [
    "PARK_SENSOR_MAP",
    "ParkBinding",
    "PARK_BINDING",
    "park_binding_problems",
    "bind_park",
    "input_order",
]

_F32 = np.float32
PARK_SENSOR_MAP = SensorMap(
    gain_mv=(35.0, 35.0, float(_F32(70.0) / _F32(np.pi / 2))),
    offset_mv=(-70.0, -70.0, -70.0),
)
"""Held x (m), y (m), theta (rad) -> mV: Vx = 35 x - 70, Vy = 35 y - 70, Vtheta = 70/(pi/2) theta - 70.

The authors map [0, 2 m] and [0, pi/2 rad] onto [-70, 0] mV; the theta gain is formed in float32 as
their code does (44.56338 mV/rad)."""


@dataclass(frozen=True)
class ParkBinding:
    """Which neurons of a parking network talk to the rover (the authors' "park" binding).

    Attributes:
        x, y, theta: Sensory neurons of the held pose.
        pulse: Start-pulse neuron.
        forward: Motor neuron of the speed command.
        turn_plus, turn_minus: Motor neurons of the positive / negative turn command.
        reference: Neurons that must be constant (the -20 mV reference neurons; modelred*: only 2).
    """

    x: int = 1
    y: int = 9
    theta: int = 10
    pulse: int = 7
    forward: int = 8
    turn_plus: int = 11
    turn_minus: int = 12
    reference: tuple[int, ...] = (2,)

    @property
    def motor_map(self) -> MotorMap:
        """v = clip(0.004 V_fwd + 0.24, 0, 0.16) m/s; w = clip(0.006 V+ + 0.36, 0, 0.18) - same(V-).

        The authors' ``RobotInterface::Actuate``: -60 mV -> 0 and -20 mV -> 0.16 m/s for the speed,
        -60 mV -> 0 and -30 mV -> 0.18 rad/s for each turn neuron.
        """
        return MotorMap(
            channels=(
                MotorChannel.bounded_affine(self.forward, 0, -60.0, -20.0, 0.0, 0.16),
                MotorChannel.bounded_affine(self.turn_plus, 1, -60.0, -30.0, 0.0, 0.18, +1.0),
                MotorChannel.bounded_affine(self.turn_minus, 1, -60.0, -30.0, 0.0, 0.18, -1.0),
            ),
            n_actions=2,
        )

    @property
    def names(self) -> dict[int, tuple[str, Role]]:
        return {
            self.x: ("sense_x", Role.SENSORY),
            self.y: ("sense_y", Role.SENSORY),
            self.theta: ("sense_theta", Role.SENSORY),
            self.pulse: ("start_pulse", Role.PULSE),
            self.forward: ("motor_forward", Role.MOTOR),
            self.turn_plus: ("motor_turn_plus", Role.MOTOR),
            self.turn_minus: ("motor_turn_minus", Role.MOTOR),
        }


PARK_BINDING = ParkBinding()


def park_binding_problems(circuit: Circuit, binding: ParkBinding = PARK_BINDING) -> list[str]:
    """Why ``circuit`` cannot be driven through ``binding`` (empty if it can)."""
    problems = []
    for i, (label, _) in binding.names.items():
        if i >= circuit.n_neurons:
            problems.append(f"{label} neuron {i} does not exist ({circuit.n_neurons} neurons)")
        elif circuit.neurons[i].role is Role.CONSTANT:
            problems.append(f"{label} neuron {i} is a constant neuron")
    for i in binding.reference:
        if i >= circuit.n_neurons or circuit.neurons[i].role is not Role.CONSTANT:
            problems.append(f"reference neuron {i} is not a constant neuron")
    return problems


def bind_park(circuit: Circuit, binding: ParkBinding = PARK_BINDING) -> Circuit:
    """A copy of ``circuit`` with the park binding's roles and names on its interface neurons.

    Raises:
        ValueError: If the circuit does not have the park binding (lists why).
    """
    problems = park_binding_problems(circuit, binding)
    if problems:
        raise ValueError(
            f"Network {circuit.name!r} does not have the park binding: " + "; ".join(problems)
        )
    for i, (name, role) in binding.names.items():
        circuit = circuit.replace_neuron(i, name=name, role=role)
    return circuit


def input_order(structure: CircuitStructure, binding: ParkBinding) -> np.ndarray:
    """Positions in ``structure.inputs`` of x, y, theta, pulse."""
    try:
        return np.array(
            [
                structure.inputs.index(i)
                for i in (binding.x, binding.y, binding.theta, binding.pulse)
            ]
        )
    except ValueError:
        raise ValueError(
            "The compiled circuit's inputs do not include the park binding's neurons; "
            "compile the circuit returned by bind_park()."
        ) from None
