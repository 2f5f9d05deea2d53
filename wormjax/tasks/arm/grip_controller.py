"""The arm's pick-and-place controller (paper Sec. VIII, Fig. 4B), built with the design operators.

Layers, input to output, and the rule that adds each part:

* **14 sensory neurons** (rule 4): the grip point's position error to A (the cube's start) and to B
  (the place), each axis split into a positive and a negative part (``a_x+`` = max(A_x - grip_x, 0),
  ...: 12 neurons), the grasp flag and the gripper's opening (:data:`SENSORS`, :func:`arm_sensors`).
  They play the part of the paper's joint-angle sensors: each couples (gap junction) to two randomly
  chosen upper interneurons (the paper's attention sparsity; seeded by ``coupling_seed``).
* **5 upper interneurons** (rule 2), one trigger per primitive, fully connected among themselves
  (excitation both ways, as the paper's arm network): ``t_start`` (a parameter neuron: the task has
  begun), ``t_at_a`` (the A errors inhibit it: active when the grip is at A), ``t_grasped`` (the grasp
  flag), ``t_lifted`` (the grip is high above B, ``b_z-``, with the cube: ``grasped``), ``t_at_b``
  (the B errors inhibit it). Each is conditioned on a parameter neuron at -20 mV (rule 3).
* **5 command neurons** (rule 1) in sequence (sequencing DO: each excites the next, which inhibits
  it): ``reach_a`` -> ``grasp`` -> ``lift`` -> ``carry`` -> ``release``; every command persists
  (self-conservation) until its successor starts, and every later primitive inhibits the ones two
  or more steps before it (the start trigger stays on: ``reach_a`` must not restart).
* **12 servo interneurons** (rule 5's positive / negative correlations, made explicit): ``g_a_x+``
  ... pass the A error to the motor of its axis while the grip should go to A (``carry`` and
  ``release``, and ``lift``, inhibit them), ``g_b_...`` the B error while it should go to B
  (``reach_a``, ``grasp`` and ``lift`` inhibit them). This is the feedback that reaches randomised
  positions; the commands decide which target the arm servos to.
* **8 motor neurons** (rule 5): ``x+``, ``x-``, ``y+``, ``y-``, ``z+``, ``z-`` (antagonistic pairs
  of the grip point's velocity, :data:`MOTOR_RANGES`) and ``open`` / ``close`` (the gripper); every
  command synapses onto every motor neuron by excitation (dense, as the paper's), its designed ones
  at weight 1 and the others at ``dense_weight``.

The paper's network has 14 motor neurons (7 joints' antagonistic pairs). Here the motor layer drives
the grip point (the environment's ``"grip"`` action mode: the arm's closed-form inverse kinematics
turns the grip point's target into the 7 joint targets, with the hand kept pointing down), so 3
Cartesian pairs and the gripper pair: 8 motor neurons. The servo interneurons stand where the paper
has sensory pathways into the motor layer.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from wormjax.circuit.circuit import Circuit, Role, SynapseType
from wormjax.controllers.base import CircuitController, build_controller
from wormjax.design import coupling, excitation, inhibition, latched_sequence
from wormjax.dynamics.ltc import Solver
from wormjax.tasks.arm.observations import (
    AT_GRASPED,
    AT_GRIP,
    AT_OPENING,
    AT_PLACE_A,
    AT_PLACE_B,
)

__all__ = [
    "PRIMITIVES",
    "SENSORS",
    "MOTORS",
    "INPUT_ENCODING",
    "MOTOR_RANGES",
    "arm_sensors",
    "arm_circuit",
    "make_arm_controller",
]


PRIMITIVES = ("reach_a", "grasp", "lift", "carry", "release")
AXES = ("x", "y", "z")
_ERRORS = tuple(f"{t}_{k}{s}" for t in ("a", "b") for k in AXES for s in ("+", "-"))
SENSORS = (*_ERRORS, "grasped", "opening")
MOTORS = ("x+", "x-", "y+", "y-", "z+", "z-", "open", "close")
TRIGGERS = ("t_start", "t_at_a", "t_grasped", "t_lifted", "t_at_b")

ERROR_FULL_SCALE_M = 0.1
"""Position error at which an error sensor saturates (-20 mV), m."""

INPUT_ENCODING = {
    **{
        name: (i, 50.0 / ERROR_FULL_SCALE_M, -70.0, ERROR_FULL_SCALE_M)
        for i, name in enumerate(_ERRORS)
    },
    "grasped": (12, 50.0, -70.0, np.inf),
    "opening": (13, 50.0 / 0.03, -70.0, 0.03),
}
"""Sensor vector index (:func:`arm_sensors`), gain mV per unit, offset mV, clip: -70 mV at 0, -20 mV
at full scale (0.1 m of error; the grasp flag 1; the gripper open 0.03 m)."""

MAX_GRIP_SPEED_MPS = 0.15
MAX_GRIPPER_SPEED_MPS = 0.06
MOTOR_RANGES = {
    # motor: (action, sign, V low mV, V high mV, output at V high)
    "x+": (0, 1.0, -70.0, -20.0, MAX_GRIP_SPEED_MPS),
    "x-": (0, -1.0, -70.0, -20.0, MAX_GRIP_SPEED_MPS),
    "y+": (1, 1.0, -70.0, -20.0, MAX_GRIP_SPEED_MPS),
    "y-": (1, -1.0, -70.0, -20.0, MAX_GRIP_SPEED_MPS),
    "z+": (2, 1.0, -70.0, -20.0, MAX_GRIP_SPEED_MPS),
    "z-": (2, -1.0, -70.0, -20.0, MAX_GRIP_SPEED_MPS),
    "open": (3, 1.0, -70.0, -20.0, MAX_GRIPPER_SPEED_MPS),
    "close": (3, -1.0, -70.0, -20.0, MAX_GRIPPER_SPEED_MPS),
}
"""Motor neuron -> the ``"grip"`` action (grip-point velocity x, y, z m/s; gripper m/s)."""

_DESIGNED_MOTORS = {
    "reach_a": ("open",),
    "grasp": ("close",),
    "lift": ("z+", "close"),
    "carry": ("close",),
    "release": ("open",),
}
_SERVO_TARGET = {"a": ("reach_a", "grasp"), "b": ("carry", "release")}


def arm_sensors(obs: jnp.ndarray) -> jnp.ndarray:
    """The 14 sensor values (:data:`SENSORS` order) from the arm's observations
    (:data:`wormjax.tasks.arm.grip_env.OBS_NAMES`): positive and negative parts of A - grip and B - grip (m),
    the grasp flag, the gripper opening (m)."""
    grip = obs[AT_GRIP]
    errors = jnp.concatenate([obs[AT_PLACE_A] - grip, obs[AT_PLACE_B] - grip])
    parts = jnp.stack([jnp.maximum(errors, 0.0), jnp.maximum(-errors, 0.0)], axis=1).reshape(-1)
    return jnp.concatenate(
        [parts, obs[AT_GRASPED : AT_GRASPED + 1], obs[AT_OPENING : AT_OPENING + 1]]
    )


AT_TOLERANCE_M = 0.012
"""Position error below which a grip counts as at A (B): the trigger's inhibitory threshold, m."""
DESCEND_TOLERANCE_M = 0.015
"""Horizontal error above which the servo does not descend toward its target, m."""


