"""The design operators of the paper (Sec. IV, Fig. 2): binary wiring motifs between two neurons.

Each operator is a function ``(circuit, x, y, ...) -> circuit`` that adds its synapses and records on
each of them the operator's name, the design rule that asked for it (if any) and a reason in words, so
``circuit.why(pre, post, kind)`` can answer "why does this synapse exist?".

========================  ======================================  ===================================
operator                  wiring                                  dynamics (paper, Fig. 2)
========================  ======================================  ===================================
excitation                X -> Y excitatory                       Y follows X, no delay or memory
inhibition                X -> Y inhibitory                       Y anti-follows X
coupling                  X <-> Y gap junction                    X and Y phase-aligned
sequencing                X -> Y excitatory, Y -> X inhibitory    X then Y: Y switches X off
conservation              X <-> Y mutual excitation               synchronised, with memory
selection                 X <-> Y mutual inhibition               antagonistic: one wins
self_conservation         X -> X excitatory                       persistent activity (bistable)
========================  ======================================  ===================================

Weights are maximum conductances in the authors' units; the defaults (1.0) are mid-range for their
optimiser's bounds [0, 2].
"""

from __future__ import annotations

from collections.abc import Callable

from wormjax.circuit.circuit import Circuit, SynapseType

__all__ = [
    "OPERATORS",
    "excitation",
    "inhibition",
    "coupling",
    "sequencing",
    "conservation",
    "selection",
    "self_conservation",
    "latched_sequence",
    "apply_operator",
]


def _add(
    circuit: Circuit,
    pre: str | int,
    post: str | int,
    kind: SynapseType,
    w: float,
    operator: str,
    rule: int | None,
    reason: str,
) -> Circuit:
    return circuit.add_synapse(pre, post, kind, w, operator=operator, rule=rule, origin=reason)


def excitation(circuit: Circuit, x, y, w: float = 1.0, *, rule=None, reason: str = "") -> Circuit:
    """One excitatory synapse X -> Y."""
    return _add(circuit, x, y, SynapseType.EXCITATORY, w, "excitation", rule, reason)


def inhibition(circuit: Circuit, x, y, w: float = 1.0, *, rule=None, reason: str = "") -> Circuit:
    """One inhibitory synapse X -> Y."""
    return _add(circuit, x, y, SynapseType.INHIBITORY, w, "inhibition", rule, reason)


def coupling(circuit: Circuit, x, y, w: float = 1.0, *, rule=None, reason: str = "") -> Circuit:
    """One gap junction between X and Y (electrical, symmetric)."""
    return _add(circuit, x, y, SynapseType.GAP_JUNCTION, w, "coupling", rule, reason)


def sequencing(
    circuit: Circuit,
    x,
    y,
    w: float = 1.0,
    w_back: float | None = None,
    *,
    rule=None,
    reason: str = "",
) -> Circuit:
    """X excites Y and Y inhibits X (weight ``w_back``, default ``w``): X's activity hands over to Y."""
    c = _add(circuit, x, y, SynapseType.EXCITATORY, w, "sequencing", rule, reason)
    w_back = w if w_back is None else w_back
    return _add(c, y, x, SynapseType.INHIBITORY, w_back, "sequencing", rule, reason)


def conservation(circuit: Circuit, x, y, w: float = 1.0, *, rule=None, reason: str = "") -> Circuit:
    """Mutual excitation X -> Y and Y -> X: the pair keeps (conserves) a shared active state."""
    c = _add(circuit, x, y, SynapseType.EXCITATORY, w, "conservation", rule, reason)
    return _add(c, y, x, SynapseType.EXCITATORY, w, "conservation", rule, reason)


def selection(circuit: Circuit, x, y, w: float = 1.0, *, rule=None, reason: str = "") -> Circuit:
    """Mutual inhibition X -> Y and Y -> X: at most one of the two stays active."""
    c = _add(circuit, x, y, SynapseType.INHIBITORY, w, "selection", rule, reason)
    return _add(c, y, x, SynapseType.INHIBITORY, w, "selection", rule, reason)


def self_conservation(
    circuit: Circuit, x, w: float = 1.0, *, rule=None, reason: str = ""
) -> Circuit:
    """X excites itself: with a strong weight the neuron has two stable states (memory)."""
    return _add(circuit, x, x, SynapseType.EXCITATORY, w, "self_conservation", rule, reason)


def latched_sequence(
    circuit: Circuit,
    primitives,
    triggers,
    *,
    w_next: float = 0.3,
    w_back: float = 2.0,
    w_self: float = 2.0,
    w_end: float = 2.0,
    w_first_trigger: float = 0.6,
    w_trigger: float = 0.3,
) -> Circuit:
    """Command neurons ``primitives`` in sequence, each a latch started by its trigger (rules 1
    and 2), from the operators above:

    * each primitive excites its successor (``w_next``), which inhibits it (``w_back``):
      :func:`sequencing`;
    * each persists (:func:`self_conservation`, ``w_self``: with the default leak, stable at -70
      mV and near -23 mV) until its successor starts;
    * every later primitive inhibits those two or more steps before it (``w_end``), so a trigger
      that stays on cannot restart an early one;
    * trigger ``triggers[i]`` excites ``primitives[i]``: the first alone starts it
      (``w_first_trigger``), a later one only with its predecessor active (``w_trigger``).

    The synapses come in that order (what a trainable vector's layout follows).
    """
    primitives, triggers = tuple(primitives), tuple(triggers)
    if len(primitives) != len(triggers):
        raise ValueError(f"{len(primitives)} primitives but {len(triggers)} triggers")
    c = circuit
    for first, second in zip(primitives, primitives[1:]):
        c = sequencing(
            c, first, second, w_next, w_back, rule=1, reason=f"{first!r} runs before {second!r}"
        )
    for p in primitives:
        c = self_conservation(
            c, p, w_self, rule=1, reason=f"{p!r} persists until its successor starts"
        )
    for i, early in enumerate(primitives):
        for late in primitives[i + 2 :]:
            c = inhibition(c, late, early, w_end, rule=1, reason=f"{late!r} ends {early!r}")
    for t, p in zip(triggers, primitives):
        w = w_first_trigger if p == primitives[0] else w_trigger
        c = excitation(c, t, p, w, rule=2, reason=f"trigger {t!r} starts {p!r}")
    return c


OPERATORS: dict[str, Callable[..., Circuit]] = {
    "excitation": excitation,
    "inhibition": inhibition,
    "coupling": coupling,
    "sequencing": sequencing,
    "conservation": conservation,
    "selection": selection,
    "self_conservation": self_conservation,
}
"""Operators by name."""


def apply_operator(circuit: Circuit, name: str, *neurons, **kwargs) -> Circuit:
    """Apply the operator called ``name`` (see :data:`OPERATORS`) to ``neurons``."""
    try:
        op = OPERATORS[name]
    except KeyError:
        raise ValueError(f"Unknown design operator {name!r}; known: {sorted(OPERATORS)}.") from None
    return op(circuit, *neurons, **kwargs)
