"""Experiment configs: frozen dataclasses, read from TOML, overridden with ``--set section.key=value``.

Unknown or mistyped keys are errors that name the key and list the valid ones (with a "did you mean");
values are type-checked against the field types. :func:`config_to_toml` writes the resolved config that
every run folder keeps.
"""

from __future__ import annotations

import dataclasses
import difflib
import tomllib
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from wormjax.io.toml_file import read_toml
from wormjax.optim.memetic import MemeticConfig

__all__ = [
    "ConfigError",
    "ExperimentSection",
    "TaskSection",
    "MemeticSection",
    "GradientSection",
    "BaselinesSection",
    "CheckpointSection",
    "OutputSection",
    "ExperimentConfig",
    "MODES",
    "load_config",
    "config_from_dict",
    "apply_overrides",
    "config_to_toml",
]

MODES = ("memetic", "gradient", "memetic+gradient")


TASK_KINDS = ("legacy_parking", "mjx_parking", "mjx_arm", "rnn_baselines")
STAGES = {
    "mjx_parking": ("kinematic", "mjx"),
    "mjx_arm": ("triggers", "commands", "motor", "kinematic", "mjx"),
}
"""The training stages of the staged task kinds (``task.stage``)."""


class ConfigError(ValueError):
    """An invalid experiment config; the message names the file and key."""


@dataclass(frozen=True)
class ExperimentSection:
    """What to run. ``max_seconds`` and ``target_cost`` stop the search early (0 / -1: never).
    ``devices``: how many devices the memetic population is split over (1: one; 0: all local
    devices; see :mod:`wormjax.optim.sharding`)."""

    name: str = "experiment"
    seed: int = 0
    mode: str = "memetic"
    max_seconds: float = 0.0
    target_cost: float = -1.0
    devices: int = 1


@dataclass(frozen=True)
class TaskSection:
    """The task.

    ``kind``: ``legacy_parking`` (the authors' kinematic rover; ``network``, ``trace``) or
    ``mjx_parking`` (the MJX rover's parking controller; ``stage`` ``kinematic`` or ``mjx``,
    ``scenes`` training scenes drawn from the seed), ``mjx_arm`` (the arm's controller, staged), or
    ``rnn_baselines`` (Table I: RNNs trained to imitate ``network`` in the legacy loop; settings in
    ``[baselines]``).
    ``init``: ``random`` (every particle uniform in [init_low, init_high]), ``random_start`` (one
    uniform draw, copied with +-init_noise, as the authors' optimiser), ``network`` (the network
    file's or design's own weights, copied with +-init_noise), ``params`` (the vector in
    ``init_params``: a run folder or its ``best.npy``, copied with +-init_noise)."""

    kind: str = "legacy_parking"
    network: str = "opt_1"
    trace: str = ""
    init: str = "random"
    init_low: float = 0.0
    init_high: float = 2.0
    stage: str = "kinematic"
    scenes: int = 4
    init_params: str = ""


@dataclass(frozen=True)
class MemeticSection(MemeticConfig):
    """The memetic optimiser's knobs (the fields of
    :class:`wormjax.optim.memetic.MemeticConfig`) and the round budget ``max_rounds``."""

    max_rounds: int = 1000

    def optimizer_config(self) -> MemeticConfig:
        names = {f.name for f in dataclasses.fields(MemeticConfig)}
        return MemeticConfig(**{k: v for k, v in dataclasses.asdict(self).items() if k in names})


@dataclass(frozen=True)
class GradientSection:
    """Gradient fine-tuning with optax: Adam on the rollout cost, global-norm clipping, and truncated
    back-propagation every ``truncate_steps`` ticks (0: through the whole rollout)."""

    optimizer: str = "adam"
    learning_rate: float = 0.003
    steps: int = 200
    clip_norm: float = 1.0
    truncate_steps: int = 0
    lower: float = 0.0
    upper: float = 2.0


@dataclass(frozen=True)
class BaselinesSection:
    """The ``rnn_baselines`` task (Table I and the noise experiments).

    Imitation data: ``train_episodes`` and ``test_episodes`` closed-loop episodes of the DO network,
    each from a start jittered by up to ``start_xy_m`` / ``start_theta_rad`` and with
    ``record_noise_mv`` of white sensor noise. Training: ``steps`` Adam steps of ``batch`` episodes
    at ``learning_rate`` for each of ``models`` (empty: the seven of Table I); ``narx_training`` ``series_parallel`` (recorded
    outputs fed back) or ``parallel`` (its own). Noise sweep (``wormjax report noise``):
    ``noise_stds_mv`` (mV), ``noise_seeds`` draws per held-out episode, on the first
    ``noise_episodes`` held-out episodes."""

    models: tuple[str, ...] = ()
    train_episodes: int = 48
    test_episodes: int = 16
    start_xy_m: float = 0.03
    start_theta_rad: float = 0.03
    record_noise_mv: float = 0.5
    steps: int = 800
    batch: int = 16
    learning_rate: float = 0.003
    narx_training: str = "series_parallel"
    noise_stds_mv: tuple[float, ...] = (0.0, 1.0, 2.0, 5.0, 10.0, 20.0)
    noise_seeds: int = 16
    noise_episodes: int = 4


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
    task: TaskSection = field(default_factory=TaskSection)
    memetic: MemeticSection = field(default_factory=MemeticSection)
    gradient: GradientSection = field(default_factory=GradientSection)
    baselines: BaselinesSection = field(default_factory=BaselinesSection)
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


