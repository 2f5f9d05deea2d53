"""The arm's joint-space pick-and-place controller (issue 19; paper Sec. VIII, Fig. 4B), built with
the design operators at their default weights: the structure comes from the five rules, the
weights from training (:mod:`wormjax.tasks.arm.task`).

Layers, input to output, and the rule that adds each part:

* **15 sensory neurons** (rule 4, :data:`SENSORS`, encodings :data:`INPUT_ENCODING`): the 7 joint
  angles, the finger travel and the grasp flag (the gripper's state), the cube's position (range
  and bearing about the shoulder axis, height) and yaw as the camera gives them, and the place B
  (range, bearing) as the table marker gives it (the observations by name,
  :data:`wormjax.tasks.arm.env.OBS_NAMES`). One more than the paper's 14: the contact flag, which a
  real gripper's servo load gives, is what tells "holding" from "closed on nothing".
* **5 upper interneurons** (rule 2), one trigger per primitive, fully connected among themselves,
  each conditioned on a parameter neuron (rule 3): ``t_start``; ``t_at_a`` (arrived at A: every
  servo neuron of A quiet while the descent gate is on); ``t_grasped`` (the grasp flag);
  ``t_lifted`` (the cube seen high, held); ``t_at_b`` (arrived at B, descending). Each joint-angle
  sensor couples (gap junction) to two randomly chosen upper interneurons (the paper's attention
  sparsity, seeded by ``coupling_seed``).
* **5 command neurons** (rule 1) in sequence, each a latch started by its trigger and ended by its
  successor (:func:`wormjax.design.latched_sequence`): ``reach_a`` -> ``grasp`` -> ``lift`` ->
  ``carry`` -> ``release``.
* **Servo interneurons** (rule 5's positive and negative correlations): for the target A and the
  target B, for each of the 5 joints the task moves (shoulder roll, shoulder pitch, elbow, wrist
  pitch, wrist roll), a pair ``a_<joint>+`` / ``a_<joint>-``: the sensors its target depends on
  (:data:`_READS`: the bearing for the shoulder roll, the range for the pitch joints, bearing and
  yaw for the wrist roll) reach both through an excitatory and an inhibitory synapse (the sign of
  each dependence is for training to find), the joint's own angle inhibits the + and excites the -
  neuron. Commands that do not servo to a target inhibit its neurons. Two hold pairs keep the
  shoulder and wrist yaw at 0. Two descent gates, ``d_a`` and ``d_b``, lower the hand onto the
  target: on while their commands run (``reach_a`` and ``grasp``; ``carry`` and ``release``) and
  the target's roll neurons are quiet (aligned above it), they reach the target's pitch-joint
  neurons through an excitatory and an inhibitory synapse.
* **16 motor neurons** (rule 5): an antagonistic pair for each joint (``<joint>+`` / ``<joint>-``,
  joint velocity, :data:`MOTOR_RANGES`) and ``open`` / ``close`` (the gripper). Every servo neuron
  excites the motor of its joint and sign; every command excites both gripper motors (its designed
  one at weight 1, the other at ``dense_weight``). With ``grasp_holds`` (:data:`HOLDS_STILL`),
  ``grasp`` also inhibits both neurons of every joint's pair: the arm holds still while the
  fingers close. Without it the pair's two neurons rest a few tenths of a mV to 2.5 mV apart above
  -70 mV (the read-out's zero) while the servo is quiet, a net joint velocity that let the
  shoulder roll drift off the cube during the grasp (``docs/mjx_arm.md``); inhibited, both sit
  below -70 mV, where each read-out is exactly 0 (at the default weight the shoulder and pitch
  joints' pairs; the wrist roll's servo drive can still outweigh it).

Every chemical synapse's ``w``, ``mu`` (threshold, mV) and ``sigma`` (slope, 1/mV) are trainable,
gap junctions' ``w`` too. The slope matters: at the operators' 0.5 /mV a synapse's sigmoid spans
about 8 mV, 6 cm of a range sensor, too narrow for one synapse to follow the inverse kinematics
across the workspace (the motor stage with ``mu`` and ``w`` alone left the grip 2-4 cm off).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from wormjax.circuit.circuit import Circuit, Role, SynapseType
from wormjax.controllers.base import CircuitController, build_controller
from wormjax.design import coupling, excitation, inhibition, latched_sequence
from wormjax.dynamics.ltc import Solver
from wormjax.tasks.arm.env import ACTION_SIZE, JOINTS, OBS_NAMES

__all__ = [
    "PRIMITIVES",
    "TRIGGERS",
    "SENSORS",
    "SERVO_JOINTS",
    "HOLD_JOINTS",
    "HOLDS_STILL",
    "JOINT_MOTORS",
    "MOTORS",
    "INPUT_ENCODING",
    "MOTOR_RANGES",
    "MAX_JOINT_SPEED_RADPS",
    "MAX_GRIPPER_SPEED_MPS",
    "SENSOR_SIGMA_PER_MV",
    "arm_circuit",
    "make_arm_controller",
]

PRIMITIVES = ("reach_a", "grasp", "lift", "carry", "release")
TRIGGERS = ("t_start", "t_at_a", "t_grasped", "t_lifted", "t_at_b")
SERVO_JOINTS = ("shoulder_roll", "shoulder_pitch", "elbow_pitch", "wrist_pitch", "wrist_roll")
"""The joints the servo moves to a target."""
HOLD_JOINTS = ("shoulder_yaw", "wrist_yaw")
"""The joints held at 0 (the hand points down)."""
_PITCH = ("shoulder_pitch", "elbow_pitch", "wrist_pitch")
SENSORS = (
    *(f"q_{j}" for j in JOINTS),
    "gripper_opening",
    "grasped",
    "object_range",
    "object_bearing",
    "object_z",
    "object_yaw",
    "b_range",
    "b_bearing",
)
JOINT_MOTORS = tuple(f"{j}{s}" for j in JOINTS for s in "+-")
"""The joints' antagonistic motor pairs (the gripper's ``open`` / ``close`` follow in :data:`MOTORS`)."""
MOTORS = (*JOINT_MOTORS, "open", "close")

# Sensor ranges mapped linearly onto [-70, -20] mV (clipped): the joints' working ranges (rad), the
# finger travel (m), the flag, the table region the camera and the marker report (m), the yaw (rad).
_SENSOR_RANGE = {
    "q_shoulder_roll": (-1.6, 1.6),
    "q_shoulder_pitch": (-0.5, 1.8),
    "q_shoulder_yaw": (-0.5, 0.5),
    "q_elbow_pitch": (0.0, 2.2),
    "q_wrist_yaw": (-0.5, 0.5),
    "q_wrist_pitch": (-0.5, 1.9),
    "q_wrist_roll": (-2.4, 2.4),
    "gripper_opening": (0.0, 0.03),
    "grasped": (0.0, 1.0),
    "object_range": (0.1, 0.45),
    "object_bearing": (-1.6, 1.6),
    "object_z": (0.0, 0.15),
    "object_yaw": (-0.8, 0.8),
    "b_range": (0.1, 0.45),
    "b_bearing": (-1.6, 1.6),
}


def _encoding() -> dict:
    """Sensor name -> (observation index, gain mV per unit, offset mV, clip) for
    :func:`~wormjax.controllers.base.build_controller`: -70 mV at the range's low end, -20 mV at
    its high end."""
    out = {}
    for name in SENSORS:
        lo, hi = _SENSOR_RANGE[name]
        gain = 50.0 / (hi - lo)
        out[name] = (OBS_NAMES.index(name), gain, -70.0 - gain * lo, np.inf)
    return out


INPUT_ENCODING = _encoding()
MAX_JOINT_SPEED_RADPS = 1.5
MAX_GRIPPER_SPEED_MPS = 0.06
MOTOR_RANGES = {
    **{
        f"{j}{s}": (i, 1.0 if s == "+" else -1.0, -70.0, -20.0, MAX_JOINT_SPEED_RADPS)
        for i, j in enumerate(JOINTS)
        for s in "+-"
    },
    "open": (7, 1.0, -70.0, -20.0, MAX_GRIPPER_SPEED_MPS),
    "close": (7, -1.0, -70.0, -20.0, MAX_GRIPPER_SPEED_MPS),
}
"""Motor neuron -> (action index, sign, V low mV, V high mV, output at V high): joint velocity
rad/s, finger velocity m/s; 0 at rest (-70 mV)."""

_SERVES = {"a": ("reach_a", "grasp", "lift"), "b": ("carry", "release")}
"""The commands that servo to each target (the others inhibit its neurons)."""
_DESCENDS = {"a": ("reach_a", "grasp"), "b": ("carry", "release")}
_TARGET_SENSORS = {"a": ("object_range", "object_bearing"), "b": ("b_range", "b_bearing")}
"""Each target's (range, bearing) sensors."""
_READS = {
    "shoulder_roll": ("bearing",),
    "shoulder_pitch": ("range",),
    "elbow_pitch": ("range",),
    "wrist_pitch": ("range",),
    "wrist_roll": ("bearing", "object_yaw"),
}
"""What sets each servo joint's target: the shoulder roll turns to the bearing, the pitch joints
reach the range, the wrist roll turns to the bearing less the cube's yaw."""
_GRIPPER = {
    "reach_a": "open",
    "grasp": "close",
    "lift": "close",
    "carry": "close",
    "release": "open",
}
HOLDS_STILL = ("grasp",)
"""The commands that inhibit every joint motor neuron when ``arm_circuit(grasp_holds=True)``."""
_TRAIN = frozenset({"w", "mu", "sigma"})
SENSOR_SIGMA_PER_MV = 0.2
"""Slope of the synapses from the sensors into the servo neurons, 1/mV (the operators' default is
0.5): a sigmoid about 20 mV wide, 40 % of a sensor's 50 mV range, so one synapse can follow its
target across the workspace (``docs/mjx_arm.md``: from 0.5 the motor stage left the grip 2-4 cm
off its goals)."""


