"""Sensory -> motor pathways of a circuit: the attention structure the design rules create (Sec. V).

A pathway is a simple path from a sensory neuron to a motor neuron through the layers (sensory ->
upper interneurons -> command -> motor, see :data:`wormjax.design.LAYERS`). By default every step goes
to a later layer (the direct pathways the rules build, one per sensor-trigger-command-motor chain);
with ``lateral=True`` a path may also move within a layer (e.g. along the command sequence, or through
the unlabelled neurons of a ``.bnn`` network, which all sit in the interneuron layer). Chemical synapses
are followed from pre to post, gap junctions both ways.
"""

from __future__ import annotations

from dataclasses import dataclass

from wormjax.circuit.circuit import Circuit, SynapseType
from wormjax.design.rules import LAYERS

__all__ = ["Pathway", "sensory_motor_pathways", "sensory_depth"]


@dataclass(frozen=True)
class Pathway:
    """One pathway: neuron names from a sensory to a motor neuron, and the synapse kinds between."""

    neurons: tuple[str, ...]
    kinds: tuple[str, ...]

    def __str__(self) -> str:
        arrow = {"excitatory": " -> ", "inhibitory": " -| ", "gap_junction": " ~ "}
        out = self.neurons[0]
        for kind, name in zip(self.kinds, self.neurons[1:], strict=True):
            out += arrow[kind] + name
        return out

    @property
    def sign(self) -> int:
        """+1 if the path has an even number of inhibitory synapses, else -1."""
        return -1 if sum(k == "inhibitory" for k in self.kinds) % 2 else 1


def _layer_of(circuit: Circuit) -> list[int]:
    out = []
    for n in circuit.neurons:
        out.append(next(k for k, roles in enumerate(LAYERS) if n.role in roles))
    return out


def _out_edges(circuit: Circuit) -> list[list[tuple[int, str]]]:
    """Successors of each neuron: chemical synapses pre -> post, gap junctions both ways."""
    out_edges: list[list[tuple[int, str]]] = [[] for _ in circuit.neurons]
    for s in circuit.synapses:
        out_edges[s.pre].append((s.post, s.kind.value))
        if s.kind is SynapseType.GAP_JUNCTION:
            out_edges[s.post].append((s.pre, s.kind.value))
    return out_edges


def sensory_depth(circuit: Circuit) -> list[int]:
    """Each neuron's synaptic distance from the nearest sensory neuron (0 for sensory neurons,
    -1 where no sensory neuron reaches it), following synapses as the pathways do."""
    out_edges = _out_edges(circuit)
    depth = [0 if n.role.value == "sensory" else -1 for n in circuit.neurons]
    frontier = [i for i, d in enumerate(depth) if d == 0]
    while frontier:
        nxt = []
        for node in frontier:
            for post, _ in out_edges[node]:
                if depth[post] < 0:
                    depth[post] = depth[node] + 1
                    nxt.append(post)
        frontier = nxt
    return depth


def sensory_motor_pathways(
    circuit: Circuit, lateral: bool = False, max_length: int = 8, limit: int = 10_000
) -> list[Pathway]:
    """Every pathway (module docstring) of at most ``max_length`` synapses, sorted by sensor, motor
    and length; at most ``limit`` (raises ValueError if there are more: raise ``limit``)."""
    layer = _layer_of(circuit)
    out_edges = _out_edges(circuit)
    sensors = [i for i, n in enumerate(circuit.neurons) if n.role.value == "sensory"]
    motors = {i for i, n in enumerate(circuit.neurons) if n.role.value == "motor"}
    found: list[Pathway] = []

    def walk(path: list[int], kinds: list[str]) -> None:
        node = path[-1]
        if node in motors:
            found.append(Pathway(tuple(circuit.neurons[i].name for i in path), tuple(kinds)))
            if len(found) > limit:
                raise ValueError(f"More than {limit} pathways; pass a larger limit.")
            return
        if len(kinds) >= max_length:
            return
        for nxt, kind in out_edges[node]:
            forward = layer[nxt] > layer[node] or (lateral and layer[nxt] == layer[node] > 0)
            if nxt not in path and forward:
                walk(path + [nxt], kinds + [kind])

    for s in sensors:
        walk([s], [])
    return sorted(found, key=lambda p: (p.neurons[0], p.neurons[-1], len(p.kinds), p.neurons))
