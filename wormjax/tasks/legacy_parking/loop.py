"""The authors' legacy parking closed loop: the rover, the park binding and the schedule joined, and
the Eq. 2 cost.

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
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from wormjax.circuit.compiled import CircuitParams, CircuitStructure
from wormjax.dynamics.ltc import Solver, ltc_step, reset_potentials
from wormjax.dynamics.maps import decode_motors, encode_sensors
from wormjax.rollout import Policy, Simulator, replay, rollout
from wormjax.tasks.legacy_parking.binding import (
    PARK_BINDING,
    PARK_SENSOR_MAP,
    ParkBinding,
    input_order,
)
from wormjax.tasks.legacy_parking.cost import point_cost
from wormjax.tasks.legacy_parking.rover import RoverState, rover_init, rover_step
from wormjax.tasks.legacy_parking.schedule import DT_S, ParkSchedule

__all__ = [
    "ParkCarry",
    "legacy_start",
    "legacy_simulator",
    "as_policy",
    "LTCParkPolicy",
    "park_closed_loop",
    "park_open_loop",
    "park_rollout",
    "TRAJECTORY_COLUMNS",
    "park_table",
]


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class ParkCarry:
    """The closed loop's simulator state (everything but the controller's), carried across steps.

    Attributes:
        step: Steps done (indexes the schedule).
        rover: The rover.
        held: Pose read back at the last sync (x m, y m, theta rad), shape (3, *batch).
        queue_v: Queued speed commands, m/s, shape (n_slots, *batch).
        queue_w: Queued turn commands, rad/s, shape (n_slots, *batch).
        cost: Eq. 2 cost so far, shape ``batch``.
        synced: Whether the last step synced (for the record).
        cost_add: What the last step added to the cost, shape ``batch`` (for the record).
    """

    step: jax.Array
    rover: RoverState
    held: jax.Array
    queue_v: jax.Array
    queue_w: jax.Array
    cost: jax.Array
    synced: jax.Array
    cost_add: jax.Array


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
        order = input_order(self.structure, self.binding)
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

    Not jitted itself (jit the caller). One :func:`wormjax.rollout.rollout` of
    :func:`legacy_simulator` and the policy (:func:`as_policy`). The LTC network is :class:`LTCParkPolicy`; the RNN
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
    simulator = legacy_simulator(schedule, batch, noise_key, noise_std_mv)
    state = legacy_start(schedule, batch, dtype, start_pose)
    out = rollout(
        simulator,
        as_policy(policy, batch, dtype, truncate_every),
        state,
        int(schedule.t_after_s.shape[0]),
        record=_record_step if record else None,
    )
    if not record:
        return out.state.cost, None
    return out.state.cost, {**out.record, "t": schedule.t_after_s}


def legacy_start(
    schedule: ParkSchedule, batch: tuple[int, ...], dtype, start_pose: jax.Array | None = None
) -> ParkCarry:
    """The closed loop's start: the rover at rest at ``start_pose`` (default the origin), the held
    pose there too, the command queues empty."""
    rover0 = rover_init(batch, dtype)
    held0 = jnp.zeros((3,) + batch, dtype)
    if start_pose is not None:
        start = jnp.broadcast_to(jnp.asarray(start_pose, dtype), (3,) + batch)
        rover0 = dataclasses.replace(rover0, x_m=start[0], y_m=start[1], theta_rad=start[2])
        held0 = start
    return ParkCarry(
        step=jnp.zeros((), jnp.int32),
        rover=rover0,
        held=held0,
        queue_v=jnp.zeros((schedule.n_slots,) + batch, dtype),
        queue_w=jnp.zeros((schedule.n_slots,) + batch, dtype),
        cost=jnp.zeros(batch, dtype),
        synced=jnp.zeros((), bool),
        cost_add=jnp.zeros(batch, dtype),
    )


def legacy_simulator(
    schedule: ParkSchedule,
    batch: tuple[int, ...] = (),
    noise_key: jax.Array | None = None,
    noise_std_mv: float | jax.Array = 0.0,
) -> Simulator:
    """The authors' rover, park binding and schedule as a :class:`~wormjax.rollout.Simulator`
    (module docstring, steps 1-2 and 5-7): ``observe`` gives the forced potentials (x, y, theta,
    pulse), mV, shape (4, *batch), ``step`` takes the command (speed m/s, turn rad/s)."""
    dtype = jax.dtypes.canonicalize_dtype(jnp.float64)
    dt = jnp.asarray(DT_S, dtype)
    point_xy = jnp.asarray(schedule.point_xy_m, dtype)
    point_theta = jnp.asarray(schedule.point_theta_rad, dtype)
    point_has_theta = jnp.asarray(schedule.point_has_theta)
    pulse_mv, sync_at, sync_slot_at, apply_v_at, apply_w_at, point_at = (
        jnp.asarray(a)
        for a in (
            schedule.pulse_mv,
            schedule.sync,
            schedule.sync_slot,
            schedule.apply_v_slot,
            schedule.apply_w_slot,
            schedule.point,
        )
    )

    def observe(s: ParkCarry) -> jax.Array:
        sensed_mv = encode_sensors(PARK_SENSOR_MAP, s.held)
        if noise_key is not None:
            sensed_mv = sensed_mv + _sensor_noise(
                noise_key, noise_std_mv, s.step, sensed_mv.shape, dtype
            )
        pulse = jnp.broadcast_to(pulse_mv[s.step].astype(dtype), (1,) + batch)
        return jnp.concatenate([sensed_mv, pulse])

    def step(s: ParkCarry, command: jax.Array) -> ParkCarry:
        k = s.step
        sync, sync_slot, point = sync_at[k], sync_slot_at[k], point_at[k]
        rover = dataclasses.replace(
            s.rover,
            v_want_mps=_take_slot(s.queue_v, apply_v_at[k], s.rover.v_want_mps),
            w_want_radps=_take_slot(s.queue_w, apply_w_at[k], s.rover.w_want_radps),
        )
        rover = rover_step(rover, dt)
        pose = jnp.stack([rover.x_m, rover.y_m, rover.theta_rad])
        held = jnp.where(sync, pose, s.held)
        slot = jnp.maximum(sync_slot, 0)
        queue_v = jnp.where(sync, s.queue_v.at[slot].set(command[0]), s.queue_v)
        queue_w = jnp.where(sync, s.queue_w.at[slot].set(command[1]), s.queue_w)
        p = jnp.maximum(point, 0)
        term = point_cost(held, point_xy[p], point_theta[p], point_has_theta[p])
        cost_add = jnp.where(point >= 0, term, 0.0)
        cost = s.cost + cost_add
        return ParkCarry(k + 1, rover, held, queue_v, queue_w, cost, sync, cost_add)

    return Simulator(reset=None, step=step, observe=observe)


def as_policy(policy, batch: tuple[int, ...], dtype, truncate_every: int = 0) -> Policy:
    """A closed-loop controller (``init(batch, dtype)``, ``step(state, forced) -> (state, command,
    extra)``, see :class:`LTCParkPolicy`) as a :class:`~wormjax.rollout.Policy` whose state is
    ``(controller state, extra, steps)``; with ``truncate_every`` its state stops
    back-propagation every this many steps (truncated BPTT; the forward result is unchanged)."""

    def step(c, forced):
        inner, _, k = c
        if truncate_every:
            cut = k % truncate_every == 0
            inner = jax.tree.map(lambda a: jnp.where(cut, jax.lax.stop_gradient(a), a), inner)
        inner, command, extra = policy.step(inner, forced)
        return (inner, extra, k + 1), command

    def init():
        inner = policy.init(batch, dtype)
        extra = jax.eval_shape(lambda: policy.step(inner, _forced_shape(batch, dtype))[2])
        zeros = jax.tree.map(lambda a: jnp.zeros(a.shape, a.dtype), extra)
        return inner, zeros, jnp.zeros((), jnp.int32)

    return Policy(init=init, step=step)


def _forced_shape(batch: tuple[int, ...], dtype) -> jax.Array:
    return jnp.zeros((4,) + batch, dtype)


def _record_step(s: ParkCarry, c, forced: jax.Array, command: jax.Array) -> dict[str, jax.Array]:
    rover, held = s.rover, s.held
    return {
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
        "sync": s.synced,
        "cost_add": s.cost_add,
        "cost_cum": s.cost,
        **c[1],
    }


def park_open_loop(
    policy,
    forced_mv: jax.Array,
    noise_key: jax.Array | None = None,
    noise_std_mv: float | jax.Array = 0.0,
) -> tuple[jax.Array, dict[str, jax.Array], jax.Array]:
    """The controller alone on a recorded sequence of forced potentials (one episode, from reset).

    The noise is drawn as in :func:`park_closed_loop` (one draw of 3 per step from
    ``fold_in(noise_key, step)``), so an open-loop replay sees the same noise sequence as the closed
    loop with the same key. Not jitted itself; a :func:`wormjax.rollout.replay`.

    Args:
        policy: The controller (:class:`LTCParkPolicy`, a baseline's policy, ...).
        forced_mv: (x, y, theta, pulse) potentials for each tick, mV, shape (time, 4).
        noise_key, noise_std_mv: White noise added to the three sensory potentials (not the pulse).

    Returns:
        ``(commands, extra, inputs)``: (time, 2) speed m/s and turn rad/s, the policy's recorded
        extras (each (time, ...)), and the inputs it saw (time, 4), noise included.
    """
    dtype = forced_mv.dtype
    steps = jnp.arange(forced_mv.shape[0], dtype=jnp.int32)
    inner = as_policy(policy, (), dtype)

    def step(c, obs):  # the noise is drawn inside the scan, a step at a time, as in the closed loop
        u, k = obs
        if noise_key is not None:
            u = u.at[:3].add(_sensor_noise(noise_key, noise_std_mv, k, (3,), dtype))
        c, command = inner.step(c[0], u)
        return (c, u), command

    noisy = Policy(init=lambda: (inner.init(), forced_mv[0]), step=step)
    _, (commands, extra, inputs) = replay(
        noisy, (forced_mv, steps), record=lambda c, obs, command: (command, c[0][1], c[1])
    )
    return commands, extra, inputs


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
