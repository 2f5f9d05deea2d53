"""The ``rnn_baselines`` experiment: imitation data from a DO network, then each baseline trained on it.

Run folder (beside ``config.toml`` and ``environment.json``):

* ``data.npz``: the training and held-out episodes (``train_*``, ``test_*``, see
  :class:`wormjax.tasks.rnn_baselines.dataset.ImitationData`);
* ``models/<name>.msgpack`` + ``.json``: each trained baseline, written as soon as it is trained;
* ``metrics.jsonl``: the training loss of every model every ``log_every`` steps;
* ``table1.json`` / ``table1.md``: Table I on the held-out episodes; ``loss.png``.

``--resume`` reuses the recorded data and every model already saved, and trains the rest: a crash
loses at most the model being trained. ``wormjax report table1`` recomputes the table from the saved
models at call time.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import jax
import numpy as np

from wormjax.tasks.rnn_baselines.dataset import ImitationData, record_imitation_data
from wormjax.tasks.rnn_baselines.store import load_baselines, save_baseline
from wormjax.tasks.rnn_baselines.train import TrainConfig, train_baseline

__all__ = [
    "DATA_FILE",
    "MODELS_DIR",
    "model_names",
    "load_data",
    "build_do_task",
    "table1_rows",
    "run_baselines",
]

DATA_FILE = "data.npz"
MODELS_DIR = "models"


def model_names(config: Any) -> tuple[str, ...]:
    """The baselines an experiment config trains: ``task.models``, or all seven of Table I if empty."""
    from wormjax.tasks.rnn_baselines.models import PAPER_MODELS

    return config.task.models or PAPER_MODELS


def build_do_task(config: Any):
    """The DO network of ``task.network`` bound to the legacy loop (a ``LegacyParkingTask``)."""
    from wormjax.tasks.legacy_parking.task import load_legacy_task

    return load_legacy_task(config.task.network, config.task.trace)


def load_data(run_dir: str | Path) -> tuple[ImitationData, ImitationData]:
    """``(train, test)`` episodes of a run folder."""
    path = Path(run_dir) / DATA_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no imitation data (is {run_dir} an rnn_baselines run?)")
    try:
        arrays = np.load(path)
    except (OSError, ValueError) as exc:  # not an .npz (np.load reports it as pickled data)
        raise ValueError(f"{path}: not an imitation data file ({exc})") from None
    with arrays:
        return (
            ImitationData.from_arrays(arrays, "train_", str(path)),
            ImitationData.from_arrays(arrays, "test_", str(path)),
        )


def _record(config: Any, task) -> tuple[ImitationData, ImitationData]:
    b = config.task
    key = jax.random.key(config.experiment.seed)
    kw = dict(
        start_xy_m=b.start_xy_m, start_theta_rad=b.start_theta_rad, noise_std_mv=b.record_noise_mv
    )
    rec = lambda i, n: record_imitation_data(
        task.structure, task.params, task.schedule, jax.random.fold_in(key, i), n, **kw
    )
    return rec(0, b.train_episodes), rec(1, b.test_episodes)


def table1_rows(config: Any, run_dir: str | Path) -> list[dict[str, Any]]:
    """Table I from the saved models of ``run_dir``, computed now on its held-out episodes."""
    from wormjax.circuit import count_trainable
    from wormjax.tasks.rnn_baselines.table1 import do_row, rmsd_row

    _, test = load_data(run_dir)
    models = load_baselines(Path(run_dir) / MODELS_DIR, model_names(config))
    task = build_do_task(config)
    rows = [rmsd_row(b, p, test) for b, p, _ in models]
    c = task.circuit
    return rows + [do_row(c.n_neurons, count_trainable(task.mask), len(c.synapses))]


def run_baselines(config: Any, run_dir: Path, resume: bool = False):
    """Run (or continue) the experiment of ``config`` (an experiment config with an
    ``rnn_baselines`` task) in ``run_dir``; returns the summary (also in ``summary.json``), whose
    ``best_cost`` is the mean linear-velocity RMSD of the baselines."""
    from wormjax.tasks.rnn_baselines.table1 import table1_markdown

    started = time.perf_counter()
    b = config.task
    task = build_do_task(config)
    data_path = run_dir / DATA_FILE
    if resume and data_path.is_file():
        train, test = load_data(run_dir)
    else:
        train, test = _record(config, task)
        arrays = {**train.save("", "train_"), **test.save("", "test_")}
        np.savez_compressed(run_dir / "data.tmp.npz", **arrays)
        (run_dir / "data.tmp.npz").replace(data_path)
    t_record = time.perf_counter() - started
    models_dir = run_dir / MODELS_DIR
    train_s = {}
    tc = TrainConfig(
        steps=b.steps,
        batch=b.batch,
        learning_rate=b.learning_rate,
        narx_series_parallel=b.narx_training == "series_parallel",
    )
    with open(run_dir / "metrics.jsonl", "a", encoding="utf-8") as metrics:
        for index, name in enumerate(model_names(config)):
            if resume and (models_dir / f"{name}.json").is_file():
                continue
            t0 = time.perf_counter()
            key = jax.random.fold_in(jax.random.key(config.experiment.seed), 100 + index)
            result = train_baseline(name, train, key, tc, progress=config.output.progress)
            train_s[name] = time.perf_counter() - t0
            save_baseline(result, models_dir, train_s=train_s[name], seed=config.experiment.seed)
            for step, loss in result.losses:
                metrics.write(json.dumps({"model": name, "step": int(step), "loss": loss}) + "\n")
            metrics.flush()
    rows = table1_rows(config, run_dir)
    (run_dir / "table1.json").write_text(
        "".join(json.dumps(r) + "\n" for r in rows), encoding="utf-8"
    )
    (run_dir / "table1.md").write_text(table1_markdown(rows), encoding="utf-8")
    if config.output.plots:
        from wormjax.tasks.rnn_baselines.viz import plot_losses

        plot_losses(run_dir / "metrics.jsonl", run_dir / "loss.png")
    summary = {
        "kind": "rnn_baselines",
        "models": list(model_names(config)),
        "train_episodes": train.n_episodes,
        "test_episodes": test.n_episodes,
        "do_cost_train_median": float(np.median(train.cost)),
        "record_s": t_record,
        "train_s": train_s,
        "total_s": time.perf_counter() - started,
        "table1": rows,
    }
    summary["best_cost"] = float(np.mean([r["rmsd_v"] for r in rows if r["rmsd_v"] is not None]))
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
    return summary
