"""Task descriptions: the plain data the five design rules turn into a circuit (paper Sec. V).

A :class:`TaskDescription` names

* the motion **primitives** (one command neuron each, Rule 1) and the **relations** between them:
  ``"temporal"`` (first, then second: a sequencing operator), ``"parallel"`` (conservation),
  ``"exclusive"`` (selection); primitives listed in ``persistent`` get a self-conservation;
* the **triggers** (one upper interneuron each, Rule 2), each exciting the command neuron of its
  primitive and coupled to the **signals** it listens to (Rule 3): parameter neurons (constant
  potentials) or pulse inputs from other circuit modules;
* the **observations** (one sensory neuron each, Rule 4), each coupled only to the triggers of its
  pathways;
* the control **actions** (one motor neuron each, Rule 5): excited by the commands of positively
  correlated primitives and inhibited by those of negatively correlated ones.

The same structure reads from TOML (:func:`load_task`); see ``wormjax/data/designs/parking_trajectory.toml``.
:func:`validate_task` checks it and raises :class:`TaskError` naming the offending entry.
"""

from __future__ import annotations

import dataclasses
import difflib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from wormjax.io.toml_file import read_toml

__all__ = [
    "RELATION_KINDS",
    "Relation",
    "Parameter",
    "Pulse",
    "Trigger",
    "Observation",
    "Action",
    "TaskDescription",
    "TaskError",
    "validate_task",
    "task_from_dict",
    "load_task",
    "primitive_order",
]

RELATION_KINDS = {
    "temporal": "sequencing",
    "parallel": "conservation",
    "exclusive": "selection",
}
"""Relation kinds and the design operator each becomes between the two command neurons."""


class TaskError(ValueError):
    """A task description is invalid; the message names the entry (e.g. ``relations[2].second``)."""


@dataclass(frozen=True)
class Relation:
    """How two primitives relate. ``kind`` in :data:`RELATION_KINDS`; for ``"temporal"``,
    ``first`` runs before ``second``."""

    kind: str
    first: str
    second: str
    weight: float = 1.0


@dataclass(frozen=True)
class Parameter:
    """A parameter neuron: a constant potential that conditions triggers (e.g. a threshold)."""

    name: str
    potential_mv: float = -20.0


@dataclass(frozen=True)
class Pulse:
    """A signal from another circuit module (e.g. the spot locator's "spot found"), a pulse neuron."""

    name: str


@dataclass(frozen=True)
class Trigger:
    """The trigger condition of a primitive: an upper interneuron.

    Attributes:
        name: Name of the interneuron.
        primitive: The primitive whose command neuron it excites.
        signals: Parameter or pulse neurons it is coupled to (Rule 3).
        description: What the condition means, in words.
    """

    name: str
    primitive: str
    signals: tuple[str, ...] = ()
    description: str = ""
    weight: float = 1.0


@dataclass(frozen=True)
class Observation:
    """An observation variable: a sensory neuron coupled to the triggers of its ``pathways``."""

    name: str
    pathways: tuple[str, ...]
    description: str = ""
    weight: float = 1.0


@dataclass(frozen=True)
class Action:
    """A control action: a motor neuron excited by the commands of ``excited_by`` and inhibited by
    those of ``inhibited_by`` (primitive names)."""

    name: str
    excited_by: tuple[str, ...] = ()
    inhibited_by: tuple[str, ...] = ()
    description: str = ""
    weight: float = 1.0


@dataclass(frozen=True)
class TaskDescription:
    """Everything the five design rules need; see the module docstring."""

    name: str
    primitives: tuple[str, ...]
    relations: tuple[Relation, ...] = ()
    persistent: tuple[str, ...] = ()
    parameters: tuple[Parameter, ...] = ()
    pulses: tuple[Pulse, ...] = ()
    triggers: tuple[Trigger, ...] = ()
    observations: tuple[Observation, ...] = ()
    actions: tuple[Action, ...] = ()
    description: str = ""
    source: str = field(default="", compare=False)


def _where(task: TaskDescription, entry: str) -> str:
    return f"{task.source}: {entry}" if task.source else entry


