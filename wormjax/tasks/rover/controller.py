"""The rover's parking controller: the three circuits of paper Fig. 3 as one LTC network, built
with the design operators (every synapse names the rule that asked for it).

* **Spot locator** (Fig. 3D): the ``search`` command neuron, held on by a parameter neuron, drives
  the ``forward`` motor until the ``spot_found`` pulse neuron (the environment's flag: the
  FIR-filtered side LIDAR's gap, :mod:`wormjax.tasks.rover.locator`) inhibits it; while it searches
  it holds every trajectory neuron off. Fixed weights.
* **Parking trajectory** (Fig. 3B/C): six command neurons in sequence (:data:`PRIMITIVES`, the
  scripted controller's primitives, :mod:`wormjax.tasks.rover.scripted`), each a latch that starts
  when its predecessor and its trigger are both active and is ended by its successors (rule 1);
  one trigger interneuron a primitive (rule 2), conditioned on a parameter neuron at -20 mV (rule
  3) and inhibited by the sensory neuron that says its condition is not yet met (rule 4); the
  commands drive the motor neurons directly and through six servo interneurons (rule 5: the
  heading hold of ``pull_up`` and ``centre``, the rear aim of ``back_in``, the creep to the centre
  of ``centre``), each inhibited by every command that does not servo. Trainable weights.
* **Rear collision avoidance** (Fig. 3E): the two rear sonars' sensory neurons inhibit the
  ``backward`` motor, graded from :data:`SONAR_SENSE_M` to :data:`SONAR_STOP_M` (inhibition DO),
  and the turns of the rear aim; they stop ``arc_in``'s turn through a relay interneuron that
  only ``arc_in`` leaves free (:data:`BLOCKED_ARC_IN`); blocked near the exit line they excite
  ``t_deep``, so a rover the curb stops short of the line turns out instead of waiting
  (:data:`BLOCKED_DEEP_W`). Fixed weights.
* **Forward pull**: a seventh servo interneuron, :data:`PULL_FORWARD`, drives a rover flagged
  short of the arc's start forward to it while ``pull_up`` runs. Fixed weights.

``pull_up`` backs up from where the spot is flagged to the arc's start (:data:`PULL_UP_MPS`,
:data:`ARC_START_X_M`) holding the heading or, flagged more than :data:`ARC_START_TOL_M` short of
it, drives forward to it through a fixed servo (:data:`PULL_FORWARD`); the scripted controller's
``pull_up`` drives forward to its own start, which on this street it has always passed.

Sensory neurons (:data:`SENSORS`, computed by :func:`rover_sensors` from the observations
:data:`wormjax.tasks.rover.env.OBS_NAMES`; each is a value f in [0, 1] forced to -70 + 50 f mV):

* ``spot_found``: the flag.
* Five *condition* sensors ``q_*``: f = clip(0.5 + q / scale, 0, 1) of a signed quantity q that is
  positive while a trigger's condition is not yet met (:data:`CONDITIONS`); its synapse onto the
  trigger lets it fire from f = 0.5 (-45 mV) on, so the set point is q = 0, the scripted
  controller's (``SCRIPT``), and the trained weights move where the trigger turns over.
* Six *servo* sensors: the positive parts of the heading (``hold_left``: -theta, ``hold_right``:
  theta), of the rear-aim error (``aim_left``/``aim_right``: the bearing from the rear to the
  spot's exit point minus the heading) and of x (``creep_forward``: -x, ``creep_back``: x), each
  over its full scale.
* ``sonar_left``/``sonar_right``: how far a rear range is inside :data:`SONAR_SENSE_M`, over
  ``SONAR_SENSE_M - SONAR_STOP_M``.
* ``short_of_start``: how far the rover is short of the arc's start, over
  :data:`PULL_FORWARD_SCALE_M` (``pull_up``'s forward pull).

Actions: v = forward - backward (m/s), w = yaw_left - yaw_right (rad/s), each motor the authors'
bounded affine map from :data:`MOTOR_LOW_MV` (0) to :data:`MOTOR_HIGH_MV` (:data:`MOTOR_FULL_SCALE`). A command's synapse onto
a motor has the weight whose steady state gives the scripted speed (:func:`drive_weight`).
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from wormjax.circuit.circuit import Circuit, Role, SynapseType
from wormjax.circuit.compiled import count_trainable, trainable_mask
from wormjax.controllers.base import CircuitController, build_controller
from wormjax.design import coupling, excitation, inhibition, latched_sequence
from wormjax.dynamics.ltc import Solver
from wormjax.tasks.rover.env import CTRL_DT_S, obs_index
from wormjax.tasks.rover.scripted import SCRIPT

__all__ = [
    "PRIMITIVES",
    "CONDITIONS",
    "SERVOS",
    "SENSORS",
    "MOTORS",
    "MOTOR_FULL_SCALE",
    "MOTOR_LOW_MV",
    "MOTOR_HIGH_MV",
    "SONAR_SENSE_M",
    "SONAR_STOP_M",
    "BLOCKED_TURN_MV",
    "BLOCKED_DEEP_W",
    "BLOCKED_ARC_IN",
    "PULL_FORWARD",
    "PULL_FORWARD_W",
    "PULL_FORWARD_SCALE_M",
    "ARC_START_TOL_M",
    "ARC_IN_BLOCK_MV",
    "CENTRED_RAD",
    "SONAR_STOP_SLOPE_PER_MV",
    "drive_weight",
    "ahead_of_arc_start",
    "rover_sensors",
    "rover_circuit",
    "make_rover_controller",
    "controller_sizes",
]

PRIMITIVES = ("pull_up", "arc_in", "back_in", "arc_out", "centre", "stop")
"""The trajectory circuit's primitives in order (after the locator's ``search``)."""

_S = SCRIPT
CONDITIONS: dict[str, tuple[str, float, str]] = {
    # trigger: (sensor, scale, what q > 0 means); q itself in _conditions()
    "t_pulled": ("q_off_start", 0.4, "the rover is still off the arc's start (m)"),
    "t_turned_in": ("q_turn_in", 0.4, "the heading is short of the diagonal (rad)"),
    "t_deep": ("q_above", 0.4, "the rear is above the exit line (m)"),
    "t_turned_out": ("q_turned", 0.2, "the heading is still turned (rad)"),
    "t_centred": ("q_off_centre", 0.1, "the rover is off centre (m) or not level (rad)"),
}
"""The triggers that wait for a condition: the sensor that inhibits each until it is met."""

TRIGGERS = ("t_found", *CONDITIONS)
"""One trigger a primitive, in :data:`PRIMITIVES` order (``t_found``: the spot flag)."""

SERVOS: dict[str, tuple[str, str, float, tuple[str, ...]]] = {
    # servo interneuron: (sensor, motor, sensor full scale, primitives it serves)
    "g_hold_left": ("hold_left", "yaw_left", 0.1, ("pull_up", "centre")),
    "g_hold_right": ("hold_right", "yaw_right", 0.1, ("pull_up", "centre")),
    "g_aim_left": ("aim_left", "yaw_left", 0.3, ("back_in",)),
    "g_aim_right": ("aim_right", "yaw_right", 0.3, ("back_in",)),
    "g_creep_forward": ("creep_forward", "forward", 0.05, ("centre",)),
    "g_creep_back": ("creep_back", "backward", 0.05, ("centre",)),
}
"""Servo interneurons: sensor -> interneuron -> motor while one of its primitives is active."""

SONAR_STOP_M = _S.sonar_stop_m
"""Rear range at which a sonar sensor saturates (reversing stopped), m (the scripted controller's)."""
SONAR_SENSE_M = 0.5
"""Rear range below which a sonar sensor depolarises, m. Its inhibition of ``backward`` (weight 2,
half on at f = 0.8, 0.16 m, slope :data:`SONAR_STOP_SLOPE_PER_MV`) lets ``back_in`` reverse at its
full 0.25 m/s with both sensors at 0.2 m, 0.13 m/s at 0.18 m, and stops it at 0.16 m (the
scripted controller: 0.17 m/s at 0.25 m, 0.12 m/s at 0.2 m, stopped at :data:`SONAR_STOP_M`)."""
SONAR_STOP_SLOPE_PER_MV = 1.0
"""Slope of each sonar's inhibition of ``backward`` (1/mV; half on at -30 mV, 0.16 m). At the
first design's 0.25 /mV the stop was graded so softly that a rover waiting for the avoidance
obstacle crept on at 1-3 cm/s until its sonar read 0.065 m: seen at an angle (the rover turns
in ``arc_in`` after the obstacle appears behind it), that was 2.3-3.6 cm from the obstacle, where
the issue asks 5 cm (``experiments/results/rover_design/analysis/obstacle_clearance.txt``). At
1 /mV the rover stops where the sonar reads about 0.16 m. It then also stops a little earlier at
the curb, which is why :data:`BLOCKED_DEEP_W` rose from 0.5 to 1.0 with it. Chosen on development
seeds 901-903 (trained vector; ``docs/rover.md``, "Stopping for the obstacle")."""

SENSORS = (
    "spot_found",
    *(c[0] for c in CONDITIONS.values()),
    *(s[0] for s in SERVOS.values()),
    "sonar_left",
    "sonar_right",
    "short_of_start",
)
"""Sensory neurons, in :func:`rover_sensors` order."""

MOTORS = ("forward", "backward", "yaw_left", "yaw_right")

MOTOR_FULL_SCALE = {"forward": 0.5, "backward": 0.5, "yaw_left": 1.2, "yaw_right": 1.2}
"""Each motor's output at :data:`MOTOR_HIGH_MV` (m/s or rad/s); 0 at and below :data:`MOTOR_LOW_MV`."""

MOTOR_LOW_MV = -67.0
"""A motor neuron's potential at which its output starts, mV: 3 mV above rest, a dead band (as a
real drive's static friction) so that the sigmoids' tails (a synapse is never quite off) and a
nearly complete inhibition give no motion at all."""
MOTOR_HIGH_MV = -20.0
"""A motor neuron's potential at full scale, mV."""

_MOTOR_RANGES = {
    m: (0 if m in ("forward", "backward") else 1, sign, MOTOR_LOW_MV, MOTOR_HIGH_MV, scale)
    for (m, scale), sign in zip(MOTOR_FULL_SCALE.items(), (1.0, -1.0, 1.0, -1.0))
}

PULL_UP_MPS = 0.1
"""``pull_up``'s reversing speed, m/s. On this street the spot is flagged with the rover's centre
0.13-0.15 m past the spot's far end (the far edge is read once the side LIDAR's beam is on the
next car's side), mostly past the arc's start (:data:`ARC_START_X_M`), so ``pull_up`` backs up
to it. Before, it drove forward to a start it had already passed (the scripted controller's,
0.2 + 0.2 y) and only handed over to ``arc_in``: the arc, a
near pivot about a point 0.19 m right of the centre, then began with the next car's corner
beside the rear half of the rover's right side, which that pivot sweeps toward the row, and in
the scenes that reach the spot close to the row (a start heading of -3 to -5 degrees) it clipped
that car, as ``arc_in`` or, entering the spot beside its face, as ``back_in`` (21 of the 22
collisions in 800 scenes of development seeds 901-904;
``experiments/results/rover_design/analysis/collision_mode_before.txt``)."""

ARC_START_X_M = 0.4
"""The arc's start along the row in the target frame at y = 0, m: the arc starts at x = 0.6 m
when the rover is 1 m from the target's line (y = 1 m: its side 0.35 m from the row). The
scripted controller's 0.2, reached by backing up, started the arc with the rear so deep in the
spot that the trained diagonal and ``arc_out`` missed (parked 0.71 / 0.735 of 200 scenes on
seeds 903 / 904, before :data:`BLOCKED_ARC_IN`). Chosen on development seeds 901-904 (trained
vector, C engine; ``experiments/results/rover_design/analysis/pull_up_reverse.jsonl``): 0.3 /
0.35 / 0.4 parked 0.985 / 0.98 / 0.99 (901), 0.955 / 0.99 / 0.99 (902), 0.995 / - / 0.99 (903)
and 0.975 / - / 0.995 (904). A rover flagged short of it (far from the row) first drives
forward to it (:data:`PULL_FORWARD`)."""
ARC_START_SLOPE = _S.arc_start_slope
"""How much farther along the row the arc starts per metre the rover is from the target's line
(the scripted controller's 0.2)."""

ARC_START_TOL_M = 0.03
"""How far short of the arc's start ``pull_up`` may hand over to ``arc_in``, m (:func:`_off_start`):
a rover flagged farther short of it first drives forward to it (:data:`PULL_FORWARD`)."""
PULL_FORWARD = "g_pull_forward"
"""The servo interneuron that drives a rover flagged short of the arc's start forward to it:
``short_of_start`` (how far short, over :data:`PULL_FORWARD_SCALE_M`) excites it, every command
but ``pull_up`` holds it off, it excites ``forward`` against ``pull_up``'s hold of it and inhibits
``backward``, which ``pull_up`` drives. Without it the arc started where the rover was flagged: in
a third of the scenes 3-22 cm short of its start (development seed 901, trained vector, weight
noise 0.02: 73-81 of 200 scenes short by more than 2 cm), and there ``arc_out``'s pivot swung the
rear-left corner into the car behind (every collision of those 1000 noisy episodes started 13-18
cm short; ``experiments/results/rover_design/analysis/arc_start_shortfall_no_pull.txt``). Fixed
weights (:data:`PULL_FORWARD_W`)."""
PULL_FORWARD_SCALE_M = 0.03
"""Shortfall at which ``short_of_start`` saturates, m (half on at 1.5 cm): at :data:`ARC_START_TOL_M`,
so the forward pull is at full speed until ``pull_up``'s trigger fires. At 0.1 m (half on at 5
cm) it faded before the trigger fired and the rover stopped 5 cm short, ``t_pulled`` just below
its turn-over."""
PULL_FORWARD_W = 1.1
"""Weight of :data:`PULL_FORWARD`'s excitation of ``forward`` (threshold -40 mV, slope 0.2 /mV): with
``short_of_start`` saturated and ``pull_up``'s design hold of ``forward`` (weight 1) it drives
forward at about :data:`PULL_UP_MPS`."""

_DRIVES: dict[str, dict[str, float]] = {
    # primitive: motor -> the scripted output (m/s, rad/s)
    "search": {"forward": _S.search_mps},
    "pull_up": {"backward": PULL_UP_MPS},
    "arc_in": {"backward": _S.arc_in_v_mps, "yaw_left": _S.arc_in_w_radps},
    "back_in": {"backward": _S.reverse_mps},
    "arc_out": {"backward": _S.arc_out_v_mps, "yaw_right": _S.arc_out_w_radps},
    "centre": {},
    "stop": {},
}

_SERVO_OUT = {"g_hold_left": 0.4, "g_hold_right": 0.4, "g_aim_left": 0.6, "g_aim_right": 0.6}
_SERVO_OUT |= {"g_creep_forward": _S.centre_max_mps, "g_creep_back": _S.centre_max_mps}
"""Each servo's motor output at full scale (m/s or rad/s): the scripted gains times the scale."""

_BLOCKED_TURNS = ("g_aim_left", "g_aim_right")
"""What a blocked rear sonar inhibits besides ``backward``: the turns of the rear aim (``back_in``)
and, through :data:`BLOCKED_ARC_IN`, ``arc_in``'s (not ``arc_out``'s, which ends as a pivot by the
curb, nor the small heading corrections of ``pull_up`` and ``centre``)."""
ARC_IN_BLOCK_MV = -35.0
"""Sonar potential at which a sonar's excitation of :data:`BLOCKED_ARC_IN` is half on (f = 0.7:
0.21 m), so the turn has stopped before the reversing does (0.16 m): a rover that the avoidance
obstacle blocks in ``arc_in`` comes to rest rather than pivoting past it."""
BLOCKED_ARC_IN = "block_arc_in"
"""The interneuron that stops ``arc_in``'s turn while a rear sonar is blocked: the sonars excite
it, every command but ``arc_in`` (and ``search``) holds it off, and it inhibits ``yaw_left``, which
carries the turn. Stopped, ``arc_in``'s 0.8 rad/s turn is a pivot that swings the rear corners
sideways into what blocks them; it matters since ``pull_up`` backs up to the arc's start, which
puts ``arc_in``, not ``back_in``, where the avoidance obstacle appears. An inhibition of
``yaw_left`` itself would also hold off the left half of ``centre``'s heading hold in the
shortest spots (on development seed 904 it left 5 of 200 scenes 10-14 degrees turned). Fixed
weights."""
BLOCKED_TURN_MV = -30.0
"""Sonar potential at which the blocked-turn inhibition of the rear aim is half on (f = 0.8:
0.16 m). At -40 mV (0.25 m, the first design) the curb, which every parking reaches, had turned
the aim off while the rear was still 0.2-0.45 m from it: the heading lagged the aim, the rover
reached the exit line 8-12 cm behind the target, and the pivot of ``arc_out`` swung a rear
corner into the car behind in the shortest spots. Chosen on development seeds 901-903 (test
stream, C engine, the trained vector; ``docs/rover.md``): -40 / -35 / -30 / -25 mV parked 0.94
/ 0.98 / 0.99 / 0.98 of 100 scenes of seed 901, 0.91 / 0.96 / 0.96 / 0.96 of 902 and 0.91 / 0.94 / 0.94 / 0.94
of 903."""
BLOCKED_DEEP_W = 1.0
"""Weight of each rear sonar's excitation of ``t_deep`` (threshold -30 mV, 0.16 m; slope 0.25
/mV): blocked behind within a few cm of the exit line, ``back_in`` has gone as deep as the curb
lets it and ``arc_out`` may start. At the design's weights it lets ``t_deep`` fire up to 3-6 cm
above the line (one or both sonars at 0.10-0.13 m) and leaves it at -43 mV or below (under its
-40 mV threshold) with the rear 0.85 m above it, where the avoidance obstacle appears. It was 0.5
(2-4 cm; -49 mV) until the sharper stop of :data:`SONAR_STOP_SLOPE_PER_MV` made the rover stop
higher above the curb. Without it the rover stalled in ``back_in`` at the curb 1-5 cm short of the
line, turned 70-85 degrees, in 8 of 100 parking scenes of a development seed (901, test stream;
15 of 100 at the design's weights) and in most failed avoidance scenes once the obstacle went.
The first choice, 0.5, was made on development seeds 901 and 902 (``docs/rover.md``); 1.0 did
as well there."""

CENTRED_RAD = 0.06
"""Heading within which ``centre`` is done (with the rover within the scripted controller's
``centred_m`` of the spot's centre), rad (3.4 deg). At the scripted 0.03 rad (``aligned_rad``,
which still ends ``arc_out``) the heading hold's output falls into the motors' dead band
(:data:`MOTOR_LOW_MV`) with the estimate 0.033-0.045 rad off, the rover stood still and
``stop`` never came: in 49 % of 200 parkings of the trained vector and 70 % of the design's
(development seed 901, C engine), once the odometry no longer drifted while the rover stood
(``wormjax.tasks.rover.sensors.STANDING_M_PER_S``); before, the gyro's bias moved the estimate
across the threshold in some of them, or away from it, and the hold then turned the parked rover
after its own drift (``experiments/results/rover_design/analysis/centre_stall.txt``)."""
_SET_POINT_MV = -45.0
"""Potential of a condition sensor at its set point (f = 0.5)."""
_CONDITION_MU_MV = -39.5
"""Threshold of a condition sensor's inhibition of its trigger: at the set point it is 6 % on
(0.12 of conductance against the parameter neuron's 2), where the trigger reaches -42 mV and
starts its (latched) command; so the trigger turns over at q = 0."""
_EXC, _INH = SynapseType.EXCITATORY, SynapseType.INHIBITORY


def drive_weight(fraction: float) -> float:
    """The weight of a fully active synapse (E = 0 mV) onto a motor neuron at rest (leak 1, -70 mV)
    whose steady state is ``fraction`` of the motor's full scale: V = -70 / (1 + w) = LOW + f (HIGH
    - LOW), so w = -70 / V - 1."""
    if not 0.0 < fraction <= 1.0:
        raise ValueError(f"fraction must be in (0, 1], got {fraction}")
    return -70.0 / (MOTOR_LOW_MV + fraction * (MOTOR_HIGH_MV - MOTOR_LOW_MV)) - 1.0


def ahead_of_arc_start(x, y):
    """How far the rover at (x, y) (target frame, m) is ahead of the arc's start along the row,
    m (negative: short of it); ``pull_up``'s condition and forward pull read it."""
    return x - (ARC_START_X_M + ARC_START_SLOPE * y)


def _off_start(ahead):
    """``pull_up``'s condition q, m: positive while the rover is ahead of the arc's start or more
    than :data:`ARC_START_TOL_M` short of it; equal to ``ahead`` from ``-ARC_START_TOL_M / 2`` on,
    so a rover backing up to the start hands over where it did before the forward pull."""
    return jnp.maximum(ahead, -ahead - ARC_START_TOL_M)


def _conditions(x, y, th):
    """The signed conditions q (:data:`CONDITIONS` order): positive until the trigger may fire."""
    return jnp.stack(
        [
            _off_start(ahead_of_arc_start(x, y)),
            _S.diagonal_rad - th,
            y - _S.arc_out_y_m,
            th - _S.aligned_rad,
            jnp.maximum(jnp.abs(x) - _S.centred_m, jnp.abs(th) - CENTRED_RAD),
        ]
    )


_X, _Y, _TH = obs_index("x_m"), obs_index("y_m"), obs_index("theta_rad")
_FOUND = obs_index("spot_found")
_SONAR = obs_index(("sonar_left_m", "sonar_right_m"))
_COND_SCALE = jnp.asarray([c[1] for c in CONDITIONS.values()])
_SERVO_SCALE = jnp.asarray([s[2] for s in SERVOS.values()])


def rover_sensors(obs: jax.Array) -> jax.Array:
    """The sensory values f in [0, 1] (:data:`SENSORS` order) from the observations
    (:data:`wormjax.tasks.rover.env.OBS_NAMES`; module docstring)."""
    x, y, th = obs[_X], obs[_Y], obs[_TH]
    cond = jnp.clip(0.5 + _conditions(x, y, th) / _COND_SCALE, 0.0, 1.0)
    aim = jnp.clip(jnp.arctan2(y - _S.arc_out_y_m, x), _S.aim_min_rad, _S.aim_max_rad)
    signed = jnp.stack([-th, th, aim - th, th - aim, -x, x])
    servo = jnp.clip(signed / _SERVO_SCALE, 0.0, 1.0)
    sonar = jnp.clip((SONAR_SENSE_M - obs[_SONAR]) / (SONAR_SENSE_M - SONAR_STOP_M), 0.0, 1.0)
    short = jnp.clip(-ahead_of_arc_start(x, y) / PULL_FORWARD_SCALE_M, 0.0, 1.0)[None]
    return jnp.concatenate([obs[_FOUND][None], cond, servo, sonar, short]).astype(obs.dtype)


def _fixed(c: Circuit, start: int) -> Circuit:
    """Synapses from position ``start`` on are fixed (not trainable)."""
    return c.with_synapses(
        dataclasses.replace(s, trainable=frozenset()) if i >= start else s
        for i, s in enumerate(c.synapses)
    )


def _trajectory(c: Circuit) -> Circuit:
    """The parking-trajectory circuit's synapses (rules 1-5; module docstring)."""
    # Rules 1 and 2: the primitives in sequence, each a latch (self-excitation 2: stable at -70 and
    # at -23 mV) that turns on only when its predecessor and its trigger are both active and is
    # ended by its successor; a later primitive ends every earlier one too
    c = latched_sequence(c, PRIMITIVES, TRIGGERS)
    # Rule 3: each trigger conditioned on its parameter neuron (-20 mV): a waiting trigger sits at
    # -37 mV (active) unless its sensor inhibits it; t_found is driven by the flag
    for t in TRIGGERS:
        w = 0.3 if t == "t_found" else 2.0
        c = coupling(c, f"p_{t[2:]}", t, w, rule=3, reason=f"{t!r} is conditioned on its parameter")
    # Rule 4: the sensory pathways into the triggers
    c = excitation(c, "spot_found", "t_found", 2.0, rule=4, reason="the locator flagged a spot")
    for t, (sensor, _, meaning) in CONDITIONS.items():
        c = inhibition(c, sensor, t, 2.0, rule=4, reason=f"{t!r} waits while {meaning}")
        c = c.shape_synapse(sensor, t, _INH, _CONDITION_MU_MV, 0.5)
    # Rule 5: the motor layer: each command's designed outputs, and the servos
    for p in PRIMITIVES:
        for m, out in _DRIVES[p].items():
            w = drive_weight(out / MOTOR_FULL_SCALE[m])
            c = excitation(c, p, m, w, rule=5, reason=f"{p!r} drives {m!r}")
    for p in PRIMITIVES:
        served = {SERVOS[g][1] for g in SERVOS if p in SERVOS[g][3]}
        for m in MOTORS:
            if m not in _DRIVES[p] and m not in served:
                w = 2.0 if p == "stop" else 1.0
                c = inhibition(c, p, m, w, rule=5, reason=f"{p!r} holds {m!r} at rest")
    for g, (sensor, motor, _, serves) in SERVOS.items():
        c = excitation(c, sensor, g, 1.0, rule=5, reason=f"{sensor!r} drives its servo")
        c = c.shape_synapse(sensor, g, _EXC, -45.0, 0.1)
        w = drive_weight(_SERVO_OUT[g] / MOTOR_FULL_SCALE[motor])
        c = excitation(c, g, motor, w, rule=5, reason=f"servo {g!r} acts through {motor!r}")
        c = c.shape_synapse(g, motor, _EXC, -40.0, 0.2)
        for p in PRIMITIVES:
            if p not in serves:
                c = inhibition(c, p, g, 2.0, rule=5, reason=f"{p!r} does not use {g!r}")
    return c


def rover_circuit() -> Circuit:
    """The whole controller (module docstring): trajectory synapses trainable, the locator's and
    the avoidance circuit's fixed."""
    c = Circuit(name="rover_parking_controller")
    for s in SENSORS[: 1 + len(CONDITIONS) + len(SERVOS)]:
        c = c.add_neuron(
            s, Role.PULSE if s == "spot_found" else Role.SENSORY, rule=4, origin=f"sensor {s}"
        )
    for side in ("left", "right"):
        c = c.add_neuron(f"sonar_{side}", Role.SENSORY, rule=4, origin=f"rear {side} sonar")
    c = c.add_neuron("p_search", Role.CONSTANT, clamp_mv=-20.0, rule=3, origin="parameter")
    for t in TRIGGERS:
        c = c.add_neuron(f"p_{t[2:]}", Role.CONSTANT, clamp_mv=-20.0, rule=3, origin="parameter")
    for t in TRIGGERS:
        c = c.add_neuron(
            t, Role.INTER, rule=2, origin=f"trigger of {PRIMITIVES[TRIGGERS.index(t)]!r}"
        )
    c = c.add_neuron("search", Role.COMMAND, rule=1, origin="command neuron of 'search'")
    for p in PRIMITIVES:
        c = c.add_neuron(p, Role.COMMAND, rule=1, origin=f"command neuron of primitive {p!r}")
    for g in SERVOS:
        c = c.add_neuron(g, Role.INTER, rule=5, origin="servo interneuron")
    c = c.add_neuron(BLOCKED_ARC_IN, Role.INTER, rule=5, origin="blocked-turn relay of 'arc_in'")
    c = c.add_neuron("short_of_start", Role.SENSORY, rule=4, origin="sensor short_of_start")
    c = c.add_neuron(PULL_FORWARD, Role.INTER, rule=5, origin="forward servo of 'pull_up'")
    for m in MOTORS:
        c = c.add_neuron(m, Role.MOTOR, rule=5, origin=f"motor {m}")
    c = _trajectory(c)
    fixed_from = c.n_synapses
    # the spot locator (Fig. 3D)
    c = excitation(c, "p_search", "search", 1.0, rule=2, reason="search until a spot is found")
    c = inhibition(c, "spot_found", "search", 2.0, rule=2, reason="a found spot ends the search")
    w = drive_weight(_S.search_mps / MOTOR_FULL_SCALE["forward"])
    c = excitation(c, "search", "forward", w, rule=5, reason="searching drives forward")
    for p in (*PRIMITIVES, *SERVOS):
        c = inhibition(c, "search", p, 2.0, rule=1, reason=f"{p!r} waits until the search ends")
    # rear collision avoidance (Fig. 3E): graded inhibition of reversing
    for side in ("left", "right"):
        c = inhibition(
            c,
            f"sonar_{side}",
            "backward",
            2.0,
            rule=5,
            reason="an obstacle close behind slows and stops reversing",
        )
        c = c.shape_synapse(f"sonar_{side}", "backward", _INH, -30.0, SONAR_STOP_SLOPE_PER_MV)
        # blocked behind, the turn stops too (but not arc_out's: it ends as a pivot by the curb)
        for post in _BLOCKED_TURNS:
            c = inhibition(
                c, f"sonar_{side}", post, 2.0, rule=5, reason="blocked behind, the turn stops"
            )
            c = c.shape_synapse(f"sonar_{side}", post, _INH, BLOCKED_TURN_MV, 0.3)
        # blocked behind at the exit line: back_in has gone as deep as the curb lets it
        c = excitation(
            c,
            f"sonar_{side}",
            "t_deep",
            BLOCKED_DEEP_W,
            rule=4,
            reason="blocked behind near the exit line, the rear is as deep as it can go",
        )
        c = c.shape_synapse(f"sonar_{side}", "t_deep", _EXC, -30.0, 0.25)
        c = excitation(
            c,
            f"sonar_{side}",
            BLOCKED_ARC_IN,
            1.0,
            rule=5,
            reason="blocked behind, arc_in's turn stops",
        )
        c = c.shape_synapse(f"sonar_{side}", BLOCKED_ARC_IN, _EXC, ARC_IN_BLOCK_MV, 0.3)
    # held off (weight 3) by every other command: at -58 mV with both sonars on, 0.1 % on
    for p in ("search", *PRIMITIVES):
        if p != "arc_in":
            c = inhibition(
                c, p, BLOCKED_ARC_IN, 3.0, rule=5, reason=f"{p!r} does not turn as arc_in"
            )
    # weight 3: against arc_in's drive (0.96) it holds yaw_left below MOTOR_LOW_MV from 0.9 on;
    # half on at -45 mV: with arc_in on the relay reaches -39 mV (95 % on) when one sonar reads
    # 0.17 m and -42 mV (80 %) at 0.19 m
    c = inhibition(c, BLOCKED_ARC_IN, "yaw_left", 3.0, rule=5, reason="stops arc_in's turn")
    c = c.shape_synapse(BLOCKED_ARC_IN, "yaw_left", _INH, -45.0, 0.5)
    c = _pull_forward(c)
    return _fixed(c, fixed_from)


def _pull_forward(c: Circuit) -> Circuit:
    """The fixed forward servo of ``pull_up`` (:data:`PULL_FORWARD`)."""
    reason = "flagged short of the arc's start, pull_up drives forward to it"
    c = excitation(c, "short_of_start", PULL_FORWARD, 1.0, rule=5, reason=reason)
    c = c.shape_synapse("short_of_start", PULL_FORWARD, _EXC, -45.0, 0.1)
    c = excitation(c, PULL_FORWARD, "forward", PULL_FORWARD_W, rule=5, reason=reason)
    c = c.shape_synapse(PULL_FORWARD, "forward", _EXC, -40.0, 0.2)
    c = inhibition(c, PULL_FORWARD, "backward", 2.0, rule=5, reason=reason)
    c = c.shape_synapse(PULL_FORWARD, "backward", _INH, -40.0, 0.2)
    for p in ("search", *PRIMITIVES):
        if p != "pull_up":
            c = inhibition(c, p, PULL_FORWARD, 2.0, rule=5, reason=f"{p!r} does not pull forward")
    return c


def make_rover_controller(
    circuit: Circuit | None = None, solver: Solver | None = None
) -> CircuitController:
    """Compile ``circuit`` (default :func:`rover_circuit`) with the rover's interface."""
    circuit = circuit if circuit is not None else rover_circuit()
    encoding = {s: (i, 50.0, -70.0, 1.0) for i, s in enumerate(SENSORS)}
    return build_controller(
        circuit,
        encoding,
        _MOTOR_RANGES,
        2,
        dt_s=CTRL_DT_S,
        solver=Solver() if solver is None else solver,
        sensors=rover_sensors,
    )


def controller_sizes(controller: CircuitController) -> dict[str, int]:
    """Neurons, synapses and trainable parameters (the paper's Fig. 3 network: 39 neurons, 49
    trainable parameters)."""
    return {
        "neurons": controller.circuit.n_neurons,
        "synapses": controller.circuit.n_synapses,
        "trainable": count_trainable(trainable_mask(controller.circuit)),
    }
