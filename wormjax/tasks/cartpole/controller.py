"""The cart-pole controller: a circuit built by the five design rules (paper Sec. V).

Why the design rules and not the tap-withdrawal (TW) circuit that the same authors' earlier work
(Hasani, Lechner et al., arXiv 1809.04423) re-purposed for the cart-pole: the TW circuit's wiring
(which neurons synapse onto which, with which synapse type and polarity) is neither in this
repository nor in the paper it follows, and a wiring written from memory would not be the TW
circuit. The design rules are here, and balancing has the structure they ask for: two mutually
exclusive primitives (push the cart toward +x, toward -x), each with one trigger condition.

Layers, input to output (:func:`cartpole_task_description`, :func:`cartpole_circuit`):

* **8 sensory neurons** (rule 4): the positive and negative parts of the four observations
  (:data:`SENSORS`, :func:`cartpole_sensors`): ``x+`` = max(x, 0), ``x-`` = max(-x, 0), and so on
  for the cart velocity, the pole angle and its rate. Each is forced to -70 mV at 0 and -20 mV at
  its :data:`FULL_SCALE` (clipped above).
* **2 upper interneurons** (rule 2), one trigger each: ``lean_right`` (the state asks for a push
  toward +x: the pole leans or falls toward +x, or the cart is right of the centre or moving right,
  which a push right first corrects by tipping the pole back, as a linear-quadratic regulator of
  the cart-pole does) and ``lean_left``, its mirror. Rule 4 couples (gap junctions) each trigger to
  the four sensors of its side: the trigger's potential is a weighted mean of theirs, the weights
  the trainable gap conductances.
* **2 command neurons** (rule 1): ``push_right`` and ``push_left``, mutually exclusive (a selection
  operator: mutual inhibition); each trigger excites its command (rule 2).
* **2 motor neurons** (rule 5): ``right`` and ``left``, an antagonistic pair of the force on the
  cart (force = right - left, :data:`MOTOR_RANGES`); each command excites its own motor and
  inhibits the other.

14 neurons, 16 synapses (8 gap junctions, 8 chemical), 16 trainable parameters: the synaptic
weights. Hand-set (fixed before training): the sensors' full scales, the motor read-out, and the
chemical synapses' thresholds and slopes (:data:`GRADED_SYNAPSE`: graded rather than the default
steep switch at -40 mV, so a small lean gives a small push; balancing is a servo, not a sequence).
"""

from __future__ import annotations

import jax.numpy as jnp

from wormjax.circuit.circuit import Circuit
from wormjax.controllers.base import CircuitController, build_controller
from wormjax.design import build_circuit
from wormjax.design.task import Action, Observation, Relation, TaskDescription, Trigger
from wormjax.dynamics.ltc import Solver
from wormjax.tasks.cartpole.env import CTRL_DT_S, MAX_FORCE_N, OBS_NAMES, obs_index

__all__ = [
    "SENSORS",
    "FULL_SCALE",
    "INPUT_ENCODING",
    "MOTOR_RANGES",
    "GRADED_SYNAPSE",
    "cartpole_sensors",
    "cartpole_task_description",
    "cartpole_circuit",
    "make_controller",
]

_QUANTITIES = ("x", "x_dot", "angle", "angle_dot")
_OBS_OF = dict(zip(_QUANTITIES, OBS_NAMES, strict=True))
SENSORS = tuple(f"{q}{s}" for q in _QUANTITIES for s in ("+", "-"))
"""The sensory neurons, in the order of :func:`cartpole_sensors`."""

FULL_SCALE = {"x": 1.0, "x_dot": 1.0, "angle": 0.1, "angle_dot": 1.0}
"""Value of each quantity (m, m/s, rad, rad/s) at which its sensory neurons saturate (-20 mV)."""

INPUT_ENCODING = {
    f"{q}{s}": (i, 50.0 / FULL_SCALE[q], -70.0, FULL_SCALE[q])
    for i, (q, s) in enumerate((q, s) for q in _QUANTITIES for s in ("+", "-"))
}
"""Sensor index (:func:`cartpole_sensors`), gain mV per unit, offset mV, clip: -70 mV at 0, -20 mV
at :data:`FULL_SCALE`."""

