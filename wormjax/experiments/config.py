"""Experiment configs: frozen dataclasses, read from TOML, overridden with ``--set section.key=value``.

Unknown or mistyped keys are errors that name the key and list the valid ones (with a "did you mean");
values are type-checked against the field types, every float must be finite (TOML's ``nan`` and ``inf``
are refused), and the budgets must make sense (``memetic.max_rounds``, ``evosax.max_rounds`` and
``gradient.steps`` >= 1, ``experiment.max_seconds`` >= 0); an empty config file is an error, not a
default run. :func:`config_to_toml` writes the resolved config that every run folder keeps.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import tomllib
import typing
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from wormjax import registry
from wormjax.io.toml_file import read_toml
from wormjax.optim.evosax_adapter import EvosaxConfig
from wormjax.optim.gradient import GradientConfig
from wormjax.optim.memetic import MemeticConfig
from wormjax.optim.registry import stage_names
from wormjax.tasks.base import TaskConfig
from wormjax.tasks.legacy_parking.config import LegacyParkingConfig

__all__ = [
    "ConfigError",
    "ExperimentSection",
    "OptimizerSection",
    "MemeticSection",
    "GradientSection",
    "EvosaxSection",
    "CheckpointSection",
    "OutputSection",
    "ExperimentConfig",
    "load_config",
    "config_from_dict",
    "apply_overrides",
    "config_to_toml",
    "load_run_config",
]


class ConfigError(ValueError):
    """An invalid experiment config; the message names the file and key."""


@dataclass(frozen=True)
class ExperimentSection:
    """What to run. ``max_seconds`` and ``target_cost`` stop the search early (0 / -1: never);
    ``max_rounds`` stops every optimiser stage after that many rounds or steps (0: the optimiser's
    own budget, ``memetic.max_rounds``, ``gradient.steps``, ``evosax.max_rounds``).
    ``devices``: how many devices a memetic or evosax population is split over (1: one; 0: all
    local devices; see :mod:`wormjax.optim.sharding`; a gradient stage runs on one). Older configs name
    the optimiser here, ``mode``: it is read as ``optimizer.name``."""

    name: str = "experiment"
    seed: int = 0
    max_seconds: float = 0.0
    target_cost: float = -1.0
    max_rounds: int = 0
    devices: int = 1


@dataclass(frozen=True)
class OptimizerSection:
    """Which optimiser runs (:mod:`wormjax.optim.registry`): ``memetic``, ``gradient``,
    ``evosax.<Strategy>`` (e.g. ``evosax.CMA_ES``; evosax is a dependency), or a
    ``+``-joined schedule of them (``memetic+gradient``), each stage starting from the best so far.
    Each is configured by its table: ``[memetic]``, ``[gradient]``, ``[evosax]``."""

    name: str = "memetic"


@dataclass(frozen=True)
class MemeticSection(MemeticConfig):
    """The memetic optimiser's knobs (the fields of
    :class:`wormjax.optim.memetic.MemeticConfig`) and the round budget ``max_rounds``."""

    max_rounds: int = 1000

    def optimizer_config(self) -> MemeticConfig:
        names = {f.name for f in dataclasses.fields(MemeticConfig)}
        return MemeticConfig(**{k: v for k, v in dataclasses.asdict(self).items() if k in names})


@dataclass(frozen=True)
class GradientSection(GradientConfig):
    """Gradient fine-tuning with optax: Adam on the rollout cost, global-norm clipping (the fields of
    :class:`wormjax.optim.gradient.GradientConfig`), the step budget ``steps``, and truncated
    back-propagation every ``truncate_steps`` ticks (0: through the whole rollout)."""

    steps: int = 200
    truncate_steps: int = 0


@dataclass(frozen=True)
class EvosaxSection(EvosaxConfig):
    """An evosax strategy's knobs (the fields of
    :class:`wormjax.optim.evosax_adapter.EvosaxConfig`) and the generation budget ``max_rounds``."""

    max_rounds: int = 1000


@dataclass(frozen=True)
class CheckpointSection:
    """Checkpoint every ``every_rounds`` rounds (or gradient steps); keep the newest ``keep``."""

    every_rounds: int = 10
    keep: int = 3


@dataclass(frozen=True)
class OutputSection:
    """Where run folders go, and whether to draw figures."""

    runs_dir: str = "runs"
    plots: bool = True
    progress: bool = True


@dataclass(frozen=True)
class ExperimentConfig:
    experiment: ExperimentSection = field(default_factory=ExperimentSection)
    optimizer: OptimizerSection = field(default_factory=OptimizerSection)
    task: TaskConfig = field(default_factory=LegacyParkingConfig)
    memetic: MemeticSection = field(default_factory=MemeticSection)
    gradient: GradientSection = field(default_factory=GradientSection)
    evosax: EvosaxSection = field(default_factory=EvosaxSection)
    checkpoint: CheckpointSection = field(default_factory=CheckpointSection)
    output: OutputSection = field(default_factory=OutputSection)


def _type_ok(value: Any, annotation: Any) -> bool:
    if typing.get_origin(annotation) is tuple:  # tuple[X, ...]: a TOML array of X
        item = typing.get_args(annotation)[0]
        return isinstance(value, (list, tuple)) and all(_type_ok(v, item) for v in value)
    kind = {"str": str, "int": int, "float": float, "bool": bool}.get(annotation, annotation)
    if kind is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if kind is int:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, kind) if isinstance(kind, type) else True


def _unknown(key: str, valid: list[str], where: str, source: str) -> ConfigError:
    near = difflib.get_close_matches(key, valid, n=1)
    hint = f" Did you mean '{where}{near[0]}'?" if near else ""
    return ConfigError(
        f"{source}: unknown config key '{where}{key}'.{hint} Valid keys: "
        + ", ".join(f"{where}{v}" for v in valid)
    )


def _type_name(hint: Any) -> str:
    if typing.get_origin(hint) is tuple:
        return f"an array of {typing.get_args(hint)[0].__name__}"
    return getattr(hint, "__name__", str(hint))


def _coerce(value: Any, hint: Any) -> Any:
    """TOML ints where floats are expected become floats; lists become tuples."""
    if hint is float:
        return float(value)
    if isinstance(value, list):
        floats = typing.get_args(hint)[:1] == (float,)
        return tuple(float(v) if floats else v for v in value)
    return value


_OLD_TASK_DEFAULTS = {
    "network": "opt_1",
    "trace": "",
    "stage": "kinematic",
    "scenes": 4,
}
"""Keys every ``[task]`` table had before each task got its own config (resolved configs of older
runs list them all): dropped where they do not apply and hold these defaults."""


def _section(cls: type, value: dict[str, Any], name: str, source: str) -> Any:
    """The dataclass ``cls`` of table ``[name]`` (keys and types checked)."""
    hints = typing.get_type_hints(cls)
    fields = [f.name for f in dataclasses.fields(cls)]
    for key, v in value.items():
        if key not in fields:
            raise _unknown(key, fields, f"{name}.", source)
        if not _type_ok(v, hints[key]):
            raise ConfigError(
                f"{source}: '{name}.{key}' must be {_type_name(hints[key])}, got {v!r}"
            )
        numbers = v if isinstance(v, list) else [v]
        if any(isinstance(x, float) and not math.isfinite(x) for x in numbers):
            raise ConfigError(f"{source}: '{name}.{key}' must be a finite number, got {v!r}")
        if any(isinstance(x, int) and not -(2**63) <= x < 2**63 for x in numbers):
            raise ConfigError(f"{source}: '{name}.{key}' does not fit a 64-bit integer: {v!r}")
    try:
        return cls(**{k: _coerce(v, hints[k]) for k, v in value.items()})
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{source}: [{name}] {exc}") from None


def _task_table(raw: dict[str, Any], source: str) -> tuple[Any, dict[str, Any], dict[str, str]]:
    """``(spec, [task] table)`` of a parsed config: the registered task of ``task.kind``, with the
    tables older configs kept apart (``[baselines]``) read in and the old universal keys that do
    not apply dropped; and where each key read in from such a table was written (its name there,
    for error messages)."""
    table = raw.get("task", {})
    if not isinstance(table, dict):
        raise ConfigError(f"{source}: 'task' must be a table ([task])")
    kind = table.get("kind", "legacy_parking")
    try:
        spec = registry.get(kind)
    except KeyError as exc:
        raise ConfigError(f"{source}: 'task.kind': {exc.args[0]}") from None
    table, origin = dict(table), {}
    for name in spec.tables:
        extra = raw.get(name, {})
        if not isinstance(extra, dict):
            raise ConfigError(f"{source}: '{name}' must be a table ([{name}])")
        for key, value in extra.items():
            if key in table and table[key] != value:
                raise ConfigError(f"{source}: '{name}.{key}' and 'task.{key}' differ; keep one")
            table[key] = value
            origin[key] = f"{name}.{key}"
    keys = spec.keys
    for key, default in _OLD_TASK_DEFAULTS.items():
        if key not in keys and table.get(key, default) == default:
            table.pop(key, None)
    return spec, table, origin


def _unused_old_table(name: str, value: Any, source: str) -> bool:
    """Whether ``[name]`` is a table another task owns (older resolved configs list every task's
    table): it is ignored, as it cannot change this task; with a warning if it holds other than that
    task's defaults."""
    owners = [s for s in registry.TASKS.values() if name in s.tables]
    if not owners or not isinstance(value, dict):
        return False
    defaults = dataclasses.asdict(owners[0].default_config())
    changed = [k for k, v in value.items() if _coerce(v, type(defaults.get(k))) != defaults.get(k)]
    if changed:
        warnings.warn(
            f"{source}: ignored [{name}] ({', '.join(f'{name}.{k}' for k in changed)} set): only "
            f"task.kind = {owners[0].name!r} reads it",
            stacklevel=2,
        )
    return True


