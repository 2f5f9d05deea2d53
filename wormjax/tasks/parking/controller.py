"""The MJX rover's parking controller: the three circuits of paper Fig. 3, joined into one network.

* **Spot locator** (Fig. 3D): a constant drive neuron excites the ``search`` command neuron, which
  excites the ``forward`` motor neuron; the ``spot_found`` pulse neuron (forced from the
  environment's spot flag: the LIDAR after the rank-order FIR filter, thresholded) inhibits
  ``search``, so the rover drives forward until the filtered LIDAR flags a spot, and the same pulse
  starts the trajectory circuit. While it searches, ``search`` inhibits the trajectory circuit's six
  command neurons (the parking agent waits). Fixed weights.
* **Parking trajectory** (Fig. 3B/C): built by the five design rules from
  ``wormjax/data/designs/mjx_parking_trajectory.toml`` (six command neurons in sequence, one upper
  interneuron per trigger gated by a parameter neuron, x / y / theta / theta_back sensors from the
  flag pose,
  motors ``backward``, ``yaw_left``, ``yaw_right``). Its synaptic weights are the trainable
  parameters.
* **Rear collision avoidance** (Fig. 3E): the two rear sonar sensory neurons inhibit ``backward``
  (inhibition DO); a sonar neuron depolarises as its range falls below 0.5 m. Fixed weights.

The network's interface (:data:`INPUT_ENCODING`, ``_MOTOR_RANGES``):

================  =======================  ====================================================
neuron            observation              potential, mV
================  =======================  ====================================================
x                 x from the flag, m       -70 - 250 x   (backing up 0.13 m: about -38)
y                 y from the flag, m       -70 - 50 y    (1 m into the spot: -20)
theta             heading from flag, rad   -70 + 31.83 theta (pi/2: -20)
theta_back        heading from flag, rad   -20 - 31.83 theta (pi/2 - theta, turned back: -20)
sonar_left/right  rear range r, m          -20 - 100 min(r, 0.5) (0.5 m and more: -70)
spot_found        spot flag (0/1)          -70 + 50 flag
================  =======================  ====================================================

Actions: v = forward - backward (m/s), w = yaw_left - yaw_right (rad/s), each channel the
authors' bounded affine map of its motor neuron (``_MOTOR_RANGES``).
"""

from __future__ import annotations

import dataclasses
from importlib import resources

import jax
import jax.numpy as jnp
import numpy as np

from wormjax.circuit.circuit import Circuit, Role
from wormjax.circuit.compiled import CircuitParams, count_trainable, trainable_mask
from wormjax.controllers.base import (
    CircuitController,
    build_controller,
    circuit_policy,
    controller_init,
    controller_step,
)
from wormjax.design import build_circuit, compose, excitation, inhibition, load_task
from wormjax.dynamics.ltc import Solver
from wormjax.rollout import Simulator, rollout
from wormjax.tasks.parking.observations import OBS_SIZE, SONAR_OBS, obs_index
from wormjax.tasks.parking.reference import PRIMITIVES, SEARCH_SPEED_MPS

__all__ = [
    "INPUT_ENCODING",
    "DT_S",
    "trajectory_design_path",
    "trajectory_circuit",
    "locator_circuit",
    "avoidance_circuit",
    "parking_circuit",
    "ParkingController",
    "make_controller",
    "controller_init",
    "controller_step",
    "settle",
    "SETTLE_TICKS",
    "searching_obs",
    "controller_sizes",
]

DT_S = 0.01
"""Network tick, s (the environment's control period)."""

INPUT_ENCODING: dict[str, tuple[int, float, float, float]] = {
    # name: (observation index, gain mV per unit, offset mV, clip of the observation above)
    "x": (14, -250.0, -70.0, np.inf),
    "y": (15, -50.0, -70.0, np.inf),
    "theta": (16, 100.0 / np.pi, -70.0, np.inf),
    "theta_back": (16, -100.0 / np.pi, -20.0, np.inf),
    "sonar_left": (10, -100.0, -20.0, 0.5),
    "sonar_right": (11, -100.0, -20.0, 0.5),
    "spot_found": (13, 50.0, -70.0, np.inf),
}
"""How each input neuron is forced from the observations (:data:`wormjax.tasks.parking.env.OBS_NAMES`)."""

_MOTOR_RANGES = {
    # motor: (action, sign, V low mV, V high mV, output at V high)
    "forward": (0, 1.0, -70.0, -40.0, SEARCH_SPEED_MPS),
    "backward": (0, -1.0, -70.0, -30.0, 0.3),
    "yaw_left": (1, 1.0, -70.0, -30.0, 0.6),
    "yaw_right": (1, -1.0, -70.0, -30.0, 0.6),
}


def trajectory_design_path():
    """The trajectory circuit's task description (TOML) shipped with wormjax."""
    return resources.files("wormjax.data").joinpath("designs", "mjx_parking_trajectory.toml")


