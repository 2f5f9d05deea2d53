"""The run folder (``wormjax run``): where a run goes (:func:`default_run_dir`) and what its start
writes (:func:`make_run_dir`: the resolved config and the environment record), and a resume over
another number of devices (:func:`resume_on_devices`)."""

from __future__ import annotations

import dataclasses
import datetime as _dt
import json
import os
import platform
import sys
import tomllib
from pathlib import Path

import jax

from wormjax.experiments.config import (
    ConfigError,
    ExperimentConfig,
    config_from_dict,
    config_to_toml,
)
from wormjax.io.provenance import versions
from wormjax.optim.sharding import is_writer

__all__ = [
    "default_run_dir",
    "make_run_dir",
    "record_environment",
    "on_devices",
    "resume_on_devices",
]


def default_run_dir(config: ExperimentConfig) -> Path:
    """``runs_dir/<name>-s<seed>-<time>``: where a run goes when no folder is given."""
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    return (
        Path(config.output.runs_dir) / f"{config.experiment.name}-s{config.experiment.seed}-{stamp}"
    )


def make_run_dir(config: ExperimentConfig, out: str | Path | None = None) -> Path:
    """Create the run folder (:func:`default_run_dir` unless ``out`` is given) and write the
    resolved config and the environment record. Of several processes (``jax.distributed``) only
    process 0 writes, and ``out`` is required (the same folder on every process).

    Raises:
        ConfigError: several processes and no ``out``.
        FileExistsError: the folder already holds a run.
    """
    if out is None and jax.process_count() > 1:
        raise ConfigError(
            f"a run over {jax.process_count()} processes needs --out RUN_DIR (the same on each)"
        )
    run_dir = Path(out) if out is not None else default_run_dir(config)
    if not is_writer():
        return run_dir
    if (run_dir / "config.toml").exists():
        raise FileExistsError(
            f"{run_dir} already holds a run; use --resume {run_dir} to continue it"
        )
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "config.toml").write_text(config_to_toml(config), encoding="utf-8")
    device = jax.devices()[0]
    env = {
        "versions": versions(),
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpu_count": os.cpu_count(),
        "device": f"{device.platform}:{getattr(device, 'device_kind', '')}",
        "device_count": jax.device_count(),
        "process_count": jax.process_count(),
        "seed": config.experiment.seed,
        "command": sys.argv,
        "xla_flags": os.environ.get("XLA_FLAGS", ""),
        "started": _dt.datetime.now().isoformat(timespec="seconds"),
    }
    (run_dir / "environment.json").write_text(json.dumps(env, indent=1) + "\n", encoding="utf-8")
    return run_dir


def record_environment(run_dir: str | Path, **fields) -> None:
    """Add ``fields`` to the run folder's ``environment.json`` (what is known only once the task
    is built, e.g. ``rollout``); process 0 of several writes, and only where the file exists."""
    path = Path(run_dir) / "environment.json"
    if not is_writer() or not path.exists():
        return
    env = {**json.loads(path.read_text(encoding="utf-8")), **fields}
    path.write_text(json.dumps(env, indent=1) + "\n", encoding="utf-8")


def on_devices(config: ExperimentConfig, devices: int, source: str) -> ExperimentConfig:
    """``config`` with ``experiment.devices`` = ``devices``, checked as a new run's config is.

    Raises:
        ConfigError: naming ``source``: ``devices`` < 0, or the population does not split.
    """
    e = dataclasses.replace(config.experiment, devices=int(devices))
    changed = dataclasses.replace(config, experiment=e)
    return config_from_dict(tomllib.loads(config_to_toml(changed)), source=source)


def resume_on_devices(run_dir: str | Path, config: ExperimentConfig, devices: int):
    """The saved ``config`` of ``run_dir`` to go on over ``devices`` devices of this process (0:
    all local ones), whatever it was written on: a checkpoint holds host values, so any number
    that splits the population resumes it, a single CPU included. Where the count changes, the
    run's ``config.toml`` is rewritten with it and ``environment.json`` records
    ``resumed_devices`` (process 0 of several).

    Raises:
        ConfigError: ``devices`` < 0 or does not split the population (nothing written).
    """
    run_dir = Path(run_dir)
    if devices == config.experiment.devices:
        return config
    source = f"{run_dir / 'config.toml'} resumed with --devices {devices}"
    new = on_devices(config, devices, source)
    if is_writer():
        (run_dir / "config.toml").write_text(config_to_toml(new), encoding="utf-8")
        record_environment(
            run_dir, resumed_devices={"from": config.experiment.devices, "to": int(devices)}
        )
    return new
