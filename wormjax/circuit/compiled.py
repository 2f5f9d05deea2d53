"""Compile a :class:`~wormjax.circuit.Circuit` into what the JAX dynamics consume.

* :class:`CircuitStructure` - static and hashable (ints and tuples only): the sparse adjacency as edge
  index tuples, fixed at trace time, and the neurons of each role. Pass it as a static argument.
* :class:`CircuitParams` - a pytree of arrays: every per-neuron and per-synapse parameter. This is what
  an optimizer changes and what ``jax.vmap`` maps over for a population.
* A trainable mask: a :class:`CircuitParams` of NumPy bool arrays, and :func:`ravel_trainable` /
  :func:`unravel_trainable` to move between the parameter pytree and one flat vector.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from wormjax.circuit.circuit import Circuit, Role, SynapseType

__all__ = [
    "CircuitStructure",
    "CircuitParams",
    "compile_circuit",
    "trainable_mask",
    "count_trainable",
    "ravel_trainable",
    "unravel_trainable",
    "params_to_circuit",
    "transfer_params",
]


@dataclass(frozen=True)
class CircuitStructure:
    """Static wiring of a compiled circuit; hashable by value.

    Attributes:
        n_neurons: Number of neurons N.
        syn_pre: Presynaptic neuron of each chemical synapse, length S.
        syn_post: Postsynaptic neuron of each chemical synapse, length S.
        gap_a: One end of each gap junction, length G.
        gap_b: The other end of each gap junction, length G.
        clamped: Constant neurons, clamped to ``CircuitParams.clamp_mv`` after every solver step.
        inputs: Neurons forced from outside before each tick (sensory, then pulse neurons, each in
            index order); the ``inputs`` vector of :func:`wormjax.dynamics.ltc_step` follows this order.
        motor: Motor neurons, in index order.
        names: Neuron names, length N.
        roles: Neuron roles (``Role.value`` strings), length N.
        incoming: For each neuron, its incoming directed edges in circuit (insertion) order, as
            positions in the combined edge list ``[chemical 0..S-1, gap a->b 0..G-1, gap b->a
            0..G-1]``. Sums are accumulated in this order, as the authors' simulator does, so
            float32 results match theirs to rounding.
    """

    n_neurons: int
    syn_pre: tuple[int, ...]
    syn_post: tuple[int, ...]
    gap_a: tuple[int, ...]
    gap_b: tuple[int, ...]
    clamped: tuple[int, ...]
    inputs: tuple[int, ...]
    motor: tuple[int, ...]
    names: tuple[str, ...]
    roles: tuple[str, ...]
    incoming: tuple[tuple[int, ...], ...]

    @property
    def edge_targets(self) -> tuple[int, ...]:
        """Target neuron of each combined directed edge (see ``incoming``)."""
        return self.syn_post + self.gap_b + self.gap_a

    @property
    def edge_sources(self) -> tuple[int, ...]:
        """Source neuron of each combined directed edge (see ``incoming``)."""
        return self.syn_pre + self.gap_a + self.gap_b

    @property
    def n_synapses(self) -> int:
        return len(self.syn_pre)

    @property
    def n_gap_junctions(self) -> int:
        return len(self.gap_a)

    @property
    def n_inputs(self) -> int:
        return len(self.inputs)


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class CircuitParams:
    """All numeric parameters of a compiled circuit (a pytree; leading axes may be batched).

    Attributes:
        cm: Membrane capacitance, shape (neurons,).
        gleak: Leak conductance, shape (neurons,).
        vleak_mv: Leak potential, mV, shape (neurons,).
        w: Chemical synapse maximum conductance, shape (synapses,).
        mu_mv: Sigmoid half-activation, mV, shape (synapses,).
        sigma_per_mv: Sigmoid slope, 1/mV, shape (synapses,).
        erev_mv: Reversal potential, mV, shape (synapses,).
        gap_w: Gap junction conductance, shape (gap_junctions,).
        clamp_mv: Potential of each clamped neuron, mV, shape (clamped,).
    """

    cm: jax.Array
    gleak: jax.Array
    vleak_mv: jax.Array
    w: jax.Array
    mu_mv: jax.Array
    sigma_per_mv: jax.Array
    erev_mv: jax.Array
    gap_w: jax.Array
    clamp_mv: jax.Array


_NEURON_FIELDS = {"cm": "cm", "gleak": "gleak", "vleak": "vleak_mv"}
_SYNAPSE_FIELDS = {"w": "w", "mu": "mu_mv", "sigma": "sigma_per_mv", "erev": "erev_mv"}


def _float_array(values) -> jax.Array:
    # float32 unless jax x64 is on (then float64): jnp's default float dtype.
    return jnp.asarray(
        np.asarray(values, dtype=np.float64), dtype=jax.dtypes.canonicalize_dtype(np.float64)
    )


def _synapse_positions(circuit: Circuit) -> tuple[list[int], list[int]]:
    """Positions in ``circuit.synapses`` of the chemical synapses and of the gap junctions: the
    order of ``CircuitParams.w`` (and mu, sigma, erev) and of ``CircuitParams.gap_w``."""
    chem = [k for k, s in enumerate(circuit.synapses) if s.kind.is_chemical]
    gaps = [k for k, s in enumerate(circuit.synapses) if s.kind is SynapseType.GAP_JUNCTION]
    return chem, gaps


def compile_circuit(circuit: Circuit) -> tuple[CircuitStructure, CircuitParams]:
    """Split a circuit into its static structure and its parameter pytree.

    Args:
        circuit: The circuit to compile.

    Returns:
        ``(structure, params)``. Arrays are float32 by default, float64 when ``jax_enable_x64`` is on.
    """
    chem_pos, gap_pos = _synapse_positions(circuit)
    chem = [circuit.synapses[k] for k in chem_pos]
    gaps = [circuit.synapses[k] for k in gap_pos]
    clamped = circuit.neurons_with_role(Role.CONSTANT)
    n_chem, n_gap = len(chem), len(gaps)
    incoming: list[list[int]] = [[] for _ in circuit.neurons]
    chem_k = gap_k = 0
    for s in circuit.synapses:
        if s.kind.is_chemical:
            incoming[s.post].append(chem_k)
            chem_k += 1
        else:  # both ends hear the junction, in the order the junction was added
            incoming[s.post].append(n_chem + gap_k)
            incoming[s.pre].append(n_chem + n_gap + gap_k)
            gap_k += 1
    structure = CircuitStructure(
        n_neurons=circuit.n_neurons,
        syn_pre=tuple(s.pre for s in chem),
        syn_post=tuple(s.post for s in chem),
        gap_a=tuple(s.pre for s in gaps),
        gap_b=tuple(s.post for s in gaps),
        clamped=clamped,
        inputs=circuit.neurons_with_role(Role.SENSORY) + circuit.neurons_with_role(Role.PULSE),
        motor=circuit.neurons_with_role(Role.MOTOR),
        names=tuple(n.name for n in circuit.neurons),
        roles=tuple(n.role.value for n in circuit.neurons),
        incoming=tuple(tuple(g) for g in incoming),
    )
    params = CircuitParams(
        cm=_float_array([n.cm for n in circuit.neurons]),
        gleak=_float_array([n.gleak for n in circuit.neurons]),
        vleak_mv=_float_array([n.vleak_mv for n in circuit.neurons]),
        w=_float_array([s.w for s in chem]),
        mu_mv=_float_array([s.mu_mv for s in chem]),
        sigma_per_mv=_float_array([s.sigma_per_mv for s in chem]),
        erev_mv=_float_array([s.erev_mv for s in chem]),
        gap_w=_float_array([s.w for s in gaps]),
        clamp_mv=_float_array([circuit.neurons[i].clamp_mv for i in clamped]),
    )
    return structure, params


def trainable_mask(circuit: Circuit) -> CircuitParams:
    """Which parameters are learned: a :class:`CircuitParams` of NumPy bool arrays.

    Taken from each neuron's and synapse's ``trainable`` set; clamp potentials are never trainable.
    """
    chem_pos, gap_pos = _synapse_positions(circuit)
    chem = [circuit.synapses[k] for k in chem_pos]
    gaps = [circuit.synapses[k] for k in gap_pos]
    fields: dict[str, np.ndarray] = {}
    for short, name in _NEURON_FIELDS.items():
        fields[name] = np.array([short in n.trainable for n in circuit.neurons], dtype=bool)
    for short, name in _SYNAPSE_FIELDS.items():
        fields[name] = np.array([short in s.trainable for s in chem], dtype=bool)
    fields["gap_w"] = np.array(["w" in s.trainable for s in gaps], dtype=bool)
    fields["clamp_mv"] = np.zeros(len(circuit.neurons_with_role(Role.CONSTANT)), dtype=bool)
    return CircuitParams(**fields)


def count_trainable(mask: CircuitParams) -> int:
    """Number of trainable scalars in a mask."""
    return int(sum(np.count_nonzero(m) for m in jax.tree_util.tree_leaves(mask)))


def _leaf_indices(mask: CircuitParams) -> list[np.ndarray]:
    return [np.flatnonzero(np.asarray(m)) for m in jax.tree_util.tree_leaves(mask)]


def ravel_trainable(params: CircuitParams, mask: CircuitParams) -> jax.Array:
    """The trainable entries of ``params`` as one vector, in field order, shape (n_trainable,).

    ``mask`` is static (NumPy); works under jit and vmap.
    """
    leaves = jax.tree_util.tree_leaves(params)
    parts = [leaf[idx] for leaf, idx in zip(leaves, _leaf_indices(mask), strict=True) if idx.size]
    if not parts:
        return jnp.zeros((0,), dtype=jax.dtypes.canonicalize_dtype(np.float64))
    return jnp.concatenate(parts)


def unravel_trainable(
    vector: jax.Array, params: CircuitParams, mask: CircuitParams
) -> CircuitParams:
    """``params`` with its trainable entries replaced from ``vector`` (inverse of ravel_trainable).

    ``vector`` has shape (n_trainable,), or (n_trainable, *batch) for a population on trailing axes
    (see :mod:`wormjax.dynamics.ltc`): then each leaf with trainable entries becomes
    (items, *batch) and the others stay shared.
    """
    leaves, treedef = jax.tree_util.tree_flatten(params)
    indices = _leaf_indices(mask)
    total = sum(idx.size for idx in indices)
    if vector.ndim == 0 or vector.shape[0] != total:
        raise ValueError(f"Vector has shape {vector.shape}; the mask selects {total} entries.")
    batch = vector.shape[1:]
    out, offset = [], 0
    for leaf, idx in zip(leaves, indices, strict=True):
        if idx.size:
            leaf = jnp.broadcast_to(
                leaf.reshape(leaf.shape + (1,) * len(batch)), leaf.shape + batch
            )
            leaf = leaf.at[idx].set(vector[offset : offset + idx.size].astype(leaf.dtype))
            offset += idx.size
        out.append(leaf)
    return jax.tree_util.tree_unflatten(treedef, out)


def params_to_circuit(circuit: Circuit, params: CircuitParams) -> Circuit:
    """Write an (unbatched) parameter pytree back into a copy of ``circuit`` (e.g. after training)."""

    def exact(a):
        # float32 values become the shortest decimal that reads back to them (0.05, not 0.0500000007)
        a = np.asarray(a)
        if a.dtype == np.float32:
            return np.array([float(str(x)) for x in a.ravel()], np.float64).reshape(a.shape)
        return a.astype(np.float64)

    p = jax.tree_util.tree_map(exact, params)
    chem_pos, gap_pos = _synapse_positions(circuit)
    clamped = circuit.neurons_with_role(Role.CONSTANT)
    neurons = list(circuit.neurons)
    for i, n in enumerate(neurons):
        neurons[i] = dataclasses.replace(
            n, cm=float(p.cm[i]), gleak=float(p.gleak[i]), vleak_mv=float(p.vleak_mv[i])
        )
    for j, i in enumerate(clamped):
        neurons[i] = dataclasses.replace(neurons[i], clamp_mv=float(p.clamp_mv[j]))
    synapses = list(circuit.synapses)
    for j, k in enumerate(chem_pos):
        synapses[k] = dataclasses.replace(
            synapses[k],
            w=float(p.w[j]),
            mu_mv=float(p.mu_mv[j]),
            sigma_per_mv=float(p.sigma_per_mv[j]),
            erev_mv=float(p.erev_mv[j]),
        )
    for j, k in enumerate(gap_pos):
        synapses[k] = dataclasses.replace(synapses[k], w=float(p.gap_w[j]))
    return dataclasses.replace(circuit, neurons=tuple(neurons), synapses=tuple(synapses))


def _synapse_keys(circuit: Circuit, positions: list[int]) -> list[tuple]:
    """(pre name, post name, type) of the synapses at ``positions`` (a circuit holds one synapse
    of a type from one neuron to another)."""
    names = [n.name for n in circuit.neurons]
    return [
        (names[circuit.synapses[k].pre], names[circuit.synapses[k].post], circuit.synapses[k].kind)
        for k in positions
    ]


def transfer_params(
    src: Circuit, src_params: CircuitParams, dst: Circuit, dst_params: CircuitParams
) -> CircuitParams:
    """``dst_params`` with the values of everything ``src`` also has taken from ``src_params``:
    neurons and clamp potentials by name, synapses by (pre, post, type).
    What only ``dst`` has keeps its value in ``dst_params``; what only ``src`` has is dropped. E.g.
    a trained parameter set carried over to a design that adds synapses (unbatched parameters).
    """

    def pairs(src_keys, dst_keys):
        where = {k: i for i, k in enumerate(src_keys)}
        got = [(where[k], j) for j, k in enumerate(dst_keys) if k in where]
        return (np.array([a for a, _ in got], int), np.array([b for _, b in got], int))

    def copy(dst_leaf, src_leaf, index):
        i, j = index
        if not j.size:
            return dst_leaf
        out = np.array(dst_leaf)
        out[j] = np.asarray(src_leaf)[i]
        return jnp.asarray(out, dst_leaf.dtype)

    neuron = pairs([n.name for n in src.neurons], [n.name for n in dst.neurons])
    clamp = pairs(
        [src.neurons[i].name for i in src.neurons_with_role(Role.CONSTANT)],
        [dst.neurons[i].name for i in dst.neurons_with_role(Role.CONSTANT)],
    )
    (src_chem, src_gap), (dst_chem, dst_gap) = _synapse_positions(src), _synapse_positions(dst)
    chem = pairs(_synapse_keys(src, src_chem), _synapse_keys(dst, dst_chem))
    gap = pairs(_synapse_keys(src, src_gap), _synapse_keys(dst, dst_gap))
    which = {"cm": neuron, "gleak": neuron, "vleak_mv": neuron, "w": chem, "mu_mv": chem,
             "sigma_per_mv": chem, "erev_mv": chem, "gap_w": gap, "clamp_mv": clamp}  # fmt: skip
    return CircuitParams(
        **{
            f.name: copy(getattr(dst_params, f.name), getattr(src_params, f.name), which[f.name])
            for f in dataclasses.fields(CircuitParams)
        }
    )
