"""The lossless native circuit format (JSON), and a loader that picks the format by file suffix.

Unlike ``.bnn``, the native format holds everything a :class:`~wormjax.circuit.Circuit` has: names,
roles, every per-neuron and per-synapse parameter, the trainable mask and each element's origin (the
design operator and rule that made a synapse, or the file line it was read from). Synapse ends are
stored by neuron name. Floats are written with ``repr`` so they read back bit for bit. The reader
checks every number against float32 (what the simulator computes in: NaN, infinities and magnitudes
above 3.4e38 are refused) and the sizes against :data:`~wormjax.io.errors.MAX_NEURONS` and
:data:`~wormjax.io.errors.MAX_SYNAPSES` before it builds anything.

Example::

    {"format": "wormjax-circuit", "version": 1, "name": "opt_1",
     "neurons": [{"name": "n0", "role": "hidden", "cm": 0.05, "gleak": 1.0, "vleak_mv": -70.0,
                  "clamp_mv": null, "trainable": [], "origin": "opt_1.bnn"}, ...],
     "synapses": [{"pre": "n1", "post": "n3", "kind": "gap_junction", "w": 0.613326,
                   "mu_mv": null, "sigma_per_mv": null, "erev_mv": null, "trainable": ["w"],
                   "origin": "opt_1.bnn:36"}, ...]}
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from wormjax.circuit.circuit import Circuit, Neuron, Role, Synapse, SynapseType
from wormjax.io.bnn import read_bnn, write_bnn
from wormjax.io.errors import (
    MAX_NEURONS,
    MAX_SYNAPSES,
    CircuitFileError,
    atomic_write_text,
    float32_problem,
    read_text_file,
)

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "circuit_to_dict",
    "circuit_from_dict",
    "read_circuit_json",
    "write_circuit_json",
    "load_circuit",
    "save_circuit",
]

FORMAT_NAME = "wormjax-circuit"
FORMAT_VERSION = 1

_NEURON_KEYS = (
    "name", "role", "cm", "gleak", "vleak_mv", "clamp_mv", "trainable", "origin", "rule",
)  # fmt: skip
_SYNAPSE_KEYS = (
    "pre", "post", "kind", "w", "mu_mv", "sigma_per_mv", "erev_mv", "trainable", "origin",
    "operator", "rule",
)  # fmt: skip


def circuit_to_dict(circuit: Circuit) -> dict[str, Any]:
    """A JSON-ready dict holding everything in ``circuit``."""
    names = [n.name for n in circuit.neurons]
    return {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "name": circuit.name,
        "neurons": [
            {
                "name": n.name,
                "role": n.role.value,
                "cm": n.cm,
                "gleak": n.gleak,
                "vleak_mv": n.vleak_mv,
                "clamp_mv": n.clamp_mv,
                "trainable": sorted(n.trainable),
                "origin": n.origin,
                "rule": n.rule,
            }
            for n in circuit.neurons
        ],
        "synapses": [
            {
                "pre": names[s.pre],
                "post": names[s.post],
                "kind": s.kind.value,
                "w": s.w,
                "mu_mv": s.mu_mv,
                "sigma_per_mv": s.sigma_per_mv,
                "erev_mv": s.erev_mv,
                "trainable": sorted(s.trainable),
                "origin": s.origin,
                "operator": s.operator,
                "rule": s.rule,
            }
            for s in circuit.synapses
        ],
    }


def _check_keys(
    entry: Any, allowed: tuple[str, ...], required: tuple[str, ...], where: str
) -> None:
    if not isinstance(entry, dict):
        raise ValueError(f"{where}: expected an object, got {type(entry).__name__}")
    unknown = sorted(set(entry) - set(allowed))
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {unknown}; allowed: {list(allowed)}")
    missing = [k for k in required if k not in entry]
    if missing:
        raise ValueError(f"{where}: missing key(s) {missing}")


_NEURON_NUMBERS = ("cm", "gleak", "vleak_mv", "clamp_mv")
_SYNAPSE_NUMBERS = ("w", "mu_mv", "sigma_per_mv", "erev_mv")
_NAMES = ("name", "origin", "operator")


def _check_values(entry: dict, numbers: tuple[str, ...], where: str) -> None:
    """Each of ``numbers`` in ``entry`` a finite float32 (or null), each text field a string."""
    for key in numbers:
        value = entry.get(key)
        if value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{where}.{key}: expected a number, got {value!r:.40}")
        problem = float32_problem(float(value))
        if problem:
            raise ValueError(f"{where}.{key}: {value!r} {problem}")
    for key in _NAMES:
        value = entry.get(key)
        if value is not None and not isinstance(value, str):
            raise ValueError(f"{where}.{key}: expected a string, got {value!r:.40}")
    trainable = entry.get("trainable", [])
    if not isinstance(trainable, list) or not all(isinstance(t, str) for t in trainable):
        raise ValueError(f"{where}.trainable: expected a list of names, got {trainable!r:.40}")


def _entries(data: dict, key: str, limit: int) -> list:
    """``data[key]``: a list of at most ``limit`` entries."""
    entries = data[key]
    if not isinstance(entries, list):
        raise ValueError(f"'{key}' must be a list, got {type(entries).__name__}")
    if len(entries) > limit:
        raise ValueError(
            f"'{key}' has {len(entries):,} entries; a circuit file may hold at most {limit:,}"
        )
    return entries


def circuit_from_dict(data: Any, source: str = "<dict>") -> Circuit:
    """Rebuild a circuit from :func:`circuit_to_dict` output.

    Raises:
        CircuitFileError: Naming ``source`` and the entry at fault (e.g. ``synapses[3].kind``).
    """
    try:
        _check_keys(
            data,
            ("format", "version", "name", "neurons", "synapses"),
            ("format", "version", "neurons", "synapses"),
            "top level",
        )
        if data["format"] != FORMAT_NAME:
            raise ValueError(f"'format' is {data['format']!r}, expected {FORMAT_NAME!r}")
        if data["version"] != FORMAT_VERSION:
            raise ValueError(
                f"'version' is {data['version']!r}; this wormjax reads {FORMAT_VERSION}"
            )
        if not isinstance(data.get("name", ""), str):
            raise ValueError(f"'name' must be a string, got {data['name']!r:.40}")
        neurons = []
        for i, entry in enumerate(_entries(data, "neurons", MAX_NEURONS)):
            where = f"neurons[{i}]"
            _check_keys(entry, _NEURON_KEYS, ("name",), where)
            _check_values(entry, _NEURON_NUMBERS, where)
            try:
                kwargs = dict(entry)
                if "role" in kwargs:
                    kwargs["role"] = Role(kwargs["role"])
                kwargs["trainable"] = frozenset(kwargs.get("trainable", ()))
                neurons.append(Neuron(**kwargs))
            except (ValueError, TypeError) as exc:
                raise ValueError(f"{where}: {exc}") from None
        index = {n.name: i for i, n in enumerate(neurons)}
        synapses = []
        for k, entry in enumerate(_entries(data, "synapses", MAX_SYNAPSES)):
            where = f"synapses[{k}]"
            _check_keys(entry, _SYNAPSE_KEYS, ("pre", "post", "kind", "w"), where)
            _check_values(entry, _SYNAPSE_NUMBERS, where)
            try:
                kwargs = dict(entry)
                for end in ("pre", "post"):
                    if not isinstance(kwargs[end], str) or kwargs[end] not in index:
                        raise ValueError(f"{end} names unknown neuron {kwargs[end]!r}")
                    kwargs[end] = index[kwargs[end]]
                kwargs["kind"] = SynapseType(kwargs["kind"])
                if "trainable" in kwargs:
                    kwargs["trainable"] = frozenset(kwargs["trainable"])
                synapses.append(Synapse(**kwargs))
            except (ValueError, TypeError) as exc:
                raise ValueError(f"{where}: {exc}") from None
        return Circuit(tuple(neurons), tuple(synapses), name=data.get("name", ""))
    except ValueError as exc:
        raise CircuitFileError(source, str(exc)) from None


def read_circuit_json(path: str | Path) -> Circuit:
    """Read a native circuit file."""
    text = read_text_file(path, "circuit JSON")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise CircuitFileError(
            path, f"invalid JSON: {exc.msg} (column {exc.colno})", exc.lineno
        ) from None
    except RecursionError:
        raise CircuitFileError(path, "invalid JSON: nested too deeply") from None
    return circuit_from_dict(data, source=str(path))


def write_circuit_json(circuit: Circuit, path: str | Path) -> None:
    """Write ``circuit`` in the native format (atomic replace)."""
    atomic_write_text(path, json.dumps(circuit_to_dict(circuit), indent=1) + "\n")


def load_circuit(path: str | Path, lenient: bool = False) -> Circuit:
    """Read a circuit from ``.bnn`` (``lenient`` as in :func:`wormjax.io.read_bnn`) or ``.json``."""
    path = Path(path)
    suffix = path.suffix.lower()
    if not path.exists():
        raise CircuitFileError(path, "no such file")
    if suffix == ".json":
        return read_circuit_json(path)
    if suffix == ".bnn":
        return read_bnn(path, lenient=lenient)
    raise CircuitFileError(path, f"unknown circuit file type {suffix!r}; use .bnn or .json")


def save_circuit(circuit: Circuit, path: str | Path) -> None:
    """Write a circuit as ``.bnn`` or ``.json`` by suffix."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".json":
        write_circuit_json(circuit, path)
    elif suffix == ".bnn":
        write_bnn(circuit, path)
    else:
        raise ValueError(f"{path}: unknown circuit file type {suffix!r}; use .bnn or .json")
