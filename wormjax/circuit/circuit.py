"""A readable, editable description of an LTC circuit.

A :class:`Circuit` is build-time data (plain Python floats and strings): named neurons with a role and
per-neuron parameters, and typed synapses with per-synapse parameters. It is immutable; every edit
returns a new circuit. :func:`wormjax.circuit.compile_circuit` turns it into the static structure and
the parameter pytree that the JAX dynamics consume.

Defaults are the authors' network-wide constants (shared/reference README, "The authors' neuron model"):
E_exc = 0 mV, E_inh = -90 mV, V_leak = -70 mV, G_leak = 1, mu = -40 mV, sigma = 0.5 /mV, Cm = 0.05.
Conductances (G_leak, w) and capacitance (Cm) are in the authors' normalised units: with dt in seconds,
Cm / dt and the conductances are added in the same equation, so Cm is in conductance x seconds.
"""

from __future__ import annotations

import dataclasses
import enum
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

__all__ = [
    "DEFAULT_CM",
    "DEFAULT_GLEAK",
    "DEFAULT_VLEAK_MV",
    "DEFAULT_MU_MV",
    "DEFAULT_SIGMA_PER_MV",
    "E_EXCITATORY_MV",
    "E_INHIBITORY_MV",
    "NEURON_PARAMS",
    "SYNAPSE_PARAMS",
    "Role",
    "SynapseType",
    "Neuron",
    "Synapse",
    "Circuit",
]

DEFAULT_CM = 0.05
"""Membrane capacitance of the authors' neurons (normalised units)."""
DEFAULT_GLEAK = 1.0
"""Leak conductance of the authors' neurons (normalised units)."""
DEFAULT_VLEAK_MV = -70.0
"""Leak (resting) potential, mV."""
DEFAULT_MU_MV = -40.0
"""Half-activation potential of the synaptic sigmoid, mV."""
DEFAULT_SIGMA_PER_MV = 0.5
"""Slope of the synaptic sigmoid, 1/mV."""
E_EXCITATORY_MV = 0.0
"""Reversal potential of an excitatory chemical synapse, mV."""
E_INHIBITORY_MV = -90.0
"""Reversal potential of an inhibitory chemical synapse, mV."""

NEURON_PARAMS = ("cm", "gleak", "vleak")
"""Per-neuron parameters that can be marked trainable."""
SYNAPSE_PARAMS = ("w", "mu", "sigma", "erev")
"""Per-synapse parameters that can be marked trainable (a gap junction has only ``w``)."""


class Role(str, enum.Enum):
    """What a neuron does in the layered design of the paper (Sec. V)."""

    SENSORY = "sensory"
    """Forced from an observation each tick (Rule 4)."""
    INTER = "inter"
    """Upper interneuron: one trigger condition (Rule 2)."""
    COMMAND = "command"
    """Command neuron: one motion primitive (Rule 1)."""
    MOTOR = "motor"
    """Read out as a control action (Rule 5)."""
    CONSTANT = "constant"
    """Clamped to a fixed potential (the authors' ``const`` neurons)."""
    PULSE = "pulse"
    """Forced from a time schedule, e.g. the parking start pulse."""
    HIDDEN = "hidden"
    """No role known (e.g. a neuron read from a ``.bnn`` file without an interface binding)."""


class SynapseType(str, enum.Enum):
    """The three synapse types of Eq. 1."""

    EXCITATORY = "excitatory"
    INHIBITORY = "inhibitory"
    GAP_JUNCTION = "gap_junction"

    @property
    def is_chemical(self) -> bool:
        return self is not SynapseType.GAP_JUNCTION

    @property
    def default_erev_mv(self) -> float | None:
        """Reversal potential a synapse of this type gets unless told otherwise, mV."""
        return {
            SynapseType.EXCITATORY: E_EXCITATORY_MV,
            SynapseType.INHIBITORY: E_INHIBITORY_MV,
        }.get(self)


def _check_trainable(names: Iterable[str], allowed: tuple[str, ...], what: str) -> frozenset[str]:
    names = frozenset(names)
    unknown = sorted(names - set(allowed))
    if unknown:
        raise ValueError(
            f"{what}: unknown trainable parameter(s) {unknown}; allowed are {list(allowed)}."
        )
    return names