def config_from_dict(raw: dict[str, Any], source: str = "<config>") -> ExperimentConfig:
    """Build a config from nested dicts (parsed TOML); raises :class:`ConfigError`."""
    sections = {f.name: f for f in dataclasses.fields(ExperimentConfig)}
    built = {}
    for name, value in raw.items():
        if name not in sections:
            raise _unknown(name, list(sections), "", source)
        if not isinstance(value, dict):
            raise ConfigError(f"{source}: '{name}' must be a table ([{name}])")
        cls = sections[name].default_factory  # type: ignore[misc]
        hints = typing.get_type_hints(cls)
        fields = [f.name for f in dataclasses.fields(cls)]
        for key, v in value.items():
            if key not in fields:
                raise _unknown(key, fields, f"{name}.", source)
            if not _type_ok(v, hints[key]):
                raise ConfigError(
                    f"{source}: '{name}.{key}' must be {_type_name(hints[key])}, got {v!r}"
                )
        try:
            built[name] = cls(**{k: _coerce(v, hints[k]) for k, v in value.items()})
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"{source}: [{name}] {exc}") from None
    config = ExperimentConfig(**built)
    _validate(config, source)
    return config


def _validate(config: ExperimentConfig, source: str) -> None:
    e, t = config.experiment, config.task
    if e.mode not in MODES:
        raise ConfigError(f"{source}: 'experiment.mode' is {e.mode!r}; choose one of {MODES}")
    if t.kind not in TASK_KINDS:
        raise ConfigError(f"{source}: 'task.kind' is {t.kind!r}; available: {list(TASK_KINDS)}")
    if t.init not in ("random", "random_start", "network", "params"):
        raise ConfigError(
            f"{source}: 'task.init' is {t.init!r}; choose random, random_start, network or params"
        )
    if t.init == "params" and not t.init_params:
        raise ConfigError(f"{source}: 'task.init' is 'params' but 'task.init_params' is empty")
    if t.kind in STAGES:
        if t.stage not in STAGES[t.kind]:
            raise ConfigError(
                f"{source}: 'task.stage' is {t.stage!r}; choose one of {STAGES[t.kind]}"
            )
        if t.scenes < 1:
            raise ConfigError(f"{source}: 'task.scenes' must be >= 1")
        if e.mode != "memetic":
            raise ConfigError(f"{source}: 'experiment.mode' must be memetic for {t.kind}")
    if t.kind == "rnn_baselines":
        _validate_baselines(config.baselines, source)
    if e.devices < 0:
        raise ConfigError(f"{source}: 'experiment.devices' must be >= 0 (0: all local devices)")
    if e.devices > 1 and config.memetic.pop_size % e.devices:
        raise ConfigError(
            f"{source}: 'memetic.pop_size' {config.memetic.pop_size} does not split over "
            f"'experiment.devices' = {e.devices}"
        )
    if config.checkpoint.every_rounds < 1 or config.checkpoint.keep < 1:
        raise ConfigError(f"{source}: checkpoint.every_rounds and checkpoint.keep must be >= 1")
    if config.gradient.optimizer not in ("adam", "sgd"):
        raise ConfigError(
            f"{source}: 'gradient.optimizer' is {config.gradient.optimizer!r}; adam or sgd"
        )
    try:
        config.memetic.optimizer_config()
    except ValueError as exc:
        raise ConfigError(f"{source}: [memetic] {exc}") from None


def _validate_baselines(b: BaselinesSection, source: str) -> None:
    from wormjax.baselines.models import BaselineSpec

    for name in b.models:
        try:
            BaselineSpec.parse(name)
        except ValueError as exc:
            raise ConfigError(f"{source}: 'baselines.models': {exc}") from None
    if b.narx_training not in ("series_parallel", "parallel"):
        raise ConfigError(
            f"{source}: 'baselines.narx_training' is {b.narx_training!r}; series_parallel or parallel"
        )
    if len(set(b.models)) != len(b.models):
        raise ConfigError(f"{source}: 'baselines.models' names a model twice")
    for key in (
        "train_episodes",
        "test_episodes",
        "steps",
        "batch",
        "noise_seeds",
        "noise_episodes",
    ):
        if getattr(b, key) < 1:
            raise ConfigError(f"{source}: 'baselines.{key}' must be >= 1")
    if b.noise_episodes > b.test_episodes:
        raise ConfigError(f"{source}: 'baselines.noise_episodes' exceeds 'baselines.test_episodes'")
    if any(x < 0 for x in b.noise_stds_mv) or min(b.start_xy_m, b.record_noise_mv) < 0:
        raise ConfigError(f"{source}: [baselines] noise levels and jitter must be >= 0")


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
    """Read a TOML experiment config, apply ``overrides``, validate."""
    raw = read_toml(path, ConfigError, "config")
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