def config_from_dict(raw: dict[str, Any], source: str = "<config>") -> ExperimentConfig:
    """Build a config from nested dicts (parsed TOML); raises :class:`ConfigError`.

    ``[task]`` is read into the config dataclass of the task ``task.kind`` names
    (:mod:`wormjax.registry`)."""
    sections = {f.name: f for f in dataclasses.fields(ExperimentConfig)}
    raw, name_key = _optimizer_table(raw, source)
    spec, task_table, origin = _task_table(raw, source)
    built = {"task": _section(spec.config, task_table, "task", source)}
    for name, value in raw.items():
        if name == "task" or name in spec.tables or _unused_old_table(name, value, source):
            continue
        if name not in sections:
            raise _unknown(name, list(sections), "", source)
        if not isinstance(value, dict):
            raise ConfigError(f"{source}: '{name}' must be a table ([{name}])")
        built[name] = _section(sections[name].default_factory, value, name, source)  # type: ignore[misc]
    config = ExperimentConfig(**built)
    _validate(config, spec, source, name_key, origin)
    return config


def _optimizer_table(raw: dict[str, Any], source: str) -> tuple[dict[str, Any], str]:
    """``(raw, the key naming the optimiser)``: an older config's ``experiment.mode`` moved to
    ``optimizer.name`` (both given and different: an error naming both)."""
    experiment = raw.get("experiment")
    if not isinstance(experiment, dict) or "mode" not in experiment:
        return raw, "optimizer.name"
    experiment = dict(experiment)
    mode = experiment.pop("mode")
    if not isinstance(mode, str):
        raise ConfigError(f"{source}: 'experiment.mode' must be str, got {mode!r}")
    optimizer = raw.get("optimizer", {})
    if not isinstance(optimizer, dict):
        raise ConfigError(f"{source}: 'optimizer' must be a table ([optimizer])")
    if optimizer.get("name", mode) != mode:
        raise ConfigError(
            f"{source}: 'experiment.mode' is {mode!r} but 'optimizer.name' is "
            f"{optimizer['name']!r}; keep one ('optimizer.name'; 'experiment.mode' is its old name)"
        )
    raw = {**raw, "experiment": experiment, "optimizer": {**optimizer, "name": mode}}
    return raw, "experiment.mode"