MOTOR_RANGES = {
    # motor: (action, sign, V low mV, V high mV, output at V high)
    "right": (0, 1.0, -70.0, -50.0, MAX_FORCE_N),
    "left": (0, -1.0, -70.0, -50.0, MAX_FORCE_N),
}
"""Motor neuron -> the force on the cart, N: 0 at rest (-70 mV), :data:`MAX_FORCE_N` from -50 mV."""

GRADED_SYNAPSE = {"trigger": (-60.0, 0.2), "command": (-60.0, 0.2)}
"""(threshold mV, slope 1/mV) of the chemical synapses leaving the triggers and the commands."""


def cartpole_sensors(obs: jnp.ndarray) -> jnp.ndarray:
    """The 8 sensor values (:data:`SENSORS` order) from the observations
    (:data:`~wormjax.tasks.cartpole.env.OBS_NAMES`): positive and negative parts of x (m),
    x_dot (m/s), angle (rad) and angle_dot (rad/s), each >= 0."""
    values = jnp.stack([obs[obs_index(_OBS_OF[q])] for q in _QUANTITIES])
    return jnp.stack([jnp.maximum(values, 0.0), jnp.maximum(-values, 0.0)], axis=1).reshape(-1)


def cartpole_task_description() -> TaskDescription:
    """What the design rules build (module docstring)."""
    side = {"right": "+", "left": "-"}
    return TaskDescription(
        name="cartpole_controller",
        description="balance a pole on a cart: push toward the side the pole falls to",
        primitives=("push_right", "push_left"),
        relations=(Relation("exclusive", "push_right", "push_left"),),
        triggers=tuple(
            Trigger(
                f"lean_{d}",
                f"push_{d}",
                description=f"the state asks for a push toward {'+' if d == 'right' else '-'}x",
            )
            for d in side
        ),
        observations=tuple(
            Observation(
                f"{q}{s}",
                (f"lean_{d}",),
                description=f"{'positive' if s == '+' else 'negative'} part of {_OBS_OF[q]}",
            )
            for q in _QUANTITIES
            for d, s in side.items()
        ),
        actions=tuple(
            Action(
                d,
                excited_by=(f"push_{d}",),
                inhibited_by=(f"push_{o}",),
                description=f"force on the cart toward {'+' if d == 'right' else '-'}x",
            )
            for d, o in (("right", "left"), ("left", "right"))
        ),
    )


def cartpole_circuit() -> Circuit:
    """The controller circuit (module docstring): :func:`~wormjax.design.build_circuit` of
    :func:`cartpole_task_description`, its chemical synapses shaped by :data:`GRADED_SYNAPSE`.
    Every synaptic weight is trainable."""
    c = build_circuit(cartpole_task_description())
    for k, s in enumerate(c.synapses):
        if not s.kind.is_chemical:
            continue
        layer = "trigger" if c.neurons[s.pre].name.startswith("lean_") else "command"
        mu, sigma = GRADED_SYNAPSE[layer]
        c = c.replace_synapse(k, mu_mv=mu, sigma_per_mv=sigma)
    return c


def make_controller(
    circuit: Circuit | None = None, solver: Solver | None = None
) -> CircuitController:
    """Compile ``circuit`` (default :func:`cartpole_circuit`) with the cart-pole interface: the
    sensors of :func:`cartpole_sensors`, one action (force on the cart, N), a
    :data:`~wormjax.tasks.cartpole.env.CTRL_DT_S` tick, ``solver`` (default ``Solver()``)."""
    circuit = circuit if circuit is not None else cartpole_circuit()
    solver = Solver() if solver is None else solver
    return build_controller(
        circuit,
        INPUT_ENCODING,
        MOTOR_RANGES,
        1,
        dt_s=CTRL_DT_S,
        solver=solver,
        sensors=cartpole_sensors,
    )