def _check_rule(rule: int | None, what: str) -> None:
    if rule is not None and rule not in (1, 2, 3, 4, 5):
        raise ValueError(f"{what}: design rule must be 1..5 or None, got {rule!r}.")


@dataclass(frozen=True)
class Neuron:
    """One neuron of a circuit.

    Attributes:
        name: Unique name within the circuit.
        role: What the neuron does (:class:`Role`).
        cm: Membrane capacitance C_m (normalised units, > 0).
        gleak: Leak conductance omega_L (>= 0).
        vleak_mv: Leak reversal potential E_L, mV.
        clamp_mv: Potential a ``CONSTANT`` neuron is clamped to, mV; None for every other role.
        trainable: Names from :data:`NEURON_PARAMS` that an optimizer may change.
        origin: Free text: why this neuron exists (design rule, file and line, ...).
        rule: The design rule (1-5, paper Sec. V) that added the neuron, or None.
    """

    name: str
    role: Role = Role.HIDDEN
    cm: float = DEFAULT_CM
    gleak: float = DEFAULT_GLEAK
    vleak_mv: float = DEFAULT_VLEAK_MV
    clamp_mv: float | None = None
    trainable: frozenset[str] = frozenset()
    origin: str = ""
    rule: int | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "role", Role(self.role))
        _check_rule(self.rule, f"neuron {self.name!r}")
        object.__setattr__(
            self,
            "trainable",
            _check_trainable(self.trainable, NEURON_PARAMS, f"neuron {self.name!r}"),
        )
        if not self.name:
            raise ValueError("A neuron needs a non-empty name.")
        if not self.cm > 0:
            raise ValueError(f"Neuron {self.name!r}: capacitance cm must be > 0, got {self.cm}.")
        if not self.gleak >= 0:
            raise ValueError(f"Neuron {self.name!r}: gleak must be >= 0, got {self.gleak}.")
        if (self.role is Role.CONSTANT) != (self.clamp_mv is not None):
            raise ValueError(
                f"Neuron {self.name!r}: a constant neuron needs clamp_mv and only a constant neuron "
                f"may have one (role={self.role.value}, clamp_mv={self.clamp_mv})."
            )


@dataclass(frozen=True)
class Synapse:
    """One synapse, from ``pre`` to ``post`` (neuron indices).

    A gap junction is symmetric: it couples ``pre`` and ``post`` both ways with the same ``w`` and has
    no sigmoid, so ``mu``, ``sigma`` and ``erev_mv`` are None for it.

    Attributes:
        pre: Index of the presynaptic neuron (for a gap junction: one end).
        post: Index of the postsynaptic neuron (for a gap junction: the other end).
        kind: :class:`SynapseType`.
        w: Maximum conductance omega (>= 0).
        mu_mv: Sigmoid half-activation potential, mV (chemical only).
        sigma_per_mv: Sigmoid slope, 1/mV (chemical only).
        erev_mv: Reversal potential E_R, mV (chemical only; defaults from the type).
        trainable: Names from :data:`SYNAPSE_PARAMS` that an optimizer may change (default: ``w``).
        origin: Why this synapse exists, in words (the reason given to the design operator, or the
            file and line it was read from).
        operator: The design operator that made it (e.g. ``"sequencing"``), or ``""``.
        rule: The design rule (1-5, paper Sec. V) that asked for the operator, or None.
    """

    pre: int
    post: int
    kind: SynapseType
    w: float
    mu_mv: float | None = None
    sigma_per_mv: float | None = None
    erev_mv: float | None = None
    trainable: frozenset[str] = frozenset({"w"})
    origin: str = ""
    operator: str = ""
    rule: int | None = None

    def __post_init__(self) -> None:
        kind = SynapseType(self.kind)
        object.__setattr__(self, "kind", kind)
        where = f"{kind.value} synapse {self.pre}->{self.post}"
        if kind.is_chemical:
            if self.mu_mv is None:
                object.__setattr__(self, "mu_mv", DEFAULT_MU_MV)
            if self.sigma_per_mv is None:
                object.__setattr__(self, "sigma_per_mv", DEFAULT_SIGMA_PER_MV)
            if self.erev_mv is None:
                object.__setattr__(self, "erev_mv", kind.default_erev_mv)
            allowed = SYNAPSE_PARAMS
        else:
            if any(x is not None for x in (self.mu_mv, self.sigma_per_mv, self.erev_mv)):
                raise ValueError(f"{where}: a gap junction has no mu, sigma or erev.")
            if self.pre == self.post:
                raise ValueError(f"{where}: a gap junction needs two different neurons.")
            allowed = ("w",)
        object.__setattr__(self, "trainable", _check_trainable(self.trainable, allowed, where))
        _check_rule(self.rule, where)
        if not self.w >= 0:
            raise ValueError(f"{where}: weight w must be >= 0, got {self.w}.")

    @property
    def key(self) -> tuple[int, int, SynapseType]:
        """Identity of the synapse: (pre, post, type); a gap junction's ends are unordered."""
        if self.kind is SynapseType.GAP_JUNCTION:
            a, b = sorted((self.pre, self.post))
            return (a, b, self.kind)
        return (self.pre, self.post, self.kind)