def _validate(
    config: ExperimentConfig, spec: Any, source: str, name_key: str, origin: dict[str, str]
) -> None:
    e, t = config.experiment, config.task
    name = config.optimizer.name
    try:
        stages = stage_names(name)
    except ValueError as exc:
        raise ConfigError(f"{source}: '{name_key}' is {name!r}; {exc}") from None
    for key, message in t.problems():
        raise ConfigError(f"{source}: '{origin.get(key, 'task.' + key)}' {message}")
    if spec.build is not None and "gradient" in stages and not spec.differentiable:
        raise ConfigError(
            f"{source}: '{name_key}' is {name!r}, but {spec.name}'s cost has no gradient; "
            "use memetic or an evosax strategy"
        )
    if e.max_rounds < 0:
        raise ConfigError(
            f"{source}: 'experiment.max_rounds' must be >= 0 (0: each optimiser's own budget), "
            f"got {e.max_rounds}"
        )
    if e.max_seconds < 0:
        raise ConfigError(
            f"{source}: 'experiment.max_seconds' must be >= 0 (0: no time limit), got {e.max_seconds}"
        )
    for key, value in (
        ("memetic.max_rounds", config.memetic.max_rounds),
        ("evosax.max_rounds", config.evosax.max_rounds),
        ("gradient.steps", config.gradient.steps),
    ):
        if value < 1:
            raise ConfigError(
                f"{source}: '{key}' must be >= 1, got {value} (a search of no round has no result)"
            )
    if config.gradient.truncate_steps < 0:
        raise ConfigError(
            f"{source}: 'gradient.truncate_steps' must be >= 0 (0: back-propagate through the "
            f"whole rollout), got {config.gradient.truncate_steps}"
        )
    if e.devices > 1 and any(s.startswith("evosax.") for s in stages):
        if config.evosax.pop_size % e.devices:
            raise ConfigError(
                f"{source}: 'evosax.pop_size' {config.evosax.pop_size} does not split over "
                f"'experiment.devices' = {e.devices}"
            )
    if e.devices < 0:
        raise ConfigError(f"{source}: 'experiment.devices' must be >= 0 (0: all local devices)")
    if e.devices > 1 and config.memetic.pop_size % e.devices:
        raise ConfigError(
            f"{source}: 'memetic.pop_size' {config.memetic.pop_size} does not split over "
            f"'experiment.devices' = {e.devices}"
        )
    for key in ("every_rounds", "keep"):
        value = getattr(config.checkpoint, key)
        if value < 1:
            raise ConfigError(f"{source}: 'checkpoint.{key}' must be >= 1, got {value}")


