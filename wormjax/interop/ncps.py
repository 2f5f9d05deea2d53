"""Interop with ncps (``pip install wormjax[ncps]``): its ``Wiring`` objects as circuits and back.

An ncps ``Wiring`` holds the sparsity and polarity of an LTC network: ``adjacency_matrix[src, dest]``
(units x units) and ``sensory_adjacency_matrix[input, dest]`` (inputs x units), entries +1 (excitatory),
-1 (inhibitory) or 0; the first ``output_dim`` units are the motor neurons, and an NCP wiring also names
command and inter neurons (``get_type_of_neuron``). It has no weights, gap junctions, constant or pulse
neurons, and its inputs are not neurons with dynamics but values fed into the synapses.

* :func:`from_ncps_wiring` gives a circuit with one sensory neuron per input (``in0``, ``in1``, ...) and
  one neuron per unit (``u0``, ...) with the role ncps gives it; every synapse gets weight ``w``.
* :func:`to_ncps_wiring` goes the other way: the externally set neurons (sensory, then pulse, then
  constant) become ncps inputs and the other neurons units, motor neurons first (ncps' convention).
  Gap junctions have no ncps equivalent: by default they raise ValueError; ``gap_junctions="drop"``
  leaves them out and ``gap_junctions="excitatory"`` turns each into excitatory synapses (input ->
  unit for a junction on an input, both ways between two units), which keeps the pathways of a design
  made with coupling operators.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from wormjax.circuit.circuit import Circuit, Role, SynapseType

__all__ = ["NcpsExport", "from_ncps_wiring", "to_ncps_wiring"]

_ROLE_OF_NCPS = {"motor": Role.MOTOR, "command": Role.COMMAND, "inter": Role.INTER}


def _ncps_wirings():
    try:
        from ncps import wirings
    except ImportError:
        raise ImportError(
            "ncps is not installed: `pip install wormjax[ncps]` (or `pip install ncps`)."
        ) from None
    return wirings


def from_ncps_wiring(wiring: Any, w: float = 1.0, name: str = "") -> Circuit:
    """A circuit with the neurons, roles and synapse polarities of an ncps ``Wiring``.

    Args:
        wiring: An ncps ``Wiring`` (built, so that its input dimension is known).
        w: Weight given to every synapse (ncps wirings carry none).
        name: Circuit name (default: the wiring's class name).
    """
    if getattr(wiring, "input_dim", None) is None:
        raise ValueError("The ncps wiring is not built: call wiring.build(input_dim) first.")
    units, n_in = int(wiring.units), int(wiring.input_dim)
    adj = np.asarray(wiring.adjacency_matrix)
    sens = np.asarray(wiring.sensory_adjacency_matrix)
    if adj.shape != (units, units) or sens.shape != (n_in, units):
        raise ValueError(
            f"ncps wiring matrices have shapes {adj.shape} and {sens.shape}; expected "
            f"({units}, {units}) and ({n_in}, {units})."
        )
    c = Circuit(name=name or type(wiring).__name__)
    for j in range(n_in):
        c = c.add_neuron(f"in{j}", Role.SENSORY, origin=f"ncps input {j}")
    for i in range(units):
        kind = wiring.get_type_of_neuron(i)
        c = c.add_neuron(
            f"u{i}", _ROLE_OF_NCPS.get(kind, Role.INTER), origin=f"ncps unit {i} ({kind})"
        )
    synapses = []
    for names, matrix in ((lambda a: f"in{a}", sens), (lambda a: f"u{a}", adj)):
        for src, dest in zip(*np.nonzero(matrix), strict=True):
            polarity = int(matrix[src, dest])
            if polarity not in (-1, 1):
                raise ValueError(f"ncps polarity {polarity} at ({src}, {dest}); expected -1 or +1.")
            kind = SynapseType.EXCITATORY if polarity > 0 else SynapseType.INHIBITORY
            synapses.append((names(src), f"u{dest}", kind))
    for pre, post, kind in synapses:
        c = c.add_synapse(pre, post, kind, w, origin="ncps wiring")
    return c


@dataclass(frozen=True)
class NcpsExport:
    """Result of :func:`to_ncps_wiring`.

    Attributes:
        wiring: The ncps ``Wiring`` (built).
        input_names: Circuit neuron names of the wiring's inputs, in input order.
        unit_names: Circuit neuron names of the wiring's units, in unit order (motors first).
    """

    wiring: Any
    input_names: tuple[str, ...]
    unit_names: tuple[str, ...]


def to_ncps_wiring(circuit: Circuit, gap_junctions: str = "error") -> NcpsExport:
    """The wiring of ``circuit`` as an ncps ``Wiring`` (see the module docstring).

    Args:
        circuit: The circuit.
        gap_junctions: ``"error"`` (default), ``"drop"`` or ``"excitatory"``.

    Raises:
        ValueError: For what ncps cannot hold (listed).
    """
    if gap_junctions not in ("error", "drop", "excitatory"):
        raise ValueError(
            f"gap_junctions must be 'error', 'drop' or 'excitatory', got {gap_junctions!r}."
        )
    inputs = (
        circuit.neurons_with_role(Role.SENSORY)
        + circuit.neurons_with_role(Role.PULSE)
        + circuit.neurons_with_role(Role.CONSTANT)
    )
    problems = []
    gaps = circuit.synapses_of_type(SynapseType.GAP_JUNCTION)
    if gaps and gap_junctions == "error":
        problems.append(f"{len(gaps)} gap junction(s) (pass gap_junctions='drop' or 'excitatory')")
    into_inputs = [s for s in circuit.synapses if s.kind.is_chemical and s.post in inputs]
    gap_between_inputs = [s for s in gaps if s.pre in inputs and s.post in inputs]
    if into_inputs or (gap_between_inputs and gap_junctions == "excitatory"):
        problems.append(
            f"{len(into_inputs) + len(gap_between_inputs)} synapse(s) end on sensory, pulse or "
            "constant neurons, which are ncps inputs"
        )
    if problems:
        raise ValueError("Circuit cannot be an ncps wiring: " + "; ".join(problems))
    motors = circuit.neurons_with_role(Role.MOTOR)
    others = [i for i in range(circuit.n_neurons) if i not in inputs and i not in motors]
    units = list(motors) + others
    unit_of = {neuron: k for k, neuron in enumerate(units)}
    input_of = {neuron: k for k, neuron in enumerate(inputs)}
    wiring = _ncps_wirings().Wiring(len(units))
    wiring.set_output_dim(len(motors))
    wiring.build(len(inputs))

    def connect(pre: int, post: int, polarity: int) -> None:
        if pre in input_of:
            wiring.add_sensory_synapse(input_of[pre], unit_of[post], polarity)
        else:
            wiring.add_synapse(unit_of[pre], unit_of[post], polarity)

    for s in circuit.synapses:
        if s.kind.is_chemical:
            connect(s.pre, s.post, 1 if s.kind is SynapseType.EXCITATORY else -1)
        elif gap_junctions == "excitatory":
            ends = [(s.pre, s.post), (s.post, s.pre)]
            for pre, post in ends:
                if post not in input_of:
                    connect(pre, post, 1)
    names = [n.name for n in circuit.neurons]
    return NcpsExport(
        wiring,
        tuple(names[i] for i in inputs),
        tuple(names[i] for i in units),
    )
