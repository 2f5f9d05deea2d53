"""The authors' legacy parking closed loop for a whole population in one Pallas kernel.

:func:`~wormjax.tasks.legacy_parking.park_rollout` is a ``lax.scan`` of XLA kernels: every tick
reads the population's potentials, rover, held pose and command queues from device memory and
writes them back. :func:`park_fused_costs` runs the same closed loop (the module docstring of
:mod:`wormjax.tasks.legacy_parking.loop`, steps 1-7) for all ticks inside one Pallas kernel instead:
each GPU thread holds one particle's potentials (mV), weights, rover (x, y m; theta rad; speeds m/s,
rad/s), held pose, command queues and cost in registers from the first tick to the last, and only
the Eq. 2 cost is written back. The per-tick timing (pulse, syncs and their queue slots, the
commands that take effect, the trace point scored) is state independent and was computed on the
host by :func:`~wormjax.tasks.legacy_parking.park_schedule`; the kernel reads it tick by tick from
five small tables (:func:`park_tables`, 2,200 entries each for the authors' trace), the same for
every particle: the only memory traffic inside the loop.

Scope. Per particle: the chemical and gap-junction weights (``w`` (synapses, batch), ``gap_w``
(gaps, batch)), as the legacy search trains them; everything else of the circuit, the park binding,
the sensor and motor maps and the schedule are compile-time constants (concrete). The solver is
``"semi_implicit"`` (any unfolds, either sigmoid mode), the start the authors' (the rover at rest at
the origin, the network at reset), no sensor noise and no recorded trajectory: what the search's
population cost needs. Everything else (perturbed starts, noise, trajectories, gradients) stays
with :func:`~wormjax.tasks.legacy_parking.park_rollout`, the reference.

Precision: float32 throughout, the arithmetic of the XLA path without x64 (the default; the
authors' simulator is float32 too, shared/reference/README.md), in the XLA path's order of
operations (the network's sums in ``structure.incoming`` order, the rover step and the Eq. 2 term
through the same functions). Through Pallas' interpreter on a CPU without FMA the costs are
:func:`~wormjax.tasks.legacy_parking.park_rollout`'s bit for bit (tests/test_park_fused.py);
on a GPU the division is made XLA's (``ieee_division``), the exponential, sine and cosine are
libdevice's (whether XLA's are too is not checked), multiply-adds may be contracted differently,
and the closed loop of random weights carries a last-bit difference far (BENCHMARKS.md, "Legacy
closed loop": XLA against itself with and without FMA on the CPU; GPU figures still to be measured).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from wormjax.circuit.compiled import CircuitParams, CircuitStructure
from wormjax.dynamics.fused import (
    _pow2,
    check_block,
    ieee_divide,
    kernel_constants,
    network_tick,
    particle_rows,
    triton_params,
)
from wormjax.dynamics.ltc import Solver
from wormjax.dynamics.maps import motor_actions
from wormjax.tasks.legacy_parking.binding import PARK_BINDING, PARK_SENSOR_MAP, ParkBinding
from wormjax.tasks.legacy_parking.cost import point_cost
from wormjax.tasks.legacy_parking.rover import RoverState, rover_step
from wormjax.tasks.legacy_parking.schedule import DT_S, ParkSchedule

__all__ = [
    "ROLLOUTS",
    "FUSED_MAX_VALUES",
    "ParkTables",
    "park_tables",
    "fused_fit_problems",
    "resolve_rollout",
    "park_fused_costs",
]

ROLLOUTS = ("auto", "xla", "pallas_fused")
"""``task.rollout`` of the legacy parking task: ``"xla"`` (:func:`park_rollout`, the reference),
``"pallas_fused"`` (:func:`park_fused_costs`) or ``"auto"`` (the kernel where it fits: on a GPU,
without x64, a network within :data:`FUSED_MAX_VALUES`; else XLA)."""

FUSED_MAX_VALUES = 200
"""At most this many per-particle values (potentials, weights and the loop's 24) for ``"auto"``
to pick the kernel: a thread has 255 registers, and what does not fit spills to memory."""

_LOOP_VALUES = 24  # rover 7, held pose 3, queues 2 x 4, cost 1, and a few temporaries
_SLOT_BITS = 3  # a slot + 1 in 3 bits: rings of up to 7 slots
_SYNC, _APPLY_V, _APPLY_W = 0, _SLOT_BITS, 2 * _SLOT_BITS
_POINT, _POINT_THETA = 3 * _SLOT_BITS, 3 * _SLOT_BITS + 1


@dataclass(frozen=True)
class ParkTables:
    """A :class:`ParkSchedule` as the kernel reads it, one entry a tick (host NumPy arrays, each
    padded with zeros to a power-of-2 length).

    Attributes:
        code: Per tick, int32: bits 0-2 the slot + 1 a sync writes (0: no sync), bits 3-5 / 6-8
            the slot + 1 whose speed / turn command takes effect (0: none), bit 9 whether a trace
            point is scored, bit 10 whether it scores the heading.
        pulse_mv: Potential forced on the pulse neuron, mV, float32.
        point_x_m, point_y_m: The scored point's position, m, float32 (0 where none).
        point_theta_rad: Its heading, rad, float32 (0 where none or without heading).
        n_steps: Ticks of the closed loop.
        n_slots: Size of the command ring.
    """

    code: np.ndarray
    pulse_mv: np.ndarray
    point_x_m: np.ndarray
    point_y_m: np.ndarray
    point_theta_rad: np.ndarray
    n_steps: int
    n_slots: int

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The five tables in the kernel's argument order."""
        return (self.code, self.pulse_mv, self.point_x_m, self.point_y_m, self.point_theta_rad)


def park_tables(schedule: ParkSchedule) -> ParkTables:
    """The kernel's tables of ``schedule`` (concrete: computed on the host).

    Raises:
        ValueError: the schedule is traced, or its ring has more than 7 slots.
    """
    try:
        s = {k: np.asarray(getattr(schedule, k)) for k in _SCHEDULE_FIELDS}
    except jax.errors.TracerArrayConversionError:
        raise ValueError(
            "park_fused_costs: the schedule must be concrete (its tables are compiled into the "
            "kernel's inputs on the host); close over it instead of passing it through jit."
        ) from None
    if schedule.n_slots >= 1 << _SLOT_BITS:
        raise ValueError(f"park_fused_costs: at most 7 command slots, got {schedule.n_slots}")
    n = int(s["point"].shape[0])
    sync_slot = np.where(s["sync"], s["sync_slot"], -1).astype(np.int64)
    p = np.maximum(s["point"], 0)
    scored = s["point"] >= 0
    with_theta = scored & s["point_has_theta"][p]
    code = (
        ((sync_slot + 1) << _SYNC)
        | ((s["apply_v_slot"].astype(np.int64) + 1) << _APPLY_V)
        | ((s["apply_w_slot"].astype(np.int64) + 1) << _APPLY_W)
        | (scored.astype(np.int64) << _POINT)
        | (with_theta.astype(np.int64) << _POINT_THETA)
    )
    size = _pow2(n)

    def table(x, dtype):
        return np.pad(np.asarray(x).astype(dtype), (0, size - n))

    xy = s["point_xy_m"].astype(np.float32)
    theta = s["point_theta_rad"].astype(np.float32)
    return ParkTables(
        code=table(code, np.int32),
        pulse_mv=table(s["pulse_mv"], np.float32),
        point_x_m=table(np.where(scored, xy[p, 0], 0.0), np.float32),
        point_y_m=table(np.where(scored, xy[p, 1], 0.0), np.float32),
        point_theta_rad=table(np.where(with_theta, theta[p], 0.0), np.float32),
        n_steps=n,
        n_slots=int(schedule.n_slots),
    )


_SCHEDULE_FIELDS = (
    "pulse_mv",
    "sync",
    "sync_slot",
    "apply_v_slot",
    "apply_w_slot",
    "point",
    "point_xy_m",
    "point_theta_rad",
    "point_has_theta",
)


def fused_fit_problems(structure: CircuitStructure, solver: Solver = Solver()) -> list[str]:
    """Why ``"auto"`` would not pick the kernel for this network on a GPU (empty: it fits)."""
    problems = []
    if solver.method != "semi_implicit":
        problems.append(f"the kernel has the semi_implicit solver, not {solver.method!r}")
    values = structure.n_neurons + structure.n_synapses + structure.n_gap_junctions + _LOOP_VALUES
    if values > FUSED_MAX_VALUES:
        problems.append(
            f"{values} values a particle (neurons, weights and the loop's {_LOOP_VALUES}) exceed "
            f"the {FUSED_MAX_VALUES} that stay in registers"
        )
    return problems


def resolve_rollout(
    requested: str, structure: CircuitStructure, solver: Solver = Solver()
) -> tuple[str, str]:
    """``(rollout, why)``: ``"xla"`` or ``"pallas_fused"`` for ``task.rollout = requested`` on
    the default backend, and one line of why.

    ``"auto"`` picks the kernel on a GPU with x64 off for a network that fits
    (:func:`fused_fit_problems`); ``"pallas_fused"`` off a GPU runs through Pallas' interpreter
    (slow: for tests).

    Raises:
        ValueError: ``requested`` is not one of :data:`ROLLOUTS`, or ``"pallas_fused"`` for a network
            the kernel cannot run.
    """
    if requested not in ROLLOUTS:
        raise ValueError(f"'task.rollout' is {requested!r}; choose one of {', '.join(ROLLOUTS)}")
    problems = fused_fit_problems(structure, solver)
    if requested == "xla":
        return "xla", "task.rollout = 'xla'"
    if requested == "pallas_fused":
        if solver.method != "semi_implicit":
            raise ValueError(f"'task.rollout' is 'pallas_fused': {problems[0]}")
        return "pallas_fused", "task.rollout = 'pallas_fused'"
    platform = jax.devices()[0].platform
    if platform != "gpu":
        return "xla", f"auto: the device is {platform}, the kernel is for a GPU"
    if jax.config.jax_enable_x64:
        return "xla", "auto: x64 is on (the XLA path is float64, the kernel float32)"
    if problems:
        return "xla", "auto: " + "; ".join(problems)
    return "pallas_fused", "auto: a GPU and a network that fits"


def park_fused_costs(
    structure: CircuitStructure,
    params: CircuitParams,
    schedule: ParkSchedule,
    binding: ParkBinding = PARK_BINDING,
    solver: Solver = Solver(),
    block: int = 128,
    interpret: bool | None = None,
    ieee_division: bool = True,
) -> jax.Array:
    """The Eq. 2 costs of a population in the legacy parking closed loop, all ticks in one kernel.

    The same numbers as ``park_rollout(structure, params, schedule, binding, solver)[0]`` without
    x64 (to float32 rounding; module docstring). Traceable (jit it or call it inside a jitted
    function), with ``params.w`` and ``params.gap_w`` traced.

    Args:
        structure: Static wiring of a circuit compiled from :func:`bind_park`'s output.
        params: ``w`` (synapses, batch) and ``gap_w`` (gaps, batch) per particle (or unbatched,
            then broadcast); every other leaf shared (items,) and concrete.
        schedule: From :func:`park_schedule`, concrete.
        binding: Interface neurons.
        solver: ``method`` must be ``"semi_implicit"``; ``unfolds`` and ``sigmoid`` are honoured.
        block: Particles per kernel program (a power of 2; one thread a particle on a GPU); the
            batch is padded to a multiple.
        interpret: Run through Pallas' interpreter; default: off a GPU.
        ieee_division: On a GPU, divide rounding to nearest as XLA does
            (:func:`~wormjax.dynamics.fused.ieee_divide`); False: Triton's faster division
            (within 2 ulp). Through the interpreter every division is XLA's.

    Returns:
        Costs, shape (batch,), float32.
    """
    check_block(block)
    consts, h = kernel_constants(structure, params, DT_S, solver, "park_fused_costs")
    tables = park_tables(schedule)
    w_in = jnp.asarray(params.w)
    batch = int(w_in.shape[1]) if w_in.ndim == 2 else 1
    if jnp.ndim(params.gap_w) == 2:
        batch = max(batch, int(jnp.shape(params.gap_w)[1]))
    padded = -(-batch // block) * block
    w = particle_rows(params.w, structure.n_synapses, batch, padded)
    gap_w = particle_rows(params.gap_w, structure.n_gap_junctions, batch, padded)
    if interpret is None:
        interpret = jax.devices()[0].platform != "gpu"
    kernel = functools.partial(
        _kernel,
        structure=structure,
        consts=consts,
        h=h,
        solver=solver,
        binding=binding,
        n_steps=tables.n_steps,
        n_slots=tables.n_slots,
        divide=ieee_divide if ieee_division and not interpret else None,
    )
    from jax.experimental import pallas as pl

    whole = lambda a: pl.BlockSpec(a.shape, lambda i: (0,))  # noqa: E731
    rows = lambda a: pl.BlockSpec((a.shape[0], block), lambda i: (0, i))  # noqa: E731
    arrays = [jnp.asarray(a) for a in tables.arrays()]
    out = pl.pallas_call(
        kernel,
        out_shape=jax.ShapeDtypeStruct((padded,), jnp.float32),
        grid=(padded // block,),
        in_specs=[whole(a) for a in arrays] + [rows(w), rows(gap_w)],
        out_specs=pl.BlockSpec((block,), lambda i: (i,)),
        interpret=interpret,
        compiler_params=None if interpret else triton_params(block),
    )(*arrays, w, gap_w)
    return out[:batch]


def _take_slot(queue: tuple[jax.Array, ...], slot: jax.Array, current: jax.Array) -> jax.Array:
    """``queue[slot]`` where ``slot`` (a scalar) is a slot, else ``current`` (slot -1)."""
    for s, q in enumerate(queue):
        current = jnp.where(slot == s, q, current)
    return current


def _kernel(
    code_ref,
    pulse_ref,
    px_ref,
    py_ref,
    ptheta_ref,
    w_ref,
    gap_w_ref,
    cost_ref,
    *,
    structure,
    consts,
    h,
    solver,
    binding,
    n_steps,
    n_slots,
    divide,
):
    """One block of particles through the whole closed loop (every state value a (block,) row)."""
    f = np.float32
    w = [w_ref[k, :] for k in range(structure.n_synapses)]
    gap_w = [gap_w_ref[k, :] for k in range(structure.n_gap_junctions)]
    network = network_tick(structure, consts, h, solver, w, gap_w, divide)
    zero = jnp.zeros(cost_ref.shape, jnp.float32)
    clamped = dict(zip(structure.clamped, consts["clamp_mv"], strict=True))
    v0 = tuple(
        jnp.full_like(zero, f(clamped.get(i, consts["vleak_mv"][i])))
        for i in range(structure.n_neurons)
    )
    gain = [f(g) for g in PARK_SENSOR_MAP.gain_mv]
    offset = [f(o) for o in PARK_SENSOR_MAP.offset_mv]
    sensors = (binding.x, binding.y, binding.theta)
    dt = f(DT_S)
    motor_map = binding.motor_map

    def field(code, at):
        return jax.lax.shift_right_logical(code, np.int32(at)) & np.int32((1 << _SLOT_BITS) - 1)

    def tick(k, carry):
        v, rover, held, queue_v, queue_w, cost = carry
        code = code_ref[k]
        # 1-2. the pulse and the held pose through the sensor map; other inputs 0 (as the XLA path)
        forced = {i: zero for i in structure.inputs}
        forced.update({n: gain[j] * held[j] + offset[j] for j, n in enumerate(sensors)})
        forced[binding.pulse] = jnp.full_like(zero, pulse_ref[k])
        # 3-4. one network step, the motor map
        v = tuple(network(list(v), forced))
        speed, turn = motor_actions(motor_map, v, jnp.float32)
        # 5. the rover: the command due now (if any) becomes the wanted speed, then it moves
        rover = RoverState(
            rover.x_m,
            rover.y_m,
            rover.theta_rad,
            rover.v_mps,
            rover.w_radps,
            _take_slot(queue_v, field(code, _APPLY_V) - 1, rover.v_want_mps),
            _take_slot(queue_w, field(code, _APPLY_W) - 1, rover.w_want_radps),
        )
        rover = rover_step(rover, dt)
        # 6. sync: the commands into their slot, the pose to the held copy
        slot = field(code, _SYNC) - 1
        sync = slot >= 0
        pose = (rover.x_m, rover.y_m, rover.theta_rad)
        held = tuple(jnp.where(sync, a, b) for a, b in zip(pose, held, strict=True))
        queue_v = tuple(jnp.where(slot == s, speed, q) for s, q in enumerate(queue_v))
        queue_w = tuple(jnp.where(slot == s, turn, q) for s, q in enumerate(queue_w))
        # 7. the Eq. 2 term of the point scored now (if any), from the held pose
        scored = jax.lax.shift_right_logical(code, np.int32(_POINT)) & np.int32(1)
        has_theta = jax.lax.shift_right_logical(code, np.int32(_POINT_THETA)) & np.int32(1)
        term = point_cost(held, (px_ref[k], py_ref[k]), ptheta_ref[k], has_theta == 1)
        cost = cost + jnp.where(scored == 1, term, f(0.0))
        return v, rover, held, queue_v, queue_w, cost

    rover0 = RoverState(*(zero,) * 7)
    queue0 = (zero,) * n_slots
    carry = (v0, rover0, (zero,) * 3, queue0, queue0, zero)
    cost_ref[...] = jax.lax.fori_loop(0, n_steps, tick, carry)[-1]