@dataclass(frozen=True)
class Circuit:
    """An immutable network description: neurons and synapses.

    Every edit (:meth:`add_neuron`, :meth:`add_synapse`, :meth:`replace_neuron`, ...) returns a new
    circuit and validates it: unique neuron names, synapse ends in range, no two synapses with the same
    (pre, post, type) (a chemical synapse and a gap junction between the same pair are distinct).

    Attributes:
        neurons: The neurons, in index order.
        synapses: The synapses, in the order they were added.
        name: A label for figures and files.
    """

    neurons: tuple[Neuron, ...] = ()
    synapses: tuple[Synapse, ...] = ()
    name: str = ""
    _index: Mapping[str, int] = field(
        default=None, init=False, repr=False, compare=False, hash=False
    )  # type: ignore[assignment]

    def __post_init__(self) -> None:
        object.__setattr__(self, "neurons", tuple(self.neurons))
        object.__setattr__(self, "synapses", tuple(self.synapses))
        index: dict[str, int] = {}
        for i, n in enumerate(self.neurons):
            if n.name in index:
                raise ValueError(
                    f"Circuit {self.name!r}: neuron name {n.name!r} used twice "
                    f"(indices {index[n.name]} and {i}); names must be unique."
                )
            index[n.name] = i
        object.__setattr__(self, "_index", index)
        seen: dict[tuple[int, int, SynapseType], int] = {}
        n_neurons = len(self.neurons)
        for k, s in enumerate(self.synapses):
            for end in (s.pre, s.post):
                if not 0 <= end < n_neurons:
                    raise ValueError(
                        f"Circuit {self.name!r}: synapse #{k} ({s.kind.value} {s.pre}->{s.post}) "
                        f"names neuron {end}, but the circuit has neurons 0..{n_neurons - 1}."
                    )
            if s.key in seen:
                raise ValueError(
                    f"Circuit {self.name!r}: synapse #{k} ({s.kind.value} {s.pre}->{s.post}) "
                    f"duplicates synapse #{seen[s.key]}; use replace_synapse to change it."
                )
            seen[s.key] = k

    # ---- look-ups -------------------------------------------------------------------------------
    @property
    def n_neurons(self) -> int:
        return len(self.neurons)

    @property
    def n_synapses(self) -> int:
        return len(self.synapses)

    def index(self, neuron: str | int) -> int:
        """Index of a neuron given by name or index; raises KeyError listing the names if unknown."""
        if isinstance(neuron, int):
            if not 0 <= neuron < self.n_neurons:
                raise KeyError(f"Neuron index {neuron} out of range 0..{self.n_neurons - 1}.")
            return neuron
        try:
            return self._index[neuron]
        except KeyError:
            raise KeyError(
                f"No neuron named {neuron!r} in circuit {self.name!r}; "
                f"known: {sorted(self._index)}."
            ) from None

    def neurons_with_role(self, role: Role | str) -> tuple[int, ...]:
        """Indices of the neurons with ``role``, in index order."""
        role = Role(role)
        return tuple(i for i, n in enumerate(self.neurons) if n.role is role)

    def synapses_of_type(self, kind: SynapseType | str) -> tuple[Synapse, ...]:
        kind = SynapseType(kind)
        return tuple(s for s in self.synapses if s.kind is kind)

    def find_synapse(self, pre: str | int, post: str | int, kind: SynapseType | str) -> int | None:
        """Position of the synapse (pre, post, type) in :attr:`synapses`, or None."""
        kind = SynapseType(kind)
        a, b = self.index(pre), self.index(post)
        probe = (min(a, b), max(a, b), kind) if kind is SynapseType.GAP_JUNCTION else (a, b, kind)
        for k, s in enumerate(self.synapses):
            if s.key == probe:
                return k
        return None

    def why(self, pre: str | int, post: str | int, kind: SynapseType | str) -> str:
        """Why does this synapse exist? Its operator, design rule and recorded reason, in words."""
        k = self.find_synapse(pre, post, kind)
        if k is None:
            raise KeyError(f"No {SynapseType(kind).value} synapse {pre}->{post} in {self.name!r}.")
        s = self.synapses[k]
        if not s.operator:
            return s.origin
        rule = f" (rule {s.rule})" if s.rule is not None else ""
        return (
            f"{s.operator} operator{rule}: {s.origin}"
            if s.origin
            else f"{s.operator} operator{rule}"
        )

    # ---- edits (each returns a new circuit) -------------------------------------------------------
    def add_neuron(self, name: str, role: Role | str = Role.HIDDEN, **params) -> Circuit:
        """A copy with one more neuron (see :class:`Neuron` for ``params``)."""
        return dataclasses.replace(
            self, neurons=self.neurons + (Neuron(name, Role(role), **params),)
        )

    def add_synapse(
        self, pre: str | int, post: str | int, kind: SynapseType | str, w: float, **params
    ) -> Circuit:
        """A copy with one more synapse; ``pre``/``post`` are names or indices."""
        s = Synapse(self.index(pre), self.index(post), SynapseType(kind), w, **params)
        return dataclasses.replace(self, synapses=self.synapses + (s,))

    def replace_neuron(self, neuron: str | int, **changes) -> Circuit:
        """A copy where one neuron's fields are changed (e.g. ``role=..., clamp_mv=...``)."""
        i = self.index(neuron)
        neurons = list(self.neurons)
        neurons[i] = dataclasses.replace(neurons[i], **changes)
        return dataclasses.replace(self, neurons=tuple(neurons))

    def replace_synapse(self, position: int, **changes) -> Circuit:
        """A copy where the synapse at ``position`` in :attr:`synapses` has fields changed."""
        synapses = list(self.synapses)
        synapses[position] = dataclasses.replace(synapses[position], **changes)
        return dataclasses.replace(self, synapses=tuple(synapses))

    def shape_synapse(
        self, pre: str | int, post: str | int, kind: SynapseType | str, mu_mv: float,
        sigma_per_mv: float,
    ) -> Circuit:  # fmt: skip
        """A copy where the chemical synapse (pre, post, kind) has threshold ``mu_mv`` (mV) and
        steepness ``sigma_per_mv`` (per mV).

        Raises:
            KeyError: There is no such synapse (naming it and the circuit).
        """
        k = self.find_synapse(pre, post, kind)
        if k is None:
            raise KeyError(f"No {SynapseType(kind).value} synapse {pre}->{post} in {self.name!r}.")
        return self.replace_synapse(k, mu_mv=mu_mv, sigma_per_mv=sigma_per_mv)

    def with_synapses(self, synapses: Iterable[Synapse]) -> Circuit:
        return dataclasses.replace(self, synapses=tuple(synapses))

    def with_neurons(self, neurons: Iterable[Neuron]) -> Circuit:
        return dataclasses.replace(self, neurons=tuple(neurons))

    # ---- summaries --------------------------------------------------------------------------------
    def sparsity(self) -> float:
        """Fraction of absent chemical connections: 1 - n_chemical / (n_neurons ** 2).

        Self-synapses count as possible connections (the paper's self-conservation operator uses them).
        """
        n_chem = sum(1 for s in self.synapses if s.kind.is_chemical)
        return 1.0 - n_chem / float(max(self.n_neurons, 1) ** 2)

    def summary(self) -> dict[str, object]:
        """Counts by role and synapse type, for printing."""
        roles = {r.value: len(self.neurons_with_role(r)) for r in Role}
        kinds = {k.value: len(self.synapses_of_type(k)) for k in SynapseType}
        return {"name": self.name, "neurons": self.n_neurons, "roles": roles, "synapses": kinds}