def primitive_order(task: TaskDescription) -> tuple[str, ...]:
    """Primitives in an order that respects every temporal relation (Kahn's algorithm, stable).

    Raises:
        TaskError: If the temporal relations contain a cycle; names the relations on it.
    """
    prims = list(task.primitives)
    after: dict[str, list[str]] = {p: [] for p in prims}
    indegree = {p: 0 for p in prims}
    for r in task.relations:
        if r.kind == "temporal":
            after[r.first].append(r.second)
            indegree[r.second] += 1
    ready = [p for p in prims if indegree[p] == 0]
    order: list[str] = []
    while ready:
        p = ready.pop(0)
        order.append(p)
        for q in after[p]:
            indegree[q] -= 1
            if indegree[q] == 0:
                ready.append(q)
    if len(order) < len(prims):
        stuck = [p for p in prims if p not in order]
        cycle = [
            f"relations[{k}] ({r.first} -> {r.second})"
            for k, r in enumerate(task.relations)
            if r.kind == "temporal" and r.first in stuck and r.second in stuck
        ]
        raise TaskError(
            _where(
                task, "temporal relations form a cycle that cannot be ordered: " + ", ".join(cycle)
            )
        )
    return tuple(order)


def validate_task(task: TaskDescription) -> None:
    """Check names, references and orderability; raise :class:`TaskError` naming the entry."""
    if not task.primitives:
        raise TaskError(_where(task, "primitives: a task needs at least one motion primitive"))
    seen: dict[str, str] = {}
    groups = [
        ("primitives", [(p, f"primitives[{i}]") for i, p in enumerate(task.primitives)]),
        ("parameters", [(p.name, f"parameters[{i}]") for i, p in enumerate(task.parameters)]),
        ("pulses", [(p.name, f"pulses[{i}]") for i, p in enumerate(task.pulses)]),
        ("triggers", [(t.name, f"triggers[{i}]") for i, t in enumerate(task.triggers)]),
        ("observations", [(o.name, f"observations[{i}]") for i, o in enumerate(task.observations)]),
        ("actions", [(a.name, f"actions[{i}]") for i, a in enumerate(task.actions)]),
    ]
    for _, entries in groups:
        for name, entry in entries:
            if not isinstance(name, str) or not name:
                raise TaskError(_where(task, f"{entry}: a name must be a non-empty string"))
            if name in seen:
                raise TaskError(
                    _where(
                        task,
                        f"{entry}: name {name!r} is already used by {seen[name]}; every "
                        "primitive, parameter, pulse, trigger, observation and action needs its "
                        "own name",
                    )
                )
            seen[name] = entry

    prims = set(task.primitives)
    triggers = {t.name for t in task.triggers}
    signals = {p.name for p in task.parameters} | {p.name for p in task.pulses}

    def check(name: str, allowed: set[str], entry: str, what: str) -> None:
        if name not in allowed:
            near = difflib.get_close_matches(name, sorted(allowed), n=1)
            hint = f"; did you mean {near[0]!r}?" if near else f"; known: {sorted(allowed)}"
            raise TaskError(_where(task, f"{entry}: unknown {what} {name!r}{hint}"))

    for k, r in enumerate(task.relations):
        if r.kind not in RELATION_KINDS:
            raise TaskError(
                _where(
                    task, f"relations[{k}].kind: {r.kind!r} is not one of {sorted(RELATION_KINDS)}"
                )
            )
        check(r.first, prims, f"relations[{k}].first", "primitive")
        check(r.second, prims, f"relations[{k}].second", "primitive")
        if r.first == r.second:
            raise TaskError(_where(task, f"relations[{k}]: relates {r.first!r} to itself"))
    for k, p in enumerate(task.persistent):
        check(p, prims, f"persistent[{k}]", "primitive")
    for k, t in enumerate(task.triggers):
        check(t.primitive, prims, f"triggers[{k}].primitive", "primitive")
        for j, s in enumerate(t.signals):
            check(s, signals, f"triggers[{k}].signals[{j}]", "parameter or pulse")
    for k, o in enumerate(task.observations):
        if not o.pathways:
            raise TaskError(
                _where(
                    task,
                    f"observations[{k}] ({o.name!r}): a sensor with no pathway; Rule 4 "
                    "couples each sensory neuron to the triggers of its pathways",
                )
            )
        for j, t in enumerate(o.pathways):
            check(t, triggers, f"observations[{k}].pathways[{j}]", "trigger")
    for k, a in enumerate(task.actions):
        for j, p in enumerate(a.excited_by):
            check(p, prims, f"actions[{k}].excited_by[{j}]", "primitive")
        for j, p in enumerate(a.inhibited_by):
            check(p, prims, f"actions[{k}].inhibited_by[{j}]", "primitive")
        both = sorted(set(a.excited_by) & set(a.inhibited_by))
        if both:
            raise TaskError(
                _where(task, f"actions[{k}] ({a.name!r}): {both} both excite and inhibit it")
            )
    untriggered = [p for p in task.primitives if p not in {t.primitive for t in task.triggers}]
    if task.triggers and untriggered:
        raise TaskError(
            _where(
                task,
                f"triggers: primitive(s) {untriggered} have no trigger (Rule 2 gives each "
                "primitive the upper interneuron of its trigger condition)",
            )
        )
    primitive_order(task)