def trajectory_circuit() -> Circuit:
    """The parking-trajectory circuit, by the five design rules (trainable weights)."""
    return build_circuit(load_task(str(trajectory_design_path())))


def _fixed(circuit: Circuit) -> Circuit:
    return circuit.with_synapses(
        dataclasses.replace(s, trainable=frozenset()) for s in circuit.synapses
    )


def locator_circuit() -> Circuit:
    """The spot-locator circuit (fixed weights; module docstring)."""
    c = Circuit(name="spot_locator")
    c = c.add_neuron("spot_found", Role.PULSE, rule=3, origin="the spot detector's flag")
    c = c.add_neuron(
        "p_search", Role.CONSTANT, clamp_mv=-20.0, rule=3, origin="parameter neuron at -20 mV"
    )
    c = c.add_neuron("search", Role.COMMAND, rule=1, origin="command neuron of primitive 'search'")
    c = c.add_neuron("forward", Role.MOTOR, rule=5, origin="forward speed")
    c = excitation(c, "p_search", "search", 1.0, rule=2, reason="search until a spot is found")
    c = inhibition(c, "spot_found", "search", 2.0, rule=2, reason="a found spot ends the search")
    c = excitation(c, "search", "forward", 1.0, rule=5, reason="searching drives forward")
    # the parking circuit waits for the spot: searching holds its command neurons off
    for p in PRIMITIVES:
        c = c.add_neuron(p, Role.COMMAND, rule=1, origin=f"command neuron of primitive {p!r}")
        c = inhibition(c, "search", p, 2.0, rule=1, reason=f"{p!r} waits until the search ends")
    return _fixed(c)


def avoidance_circuit() -> Circuit:
    """The rear collision-avoidance circuit (fixed weights; module docstring)."""
    c = Circuit(name="rear_collision_avoidance")
    for side in ("left", "right"):
        c = c.add_neuron(
            f"sonar_{side}", Role.SENSORY, rule=4, origin=f"rear {side} sonar range, m"
        )
    c = c.add_neuron("backward", Role.MOTOR, rule=5, origin="reverse speed")
    for side in ("left", "right"):
        c = inhibition(
            c,
            f"sonar_{side}",
            "backward",
            6.0,
            rule=5,
            reason="an obstacle close behind stops reversing",
        )
    return _fixed(c)


def parking_circuit() -> Circuit:
    """The whole controller: trajectory, spot locator and collision avoidance joined by name."""
    return compose(
        trajectory_circuit(), locator_circuit(), avoidance_circuit(), name="mjx_parking_controller"
    )


ParkingController = CircuitController
"""The parking controller's type (a :class:`~wormjax.controllers.base.CircuitController`)."""


def make_controller(
    circuit: Circuit | None = None, solver: Solver | None = None
) -> ParkingController:
    """Compile ``circuit`` (default :func:`parking_circuit`) with the parking interface.

    Args:
        circuit: The parking circuit (default :func:`parking_circuit`).
        solver: The LTC solver (default ``Solver()``).

    Raises:
        ValueError: If an input neuron has no encoding or a motor neuron no read-out.
    """
    circuit = circuit if circuit is not None else parking_circuit()
    solver = Solver() if solver is None else solver
    return build_controller(circuit, INPUT_ENCODING, _MOTOR_RANGES, 2, dt_s=DT_S, solver=solver)


SETTLE_TICKS = 100
"""Ticks of searching :func:`settle` runs before an episode that starts at the spot."""


def searching_obs(dtype=jnp.float32) -> jax.Array:
    """The observations while searching at the start: no flag, pose 0, sonars clear (3 m), shape
    (17,)."""
    return jnp.zeros((OBS_SIZE,), dtype).at[obs_index(SONAR_OBS)].set(3.0)


def settle(
    controller: ParkingController, params: CircuitParams, ticks: int = SETTLE_TICKS
) -> jax.Array:
    """Potentials after ``ticks`` ticks of searching at the start (:func:`searching_obs`): the state
    the network is in when a spot is flagged. Used where an episode starts at the spot."""
    obs = searching_obs(params.w.dtype)
    at_start = Simulator(reset=None, step=lambda s, action: s, observe=lambda s: obs)
    return rollout(at_start, circuit_policy(controller, params), None, ticks).policy_state


def controller_sizes(controller: ParkingController) -> dict[str, int]:
    """Neurons, synapses and trainable parameters of the whole controller and of the trajectory
    circuit (the paper's Fig. 3B network: 39 neurons, 49 trainable parameters)."""
    traj = trajectory_circuit()
    return {
        "neurons": controller.circuit.n_neurons,
        "synapses": controller.circuit.n_synapses,
        "trainable": count_trainable(controller.mask),
        "trajectory_neurons": traj.n_neurons,
        "trajectory_synapses": traj.n_synapses,
        "trajectory_trainable": count_trainable(trainable_mask(traj)),
    }