def _trainable(c: Circuit) -> Circuit:
    """Every chemical synapse's ``w``, ``mu`` and ``sigma`` trainable, every gap junction's
    ``w``; the sensor-to-servo synapses at :data:`SENSOR_SIGMA_PER_MV`."""
    gap = SynapseType.GAP_JUNCTION
    sensors = {c.index(n) for n in SENSORS}
    servos = {c.index(n.name) for n in c.neurons if n.origin in ("servo", "hold servo")}

    def one(s):
        if s.kind == gap:
            return dataclasses.replace(s, trainable=frozenset({"w"}))
        if s.pre in sensors and s.post in servos:
            return dataclasses.replace(s, trainable=_TRAIN, sigma_per_mv=SENSOR_SIGMA_PER_MV)
        return dataclasses.replace(s, trainable=_TRAIN)

    return c.with_synapses(one(s) for s in c.synapses)


def arm_circuit(
    coupling_seed: int = 0, dense_weight: float = 0.1, grasp_holds: bool = False
) -> Circuit:
    """The controller circuit (module docstring), at the operators' default weights (1, threshold
    -40 mV) except the latches' (the sequence's own operator defaults) and the dense gripper
    synapses (``dense_weight``); ``grasp_holds``: the :data:`HOLDS_STILL` commands' inhibitory
    synapses onto every joint motor neuron, added last (a vector of the design without them carries
    over with :func:`wormjax.circuit.compiled.transfer_params`)."""
    c = Circuit(name="mjx_arm_joint_controller")
    for s in SENSORS:
        c = c.add_neuron(s, Role.SENSORY, rule=4, origin=f"sensor {s}")
    for t in TRIGGERS:
        c = c.add_neuron(f"p_{t[2:]}", Role.CONSTANT, clamp_mv=-20.0, rule=3, origin="parameter")
    for t in TRIGGERS:
        c = c.add_neuron(t, Role.INTER, rule=2, origin=f"trigger {t}")
    for p in PRIMITIVES:
        c = c.add_neuron(p, Role.COMMAND, rule=1, origin=f"command neuron of primitive {p!r}")
    for target in ("a", "b"):
        for j in SERVO_JOINTS:
            for sign in "+-":
                c = c.add_neuron(f"{target}_{j}{sign}", Role.INTER, rule=5, origin="servo")
        c = c.add_neuron(f"d_{target}", Role.INTER, rule=5, origin="descent gate")
    for j in HOLD_JOINTS:
        for sign in "+-":
            c = c.add_neuron(f"h_{j}{sign}", Role.INTER, rule=5, origin="hold servo")
    for m in MOTORS:
        c = c.add_neuron(m, Role.MOTOR, rule=5, origin=f"motor {m}")

    # Rules 1 and 2: the primitives in sequence, each a latch started by its trigger
    c = latched_sequence(c, PRIMITIVES, TRIGGERS)
    # Rule 2: fully connected upper interneurons
    for t in TRIGGERS:
        for u in TRIGGERS:
            if t != u:
                c = excitation(c, t, u, rule=2, reason="upper interneurons are fully connected")
    # Rule 3: each trigger conditioned on its parameter neuron
    for t in TRIGGERS:
        c = coupling(c, f"p_{t[2:]}", t, rule=3, reason=f"{t!r} is conditioned on its parameter")
    # Rule 4: sensory pathways into the triggers
    for target, trigger in (("a", "t_at_a"), ("b", "t_at_b")):
        for j in SERVO_JOINTS:
            for sign in "+-":
                c = inhibition(
                    c,
                    f"{target}_{j}{sign}",
                    trigger,
                    rule=4,
                    reason=f"an error to {target.upper()} means not arrived",
                )
        c = excitation(c, f"d_{target}", trigger, rule=4, reason="arrived once lowered onto it")
    c = excitation(c, "grasped", "t_grasped", rule=4, reason="the fingers hold the cube")
    c = excitation(c, "object_z", "t_lifted", rule=4, reason="the cube is seen high")
    c = excitation(c, "grasped", "t_lifted", rule=4, reason="lifted means lifted while held")
    rng = np.random.default_rng(coupling_seed)
    for j in JOINTS:
        for t in rng.choice(TRIGGERS[1:], size=2, replace=False):
            c = coupling(
                c,
                f"q_{j}",
                str(t),
                rule=4,
                reason="each joint-angle sensor couples to two random upper interneurons",
            )
    # Rule 5: the servo of each target
    for target in ("a", "b"):
        for j in SERVO_JOINTS:
            rng_s, bearing_s = _TARGET_SENSORS[target]
            named = {"range": rng_s, "bearing": bearing_s, "object_yaw": "object_yaw"}
            ins = tuple(named[r] for r in _READS[j])
            for sign in "+-":
                n = f"{target}_{j}{sign}"
                for s in ins:
                    why = f"where {target.upper()} is sets {j}'s target"
                    c = excitation(c, s, n, rule=5, reason=why)
                    c = inhibition(c, s, n, rule=5, reason=why)
                own = excitation if sign == "-" else inhibition
                c = own(c, f"q_{j}", n, rule=5, reason=f"{j}'s angle against its target")
                if j in _PITCH:
                    why = "the descent lowers the hand"
                    c = excitation(c, f"d_{target}", n, rule=5, reason=why)
                    c = inhibition(c, f"d_{target}", n, rule=5, reason=why)
                for p in PRIMITIVES:
                    if p not in _SERVES[target]:
                        c = inhibition(c, p, n, rule=5, reason=f"{p!r} does not go to {target}")
                c = excitation(c, n, f"{j}{sign}", rule=5, reason=f"servo of {j}")
        gate = f"d_{target}"
        for p in _DESCENDS[target]:
            c = excitation(c, p, gate, rule=5, reason=f"{p!r} lowers the hand onto it")
        for sign in "+-":
            c = inhibition(
                c,
                f"{target}_shoulder_roll{sign}",
                gate,
                rule=5,
                reason="no descent before the hand is above the target",
            )
        for p in PRIMITIVES:
            if p not in _DESCENDS[target]:
                c = inhibition(c, p, gate, rule=5, reason=f"{p!r} keeps the hand up")
    for j in HOLD_JOINTS:
        for sign in "+-":
            n = f"h_{j}{sign}"
            own = excitation if sign == "-" else inhibition
            c = own(c, f"q_{j}", n, rule=5, reason=f"{j} is held at 0")
            c = excitation(c, n, f"{j}{sign}", rule=5, reason=f"hold {j}")
    for p in PRIMITIVES:
        for m in ("open", "close"):
            w = 1.0 if m == _GRIPPER[p] else dense_weight
            c = excitation(c, p, m, w, rule=5, reason=f"{p!r} synapses onto the gripper motors")
    if grasp_holds:
        for p in HOLDS_STILL:
            for m in JOINT_MOTORS:
                why = f"the arm holds still while {p!r} runs"
                c = inhibition(c, p, m, rule=5, reason=why)
    return _trainable(c)


def make_arm_controller(
    circuit: Circuit | None = None, solver: Solver | None = None
) -> CircuitController:
    """Compile ``circuit`` (default :func:`arm_circuit`) with the arm's joint interface: the
    observations by name in, :data:`~wormjax.tasks.arm.env.ACTION_SIZE` velocity commands out."""
    circuit = arm_circuit() if circuit is None else circuit
    solver = Solver() if solver is None else solver
    return build_controller(
        circuit, INPUT_ENCODING, MOTOR_RANGES, ACTION_SIZE, dt_s=0.01, solver=solver
    )
