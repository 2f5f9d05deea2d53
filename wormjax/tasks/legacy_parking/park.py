"""The authors' legacy parking closed loop: park binding, timing schedule, rover, Eq. 2 cost.

This reproduces the authors' C++ simulator exactly as described in the reference README
(``shared/reference/README.md``, "The parking interface" and "The legacy kinematic rover"). One
closed-loop step, in order:

1. pulse: the start-pulse neuron is forced to -20 mV while 0.1 <= t <= 0.3 s, else -70 mV
   (t = float32 loop time at the start of the step);
2. the sensory neurons are forced from the HELD x, y, theta through the sensor map;
3. one network step (:func:`wormjax.dynamics.ltc_step`);
4. the motor map gives the speed and turn commands;
5. one rover step: its float32 clock advances by dt, at most one queued command of each kind whose
   due time has come becomes the wanted speed, then speeds ramp and the pose moves;
6. sync (every 11 steps, from a float32 counter): the commands are queued with their delays
   (0.15 s speed, 0.10 s turn) and x, y, theta are copied to the held copy;
7. cost: at the first step whose loop time (after its increment) reaches a trace point's t, add the
   squared error of the held pose to that point (Eq. 2), at most one point a step.

Every float32 clock comparison is state independent, so it is done once on the host
(:func:`park_schedule`) and the JAX loop only reads per-step flags and slot indices: the rollout is a
single ``lax.scan`` with no Python loop over time, vmap-able over parameters.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass, field
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from wormjax.circuit.circuit import Circuit, Role
from wormjax.circuit.compiled import CircuitParams, CircuitStructure
from wormjax.dynamics.ltc import Solver, ltc_step, reset_potentials
from wormjax.dynamics.maps import MotorChannel, MotorMap, SensorMap, decode_motors, encode_sensors
from wormjax.tasks.legacy_parking.cost import point_cost
from wormjax.tasks.legacy_parking.rover import RoverState, rover_init, rover_step
from wormjax.tasks.legacy_parking.trace import ReferenceTrace

__all__ = [
    "DT_S",
    "PULSE_ON_MV",
    "PULSE_OFF_MV",
    "PARK_SENSOR_MAP",
    "ParkBinding",
    "PARK_BINDING",
    "park_binding_problems",
    "bind_park",
    "ParkSchedule",
    "park_schedule",
    "ParkCarry",
    "LTCParkPolicy",
    "park_closed_loop",
    "park_open_loop",
    "park_rollout",
    "TRAJECTORY_COLUMNS",
    "park_table",
]

DT_S = 0.01
"""The authors' tick, s."""
PULSE_ON_MV = -20.0
PULSE_OFF_MV = -70.0
_PULSE_WINDOW_S = (0.1, 0.3)
_SYNC_PERIOD_S = 0.1
_SPEED_DELAY_S = 0.15
_TURN_DELAY_S = 0.10
_N_SLOTS = 4  # command ring: the delays (<= 0.15 s) span at most two syncs (0.11 s apart)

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


def _input_order(structure: CircuitStructure, binding: ParkBinding) -> np.ndarray:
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


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class ParkSchedule:
    """Per-step timing of the closed loop, precomputed in float32 on the host (a pytree of arrays).

    Attributes:
        t_after_s: Loop time after each step's increment, s, shape (time,).
        pulse_mv: Potential forced on the pulse neuron each step, mV, shape (time,).
        sync: Whether each step ends with a sync, shape (time,).
        sync_slot: Queue slot a sync writes its commands to (-1: no sync), shape (time,).
        apply_v_slot: Queue slot whose speed command takes effect at each step, or -1, (time,).
        apply_w_slot: Same for the turn command, (time,).
        point: Trace point scored at each step, or -1, shape (time,).
        point_xy_m: Trace positions, m, shape (points, 2).
        point_theta_rad: Trace headings, rad, shape (points,).
        point_has_theta: Whether a point scores the heading, shape (points,).
        n_slots: Size of the command queue ring (static).
    """

    t_after_s: jax.Array
    pulse_mv: jax.Array
    sync: jax.Array
    sync_slot: jax.Array
    apply_v_slot: jax.Array
    apply_w_slot: jax.Array
    point: jax.Array
    point_xy_m: jax.Array
    point_theta_rad: jax.Array
    point_has_theta: jax.Array
    n_slots: int = field(metadata=dict(static=True), default=4)

    @property
    def n_steps(self) -> int:
        return int(self.t_after_s.shape[0])


