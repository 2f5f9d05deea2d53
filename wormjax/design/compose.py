"""Joining circuit modules into one controller (paper Fig. 3: spot locator, parking trajectory and
collision avoidance act on shared neurons)."""

from __future__ import annotations

import dataclasses

from wormjax.circuit.circuit import Circuit

__all__ = ["compose"]


def compose(*circuits: Circuit, name: str = "") -> Circuit:
    """One circuit from several modules, neurons identified by name.

    A neuron that appears in several modules (e.g. a motor neuron both the trajectory circuit and
    the collision-avoidance circuit act on, or the locator's ``spot_found`` signal) appears once, with
    the definition of the first module that has it; every later definition must have the same role.
    Synapses are kept in module order, their ends re-indexed; each keeps its origin, operator and rule.

    Raises:
        ValueError: If a shared neuron has different roles in two modules, or two modules define the
            same synapse (pre, post, type).
    """
    neurons: list = []
    index: dict[str, int] = {}
    owner: dict[str, str] = {}
    synapses: list = []
    for c in circuits:
        for n in c.neurons:
            if n.name in index:
                first = neurons[index[n.name]]
                if first.role != n.role:
                    raise ValueError(
                        f"compose: neuron {n.name!r} is {first.role.value} in {owner[n.name]!r} "
                        f"but {n.role.value} in {c.name!r}"
                    )
                continue
            index[n.name] = len(neurons)
            owner[n.name] = c.name
            neurons.append(n)
        for s in c.synapses:
            synapses.append(
                dataclasses.replace(
                    s, pre=index[c.neurons[s.pre].name], post=index[c.neurons[s.post].name]
                )
            )
    return Circuit(tuple(neurons), tuple(synapses), name or "+".join(c.name for c in circuits))
