"""The liquid time-constant (LTC) neuron and synapse model, Eq. 1 of the paper, as pure JAX functions.

For neuron i with potential V_i (mV)::

    C_m dV_i/dt = G_L (E_L - V_i) + sum_j w_ij g_ij(V_j) (E_ij - V_i) + sum_gap w_ij (V_j - V_i)
    g_ij(V_j)   = 1 / (1 + exp(-sigma_ij (V_j - mu_ij)))

Collecting terms, dV_i/dt = (drive_i - conductance_i * V_i) / C_m with

    conductance_i = G_L + sum_j w_ij g_ij + sum_gap w_ij
    drive_i       = G_L E_L + sum_j w_ij g_ij E_ij + sum_gap w_ij V_j

The sums run over the static edge lists of a :class:`~wormjax.circuit.CircuitStructure`, so one step
costs O(neurons + synapses); no N x N matrix is formed.

Batching. Every function acts on one example, ``v`` of shape (neurons,), and can be vmapped. It also
accepts particles on TRAILING axes: ``v`` of shape (neurons, *batch), each parameter leaf either
unbatched, e.g. ``w`` (synapses,), or per particle, ``w`` (synapses, *batch). Then every per-neuron
and per-edge operation works on contiguous rows of particles, which XLA vectorises well: on a CPU
this layout is about twice as fast as ``jax.vmap`` over a leading axis (see BENCHMARKS.md). Both
give identical numbers.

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
    "SIGMOIDS",
    "Solver",
    "shared_sigmoid_problems",
    "sigmoid_conductance",
    "vector_field",
    "ltc_step",
    "reset_potentials",
    "force_inputs",
    "clamp_constants",
    "simulate",
]

SOLVERS = ("semi_implicit", "euler", "rk4")
AGGREGATIONS = ("ordered", "segment_sum")
SIGMOIDS = ("per_synapse", "per_neuron")
_MAX_UNROLLED_UNFOLDS = 8


@dataclass(frozen=True)
class Solver:
    """How a tick is integrated; static (hashable) under jit.

    Attributes:
        method: One of :data:`SOLVERS`.
        unfolds: Sub-steps per tick (the authors use 1, ncps 6).
        aggregation: How per-edge terms are summed per neuron: ``"ordered"`` (each neuron's
            incoming edges added one by one in insertion order, as the authors' simulator does, laid
            out as ELL slots so every add is a whole-array operation; the default, fastest for the
            circuits of the paper, see BENCHMARKS.md) or ``"segment_sum"``
            (``jax.ops.segment_sum``, which sums in an unspecified order: on a GPU its scatter-add
            order varies, so a vmapped and a trailing-axis population agree only to rounding there).
        sigmoid: ``"per_synapse"`` (the default: one sigmoid per chemical synapse, with its own
            mu and sigma) or ``"per_neuron"`` (one sigmoid per presynaptic neuron, with the mu and
            sigma of its first outgoing synapse, shared by all of them). ``"per_neuron"`` computes
            the same numbers, bit for bit, when every synapse leaving a neuron has the same mu and
            sigma (the authors' model: network-wide constants), in fewer exponentials; check a
            circuit with :func:`shared_sigmoid_problems` before choosing it, and keep mu and sigma
            out of training.
    """

    method: str = "semi_implicit"
    unfolds: int = 1
    aggregation: str = "ordered"
    sigmoid: str = "per_synapse"

    def __post_init__(self) -> None:
        if self.method not in SOLVERS:
            raise ValueError(f"Unknown solver method {self.method!r}; choose one of {SOLVERS}.")
        if not (isinstance(self.unfolds, int) and self.unfolds >= 1):
            raise ValueError(f"Solver unfolds must be an int >= 1, got {self.unfolds!r}.")
        if self.aggregation not in AGGREGATIONS:
            raise ValueError(
                f"Unknown aggregation {self.aggregation!r}; choose one of {AGGREGATIONS}."
            )
        if self.sigmoid not in SIGMOIDS:
            raise ValueError(f"Unknown sigmoid {self.sigmoid!r}; choose one of {SIGMOIDS}.")


def _rows(x: jax.Array, ndim: int) -> jax.Array:
    """x with trailing singleton axes so that an (items, *b) array broadcasts against ndim dims."""
    return x.reshape(x.shape + (1,) * (ndim - x.ndim))


def _accumulate(
    init: jax.Array, edge_values: jax.Array, structure: CircuitStructure, aggregation: str
) -> jax.Array:
    """out[i] = init[i] + the sum of edge_values[e] over the edges e into neuron i.

    Args:
        init: shape (neurons, *batch).
        edge_values: shape (edges, *batch), in the combined edge order of ``structure.incoming``.

    ``"ordered"`` adds the terms one by one in ``structure.incoming`` order, starting from
    ``init`` (the authors' order of float32 operations); ``"segment_sum"`` sums all edges first.
    """
    if edge_values.shape[0] == 0:
        return init
    if aggregation == "segment_sum":
        targets = np.asarray(structure.edge_targets, np.int32)
        return init + jax.ops.segment_sum(edge_values, targets, num_segments=structure.n_neurons)
    # ELL layout: slot k of every neuron holds its k-th incoming edge, or a row of zeros. Adding
    # slot by slot keeps each neuron's insertion order (x + 0.0 == x), and every add is a whole
    # (neurons, *batch) array, which vectorises (about 3x faster on a CPU than one sum per neuron).
    padded = jnp.concatenate([edge_values, jnp.zeros((1,) + edge_values.shape[1:], init.dtype)])
    acc = init
    for slot in _ell_slots(structure.incoming, edge_values.shape[0]):
        acc = acc + padded[np.asarray(slot, np.int32)]
    return acc


@functools.lru_cache(maxsize=256)
def _ell_slots(incoming: tuple[tuple[int, ...], ...], n_edges: int) -> tuple[tuple[int, ...], ...]:
    """Slot k: the k-th incoming edge of every neuron, or ``n_edges`` (the zero row) if it has none."""
    depth = max((len(edges) for edges in incoming), default=0)
    return tuple(
        tuple(edges[k] if k < len(edges) else n_edges for edges in incoming) for k in range(depth)
    )


@jax.custom_jvp
def _logistic(x: jax.Array) -> jax.Array:
    return 1.0 / (1.0 + jnp.exp(-x))


@_logistic.defjvp
def _logistic_jvp(primals, tangents):
    # d/dx = g (1 - g): finite everywhere, where the formula's own derivative exp(-x) / (1 +
    # exp(-x))^2 is inf / inf = NaN once exp(-x) overflows float32 (x < -88, e.g. a slope of 2 /mV
    # 45 mV under the threshold), and a NaN gradient then poisons a whole back-propagated episode
    (x,), (dx,) = primals, tangents
    g = _logistic(x)
    return g, g * (1.0 - g) * dx


def sigmoid_conductance(
    v_pre_mv: jax.Array, mu_mv: jax.Array, sigma_per_mv: jax.Array
) -> jax.Array:
    """Synaptic activation g = 1 / (1 + exp(-sigma (V_pre - mu))), in [0, 1]. Its values are that
    formula's, bit for bit; its derivative is g (1 - g), finite where ``exp`` overflows."""
    return _logistic(sigma_per_mv * (v_pre_mv - mu_mv))


@functools.lru_cache(maxsize=256)
def _sigmoid_sources(syn_pre: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(presynaptic neurons in first-use order, the first synapse of each, each synapse's position
    among those neurons) for one sigmoid per presynaptic neuron."""
    sources: dict[int, int] = {}
    for k, pre in enumerate(syn_pre):
        sources.setdefault(pre, k)
    position = {pre: j for j, pre in enumerate(sources)}
    return (
        np.asarray(list(sources), np.int32),
        np.asarray(list(sources.values()), np.int32),
        np.asarray([position[pre] for pre in syn_pre], np.int32),
    )


def shared_sigmoid_problems(structure: CircuitStructure, params: CircuitParams) -> list[str]:
    """Why ``Solver(sigmoid="per_neuron")`` would change the results for these (concrete)
    parameters: one line for each neuron whose outgoing synapses differ in mu or sigma; empty when
    it computes the same numbers as the default."""
    neurons, first, _ = _sigmoid_sources(structure.syn_pre)
    pre = np.asarray(structure.syn_pre)
    problems = []
    for name in ("mu_mv", "sigma_per_mv"):
        x = np.asarray(getattr(params, name))
        for n, f in zip(neurons, first, strict=True):
            if np.any(x[pre == n] != x[f]):
                problems.append(f"{structure.names[n]}: its outgoing synapses differ in {name}")
    return problems


def _edge_terms(
    structure: CircuitStructure, params: CircuitParams, v: jax.Array, sigmoid: str = "per_synapse"
) -> tuple[jax.Array, jax.Array]:
    """(conductance, drive) of every directed edge, each shape (edges, *batch), in the combined
    edge order of ``structure.incoming``: chemical synapses (w g(V_pre), w g(V_pre) E_rev), then
    both directions of each gap junction (w, w V_other)."""
    nd, batch = v.ndim, v.shape[1:]
    pre = np.asarray(structure.syn_pre, np.int32)
    if sigmoid == "per_neuron" and len(pre):
        neurons, first, position = _sigmoid_sources(structure.syn_pre)
        mu, sigma = params.mu_mv[first], params.sigma_per_mv[first]
        g = sigmoid_conductance(v[neurons], _rows(mu, nd), _rows(sigma, nd))[position]
    else:
        g = sigmoid_conductance(v[pre], _rows(params.mu_mv, nd), _rows(params.sigma_per_mv, nd))
    wg = jnp.broadcast_to(_rows(params.w, nd) * g, (structure.n_synapses,) + batch)
    w2 = _rows(jnp.concatenate([params.gap_w, params.gap_w]), nd)
    src = np.asarray(structure.gap_a + structure.gap_b, np.int32)
    gap_drive = jnp.broadcast_to(w2 * v[src], (len(src),) + batch)
    conductance = jnp.concatenate([wg, jnp.broadcast_to(w2, gap_drive.shape)])
    drive = jnp.concatenate([wg * _rows(params.erev_mv, nd), gap_drive])
    return conductance, drive


def _conductance_and_drive(
    structure: CircuitStructure,
    params: CircuitParams,
    v: jax.Array,
    aggregation: str,
    sigmoid: str = "per_synapse",
) -> tuple[jax.Array, jax.Array]:
    """(conductance, drive), each shape (neurons, *batch): C_m dV/dt = drive - conductance * V."""
    nd = v.ndim
    cond_e, drive_e = _edge_terms(structure, params, v, sigmoid)
    gleak = jnp.broadcast_to(_rows(params.gleak, nd), v.shape)
    leak_drive = jnp.broadcast_to(_rows(params.gleak * params.vleak_mv, nd), v.shape)
    conductance = _accumulate(gleak, cond_e, structure, aggregation)
    drive = _accumulate(leak_drive, drive_e, structure, aggregation)
    return conductance, drive


def vector_field(
    structure: CircuitStructure,
    params: CircuitParams,
    v: jax.Array,
    aggregation: str = "ordered",
    sigmoid: str = "per_synapse",
) -> jax.Array:
    """dV/dt of Eq. 1 in mV/s for potentials ``v`` (mV), shape (neurons, *batch) like ``v``;
    ``aggregation`` and ``sigmoid`` as in :class:`Solver`."""
    conductance, drive = _conductance_and_drive(structure, params, v, aggregation, sigmoid)
    return _divide(drive - conductance * v, _rows(params.cm, v.ndim))


def clamp_constants(structure: CircuitStructure, params: CircuitParams, v: jax.Array) -> jax.Array:
    """``v`` with every constant neuron set to its clamp potential."""
    if not structure.clamped:
        return v
    idx = np.asarray(structure.clamped, np.int32)
    clamp = jnp.broadcast_to(_rows(params.clamp_mv, v.ndim), (len(idx),) + v.shape[1:])
    return v.at[idx].set(clamp.astype(v.dtype))


def force_inputs(
    structure: CircuitStructure, v: jax.Array, inputs_mv: jax.Array | None
) -> jax.Array:
    """``v`` with the input neurons (``structure.inputs``) set to ``inputs_mv`` (mV).

    ``inputs_mv`` has shape (inputs,) or (inputs, *batch) (broadcast against ``v``'s batch axes).
    """
    if inputs_mv is None or not structure.inputs:
        return v
    inputs_mv = jnp.asarray(inputs_mv, v.dtype)
    if inputs_mv.ndim == 0 or inputs_mv.shape[0] != structure.n_inputs:
        raise ValueError(
            f"inputs_mv has shape {inputs_mv.shape}; the circuit has {structure.n_inputs} input "
            f"neurons {structure.inputs} (sensory, then pulse)."
        )
    inputs_mv = jnp.broadcast_to(_rows(inputs_mv, v.ndim), (structure.n_inputs,) + v.shape[1:])
    return v.at[np.asarray(structure.inputs, np.int32)].set(inputs_mv)


def reset_potentials(structure: CircuitStructure, params: CircuitParams) -> jax.Array:
    """The reset state: every neuron at its leak potential, then the constants clamped.

    Shape (neurons, *batch), where batch is the broadcast of the parameters' trailing axes.
    """
    batch = jnp.broadcast_shapes(*(leaf.shape[1:] for leaf in jax.tree_util.tree_leaves(params)))
    v = jnp.broadcast_to(_rows(params.vleak_mv, 1 + len(batch)), (structure.n_neurons,) + batch)
    return clamp_constants(structure, params, v)


def _divide(x: jax.Array, h: jax.Array) -> jax.Array:
    """x / h as a true IEEE division, elementwise, for an ``h`` that broadcasts against ``x``.

    XLA rewrites a division by a broadcast value into a multiplication by its reciprocal, which is
    off by one ulp in about a quarter of cases, and does so in some compiled contexts and not
    others (e.g. under vmap). Dividing by ``0 * x + h``, an array XLA cannot prove constant, keeps
    the division the authors' code performs, identically batched or not.
    """
    return x / (0.0 * x + h)


def _substep(
    structure: CircuitStructure, params: CircuitParams, v: jax.Array, h: jax.Array, solver: Solver
) -> jax.Array:
    agg, sig = solver.aggregation, solver.sigmoid
    if solver.method == "semi_implicit":
        # Same float32 operation order as the authors' Neuron::ComputeV_next:
        #   lhs = Cm/h + G_L (+ each edge's conductance); rhs = V Cm / h + G_L E_L (+ each drive).
        nd = v.ndim
        cond_e, drive_e = _edge_terms(structure, params, v, sig)
        cm = _rows(params.cm, nd)
        lhs0 = jnp.broadcast_to(_divide(cm, h) + _rows(params.gleak, nd), v.shape)
        rhs0 = _divide(v * cm, h) + _rows(params.gleak * params.vleak_mv, nd)
        v = _accumulate(rhs0, drive_e, structure, agg) / _accumulate(lhs0, cond_e, structure, agg)
    elif solver.method == "euler":
        v = v + h * vector_field(structure, params, v, agg, sig)
    else:  # rk4

        def f(x):
            return vector_field(structure, params, x, agg, sig)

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
        params: Parameters: leaves (items,) shared, or (items, *batch) per particle.
        v: Membrane potentials before the tick, mV, shape (neurons,) or (neurons, *batch).
        inputs_mv: Potentials forced on ``structure.inputs`` before the tick, mV, shape (inputs,)
            or (inputs, *batch); None forces nothing.
        dt: Tick length, s (the authors use 0.01 s).
        solver: Method, sub-steps per tick and aggregation (static).

    Returns:
        Potentials after the tick, mV, same shape and dtype as ``v``.
    """
    if v.ndim == 0 or v.shape[0] != structure.n_neurons:
        raise ValueError(
            f"v has shape {v.shape}; the circuit has {structure.n_neurons} neurons, so v must be "
            "(neurons,) or (neurons, *batch)."
        )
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
        v0: Initial potentials, mV, shape (neurons,) or (neurons, *batch).
        inputs_mv: Forced input potentials for each tick, mV, shape (time, inputs[, *batch]), or
            None for a free run (then ``n_steps`` is required).
        n_steps: Number of ticks when ``inputs_mv`` is None.

    Returns:
        Potentials, mV, shape (time + 1, neurons[, *batch]); row 0 is ``v0``.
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