def park_schedule(trace: ReferenceTrace, n_steps: int | None = None) -> ParkSchedule:
    """Precompute the closed loop's float32 clocks exactly as the authors' code runs them.

    Args:
        trace: Reference trajectory; its points are scored in order.
        n_steps: Number of steps; default: up to the step that scores the last point.

    Returns:
        The schedule (NumPy arrays, moved to the device on first use).
    """
    if n_steps is not None and n_steps < 1:
        raise ValueError(f"park_schedule: n_steps must be >= 1, got {n_steps}.")
    f32 = np.float32
    dt = f32(DT_S)
    # Default: until the last point is scored (float32 drift is far below the 100-step margin).
    limit = n_steps if n_steps is not None else int(max(trace.t_s[-1], 0.0) / DT_S) + 100
    t = f32(0.0)  # loop time at the start of a step
    counter = f32(0.0)  # sync counter
    clock = f32(0.0)  # the rover's own clock
    # FIFO queues of (due time, slot). Comparisons are float32 values against double constants,
    # as in the authors' C++ (float compared with a double literal).
    queue_v: list[tuple[float, int]] = []
    queue_w: list[tuple[float, int]] = []
    rows: dict[str, list] = {k: [] for k in ("t", "pulse", "sync", "slot", "av", "aw", "pt")}
    n_syncs, next_point, k = 0, 0, 0
    while k < limit:
        lo, hi = _PULSE_WINDOW_S
        rows["pulse"].append(PULSE_ON_MV if lo <= float(t) <= hi else PULSE_OFF_MV)
        clock = f32(clock + dt)
        for queue, key in ((queue_v, "av"), (queue_w, "aw")):
            rows[key].append(queue.pop(0)[1] if queue and float(clock) >= queue[0][0] else -1)
        if float(counter) >= _SYNC_PERIOD_S:
            counter = f32(0.0)
            slot = n_syncs % _N_SLOTS
            if any(s == slot for _, s in queue_v + queue_w):
                raise RuntimeError("park_schedule: command ring too small for the delays")
            queue_v.append((float(f32(clock + f32(_SPEED_DELAY_S))), slot))
            queue_w.append((float(f32(clock + f32(_TURN_DELAY_S))), slot))
            rows["sync"].append(True)
            rows["slot"].append(slot)
            n_syncs += 1
        else:
            rows["sync"].append(False)
            rows["slot"].append(-1)
        counter = f32(counter + dt)
        t = f32(t + dt)
        rows["t"].append(t)
        if next_point < trace.n_points and float(t) >= trace.t_s[next_point]:
            rows["pt"].append(next_point)
            next_point += 1
        else:
            rows["pt"].append(-1)
        k += 1
        if n_steps is None and next_point == trace.n_points:
            break
    return ParkSchedule(
        t_after_s=np.asarray(rows["t"], np.float32),
        pulse_mv=np.asarray(rows["pulse"], np.float32),
        sync=np.asarray(rows["sync"], bool),
        sync_slot=np.asarray(rows["slot"], np.int32),
        apply_v_slot=np.asarray(rows["av"], np.int32),
        apply_w_slot=np.asarray(rows["aw"], np.int32),
        point=np.asarray(rows["pt"], np.int32),
        point_xy_m=np.asarray(trace.xy_m, np.float64),
        point_theta_rad=np.asarray(trace.theta_rad, np.float64),
        point_has_theta=np.asarray(trace.has_theta, bool),
        n_slots=_N_SLOTS,
    )


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class ParkCarry:
    """State carried across closed-loop steps.

    Attributes:
        controller: The controller's state (a pytree; for the LTC network the membrane
            potentials, mV, shape (neurons, *batch)).
        rover: The rover.
        held: Pose read back at the last sync (x m, y m, theta rad), shape (3,).
        queue_v: Queued speed commands, m/s, shape (n_slots,).
        queue_w: Queued turn commands, rad/s, shape (n_slots,).
        cost: Eq. 2 cost so far.
    """

    controller: Any
    rover: RoverState
    held: jax.Array
    queue_v: jax.Array
    queue_w: jax.Array
    cost: jax.Array


TRAJECTORY_COLUMNS = (
    "step",
    "t",
    "x",
    "y",
    "theta",
    "v_want",
    "w_want",
    "v_is",
    "w_is",
    "sense_x",
    "sense_y",
    "sense_theta",
    "in_pulse_mV",
    "in_x_mV",
    "in_y_mV",
    "in_theta_mV",
    "motor_v",
    "motor_w",
    "sync",
    "cost_add",
    "cost_cum",
)
"""Columns of a recorded closed-loop trajectory, before ``v_0..v_{N-1}`` (as the oracle files)."""