def apply_overrides(
    raw: dict[str, Any], overrides: list[str], source: str = "--set"
) -> dict[str, Any]:
    """``raw`` with ``section.key=value`` overrides (values in TOML syntax; bare words are strings)."""
    raw = {k: dict(v) if isinstance(v, dict) else v for k, v in raw.items()}
    for item in overrides:
        if "=" not in item or "." not in item.split("=", 1)[0]:
            raise ConfigError(f"{source} {item!r}: expected section.key=value")
        path, text = item.split("=", 1)
        section, key = path.strip().split(".", 1)
        try:
            value = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            value = text
        raw.setdefault(section, {})
        if not isinstance(raw[section], dict):
            raise ConfigError(f"{source} {item!r}: '{section}' is not a table")
        raw[section][key] = value
    return raw


def load_config(path: str | Path, overrides: list[str] | None = None) -> ExperimentConfig:
    """Read a TOML experiment config, apply ``overrides``, validate.

    Raises:
        ConfigError: naming the file and the key; for an empty file too (it would otherwise run
            a full default training).
    """
    raw = read_toml(path, ConfigError, "config")
    if not raw:
        raise ConfigError(
            f"{path}: the config file is empty (no tables or keys); start from a shipped one, "
            "e.g. experiments/legacy_parking.toml"
        )
    return config_from_dict(apply_overrides(raw, overrides or []), source=str(path))


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")  # pragma: no cover


def config_to_toml(config: ExperimentConfig) -> str:
    """The resolved config as TOML text (reads back to an equal config)."""
    lines = []
    for section in dataclasses.fields(config):
        lines.append(f"[{section.name}]")
        for key, value in dataclasses.asdict(getattr(config, section.name)).items():
            lines.append(f"{key} = {_toml_value(value)}")
        lines.append("")
    return "\n".join(lines)


def load_run_config(run_dir: str | Path, kind: str | None = None) -> ExperimentConfig:
    """The resolved config of a run folder (its ``config.toml``); with ``kind``, only a run of
    that task.

    Raises:
        FileNotFoundError: no such folder, or no ``config.toml`` in it.
        ConfigError: the run's task is not ``kind``.
    """
    path = Path(run_dir) / "config.toml"
    if not Path(run_dir).is_dir():
        raise FileNotFoundError(f"{run_dir}: no such run folder")
    if not path.is_file():
        raise FileNotFoundError(f"{run_dir}: no config.toml (not a run folder)")
    config = load_config(path)
    if kind is not None and config.task.kind != kind:
        raise ConfigError(f"{path}: task.kind is {config.task.kind!r}, not {kind}")
    return config
