"""The five design rules of the paper (Sec. V) as a circuit builder, and the sparsity of a design.

:func:`build_circuit` turns a :class:`~wormjax.design.task.TaskDescription` into a layered circuit
(sensory -> upper interneurons -> command -> motor), applying, in order:

* Rule 1 - one command neuron per motion primitive; a sequencing operator between temporally
  dependent primitives, conservation between parallel ones, selection between mutually exclusive ones,
  self-conservation on persistent ones;
* Rule 2 - one upper interneuron per trigger condition, exciting its primitive's command neuron;
* Rule 3 - each trigger coupled (gap junction) to the parameter or pulse neurons it listens to;
* Rule 4 - one sensory neuron per observation, coupled only to the triggers of its pathways;
* Rule 5 - one motor neuron per control action, excited by the commands of positively correlated
  primitives and inhibited by those of negatively correlated ones.

Every neuron records the rule that added it, every synapse its operator and rule and a reason.
"""

from __future__ import annotations

from wormjax.circuit.circuit import Circuit, Role
from wormjax.design.operators import (
    OPERATORS,
    coupling,
    excitation,
    inhibition,
    self_conservation,
)
from wormjax.design.task import RELATION_KINDS, TaskDescription, primitive_order, validate_task

__all__ = ["build_circuit", "design_sparsity", "LAYERS"]

LAYERS = (
    (Role.SENSORY, Role.CONSTANT, Role.PULSE),
    (Role.INTER, Role.HIDDEN),
    (Role.COMMAND,),
    (Role.MOTOR,),
)
"""The layers of a DO-based network, input to output (hidden neurons drawn with interneurons)."""


def build_circuit(task: TaskDescription) -> Circuit:
    """Apply the five design rules to ``task``.

    Neuron order: sensory, parameter (constant), pulse, upper interneurons, command neurons (in an
    order that respects the temporal relations), motor. Names are the task's names; a command neuron
    is named after its primitive.

    Raises:
        TaskError: If the task is invalid (see :func:`~wormjax.design.task.validate_task`).
    """
    validate_task(task)
    c = Circuit(name=task.name)
    for o in task.observations:
        c = c.add_neuron(
            o.name, Role.SENSORY, rule=4, origin=o.description or "observation variable"
        )
    for p in task.parameters:
        c = c.add_neuron(
            p.name,
            Role.CONSTANT,
            clamp_mv=p.potential_mv,
            rule=3,
            origin=f"parameter neuron at {p.potential_mv:g} mV",
        )
    for p in task.pulses:
        c = c.add_neuron(p.name, Role.PULSE, rule=3, origin="signal from another circuit module")
    for t in task.triggers:
        c = c.add_neuron(
            t.name,
            Role.INTER,
            rule=2,
            origin=t.description or f"trigger condition of {t.primitive!r}",
        )
    for p in primitive_order(task):
        c = c.add_neuron(p, Role.COMMAND, rule=1, origin=f"command neuron of primitive {p!r}")
    for a in task.actions:
        c = c.add_neuron(a.name, Role.MOTOR, rule=5, origin=a.description or "control action")

    # Rule 1: relations between the primitives' command neurons.
    for r in task.relations:
        op = RELATION_KINDS[r.kind]
        reason = {
            "temporal": f"{r.first!r} runs before {r.second!r}",
            "parallel": f"{r.first!r} and {r.second!r} run together",
            "exclusive": f"{r.first!r} and {r.second!r} exclude each other",
        }[r.kind]
        c = OPERATORS[op](c, r.first, r.second, r.weight, rule=1, reason=reason)
    for p in task.persistent:
        c = self_conservation(c, p, rule=1, reason=f"{p!r} persists once started")
    # Rule 2: each trigger excites its command neuron.
    for t in task.triggers:
        c = excitation(
            c,
            t.name,
            t.primitive,
            t.weight,
            rule=2,
            reason=f"trigger {t.name!r} starts {t.primitive!r}",
        )
    # Rule 3: triggers listen to their signals.
    for t in task.triggers:
        for s in t.signals:
            c = coupling(
                c, s, t.name, t.weight, rule=3, reason=f"{t.name!r} is conditioned on {s!r}"
            )
    # Rule 4: sensors couple only to the triggers of their pathways.
    for o in task.observations:
        for t in o.pathways:
            c = coupling(
                c, o.name, t, o.weight, rule=4, reason=f"{o.name!r} feeds the pathway of {t!r}"
            )
    # Rule 5: commands drive the motors.
    for a in task.actions:
        for p in a.excited_by:
            c = excitation(
                c,
                p,
                a.name,
                a.weight,
                rule=5,
                reason=f"{p!r} correlates positively with {a.name!r}",
            )
        for p in a.inhibited_by:
            c = inhibition(
                c,
                p,
                a.name,
                a.weight,
                rule=5,
                reason=f"{p!r} correlates negatively with {a.name!r}",
            )
    return c


def _layer(role: Role) -> int:
    for k, roles in enumerate(LAYERS):
        if role in roles:
            return k
    raise AssertionError(role)  # every role is in a layer


def design_sparsity(circuit: Circuit) -> dict[str, float | int | str]:
    """Sparsity of a circuit under two definitions (both reported; the paper does not define its own).

    * ``all_pairs`` = 1 - synapses / neurons^2: the fraction of absent connections among all ordered
      neuron pairs (self-pairs included), each chemical synapse and each gap junction counting once.
    * ``layered`` = 1 - synapses / (the synapses of the fully connected layered network with the same
      layers: every input (sensory, parameter, pulse) to every upper interneuron, every interneuron to
      every command neuron, every command neuron to every other and to itself, and every command neuron
      to every motor neuron). This compares a design with the dense network its rules could have
      produced, and is the sense in which the paper's designs are "about 80 % sparse".
    """
    counts = [0, 0, 0, 0]
    for n in circuit.neurons:
        counts[_layer(n.role)] += 1
    n_in, n_inter, n_cmd, n_motor = counts
    dense_layered = n_in * n_inter + n_inter * n_cmd + n_cmd * n_cmd + n_cmd * n_motor
    n_syn = circuit.n_synapses
    n = circuit.n_neurons
    return {
        "synapses": n_syn,
        "neurons": n,
        "all_pairs": 1.0 - n_syn / float(max(n * n, 1)),
        "layered": 1.0 - n_syn / float(dense_layered) if dense_layered else float("nan"),
        "layered_dense_synapses": dense_layered,
        "definition": "all_pairs = 1 - synapses/neurons^2; layered = 1 - synapses/(in*inter + "
        "inter*command + command^2 + command*motor)",
    }