@dataclass(frozen=True)
class LTCParkPolicy:
    """A compiled LTC network as the closed loop's controller (the authors' setting).

    The policy interface of :func:`park_closed_loop`: ``init(batch, dtype)`` gives the controller
    state, ``step(state, forced_mv)`` takes the forced potentials ``(x, y, theta, pulse)``, mV, shape
    (4, *batch), and returns ``(state, command, extra)``: command = (speed m/s, turn rad/s), shape
    (2, *batch); ``extra`` is a dict of arrays recorded per step when a trajectory is requested.

    Attributes:
        structure: Static wiring of a circuit compiled from :func:`bind_park`'s output.
        params: Its parameters (one particle, or a population on trailing axes).
        binding: Interface neurons.
        solver: Network solver.
    """

    structure: CircuitStructure
    params: CircuitParams
    binding: ParkBinding = PARK_BINDING
    solver: Solver = Solver()

    def init(self, batch: tuple[int, ...], dtype) -> jax.Array:
        return reset_potentials(self.structure, self.params).astype(dtype)

    def step(self, v_mv: jax.Array, forced_mv: jax.Array):
        order = _input_order(self.structure, self.binding)
        batch = forced_mv.shape[1:]
        inputs = (
            jnp.zeros((self.structure.n_inputs,) + batch, forced_mv.dtype).at[order].set(forced_mv)
        )
        v = ltc_step(
            self.structure, self.params, v_mv, inputs, jnp.asarray(DT_S, v_mv.dtype), self.solver
        )
        return v, decode_motors(self.binding.motor_map, v), {"v": v}


def _sensor_noise(noise_key: jax.Array, noise_std_mv, step: jax.Array, shape, dtype) -> jax.Array:
    """White noise of ``noise_std_mv`` (mV) for the sensory potentials, drawn from
    ``fold_in(noise_key, step)``: the one draw both the closed loop and the open-loop replay use."""
    return noise_std_mv * jax.random.normal(jax.random.fold_in(noise_key, step), shape, dtype)


def _take_slot(queue: jax.Array, slot: jax.Array, current: jax.Array) -> jax.Array:
    return jnp.where(slot >= 0, queue[jnp.maximum(slot, 0)], current)