def _error_mv(error_m: float) -> float:
    """An error sensor's potential at ``error_m`` (:data:`INPUT_ENCODING`), mV."""
    return -70.0 + 50.0 * error_m / ERROR_FULL_SCALE_M


def arm_circuit(coupling_seed: int = 0, dense_weight: float = 0.05) -> Circuit:
    """The controller circuit (module docstring). Every synapse is trainable.

    The design weights make it work before any training (the sequence and the servo follow from
    the LTC steady states, with the default leak 1 and synapse thresholds at -40 mV): a command is
    a latch (self-excitation 2: stable at -70 mV and at -23 mV) that switches on only when both its
    predecessor and its trigger are active (0.3 each; 0.44 is needed) and is switched off by its
    successor (inhibition 3). Triggers sit at -32 mV (their parameter neuron, coupling 3) unless their
    sensors inhibit them (the at-A / at-B triggers: any error above :data:`AT_TOLERANCE_M`), or are
    driven by their sensor (grasped; lifted: the grip 5.6 cm above the table). The servo gates pass
    their error through a graded synapse (threshold at 2 cm of error), the vertical gates only once
    the horizontal error is below :data:`DESCEND_TOLERANCE_M` (the arm moves level, then descends).
    """
    exc, inh, gap = SynapseType.EXCITATORY, SynapseType.INHIBITORY, SynapseType.GAP_JUNCTION
    c = Circuit(name="mjx_arm_controller")
    for s in SENSORS:
        c = c.add_neuron(s, Role.SENSORY, rule=4, origin=f"sensor {s}")
    for t in TRIGGERS:
        c = c.add_neuron(f"p_{t[2:]}", Role.CONSTANT, clamp_mv=-20.0, rule=3, origin="parameter")
    for t in TRIGGERS:
        c = c.add_neuron(t, Role.INTER, rule=2, origin=f"trigger {t}")
    for p in PRIMITIVES:
        c = c.add_neuron(p, Role.COMMAND, rule=1, origin=f"command neuron of primitive {p!r}")
    for target in ("a", "b"):
        for k in AXES:
            for sign in ("+", "-"):
                c = c.add_neuron(
                    f"g_{target}_{k}{sign}", Role.INTER, rule=5, origin="servo interneuron"
                )
    for m in MOTORS:
        c = c.add_neuron(m, Role.MOTOR, rule=5, origin=f"motor {m}")

    # Rules 1 and 2: the primitives in sequence, each a latch ended by its successor (a later one
    # also ends every earlier one: the start trigger stays on), each started by its trigger
    c = latched_sequence(c, PRIMITIVES, TRIGGERS, w_back=3.0, w_end=3.0)
    # Rule 2: fully connected triggers
    for t in TRIGGERS:
        for u in TRIGGERS:
            if t != u:
                c = excitation(
                    c, t, u, 0.02, rule=2, reason="upper interneurons are fully connected"
                )
    # Rule 3: triggers conditioned on their parameter neurons
    for t in TRIGGERS:
        w = 3.0 if t in ("t_start", "t_at_a", "t_at_b") else 0.3
        c = coupling(c, f"p_{t[2:]}", t, w, rule=3, reason=f"{t!r} is conditioned on its parameter")
    # Rule 4: sensory pathways into the triggers
    at_mv = _error_mv(AT_TOLERANCE_M)
    for target, trigger in (("a", "t_at_a"), ("b", "t_at_b")):
        for name in (n for n in _ERRORS if n.startswith(target)):
            c = inhibition(
                c, name, trigger, 3.0, rule=4, reason=f"an error to {target.upper()} keeps it off"
            )
            c = c.shape_synapse(name, trigger, inh, at_mv, 1.0)
    c = coupling(c, "grasped", "t_grasped", 3.0, rule=4, reason="the fingers hold the cube")
    c = excitation(c, "b_z-", "t_lifted", 3.0, rule=4, reason="the grip is high above the table")
    c = c.shape_synapse("b_z-", "t_lifted", exc, _error_mv(0.056), 1.0)
    c = coupling(c, "grasped", "t_lifted", 0.1, rule=4, reason="lifted means lifted with the cube")
    rng = np.random.default_rng(coupling_seed)
    for name in _ERRORS:
        for t in rng.choice(TRIGGERS[1:], size=2, replace=False):
            if (
                c.find_synapse(name, str(t), gap) is None
                and c.find_synapse(str(t), name, gap) is None
            ):
                c = coupling(
                    c,
                    name,
                    str(t),
                    0.02,
                    rule=4,
                    reason="each position sensor couples to two random upper interneurons",
                )
    # Rule 5: the servo: error sensors through gates to the motors of their axis
    descend_mv = _error_mv(DESCEND_TOLERANCE_M)
    for target, active in _SERVO_TARGET.items():
        for k in AXES:
            for sign in ("+", "-"):
                gate, sensor = f"g_{target}_{k}{sign}", f"{target}_{k}{sign}"
                c = excitation(c, sensor, gate, 2.0, rule=5, reason=f"{sensor!r} drives its gate")
                c = c.shape_synapse(sensor, gate, exc, _error_mv(0.02), 0.2)
                c = excitation(
                    c, gate, f"{k}{sign}", 3.0, rule=5, reason=f"servo toward {target.upper()}"
                )
                c = c.shape_synapse(gate, f"{k}{sign}", exc, -40.0, 0.25)
                for p in PRIMITIVES:
                    if p not in active:
                        c = inhibition(
                            c,
                            p,
                            gate,
                            3.0,
                            rule=5,
                            reason=f"{p!r} does not servo to {target.upper()}",
                        )
        gate = f"g_{target}_z-"
        for name in (f"{target}_{k}{s}" for k in "xy" for s in "+-"):
            c = inhibition(
                c, name, gate, 3.0, rule=5, reason=f"no descent while not above {target.upper()}"
            )
            c = c.shape_synapse(name, gate, inh, descend_mv, 1.0)
    for p in PRIMITIVES:
        for m in MOTORS:
            w = 1.0 if m in _DESIGNED_MOTORS[p] else dense_weight
            c = excitation(c, p, m, w, rule=5, reason=f"{p!r} synapses onto the motor layer")
    return c


def make_arm_controller(
    circuit: Circuit | None = None, solver: Solver | None = None
) -> CircuitController:
    """Compile ``circuit`` (default :func:`arm_circuit`) with the arm's ``"grip"`` interface and
    ``solver`` (default ``Solver()``)."""
    circuit = circuit if circuit is not None else arm_circuit()
    solver = Solver() if solver is None else solver
    return build_controller(
        circuit, INPUT_ENCODING, MOTOR_RANGES, 4, dt_s=0.01, solver=solver, sensors=arm_sensors
    )
