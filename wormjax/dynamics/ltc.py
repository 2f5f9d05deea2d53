"""The liquid time-constant (LTC) neuron and synapse model, Eq. 1 of the paper, as pure JAX functions.

For neuron i with potential V_i (mV)::

    C_m dV_i/dt = G_L (E_L - V_i) + sum_j w_ij g_ij(V_j) (E_ij - V_i) + sum_gap w_ij (V_j - V_i)
    g_ij(V_j)   = 1 / (1 + exp(-sigma_ij (V_j - mu_ij)))

Collecting terms, dV_i/dt = (drive_i - conductance_i * V_i) / C_m with

    conductance_i = G_L + sum_j w_ij g_ij + sum_gap w_ij
    drive_i       = G_L E_L + sum_j w_ij g_ij E_ij + sum_gap w_ij V_j

The sums run over the static edge lists of a :class:`~wormjax.circuit.CircuitStructure`, so one step
costs O(neurons + synapses); no N x N matrix is formed. Each function acts on ONE example; batch a
population with ``jax.vmap`` over ``params`` and/or ``v``.

Solvers (``Solver.method``), each applied ``Solver.unfolds`` times per tick of length ``dt``:

* ``"semi_implicit"`` - the fused step of the authors' simulator and of ncps: every neuron is
  updated from the previous potentials of all others and implicitly in its own potential,
  ``V <- (C_m/h V + drive) / (C_m/h + conductance)`` with h = dt / unfolds. Unconditionally stable.
* ``"euler"`` - explicit Euler, ``V <- V + h (drive - conductance V) / C_m``.
* ``"rk4"`` - classical 4th-order Runge-Kutta on the same vector field.

Forced neurons (``structure.inputs``: sensory and pulse) are set before the tick and then evolve
through the tick like any other neuron, as in the authors' simulator; constant neurons
(``structure.clamped``) are reset to their clamp potential after every sub-step.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from wormjax.circuit.compiled import CircuitParams, CircuitStructure

__all__ = [
    "SOLVERS",
    "AGGREGATIONS",
    "Solver",
    "sigmoid_conductance",
    "vector_field",
    "ltc_step",
    "reset_potentials",
    "force_inputs",
    "clamp_constants",
    "simulate",
]

SOLVERS = ("semi_implicit", "euler", "rk4")
AGGREGATIONS = ("unrolled", "segment_sum")
_MAX_UNROLLED_UNFOLDS = 8


@dataclass(frozen=True)
class Solver:
    """How a tick is integrated; static (hashable) under jit.

    Attributes:
        method: One of :data:`SOLVERS`.
        unfolds: Sub-steps per tick (the authors use 1, ncps 6).
        aggregation: How per-synapse terms are summed per neuron: ``"unrolled"`` (a sum over the
            static incoming-edge list of each neuron, written out at trace time; fastest for the
            circuits of the paper, see BENCHMARKS.md) or ``"segment_sum"`` (``jax.ops.segment_sum``;
            compiles in constant time for very large circuits).
    """

    method: str = "semi_implicit"
    unfolds: int = 1
    aggregation: str = "unrolled"

    def __post_init__(self) -> None:
        if self.method not in SOLVERS:
            raise ValueError(f"Unknown solver method {self.method!r}; choose one of {SOLVERS}.")
        if not (isinstance(self.unfolds, int) and self.unfolds >= 1):
            raise ValueError(f"Solver unfolds must be an int >= 1, got {self.unfolds!r}.")
        if self.aggregation not in AGGREGATIONS:
            raise ValueError(
                f"Unknown aggregation {self.aggregation!r}; choose one of {AGGREGATIONS}."
            )


def _accumulate(
    init: jax.Array, edge_values: jax.Array, structure: CircuitStructure, aggregation: str
) -> jax.Array:
    """out[i] = init[i] + sum of edge_values[e] over the edges e into neuron i; shape (neurons,).

    ``"unrolled"`` adds the terms one by one in ``structure.incoming`` order, starting from
    ``init`` (the authors' order of float32 operations); ``"segment_sum"`` sums all edges first.
    """
    if edge_values.shape[0] == 0:
        return init
    if aggregation == "segment_sum":
        targets = np.asarray(structure.edge_targets, np.int32)
        return init + jax.ops.segment_sum(edge_values, targets, num_segments=structure.n_neurons)
    rows = []
    for i, edges in enumerate(structure.incoming):
        acc = init[i]
        for e in edges:
            acc = acc + edge_values[e]
        rows.append(acc)
    return jnp.stack(rows)


def sigmoid_conductance(v_pre_mv: jax.Array, mu_mv: jax.Array, sigma_per_mv: jax.Array) -> jax.Array:
    """Synaptic activation g = 1 / (1 + exp(-sigma (V_pre - mu))), in [0, 1]."""
    return 1.0 / (1.0 + jnp.exp(-sigma_per_mv * (v_pre_mv - mu_mv)))


def _edge_terms(
    structure: CircuitStructure, params: CircuitParams, v: jax.Array
) -> tuple[jax.Array, jax.Array]:
    """Per directed edge (combined list, see CircuitStructure.incoming): (conductance, drive).

    Chemical: (w g(V_pre), w g(V_pre) E_rev); gap junction: (w, w V_other).
    """
    parts_cond, parts_drive = [], []
    if structure.n_synapses:
        pre = np.asarray(structure.syn_pre, np.int32)
        wg = params.w * sigmoid_conductance(v[pre], params.mu_mv, params.sigma_per_mv)
        parts_cond.append(wg)
        parts_drive.append(wg * params.erev_mv)
    if structure.n_gap_junctions:
        w2 = jnp.concatenate([params.gap_w, params.gap_w])
        src = np.asarray(structure.gap_a + structure.gap_b, np.int32)
        parts_cond.append(w2)
        parts_drive.append(w2 * v[src])
    if not parts_cond:
        empty = jnp.zeros((0,), v.dtype)
        return empty, empty
    return jnp.concatenate(parts_cond), jnp.concatenate(parts_drive)


def _conductance_and_drive(
    structure: CircuitStructure, params: CircuitParams, v: jax.Array, aggregation: str
) -> tuple[jax.Array, jax.Array]:
    """(conductance, drive), each shape (neurons,), so that C_m dV/dt = drive - conductance * V."""
    cond_e, drive_e = _edge_terms(structure, params, v)
    conductance = _accumulate(params.gleak, cond_e, structure, aggregation)
    drive = _accumulate(params.gleak * params.vleak_mv, drive_e, structure, aggregation)
    return conductance, drive


def vector_field(
    structure: CircuitStructure, params: CircuitParams, v: jax.Array, aggregation: str = "unrolled"
) -> jax.Array:
    """dV/dt of Eq. 1 in mV/s, shape (neurons,), for potentials ``v`` (mV, shape (neurons,))."""
    conductance, drive = _conductance_and_drive(structure, params, v, aggregation)
    return (drive - conductance * v) / params.cm


def clamp_constants(structure: CircuitStructure, params: CircuitParams, v: jax.Array) -> jax.Array:
    """``v`` with every constant neuron set to its clamp potential."""
    if not structure.clamped:
        return v
    return v.at[np.asarray(structure.clamped, np.int32)].set(params.clamp_mv.astype(v.dtype))


def force_inputs(structure: CircuitStructure, v: jax.Array, inputs_mv: jax.Array | None) -> jax.Array:
    """``v`` with the input neurons (``structure.inputs``) set to ``inputs_mv`` (mV)."""
    if inputs_mv is None or not structure.inputs:
        return v
    inputs_mv = jnp.asarray(inputs_mv, v.dtype)
    if inputs_mv.shape != (structure.n_inputs,):
        raise ValueError(
            f"inputs_mv has shape {inputs_mv.shape}; the circuit has {structure.n_inputs} input "
            f"neurons {structure.inputs} (sensory, then pulse)."
        )
    return v.at[np.asarray(structure.inputs, np.int32)].set(inputs_mv)


def reset_potentials(structure: CircuitStructure, params: CircuitParams) -> jax.Array:
    """The reset state: every neuron at its leak potential, then the constants clamped; (neurons,)."""
    return clamp_constants(structure, params, params.vleak_mv)


def _divide(x: jax.Array, h: jax.Array) -> jax.Array:
    """x / h as a true IEEE division, elementwise, for a scalar h.

    XLA rewrites a division by a broadcast value into a multiplication by its reciprocal, which is
    off by one ulp in about a quarter of cases, and does so in some compiled contexts and not
    others (e.g. under vmap). Dividing by ``0 * x + h``, an array XLA cannot prove constant, keeps
    the division the authors' code performs, identically batched or not.
    """
    return x / (0.0 * x + h)


def _substep(
    structure: CircuitStructure, params: CircuitParams, v: jax.Array, h: jax.Array, solver: Solver
) -> jax.Array:
    agg = solver.aggregation
    if solver.method == "semi_implicit":
        # Same float32 operation order as the authors' Neuron::ComputeV_next:
        #   lhs = Cm/h + G_L (+ each edge's conductance); rhs = V Cm / h + G_L E_L (+ each drive).
        cond_e, drive_e = _edge_terms(structure, params, v)
        cm_h = _divide(params.cm, h)
        lhs = _accumulate(cm_h + params.gleak, cond_e, structure, agg)
        rhs = _accumulate(
            _divide(v * params.cm, h) + params.gleak * params.vleak_mv, drive_e, structure, agg
        )
        v = rhs / lhs
    elif solver.method == "euler":
        v = v + h * vector_field(structure, params, v, agg)
    else:  # rk4
        def f(x):
            return vector_field(structure, params, x, agg)

        k1 = f(v)
        k2 = f(v + 0.5 * h * k1)
        k3 = f(v + 0.5 * h * k2)
        k4 = f(v + h * k3)
        v = v + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return clamp_constants(structure, params, v)


@functools.partial(jax.jit, static_argnames=("structure", "solver"))
def ltc_step(
    structure: CircuitStructure,
    params: CircuitParams,
    v: jax.Array,
    inputs_mv: jax.Array | None,
    dt: float | jax.Array,
    solver: Solver = Solver(),
) -> jax.Array:
    """Advance the membrane potentials by one tick of Eq. 1.

    Args:
        structure: Static wiring (hashable; a static argument under jit).
        params: Parameters of one circuit.
        v: Membrane potentials before the tick, mV, shape (neurons,).
        inputs_mv: Potentials forced on ``structure.inputs`` before the tick, mV, shape (inputs,);
            None forces nothing.
        dt: Tick length, s (the authors use 0.01 s).
        solver: Method, sub-steps per tick and aggregation (static).

    Returns:
        Potentials after the tick, mV, shape (neurons,), same dtype as ``v``.
    """
    v = force_inputs(structure, v, inputs_mv)
    h = jnp.asarray(dt, v.dtype) / solver.unfolds
    if solver.unfolds <= _MAX_UNROLLED_UNFOLDS:  # unrolled: the whole tick stays one fused kernel
        for _ in range(solver.unfolds):
            v = _substep(structure, params, v, h, solver)
        return v
    return jax.lax.fori_loop(
        0, solver.unfolds, lambda _, x: _substep(structure, params, x, h, solver), v
    )


@functools.partial(jax.jit, static_argnames=("structure", "solver", "n_steps"))
def simulate(
    structure: CircuitStructure,
    params: CircuitParams,
    v0: jax.Array,
    inputs_mv: jax.Array | None,
    dt: float | jax.Array,
    solver: Solver = Solver(),
    n_steps: int | None = None,
) -> jax.Array:
    """Open-loop simulation with ``lax.scan``.

    Args:
        structure, params, dt, solver: As for :func:`ltc_step`.
        v0: Initial potentials, mV, shape (neurons,).
        inputs_mv: Forced input potentials for each tick, mV, shape (time, inputs), or None for a
            free run (then ``n_steps`` is required).
        n_steps: Number of ticks when ``inputs_mv`` is None.

    Returns:
        Potentials, mV, shape (time + 1, neurons); row 0 is ``v0``.
    """
    if inputs_mv is None:
        if n_steps is None:
            raise ValueError("simulate: give inputs_mv or n_steps.")
        xs, length = None, n_steps
    else:
        xs, length = inputs_mv, None

    def tick(v, u):
        v = ltc_step(structure, params, v, u, dt, solver)
        return v, v

    _, vs = jax.lax.scan(tick, v0, xs, length=length)
    return jnp.concatenate([v0[None], vs], axis=0)