def park_closed_loop(
    policy,
    schedule: ParkSchedule,
    batch: tuple[int, ...] = (),
    start_pose: jax.Array | None = None,
    noise_key: jax.Array | None = None,
    noise_std_mv: float | jax.Array = 0.0,
    record: bool = False,
    truncate_every: int = 0,
) -> tuple[jax.Array, dict[str, jax.Array] | None]:
    """The legacy parking closed loop (module docstring) around any controller ``policy``.

    Not jitted itself (jit the caller). The LTC network is :class:`LTCParkPolicy`; the RNN
    baselines of :mod:`wormjax.tasks.rnn_baselines` implement the same ``init``/``step`` interface.

    Args:
        policy: The controller (see :class:`LTCParkPolicy` for the interface).
        schedule: From :func:`park_schedule`.
        batch: Trailing batch shape of the policy's state and commands (a population of LTC
            parameters on trailing axes); ``()`` for one episode (vmap for more).
        start_pose: Start (x m, y m, theta rad), shape (3, *batch); default the origin, heading 0.
            The held (sensed) pose starts there too.
        noise_key: If given, white Gaussian noise of standard deviation ``noise_std_mv`` (mV) is
            added to the three sensory potentials at every step (not to the pulse); a fresh draw
            each step from ``fold_in(noise_key, step)``.
        noise_std_mv: Its standard deviation, mV (0 adds exact zeros).
        record: Also return the per-step trajectory (memory grows with the horizon only then).
        truncate_every: For gradients: stop back-propagation through the controller state every
            this many steps (truncated BPTT); 0 back-propagates through the whole rollout.

    Returns:
        ``(cost, trajectory)``: the Eq. 2 cost, shape ``batch``, and, if ``record``, a dict of
        per-step arrays keyed by :data:`TRAJECTORY_COLUMNS` (without ``step``), each (time, *batch),
        plus the policy's ``extra`` (for the LTC network ``"v"``, (time, neurons, *batch)).
    """
    dtype = jax.dtypes.canonicalize_dtype(jnp.float64)
    dt = jnp.asarray(DT_S, dtype)
    point_xy = jnp.asarray(schedule.point_xy_m, dtype)
    point_theta = jnp.asarray(schedule.point_theta_rad, dtype)
    point_has_theta = jnp.asarray(schedule.point_has_theta)

    def step(carry: ParkCarry, xs):
        pulse_mv, sync, sync_slot, apply_v, apply_w, point, k = xs
        if truncate_every:
            cut = k % truncate_every == 0
            carry = dataclasses.replace(
                carry,
                controller=jax.tree.map(
                    lambda a: jnp.where(cut, jax.lax.stop_gradient(a), a), carry.controller
                ),
            )
        sensed_mv = encode_sensors(PARK_SENSOR_MAP, carry.held)
        if noise_key is not None:
            sensed_mv = sensed_mv + _sensor_noise(
                noise_key, noise_std_mv, k, sensed_mv.shape, dtype
            )
        pulse = jnp.broadcast_to(pulse_mv.astype(dtype), (1,) + batch)
        forced = jnp.concatenate([sensed_mv, pulse])
        state, command, extra = policy.step(carry.controller, forced)  # (speed m/s, turn rad/s)

        rover = carry.rover
        rover = dataclasses.replace(
            rover,
            v_want_mps=_take_slot(carry.queue_v, apply_v, rover.v_want_mps),
            w_want_radps=_take_slot(carry.queue_w, apply_w, rover.w_want_radps),
        )
        rover = rover_step(rover, dt)

        pose = jnp.stack([rover.x_m, rover.y_m, rover.theta_rad])
        held = jnp.where(sync, pose, carry.held)
        slot = jnp.maximum(sync_slot, 0)
        queue_v = jnp.where(sync, carry.queue_v.at[slot].set(command[0]), carry.queue_v)
        queue_w = jnp.where(sync, carry.queue_w.at[slot].set(command[1]), carry.queue_w)

        p = jnp.maximum(point, 0)
        term = point_cost(held, point_xy[p], point_theta[p], point_has_theta[p])
        cost_add = jnp.where(point >= 0, term, 0.0)
        cost = carry.cost + cost_add
        new = ParkCarry(state, rover, held, queue_v, queue_w, cost)
        if not record:
            return new, None
        out = {
            "x": rover.x_m,
            "y": rover.y_m,
            "theta": rover.theta_rad,
            "v_want": rover.v_want_mps,
            "w_want": rover.w_want_radps,
            "v_is": rover.v_mps,
            "w_is": rover.w_radps,
            "sense_x": held[0],
            "sense_y": held[1],
            "sense_theta": held[2],
            "in_pulse_mV": forced[3],
            "in_x_mV": forced[0],
            "in_y_mV": forced[1],
            "in_theta_mV": forced[2],
            "motor_v": command[0],
            "motor_w": command[1],
            "sync": sync,
            "cost_add": cost_add,
            "cost_cum": cost,
            **extra,
        }
        return new, out

    steps = jnp.arange(schedule.t_after_s.shape[0], dtype=jnp.int32)
    xs = (
        schedule.pulse_mv,
        schedule.sync,
        schedule.sync_slot,
        schedule.apply_v_slot,
        schedule.apply_w_slot,
        schedule.point,
        steps,
    )
    rover0 = rover_init(batch, dtype)
    held0 = jnp.zeros((3,) + batch, dtype)
    if start_pose is not None:
        start = jnp.broadcast_to(jnp.asarray(start_pose, dtype), (3,) + batch)
        rover0 = dataclasses.replace(rover0, x_m=start[0], y_m=start[1], theta_rad=start[2])
        held0 = start
    carry0 = ParkCarry(
        controller=policy.init(batch, dtype),
        rover=rover0,
        held=held0,
        queue_v=jnp.zeros((schedule.n_slots,) + batch, dtype),
        queue_w=jnp.zeros((schedule.n_slots,) + batch, dtype),
        cost=jnp.zeros(batch, dtype),
    )
    final, traj = jax.lax.scan(step, carry0, xs)
    if record:
        traj["t"] = schedule.t_after_s
    return final.cost, traj


