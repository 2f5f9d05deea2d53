"""Reader and writer of the authors' ``.bnn`` network format.

One statement a line, whitespace-separated; ``#`` lines and blank lines are ignored:

* ``size N`` - N neurons; must come before any statement that names a neuron.
* ``cm i C`` - capacitance of neuron i.
* ``const i V`` - neuron i is clamped to V mV.
* ``ex s d w`` / ``inh s d w`` - excitatory / inhibitory chemical synapse s -> d with weight w.
* ``gj a b w`` - gap junction between a and b.
* ``def name value`` - a named value; ``name`` may then stand in for any number.

Everything else takes the authors' network-wide constants (G_leak = 1, V_leak = -70 mV, mu = -40 mV,
sigma = 0.5 /mV, E_exc = 0 mV, E_inh = -90 mV, Cm = 0.05 unless ``cm`` says otherwise).

Strict mode (the default) raises :class:`~wormjax.io.errors.CircuitFileError` naming the file and line
for a malformed line, an unknown keyword, a neuron index out of range, a duplicate synapse (same
source, destination and type), a number that is not finite in float32 (what the simulator computes
in: magnitudes above 3.4e38, or a capacitance that rounds to 0), or a last line without a newline
(every file the authors ship ends with one: a file cut short). Lenient mode reproduces the authors'
loader: such lines are skipped with a :class:`~wormjax.io.errors.CircuitFileWarning` and the FIRST of
two duplicate synapses is kept; a last line without a newline is read with a warning. In both modes a
gap junction listed in both directions with the same weight (as the authors' writer does) is one
junction, a leading UTF-8 byte-order mark is ignored, and a file of more than
:data:`~wormjax.io.errors.MAX_NEURONS` neurons or :data:`~wormjax.io.errors.MAX_SYNAPSES` synapses is
refused before anything of that size is allocated.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from wormjax.circuit.circuit import (
    DEFAULT_CM,
    DEFAULT_GLEAK,
    DEFAULT_MU_MV,
    DEFAULT_SIGMA_PER_MV,
    DEFAULT_VLEAK_MV,
    Circuit,
    Neuron,
    Role,
    Synapse,
    SynapseType,
)
from wormjax.io.errors import (
    MAX_NEURONS,
    MAX_SYNAPSES,
    CircuitFileError,
    CircuitFileWarning,
    atomic_write_text,
    float32_problem,
    quote,
    read_text_file,
)

__all__ = ["read_bnn", "parse_bnn", "format_bnn", "write_bnn", "bnn_incompatibilities"]

_SYNAPSE_KEYWORDS = {
    "ex": SynapseType.EXCITATORY,
    "inh": SynapseType.INHIBITORY,
    "gj": SynapseType.GAP_JUNCTION,
}
_ARITY = {"size": 1, "cm": 2, "const": 2, "ex": 3, "inh": 3, "gj": 3, "def": 2}


class _Skip(Exception):
    """A problem with one line: raised in strict mode, warned about and skipped in lenient mode."""


def _neuron_name(i: int) -> str:
    return f"n{i}"


def parse_bnn(text: str, source: str | Path = "<string>", lenient: bool = False) -> Circuit:
    """Parse ``.bnn`` text into a :class:`~wormjax.circuit.Circuit`.

    Args:
        text: File contents.
        source: File name used in messages and in each element's ``origin``.
        lenient: Skip bad lines with a warning and keep the first duplicate, like the authors' loader.

    Returns:
        A circuit with neurons ``n0..n{N-1}`` (role ``constant`` for ``const`` neurons, ``hidden`` for
        the rest) and the synapses in file order.

    Raises:
        CircuitFileError: For the problems listed in the module docstring (strict mode), and in both
            modes for a file with no ``size`` statement or beyond the size limits.
    """
    source = str(source)
    text = text.removeprefix("\ufeff")
    lines = text.splitlines()
    if text.strip() and text[-1] not in "\r\n" and lines[-1].strip():
        problem = (
            f"the last line ({quote(lines[-1].strip())}) has no newline at its end: the file looks "
            "truncated (every .bnn file ends with a newline)"
        )
        if not lenient:
            raise CircuitFileError(source, problem, len(lines))
        warnings.warn(
            f"{source}:{len(lines)}: {problem}; read as it is", CircuitFileWarning, stacklevel=2
        )
    name = Path(source).stem if source != "<string>" else ""
    defs: dict[str, float] = {}
    size: int | None = None
    cm: dict[int, float] = {}
    clamp: dict[int, float] = {}
    synapses: list[Synapse] = []
    seen: dict[tuple, tuple[int, float, tuple[int, int], bool]] = {}

    def number(token: str) -> float:
        if token in defs:
            return defs[token]
        try:
            value = float(token)
        except ValueError:
            known = f" (defined names: {quote(str(sorted(defs)), 80)})" if defs else ""
            raise _Skip(f"{quote(token)} is not a number or a defined name{known}") from None
        problem = float32_problem(value)
        if problem:
            raise _Skip(f"{quote(token)} {problem}")
        return value

    def neuron(token: str) -> int:
        value = number(token)
        if value != int(value):
            raise _Skip(f"neuron index {quote(token)} is not an integer")
        i = int(value)
        if size is None:
            raise _Skip("a neuron is named before the 'size N' statement")
        if not 0 <= i < size:
            raise _Skip(f"neuron index {i} out of range 0..{size - 1} (size {size})")
        return i

    for lineno, raw in enumerate(lines, start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        tokens = line.split()
        keyword, args = tokens[0], tokens[1:]
        try:
            if keyword not in _ARITY:
                raise _Skip(f"unknown keyword {quote(keyword)}; known: {sorted(_ARITY)}")
            if len(args) != _ARITY[keyword]:
                raise _Skip(
                    f"'{keyword}' takes {_ARITY[keyword]} value(s), got {len(args)}: {quote(line)}"
                )
            if keyword == "def":
                if args[0] in defs:
                    raise _Skip(f"name {quote(args[0])} defined twice")
                try:
                    float(args[0])
                    raise _Skip(f"cannot define a number ({quote(args[0])}) as a name")
                except ValueError:
                    pass
                defs[args[0]] = number(args[1])
            elif keyword == "size":
                if size is not None:
                    raise _Skip(f"second 'size' statement (size is already {size})")
                value = number(args[0])
                if value != int(value) or value < 1:
                    raise _Skip(f"size must be a positive integer, got {quote(args[0])}")
                if value > MAX_NEURONS:
                    raise CircuitFileError(  # in both modes: nothing of that size is made
                        source,
                        f"size {value:.0f} is more than the {MAX_NEURONS:,} neurons a circuit "
                        "file may declare",
                        lineno,
                    )
                size = int(value)
            elif keyword == "cm":
                i, c = neuron(args[0]), number(args[1])
                if not np.float32(c) > 0:
                    raise _Skip(f"capacitance must be > 0 in float32, got {c:g}")
                if i in cm:
                    raise _Skip(f"capacitance of neuron {i} set twice")
                cm[i] = c
            elif keyword == "const":
                i, v = neuron(args[0]), number(args[1])
                if i in clamp:
                    raise _Skip(f"neuron {i} made constant twice")
                clamp[i] = v
            else:
                kind = _SYNAPSE_KEYWORDS[keyword]
                a, b, w = neuron(args[0]), neuron(args[1]), number(args[2])
                if w < 0:
                    raise _Skip(f"synapse weight must be >= 0, got {w}")
                if kind is SynapseType.GAP_JUNCTION and a == b:
                    raise _Skip(f"gap junction from neuron {a} to itself")
                key = (
                    (min(a, b), max(a, b), kind)
                    if kind is SynapseType.GAP_JUNCTION
                    else (a, b, kind)
                )
                if key in seen:
                    first_line, first_w, first_ends, paired = seen[key]
                    if first_ends == (b, a) and w == first_w and not paired:
                        # The authors' writer lists each junction in both directions: one junction.
                        seen[key] = (first_line, first_w, first_ends, True)
                        continue
                    raise _Skip(
                        f"duplicate {keyword} synapse {a} -> {b} (first on line {first_line}, "
                        f"w={first_w:g}); the first is kept in lenient mode"
                    )
                if len(synapses) >= MAX_SYNAPSES:
                    raise CircuitFileError(  # in both modes
                        source,
                        f"more than the {MAX_SYNAPSES:,} synapses a circuit file may hold",
                        lineno,
                    )
                seen[key] = (lineno, w, (a, b), False)
                synapses.append(Synapse(a, b, kind, w, origin=f"{Path(source).name}:{lineno}"))
        except _Skip as problem:
            if not lenient:
                raise CircuitFileError(source, str(problem), lineno) from None
            warnings.warn(
                f"{source}:{lineno}: {problem}; line skipped", CircuitFileWarning, stacklevel=2
            )

    if size is None:
        raise CircuitFileError(source, "no 'size N' statement: not a .bnn network (or truncated)")
    neurons = []
    for i in range(size):
        is_const = i in clamp
        neurons.append(
            Neuron(
                _neuron_name(i),
                Role.CONSTANT if is_const else Role.HIDDEN,
                cm=cm.get(i, DEFAULT_CM),
                clamp_mv=clamp.get(i),
                origin=f"{Path(source).name}",
            )
        )
    return Circuit(tuple(neurons), tuple(synapses), name=name)


def read_bnn(path: str | Path, lenient: bool = False) -> Circuit:
    """Read a ``.bnn`` file (see :func:`parse_bnn`); missing, empty or binary files raise
    :class:`~wormjax.io.errors.CircuitFileError`."""
    return parse_bnn(read_text_file(path, ".bnn"), source=path, lenient=lenient)


def bnn_incompatibilities(circuit: Circuit) -> list[str]:
    """Reasons why ``circuit`` cannot be written as ``.bnn`` without loss (empty if it can)."""
    problems = []
    for i, n in enumerate(circuit.neurons):
        if n.gleak != DEFAULT_GLEAK:
            problems.append(
                f"neuron {i} ({n.name}) has gleak={n.gleak}, .bnn fixes {DEFAULT_GLEAK}"
            )
        if n.vleak_mv != DEFAULT_VLEAK_MV:
            problems.append(
                f"neuron {i} ({n.name}) has vleak_mv={n.vleak_mv}, .bnn fixes {DEFAULT_VLEAK_MV}"
            )
    for k, s in enumerate(circuit.synapses):
        if not s.kind.is_chemical:
            continue
        for field, fixed in (
            ("mu_mv", DEFAULT_MU_MV),
            ("sigma_per_mv", DEFAULT_SIGMA_PER_MV),
            ("erev_mv", s.kind.default_erev_mv),
        ):
            if getattr(s, field) != fixed:
                problems.append(
                    f"synapse #{k} ({s.kind.value} {s.pre}->{s.post}) has {field}="
                    f"{getattr(s, field)}, .bnn fixes {fixed}"
                )
    return problems


def _fmt(x: float, digits: int | None = None) -> str:
    if digits is not None:
        return f"{float(x):.{digits}g}"
    text = repr(float(x))
    return text[:-2] if text.endswith(".0") else text


def format_bnn(circuit: Circuit, gap_junctions: str = "once", digits: int | None = None) -> str:
    """The ``.bnn`` text of a circuit.

    Args:
        circuit: Must use the authors' constants (see :func:`bnn_incompatibilities`).
        gap_junctions: ``"once"`` lists each junction once; ``"both"`` lists it in both directions
            like the authors' writer.
        digits: Significant digits of the numbers (``%.{digits}g``); None writes the shortest text
            that reads back exactly.

    Raises:
        ValueError: If the circuit does not fit the format; the message lists every reason.
    """
    if gap_junctions not in ("once", "both"):
        raise ValueError(f"gap_junctions must be 'once' or 'both', got {gap_junctions!r}.")
    problems = bnn_incompatibilities(circuit)
    if problems:
        raise ValueError(
            "Circuit does not fit the .bnn format (use the native format instead):\n  "
            + "\n  ".join(problems)
        )
    lines = [f"size {circuit.n_neurons}"]
    lines += [f"cm {i} {_fmt(n.cm, digits)}" for i, n in enumerate(circuit.neurons)]
    lines += [
        f"const {i} {_fmt(n.clamp_mv, digits)}"
        for i, n in enumerate(circuit.neurons)
        if n.role is Role.CONSTANT
    ]
    keyword = {v: k for k, v in _SYNAPSE_KEYWORDS.items()}
    for s in circuit.synapses:
        lines.append(f"{keyword[s.kind]} {s.pre} {s.post} {_fmt(s.w, digits)}")
        if s.kind is SynapseType.GAP_JUNCTION and gap_junctions == "both":
            lines.append(f"gj {s.post} {s.pre} {_fmt(s.w, digits)}")
    return "\n".join(lines) + "\n"


def write_bnn(
    circuit: Circuit, path: str | Path, gap_junctions: str = "once", digits: int | None = None
) -> None:
    """Write ``circuit`` to ``path`` as ``.bnn`` (see :func:`format_bnn`); atomic replace (errors
    name ``path``, see :func:`~wormjax.io.errors.atomic_write_text`)."""
    atomic_write_text(path, format_bnn(circuit, gap_junctions, digits))
