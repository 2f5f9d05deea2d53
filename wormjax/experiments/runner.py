"""The experiment runner behind ``wormjax run``: search, metrics, checkpoints, outputs.

A run folder holds ``config.toml`` (resolved), ``environment.json`` (package versions, device, seed,
command), ``metrics.jsonl`` (one line a round or gradient step), ``checkpoints/`` (orbax, atomic),
``best.json`` (native circuit), ``best.bnn`` (where the circuit fits the authors' format),
``summary.json`` (costs, evaluations, compile and search times) and figures. ``--resume`` restores the
latest checkpoint and continues; with the same config and seed the result equals an uninterrupted run
(bit for bit on the CPU) as long as the run stops on round counts (``max_seconds`` and ``target_cost``
depend on wall time only through when they stop).
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import json
import os
import platform
import sys
import time
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from wormjax import registry
from wormjax.experiments.checkpoint import Checkpoints
from wormjax.experiments.config import (
    ConfigError,
    ExperimentConfig,
    config_to_toml,
    load_config,
)
from wormjax.optim import gradient as grad_lib
from wormjax.optim import memetic
from wormjax.optim.sharding import host_value, is_writer
from wormjax.tasks.base import Task, load_params_vector

__all__ = [
    "RunResult",
    "make_run_dir",
    "build_task",
    "run_experiment",
    "resume_experiment",
]


@dataclass(frozen=True)
class RunResult:
    """What a run produced (also written to ``summary.json``); ``best_vector`` is the whole trainable
    vector (what ``best.npy`` holds), for a staged task too; ``None`` for a task with its own run
    that trains no such vector (the RNN baselines)."""

    run_dir: Path
    best_cost: float | None
    best_vector: np.ndarray | None
    summary: dict[str, Any]
    kind: str = "legacy_parking"


def _versions() -> dict[str, str]:
    out = {}
    for name in ("wormjax", "jax", "jaxlib", "numpy", "optax", "orbax-checkpoint", "matplotlib"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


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
        "versions": _versions(),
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


def checked_stage_vector(task, full: np.ndarray, source: str) -> jax.Array:
    """The task's (stage's) vector from a whole trainable vector ``full`` read from ``source``.

    Raises:
        ConfigError: naming ``source``, if ``full`` is not the controller's length.
    """
    need = np.asarray(task.full_vector(task.initial_vector())).shape
    if full.shape != need:
        raise ConfigError(
            f"{source}: vector of shape {full.shape}; the controller has {need[0]} parameters"
        )
    return task.stage_vector(full)


def build_task(config: ExperimentConfig) -> Task:
    """The task a config names (:func:`wormjax.registry.load`), built for the experiment's seed.

    Raises:
        ConfigError: the task could not be built from the config (the message names the key).
    """
    try:
        return registry.load(config.task, config.experiment.seed)
    except (ValueError, TypeError) as exc:
        raise ConfigError(str(exc)) from None


def compile_memetic_round(task, state, config: ExperimentConfig):
    """``(state, round_fn)``: the memetic state placed on ``experiment.devices`` devices (split
    along the particles, :mod:`wormjax.optim.sharding`; as it is for one device) and one memetic
    round of ``task`` compiled for it (``round_fn(state) -> state``).

    On several devices of a CPU in one process the round is a
    :class:`~wormjax.optim.sharding.SplitRound` (no collective: XLA's in-process CPU collectives
    can stall); on GPUs, or across hosts, XLA partitions the jitted round itself. Both give the
    one-device result."""
    mc = config.memetic.optimizer_config()
    if config.experiment.devices == 1:
        round_fn = jax.jit(lambda s: memetic.run_round(s, task.population_cost, mc))
        return state, round_fn.lower(state).compile()
    from wormjax.optim.sharding import (
        SplitRound,
        memetic_shardings,
        population_mesh,
        shard_state,
    )

    mesh = population_mesh(config.experiment.devices)
    state = shard_state(state, mesh)
    if mesh.devices.flat[0].platform == "cpu" and jax.process_count() == 1:
        return state, SplitRound(task.population_cost, mc, mesh).compile(state)
    shardings = memetic_shardings(mesh)
    round_fn = jax.jit(
        lambda s: memetic.run_round(s, task.population_cost, mc),
        in_shardings=(shardings,),
        out_shardings=shardings,
    )
    return state, round_fn.lower(state).compile()


def _host_state(state: memetic.MemeticState) -> memetic.MemeticState:
    """``state`` with NumPy arrays on this process (the key kept as it is): one gather a round
    when the population is split over several processes (every process calls this)."""
    return state.replace(
        **{
            f.name: host_value(getattr(state, f.name))
            for f in dataclasses.fields(state)
            if f.name != "key"
        }
    )


def _initial_state(task: Task, config: ExperimentConfig) -> memetic.MemeticState:
    mc = config.memetic.optimizer_config()
    key = jax.random.key(config.experiment.seed)
    key_init, key_state = jax.random.split(key)
    t = config.task
    dtype = task.dtype
    if t.init == "random":
        pop = jax.random.uniform(key_init, (mc.pop_size, task.dim), dtype, t.init_low, t.init_high)
        return memetic.init_from_population(key_state, pop, mc)
    if t.init == "random_start":
        start = jax.random.uniform(key_init, (task.dim,), dtype, t.init_low, t.init_high)
    elif t.init == "params":
        full = load_params_vector(t.init_params)
        start = jnp.asarray(
            checked_stage_vector(task, full, f"task.init_params {t.init_params}"), dtype
        )
    else:
        start = task.initial_vector()
    state = memetic.init(key_state, start, mc)
    if t.init == "params":  # fine-tuning: the given vector itself is one of the particles
        state = state.replace(population=state.population.at[0].set(start))
    return state


class _Metrics:
    """``metrics.jsonl``, one line a round or step (process 0 of several writes it; the others
    write nothing)."""

    def __init__(self, path: Path) -> None:
        self._file = open(path, "a", encoding="utf-8") if is_writer() else None

    def write(self, row: dict[str, Any]) -> None:
        if self._file is not None:
            self._file.write(json.dumps(row) + "\n")
            self._file.flush()

    def close(self) -> None:
        if self._file is not None:
            self._file.close()


def _progress(total: int, enabled: bool, desc: str):
    if not enabled or not is_writer():
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="round", file=sys.stderr, dynamic_ncols=True)


def _checkpoint_tree(
    phase: int, state: memetic.MemeticState, g: grad_lib.GradientState, elapsed: float
) -> dict[str, Any]:
    return {
        "phase": jnp.int32(phase),
        "memetic": state,
        "gradient": g,
        "elapsed_s": jnp.float64(elapsed) if jax.config.jax_enable_x64 else jnp.float32(elapsed),
    }


def run_experiment(
    config: ExperimentConfig, run_dir: Path, resume: bool = False, started: float | None = None
) -> RunResult:
    """Run (or, with ``resume``, continue) the experiment of ``config`` in ``run_dir``."""
    started = time.perf_counter() if started is None else started
    spec = registry.get(config.task.kind)
    if spec.run is not None:  # a task that trains something other than one vector
        summary = spec.run(config, run_dir, resume)
        return RunResult(run_dir, summary.get("best_cost"), None, summary, spec.name)
    task = build_task(config)
    mc = config.memetic.optimizer_config()
    gc = config.gradient
    state = _initial_state(task, config)
    optimizer = grad_lib.make_optimizer(gc)
    gstate = grad_lib.init(state.best, optimizer)
    ckpt = Checkpoints(run_dir / "checkpoints", keep=config.checkpoint.keep)
    phase, elapsed_before = 0, 0.0
    if resume:
        tree = ckpt.restore(_checkpoint_tree(0, state, gstate, 0.0))
        phase, state, gstate = int(tree["phase"]), tree["memetic"], tree["gradient"]
        elapsed_before = float(tree["elapsed_s"])
    metrics = _Metrics(run_dir / "metrics.jsonl")
    e = config.experiment
    target = e.target_cost if e.target_cost >= 0 else -np.inf
    deadline = e.max_seconds if e.max_seconds > 0 else np.inf
    t_search = time.perf_counter()

    def elapsed() -> float:
        return elapsed_before + time.perf_counter() - t_search

    times = {"compile_s": 0.0}
    # ---- memetic phase --------------------------------------------------------------------------
    if e.mode in ("memetic", "memetic+gradient") and phase == 0:
        t0 = time.perf_counter()
        state, round_fn = compile_memetic_round(task, state, config)
        times["compile_s"] += time.perf_counter() - t0
        t_search = time.perf_counter()
        host = _host_state(state)  # what the loop reads, on this process
        bar = _progress(config.memetic.max_rounds, config.output.progress, "memetic")
        if bar is not None:
            bar.update(int(host.round))
        while (
            int(host.round) < config.memetic.max_rounds
            and int(host.stale_rounds) < mc.patience
            and float(host.best_cost) > target
            and elapsed() < deadline
        ):
            t_round = time.perf_counter()
            evals_before = int(host.n_evaluations)
            state = round_fn(state)
            host = _host_state(state)
            best = float(host.best_cost)
            dt = time.perf_counter() - t_round
            evals = int(host.n_evaluations) - evals_before
            finite = host.cost[np.isfinite(host.cost)]
            row = {
                "phase": "memetic",
                "round": int(host.round),
                "best_cost": best,
                "mean_cost": float(finite.mean()) if finite.size else None,
                "evaluations": int(host.n_evaluations),
                "evals_per_s": evals / dt,
                "nan_costs": int(host.n_nan),
                "step_size": float(host.step_size),
                "elapsed_s": elapsed(),
            }
            metrics.write(row)
            if bar is not None:
                bar.update(1)
                bar.set_postfix(best=f"{best:.4g}", evals_s=f"{evals / dt:.0f}")
            if int(host.round) % config.checkpoint.every_rounds == 0:
                ckpt.save(int(host.round), _checkpoint_tree(0, state, gstate, elapsed()))
        if bar is not None:
            bar.close()
        ckpt.save(int(host.round), _checkpoint_tree(0, state, gstate, elapsed()))
        state = host  # the rest of the run reads it on this process
        gstate = grad_lib.init(jnp.asarray(state.best), optimizer)
        phase = 1 if e.mode == "memetic+gradient" else 2
    elif e.mode == "gradient" and phase == 0:
        start = state.population[0] if config.task.init != "network" else task.initial_vector()
        gstate = grad_lib.init(start, optimizer)
        phase = 1
    # ---- gradient phase -------------------------------------------------------------------------
    if phase == 1:
        t0 = time.perf_counter()
        step_fn = (
            jax.jit(
                lambda g: grad_lib.step(g, lambda x: task.cost(x, gc.truncate_steps), optimizer, gc)
            )
            .lower(gstate)
            .compile()
        )
        times["compile_s"] += time.perf_counter() - t0
        bar = _progress(gc.steps, config.output.progress, "gradient")
        if bar is not None:
            bar.update(int(gstate.step))
        base = int(state.round)
        while (
            int(gstate.step) < gc.steps
            and float(gstate.best_cost) > target
            and elapsed() < deadline
        ):
            gstate, info = step_fn(gstate)
            row = {
                "phase": "gradient",
                "step": int(gstate.step),
                "cost": float(info["cost"]),
                "best_cost": float(gstate.best_cost),
                "grad_norm": float(info["grad_norm"]),
                "nan_grads": int(gstate.n_nan),
                "elapsed_s": elapsed(),
            }
            metrics.write(row)
            if bar is not None:
                bar.update(1)
                bar.set_postfix(best=f"{float(gstate.best_cost):.4g}")
            if int(gstate.step) % config.checkpoint.every_rounds == 0:
                ckpt.save(base + int(gstate.step), _checkpoint_tree(1, state, gstate, elapsed()))
        if bar is not None:
            bar.close()
        ckpt.save(base + int(gstate.step) + 1, _checkpoint_tree(2, state, gstate, elapsed()))
    metrics.close()
    ckpt.close()
    times["search_s"] = elapsed()
    # ---- outputs --------------------------------------------------------------------------------
    candidates = [(float(state.best_cost), np.asarray(state.best))]
    if e.mode != "memetic":
        candidates.append((float(gstate.best_cost), np.asarray(gstate.best)))
    best_cost, best = min(candidates, key=lambda c: c[0])
    summary = _write_outputs(task, config, run_dir, best, best_cost, state, gstate, times, started)
    return RunResult(
        run_dir, best_cost, np.asarray(task.full_vector(best)), summary, config.task.kind
    )


def _write_outputs(task, config, run_dir, best, best_cost, state, gstate, times, started):
    """The run's outputs and summary (files from process 0 of several only)."""
    from wormjax.io import bnn_incompatibilities, write_bnn, write_circuit_json

    circuit = task.to_circuit(best)
    circuit = dataclasses.replace(circuit, name=f"{config.experiment.name}_best")
    wrote_bnn = not bnn_incompatibilities(circuit)
    write = is_writer()
    if write:
        write_circuit_json(circuit, run_dir / "best.json")
        np.save(run_dir / "best.npy", np.asarray(task.full_vector(best)))
    if write and wrote_bnn:
        write_bnn(circuit, run_dir / "best.bnn", digits=9)
    times["to_best_bnn_s"] = time.perf_counter() - started
    summary = {
        "best_cost": best_cost,
        "rounds": int(state.round),
        "evaluations": int(state.n_evaluations),
        "nan_costs": int(state.n_nan),
        "gradient_steps": int(gstate.step),
        "nan_gradients": int(gstate.n_nan),
        "best_bnn": wrote_bnn,
        **times,
    }
    if not write:
        return summary
    if config.output.plots:
        from wormjax.viz.training import plot_training

        task.write_figures(best, run_dir, f"{config.experiment.name}: best cost {best_cost:.4g}")
        plot_training(run_dir / "metrics.jsonl", run_dir / "cost.png")
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
    return summary


def resume_experiment(run_dir: str | Path) -> RunResult:
    """Continue the run in ``run_dir`` from its latest checkpoint, with its saved config."""
    run_dir = Path(run_dir)
    config = load_config(run_dir / "config.toml")
    return run_experiment(config, run_dir, resume=True)
