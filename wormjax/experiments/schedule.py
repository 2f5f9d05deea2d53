"""Multi-stage experiments: one TOML config whose ``[[schedule]]`` entries run in sequence.

Each entry has a ``name`` and a list ``set`` of ``section.key=value`` overrides (the syntax of
``wormjax run --set``) applied to the rest of the file. Stage ``k`` runs in ``RUN_DIR/<k>-<name>/``
as an ordinary run (its own config.toml, checkpoints, metrics.jsonl, best.npy); every stage after the
first starts from the previous stage's result (``task.init = "params"``, ``task.init_params`` its
folder), so a schedule trains a controller hierarchically. The resolved schedule is kept in
``RUN_DIR/schedule.toml``; ``wormjax run --resume RUN_DIR`` skips finished stages (those with a
``summary.json``), continues an interrupted one from its latest checkpoint and runs the rest::

    [[schedule]]
    name = "triggers"
    set = ["task.stage=triggers", "experiment.max_seconds=120"]

    [[schedule]]
    name = "motor"
    set = ["task.stage=motor"]
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from wormjax.experiments.config import ConfigError, apply_overrides, config_from_dict
from wormjax.io.toml_file import read_toml
from wormjax.optim.sharding import is_writer

__all__ = ["has_schedule", "stage_configs", "saved_schedule", "run_schedule"]


def has_schedule(path: str | Path) -> bool:
    """Whether the config file at ``path`` has ``[[schedule]]`` entries."""
    return "schedule" in read_toml(path, ConfigError, "config")


def stage_configs(path: str | Path, overrides: list[str] | None = None, run_dir=None):
    """``[(stage folder name, ExperimentConfig)]`` of the schedule in ``path`` (``overrides`` apply
    to every stage, before the stage's own). With ``run_dir``, stages after the first start from the
    previous stage's folder in it.

    Raises:
        ConfigError: naming the file and the entry at fault.
    """
    raw = read_toml(path, ConfigError, "config")
    entries = raw.pop("schedule", None)
    if not isinstance(entries, list) or not entries:
        raise ConfigError(f"{path}: 'schedule' must be a non-empty array of tables ([[schedule]])")
    base = apply_overrides(raw, overrides or [])
    out, previous = [], None
    for k, entry in enumerate(entries):
        where = f"{path}: schedule[{k}]"
        if not isinstance(entry, dict) or set(entry) - {"name", "set"} or "name" not in entry:
            raise ConfigError(f"{where}: needs 'name' and optionally 'set' (a list of overrides)")
        sets = entry.get("set", [])
        if not isinstance(sets, list) or not all(isinstance(s, str) for s in sets):
            raise ConfigError(f"{where}: 'set' must be a list of 'section.key=value' strings")
        folder = f"{k}-{entry['name']}"
        chain = []
        if previous is not None and run_dir is not None:
            chain = ["task.init=params", f"task.init_params={Path(run_dir) / previous}"]
        stage_raw = apply_overrides(base, list(sets) + chain, source=where)
        if previous is not None and run_dir is None:
            # validate without a folder to chain from
            stage_raw["task"] = {**stage_raw.get("task", {}), "init": "network"}
        out.append((folder, config_from_dict(stage_raw, source=where)))
        previous = folder
    return out


def _finished(stage_dir: Path, kind: str):
    from wormjax.experiments.runner import RunResult

    summary = json.loads((stage_dir / "summary.json").read_text(encoding="utf-8"))
    vector = np.load(stage_dir / "best.npy")
    return RunResult(stage_dir, summary["best_cost"], vector, summary, kind)


def saved_schedule(run_dir: str | Path) -> tuple[Path, list[str]]:
    """``(RUN_DIR/schedule.toml, the overrides it ran with)``: what ``--resume RUN_DIR`` continues."""
    run_dir = Path(run_dir)
    sets = run_dir / "schedule_overrides.txt"
    return run_dir / "schedule.toml", sets.read_text().splitlines() if sets.exists() else []


def run_schedule(
    path: str | Path | None,
    run_dir: str | Path,
    overrides: list[str] | None = None,
    resume: bool = False,
    until: str | None = None,
    progress_fn: Callable[[str], None] | None = None,
    stop: Any = None,
) -> list[Any]:
    """Run (or, with ``resume``, continue) the stages of the schedule in ``path`` under ``run_dir``,
    all of them or up to the one named ``until`` (e.g. the CPU stages, before a GPU one); returns each
    stage's :class:`~wormjax.experiments.runner.RunResult`. ``progress_fn(folder)`` is called as a
    stage starts from scratch (the CLI prints ``stage <folder>``); ``stop`` (an
    :class:`~wormjax.experiments.runner.Interrupt`) is passed to each stage's run."""
    from wormjax.experiments.runner import make_run_dir, resume_experiment, run_experiment

    run_dir = Path(run_dir)
    saved, saved_sets = run_dir / "schedule.toml", run_dir / "schedule_overrides.txt"
    if resume:
        path, overrides = saved_schedule(run_dir)
    elif saved.exists():
        raise FileExistsError(
            f"{run_dir} already holds a schedule; use --resume {run_dir} to continue it"
        )
    stages = stage_configs(path, overrides, run_dir)  # every stage validated before any runs
    names = [folder.split("-", 1)[1] for folder, _ in stages]
    if until is not None:
        if until not in names:
            raise ConfigError(f"{path}: no stage named {until!r}; stages: {names}")
        stages = stages[: names.index(until) + 1]
    if not resume and is_writer():  # process 0 of several writes the folder
        run_dir.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(path, saved)
        if overrides:
            saved_sets.write_text("\n".join(overrides) + "\n")
    results = []
    for folder, config in stages:
        stage_dir = run_dir / folder
        if (stage_dir / "summary.json").exists():
            results.append(_finished(stage_dir, config.task.kind))
        elif (stage_dir / "config.toml").exists():
            results.append(resume_experiment(stage_dir, stop=stop))
        else:
            if progress_fn is not None:
                progress_fn(folder)
            results.append(run_experiment(config, make_run_dir(config, stage_dir), stop=stop))
    return results