_SCHEMA: dict[str, tuple[type, tuple[str, ...], tuple[str, ...]]] = {
    "relations": (Relation, ("kind", "first", "second"), ()),
    "parameters": (Parameter, ("name",), ()),
    "pulses": (Pulse, ("name",), ()),
    "triggers": (Trigger, ("name", "primitive"), ("signals",)),
    "observations": (Observation, ("name", "pathways"), ("pathways",)),
    "actions": (Action, ("name",), ("excited_by", "inhibited_by")),
}


def _unknown_key(key: str, allowed: list[str], where: str, source: str) -> TaskError:
    near = difflib.get_close_matches(key, allowed, n=1)
    hint = f" Did you mean {near[0]!r}?" if near else f" Valid keys: {allowed}."
    return TaskError(
        f"{source}: {where}{key}: unknown key.{hint}"
        if source
        else f"{where}{key}: unknown key.{hint}"
    )


def task_from_dict(raw: dict[str, Any], source: str = "") -> TaskDescription:
    """Build and validate a task from a dict (e.g. parsed TOML); errors name the key at fault."""
    top = [f.name for f in dataclasses.fields(TaskDescription) if f.name != "source"]
    for key in raw:
        if key not in top:
            raise _unknown_key(key, top, "", source)
    kwargs: dict[str, Any] = {"source": source}
    for key, value in raw.items():
        if key in _SCHEMA:
            cls, required, tuple_fields = _SCHEMA[key]
            names = [f.name for f in dataclasses.fields(cls)]
            if not isinstance(value, list):
                raise TaskError(f"{source}: {key}: expected a list of tables ([[{key}]])")
            items = []
            for i, entry in enumerate(value):
                where = f"{key}[{i}]."
                if not isinstance(entry, dict):
                    raise TaskError(f"{source}: {key}[{i}]: expected a table")
                for k in entry:
                    if k not in names:
                        raise _unknown_key(k, names, where, source)
                missing = [k for k in required if k not in entry]
                if missing:
                    raise TaskError(f"{source}: {key}[{i}]: missing key(s) {missing}")
                entry = {k: tuple(v) if k in tuple_fields else v for k, v in entry.items()}
                try:
                    items.append(cls(**entry))
                except TypeError as exc:
                    raise TaskError(f"{source}: {key}[{i}]: {exc}") from None
            kwargs[key] = tuple(items)
        elif key in ("primitives", "persistent"):
            if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
                raise TaskError(f"{source}: {key}: expected a list of names")
            kwargs[key] = tuple(value)
        else:
            kwargs[key] = value
    if "name" not in kwargs:
        raise TaskError(f"{source}: name: a task needs a name")
    if "primitives" not in kwargs:
        raise TaskError(f"{source}: primitives: a task needs its list of motion primitives")
    task = TaskDescription(**kwargs)
    validate_task(task)
    return task


def load_task(path: str | Path) -> TaskDescription:
    """Read a task description from a TOML file (errors name the file and the key or entry)."""
    raw = read_toml(path, TaskError, "task")
    return task_from_dict(raw, source=str(path))