def park_open_loop(
    policy,
    forced_mv: jax.Array,
    noise_key: jax.Array | None = None,
    noise_std_mv: float | jax.Array = 0.0,
) -> tuple[jax.Array, dict[str, jax.Array], jax.Array]:
    """The controller alone on a recorded sequence of forced potentials (one episode, from reset).

    The noise is drawn as in :func:`park_closed_loop` (one draw of 3 per step from
    ``fold_in(noise_key, step)``), so an open-loop replay sees the same noise sequence as the closed
    loop with the same key. Not jitted itself.

    Args:
        policy: The controller (:class:`LTCParkPolicy`, a baseline's policy, ...).
        forced_mv: (x, y, theta, pulse) potentials for each tick, mV, shape (time, 4).
        noise_key, noise_std_mv: White noise added to the three sensory potentials (not the pulse).

    Returns:
        ``(commands, extra, inputs)``: (time, 2) speed m/s and turn rad/s, the policy's recorded
        extras (each (time, ...)), and the inputs it saw (time, 4), noise included.
    """
    dtype = forced_mv.dtype

    def tick(state, xs):
        u, k = xs
        if noise_key is not None:
            u = u.at[:3].add(_sensor_noise(noise_key, noise_std_mv, k, (3,), dtype))
        state, command, extra = policy.step(state, u)
        return state, (command, extra, u)

    steps = jnp.arange(forced_mv.shape[0], dtype=jnp.int32)
    _, (commands, extra, seen) = jax.lax.scan(tick, policy.init((), dtype), (forced_mv, steps))
    return commands, extra, seen


@functools.partial(
    jax.jit, static_argnames=("structure", "binding", "solver", "record", "truncate_every")
)
def park_rollout(
    structure: CircuitStructure,
    params: CircuitParams,
    schedule: ParkSchedule,
    binding: ParkBinding = PARK_BINDING,
    solver: Solver = Solver(),
    record: bool = False,
    truncate_every: int = 0,
    start_pose: jax.Array | None = None,
    noise_key: jax.Array | None = None,
    noise_std_mv: float | jax.Array = 0.0,
) -> tuple[jax.Array, dict[str, jax.Array] | None]:
    """Run the legacy parking closed loop of an LTC network for ``schedule.n_steps`` steps.

    Args:
        structure: Static wiring of a circuit compiled from :func:`bind_park`'s output.
        params: Its parameters: one particle, or a population on trailing axes (leaves
            (items, *batch), see :mod:`wormjax.dynamics.ltc`); ``jax.vmap`` works too.
        schedule: From :func:`park_schedule`.
        binding: Interface neurons (static).
        solver: Network solver (static); the authors' is ``Solver()``.
        record: Also return the per-step trajectory (memory grows with the horizon only then).
        truncate_every: For gradients: stop back-propagation through the network state every this
            many steps (truncated BPTT); 0 back-propagates through the whole rollout. The forward
            result is unchanged.
        start_pose, noise_key, noise_std_mv: Perturbations, see :func:`park_closed_loop`
            (default none: the authors' loop).

    Returns:
        ``(cost, trajectory)``: the Eq. 2 cost, shape (*batch,), and, if ``record``, a dict of
        per-step arrays keyed by :data:`TRAJECTORY_COLUMNS` (without ``step``), each (time, *batch),
        plus ``"v"``, shape (time, neurons, *batch); else None.
    """
    policy = LTCParkPolicy(structure, params, binding, solver)
    batch = reset_potentials(structure, params).shape[1:]
    return park_closed_loop(
        policy,
        schedule,
        batch,
        start_pose=start_pose,
        noise_key=noise_key,
        noise_std_mv=noise_std_mv,
        record=record,
        truncate_every=truncate_every,
    )


def park_table(
    structure: CircuitStructure, params: CircuitParams, trajectory: dict[str, jax.Array]
) -> tuple[tuple[str, ...], np.ndarray]:
    """A recorded closed loop as a table like the oracle's ``closed_*_eval.csv``.

    Args:
        structure, params: The circuit that was run (for the reset row).
        trajectory: The ``record=True`` output of :func:`park_rollout`.

    Returns:
        ``(header, rows)``: :data:`TRAJECTORY_COLUMNS` then ``v_0..v_{N-1}``; row 0 is the initial
        state (forced inputs NaN, everything else 0, potentials at reset), row k is after step k.
    """
    n_steps = int(np.asarray(trajectory["t"]).shape[0])
    header = TRAJECTORY_COLUMNS + tuple(f"v_{i}" for i in range(structure.n_neurons))
    cols = [np.arange(1, n_steps + 1, dtype=np.float64)]
    cols += [np.asarray(trajectory[c], np.float64) for c in TRAJECTORY_COLUMNS[1:]]
    body = np.column_stack(cols + [np.asarray(trajectory["v"], np.float64)])
    first = np.zeros((1, body.shape[1]))
    for c in ("in_pulse_mV", "in_x_mV", "in_y_mV", "in_theta_mV"):
        first[0, header.index(c)] = np.nan
    first[0, len(TRAJECTORY_COLUMNS) :] = np.asarray(
        reset_potentials(structure, params), np.float64
    )
    return header, np.vstack([first, body])
