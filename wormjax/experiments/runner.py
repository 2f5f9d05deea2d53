"""The experiment runner behind ``wormjax run``: search, metrics, checkpoints, outputs.

The search is a schedule of optimiser stages (``optimizer.name``: ``memetic``, ``gradient``,
``evosax.CMA_ES``, ... or a ``+``-joined list such as ``memetic+gradient``), each an
:class:`~wormjax.optim.base.Optimizer` run by one generic loop: its ``step`` compiled once per
stage, a host loop with a progress bar, a metrics row a step, a checkpoint every
``checkpoint.every_rounds`` steps; a stage stops at its budget (``experiment.max_rounds``, else the
optimiser's own: ``memetic.max_rounds``, ``gradient.steps``, ``evosax.max_rounds``) or on the
optimiser's own stop (the memetic patience), and the run on ``target_cost`` or ``max_seconds``.
Every stage after the first starts from the best vector of the stages before it. Randomness comes
from one driver key (``experiment.seed``), split for every step and every stage's start; a checkpoint
holds the running stage's index, every stage's state, the driver key and the search time.

A run folder holds ``config.toml`` (resolved), ``environment.json`` (package versions, device, seed,
command), ``metrics.jsonl`` (one line a round or gradient step; ``phase`` names its optimiser,
``stage`` its index in a ``+``-joined chain, whose stages each count ``evaluations`` from 0),
``checkpoints/`` (orbax, atomic), ``best.json`` (native circuit), ``best.bnn`` (where the circuit fits the authors' format),
``summary.json`` (costs, evaluations, compile and search times) and figures. ``--resume`` restores the
latest checkpoint and continues (``metrics.jsonl`` cut back to the checkpoint's rows, so that no round
is listed twice; a run folder with no checkpoint yet starts again from the beginning); with the same
config and seed the result equals an uninterrupted run (bit for bit on the CPU) as long as the run
stops on round counts (``max_seconds`` and ``target_cost`` depend on wall time only through when they
stop).

Interrupts: inside :func:`graceful_interrupts` (what ``wormjax run`` uses), SIGINT or SIGTERM during
the search abandons the round in flight, writes a checkpoint of the last finished one and the metrics
so far, and raises :class:`RunInterrupted`; during a compile the process ends at once with the signal
(nothing of the stage has run yet); a second signal ends it at once too. One process only: under
``jax.distributed`` the signals keep their usual meaning.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from wormjax import registry
from wormjax.experiments.building import build_task, checked_stage_vector, placed_rollout
from wormjax.experiments.checkpoint import Checkpoints
from wormjax.experiments.config import (
    ConfigError,
    ExperimentConfig,
    load_config,
)
from wormjax.experiments.interrupts import (
    Interrupt,
    RunInterrupted,
    graceful_interrupts,
    remove_unstarted_run,
)
from wormjax.experiments.run_dir import (
    default_run_dir,
    make_run_dir,
    record_environment,
    resume_on_devices,
)
from wormjax.optim.base import SUMMARY_COUNTS, Optimizer
from wormjax.optim.registry import config_section, make_optimizer, stage_names
from wormjax.optim.sharding import (
    SplitRound,
    SplitStep,
    host_value,
    is_writer,
    memetic_shardings,
    population_mesh,
    replicate,
    shard_state,
)
from wormjax.tasks.base import Task, load_params_vector

__all__ = [
    "Interrupt",
    "RunInterrupted",
    "RunResult",
    "graceful_interrupts",
    "remove_unstarted_run",
    "default_run_dir",
    "make_run_dir",
    "build_task",
    "checked_stage_vector",
    "compile_memetic_round",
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


@dataclass(frozen=True)
class _Stage:
    """One optimiser of the run's schedule, the cost it minimises and its step budget."""

    optimizer: Optimizer
    cost_fn: Callable[[jax.Array], jax.Array]
    budget: int

    def step(self, key: jax.Array, state: Any, hyper: Any) -> tuple[Any, dict[str, jax.Array]]:
        """The optimiser's step on this stage's cost (jit it)."""
        return self.optimizer.step(key, state, self.cost_fn, hyper)


def _stage(name: str, task: Task, config: ExperimentConfig) -> _Stage:
    section = getattr(config, config_section(name))
    optimizer = make_optimizer(name, section, task.dim, task.dtype)
    own = section.steps if name == "gradient" else section.max_rounds
    truncate = config.gradient.truncate_steps

    def vector_cost(x: jax.Array) -> jax.Array:  # differentiable; truncated BPTT where asked for
        # Task.cost(x) is the protocol; only a task with truncated back-propagation (the legacy
        # loop) takes truncate_every, and only gradient.truncate_steps > 0 passes it
        return task.cost(x, truncate_every=truncate) if truncate else task.cost(x)

    cost_fn = task.population_cost if optimizer.batched else vector_cost
    return _Stage(optimizer, cost_fn, config.experiment.max_rounds or own)


def _stages(task: Task, config: ExperimentConfig) -> list[_Stage]:
    """The stages of ``optimizer.name`` (``memetic+gradient``: two), in order."""
    return [_stage(name, task, config) for name in stage_names(config.optimizer.name)]


def _root_keys(config: ExperimentConfig) -> tuple[jax.Array, jax.Array]:
    """``(key of the first stage's start, the run's driver key)`` from ``experiment.seed``."""
    key_start, key_run = jax.random.split(jax.random.key(config.experiment.seed))
    return key_start, key_run


def _start_state(optimizer: Optimizer, task: Task, config: ExperimentConfig, key: jax.Array):
    """The first stage's state, started as ``task.init`` says: ``random`` (a population optimiser's
    every particle uniform in [init_low, init_high]; for one without a population, one uniform
    draw, as ``random_start``), ``network`` (the design's vector), ``params`` (a saved vector)."""
    key_init, key_state = jax.random.split(key)
    t = config.task
    dtype, hyper = task.dtype, optimizer.default_hyper
    if t.init == "random" and optimizer.init_population is not None:
        shape = (optimizer.pop_size, task.dim)
        population = jax.random.uniform(key_init, shape, dtype, t.init_low, t.init_high)
        return optimizer.init_population(key_state, population, hyper)
    if t.init in ("random", "random_start"):
        start = jax.random.uniform(key_init, (task.dim,), dtype, t.init_low, t.init_high)
    elif t.init == "params":
        full = load_params_vector(t.init_params)
        source = f"task.init_params {t.init_params}"
        start = jnp.asarray(checked_stage_vector(task, full, source), dtype)
    else:
        start = task.initial_vector()
    return optimizer.init(key_state, start, hyper)


def _initial_state(task: Task, config: ExperimentConfig):
    """The memetic search's first state for ``config`` (what a memetic run starts from)."""
    optimizer = make_optimizer("memetic", config.memetic, task.dim, task.dtype)
    return _start_state(optimizer, task, config, _root_keys(config)[0])


def _sharded_memetic_step(stage: _Stage, state, key, config: ExperimentConfig):
    """``(state, step_fn)`` of a memetic stage on ``experiment.devices`` devices: see
    :func:`compile_memetic_round`."""
    hyper = stage.optimizer.default_hyper
    try:
        mesh = population_mesh(config.experiment.devices)
    except ValueError as exc:  # more devices asked for than there are
        raise ConfigError(f"'experiment.devices' is {config.experiment.devices}: {exc}") from None
    state = shard_state(state, mesh)
    if mesh.devices.flat[0].platform == "cpu" and jax.process_count() == 1:
        split = SplitRound(stage.cost_fn, config.memetic.structure(), mesh)
        return state, split.compile(key, state, hyper)
    shardings = memetic_shardings(mesh)
    whole = jax.sharding.NamedSharding(mesh, jax.sharding.PartitionSpec())
    step = jax.jit(
        stage.step, in_shardings=(whole, shardings, whole), out_shardings=(shardings, whole)
    )
    key, hyper = replicate((key, hyper), mesh)
    compiled = step.lower(key, state, hyper).compile()

    def step_fn(key, state, hyper):
        key, hyper = replicate((key, hyper), mesh)
        return compiled(key, state, hyper)

    return state, step_fn


def _split_ask_tell_step(stage: _Stage, state, key, config: ExperimentConfig):
    """``(state, step_fn)`` of an ask / tell stage (evosax) whose population is evaluated over
    ``experiment.devices`` devices of this process (:class:`~wormjax.optim.sharding.SplitStep`)."""
    if jax.process_count() > 1:
        raise ConfigError(
            f"'experiment.devices' is {config.experiment.devices}: an {stage.optimizer.name} "
            "stage splits its population over one process's devices only (not across hosts)"
        )
    try:
        mesh = population_mesh(config.experiment.devices)
        split = SplitStep(stage.optimizer, stage.cost_fn, mesh)
    except ValueError as exc:  # more devices than there are, or a population that won't split
        raise ConfigError(f"'experiment.devices' is {config.experiment.devices}: {exc}") from None
    state = jax.device_put(state, mesh.devices.flat[0])
    return state, split.compile(key, state, stage.optimizer.default_hyper)


def _compile_step(stage: _Stage, state, key, config: ExperimentConfig):
    """``(state, step_fn)``: ``state`` placed for the stage and its step compiled once,
    ``step_fn(key, state, hyper) -> (state, metrics)`` (``hyper`` a traced argument of the
    structure of the optimiser's ``default_hyper``: no recompile between steps). With
    ``experiment.devices`` other than 1 a memetic round is split over the devices, and so is an
    ask / tell optimiser's evaluation; a gradient stage runs on one device."""
    if config.experiment.devices != 1:
        if stage.optimizer.name == "memetic":
            return _sharded_memetic_step(stage, state, key, config)
        if stage.optimizer.ask is not None:
            return _split_ask_tell_step(stage, state, key, config)
    return state, jax.jit(stage.step).lower(key, state, stage.optimizer.default_hyper).compile()


def compile_memetic_round(task, state, config: ExperimentConfig):
    """``(state, round_fn)``: the memetic state placed on ``experiment.devices`` devices (split
    along the particles, :mod:`wormjax.optim.sharding`; as it is for one device) and one memetic
    round of ``task`` compiled for it (``round_fn(state) -> state``, drawn from ``state.key`` as
    :func:`wormjax.optim.memetic.run_round` is).

    On several devices of a CPU in one process the round is a
    :class:`~wormjax.optim.sharding.SplitRound` (no collective: XLA's in-process CPU collectives
    can stall); on GPUs, or across hosts, XLA partitions the jitted round itself. Both give the
    one-device result."""
    stage = _stage("memetic", task, config)
    state, step_fn = _compile_step(stage, state, state.key, config)
    hyper = stage.optimizer.default_hyper
    return state, lambda s: step_fn(s.key, s, hyper)[0]


def _host(tree) -> dict[str, Any]:
    """A dict of scalar arrays as Python numbers on this process (NaN: ``None``)."""
    out = {}
    for name, value in tree.items():
        v = host_value(value).item()
        out[name] = None if isinstance(v, float) and math.isnan(v) else v
    return out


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


class _Clock:
    """Search time in seconds: what the checkpoint recorded, plus the time running since
    :meth:`start` (compiles excluded)."""

    def __init__(self, before: float) -> None:
        self._before, self._since = before, None

    def start(self) -> None:
        self._since = time.perf_counter()

    def pause(self) -> None:
        self._before, self._since = self(), None

    def __call__(self) -> float:
        running = 0.0 if self._since is None else time.perf_counter() - self._since
        return self._before + running


@dataclass
class _Run:
    """What a run's stages share: its config, stages, files, clock and compile time."""

    config: ExperimentConfig
    stages: list[_Stage]
    metrics: _Metrics
    ckpt: Checkpoints
    clock: _Clock
    run_dir: Path
    stop: Interrupt | None = None
    compile_s: float = 0.0
    task: Task | None = None

    @property
    def target(self) -> float:
        e = self.config.experiment
        return e.target_cost if e.target_cost >= 0 else -math.inf

    @property
    def deadline(self) -> float:
        e = self.config.experiment
        return e.max_seconds if e.max_seconds > 0 else math.inf

    def over(self, best_cost: float) -> bool:
        """Whether the whole run stops: the target reached or the time up."""
        return best_cost <= self.target or self.clock() >= self.deadline

    def save(self, stage: int, states: list, key: jax.Array) -> int:
        """A checkpoint numbered by the steps of every stage so far; returns that number."""
        steps = sum(
            int(host_value(s.optimizer.counts(state)["steps"]))
            for s, state in zip(self.stages, states)
        )
        self.ckpt.save(steps, _checkpoint_tree(stage, states, key, self.clock()))
        return steps

    def interrupted(self, steps: int, states: list | None = None) -> RunInterrupted | None:
        """The exception to raise if a stop was asked for (the checkpoint ``steps`` written); with
        ``states``, the best vector so far is written as ``best.npy`` too (nothing found is lost
        to a stop; the resumed run's end overwrites it)."""
        if not self.stop:
            return None
        if states is not None and self.task is not None and is_writer():
            found = [(st, s) for st, s in zip(self.stages, states) if s is not None]
            cost, best = _best([st for st, _ in found], [s for _, s in found])
            if math.isfinite(cost):
                np.save(self.run_dir / "best.npy", np.asarray(self.task.full_vector(best)))
        return RunInterrupted(self.stop.signum, self.run_dir, steps)


def _finished(tree: Any, stop: Interrupt | None) -> bool:
    """Wait for the arrays of ``tree`` (a step dispatched asynchronously); False, within 0.05 s,
    if a stop is asked for before they are ready (the step is abandoned). A helper thread does
    the blocking wait, so that this thread's signal handler runs and no step waits longer than
    it takes."""
    if stop is None:
        return True
    leaves = [x for x in jax.tree_util.tree_leaves(tree) if isinstance(x, jax.Array)]
    if all(x.is_ready() for x in leaves):
        return True
    ready = threading.Event()

    def wait() -> None:
        try:
            jax.block_until_ready(leaves)
        finally:  # an error in the step is raised where its values are read
            ready.set()

    threading.Thread(target=wait, daemon=True).start()
    while not ready.wait(0.05):
        if stop:
            return False
    return True


def _checkpoint_tree(stage: int, states: list, key: jax.Array, elapsed: float) -> dict[str, Any]:
    """What a checkpoint holds: the running stage, every stage's state (those not begun: their
    placeholders), the driver key and the search time so far."""
    return {
        "stage": jnp.int32(stage),
        "states": list(states),
        "key": key,
        "elapsed_s": jnp.float64(elapsed) if jax.config.jax_enable_x64 else jnp.float32(elapsed),
    }


def _progress(total: int, enabled: bool, desc: str, unit: str):
    if not enabled or not is_writer():
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, dynamic_ncols=True)


def _run_stage(run: _Run, k: int, states: list, key: jax.Array):
    """Stage ``k`` from ``states[k]`` until it stops: ``(its state, the driver key)``."""
    stage = run.stages[k]
    optimizer, hyper = stage.optimizer, stage.optimizer.default_hyper
    state = states[k]
    counts = _host(optimizer.counts(state))

    def stopped(counts: dict[str, Any], state) -> bool:
        best_cost = float(host_value(optimizer.best(state)[1]))
        return counts["steps"] >= stage.budget or counts["done"] or run.over(best_cost)

    if stopped(counts, state):
        return state, key
    if run.stop:  # asked before this stage began: its predecessor's end is saved
        raise run.interrupted(run.save(k, states, key))
    t0 = time.perf_counter()
    with run.stop.at_once() if run.stop is not None else contextlib.nullcontext():
        state, step_fn = _compile_step(stage, state, key, run.config)
    run.compile_s += time.perf_counter() - t0
    bar = _progress(stage.budget, run.config.output.progress, optimizer.name, optimizer.unit)
    if bar is not None:
        bar.update(counts["steps"])
    run.clock.start()
    while not stopped(counts, state) and not run.stop:
        key_next, key_step = jax.random.split(key)
        t_step = time.perf_counter()
        evaluations = counts.get("evaluations", 0)
        state_next, metrics = step_fn(key_step, state, hyper)
        if not _finished(metrics, run.stop):
            break  # abandoned: the checkpoint holds the state and key before it
        state, key = state_next, key_next
        row = {"phase": optimizer.name, "stage": k, **_host(metrics)}
        counts = _host(optimizer.counts(state))
        dt = time.perf_counter() - t_step
        if "evaluations" in counts:
            row["evals_per_s"] = (counts["evaluations"] - evaluations) / dt
        row["elapsed_s"] = run.clock()
        run.metrics.write(row)
        if bar is not None:
            bar.update(1)
            rate = {"evals_s": f"{row['evals_per_s']:.0f}"} if "evals_per_s" in row else {}
            bar.set_postfix(best=f"{row['best_cost']:.4g}", **rate)
        if counts["steps"] % run.config.checkpoint.every_rounds == 0:
            run.save(k, [*states[:k], state, *states[k + 1 :]], key)
    run.clock.pause()
    if bar is not None:
        bar.close()
    states = [*states[:k], state, *states[k + 1 :]]
    steps = run.save(k, states, key)
    if run.stop:
        raise run.interrupted(steps, states[: k + 1])
    return state, key


def _best(stages: list[_Stage], states: list) -> tuple[float, np.ndarray]:
    """``(cost, vector)`` of the best vector the stages found (the first of equals)."""
    found = []
    for stage, state in zip(stages, states):
        x, cost = stage.optimizer.best(state)
        found.append((float(host_value(cost)), host_value(x)))
    return min(found, key=lambda c: c[0])


def _search(run: _Run, stage: int, states: list, key: jax.Array) -> tuple[int, list]:
    """Run the stages from ``stage`` on; ``(the last stage begun, every stage's state)``. Each
    stage after the first starts from the best vector of those before it, unless the run is over
    or no evaluation so far had a finite cost (every rollout diverged: no result to start from)."""
    states = list(states)
    for k in range(stage, len(run.stages)):
        if k > stage:
            cost, x = _best(run.stages[:k], states)
            if run.over(cost) or not math.isfinite(cost):
                return k - 1, states
            optimizer = run.stages[k].optimizer
            key, key_init = jax.random.split(key)
            states[k] = optimizer.init(key_init, jnp.asarray(x), optimizer.default_hyper)
        states[k], key = _run_stage(run, k, states, key)
    return len(run.stages) - 1, states


def _cut_rows(path: Path, rows: int) -> None:
    """Keep the first ``rows`` complete lines of ``path`` (a resumed run's ``metrics.jsonl``: what
    was written after its checkpoint is run again)."""
    if not is_writer() or not path.exists():
        return
    with open(path, "rb") as f:
        lines = f.read().split(b"\n")
    kept = [line + b"\n" for line in lines[:-1]][:rows]  # the last piece: after the last newline
    with open(path, "wb") as f:
        f.write(b"".join(kept))


def run_experiment(
    config: ExperimentConfig,
    run_dir: Path,
    resume: bool = False,
    started: float | None = None,
    stop: Interrupt | None = None,
) -> RunResult:
    """Run (or, with ``resume``, continue) the experiment of ``config`` in ``run_dir``.

    Args:
        config: The resolved config.
        run_dir: The run folder (:func:`make_run_dir`).
        resume: Continue from the newest complete checkpoint (none yet: from the start), with
            ``metrics.jsonl`` cut back to it.
        started: ``time.perf_counter()`` when the command started (for ``to_best_bnn_s``).
        stop: From :func:`graceful_interrupts`: stop, checkpointed, when a signal asks for it.

    Raises:
        RunInterrupted: ``stop`` was asked for; the checkpoint and metrics are written.
    """
    started = time.perf_counter() if started is None else started
    if stop is not None and jax.process_count() > 1:
        stop.release()  # every process would have to agree on where to stop
        stop = None
    spec = registry.get(config.task.kind)
    if spec.run is not None:  # a task that trains something other than one vector
        summary = spec.run(config, run_dir, resume)
        return RunResult(run_dir, summary.get("best_cost"), None, summary, spec.name)
    task = placed_rollout(build_task(config), config)
    record_environment(
        run_dir,
        rollout=getattr(task, "rollout", "xla"),
        rollout_reason=getattr(task, "rollout_reason", "the task's own (XLA)"),
    )
    stages = _stages(task, config)
    key_start, key = _root_keys(config)
    first = _start_state(stages[0].optimizer, task, config, key_start)
    x, key_unused = task.initial_vector(), jax.random.key(0)  # placeholders' values are unused
    states = [first] + [
        s.optimizer.init(key_unused, x, s.optimizer.default_hyper) for s in stages[1:]
    ]
    ckpt = Checkpoints(run_dir / "checkpoints", keep=config.checkpoint.keep)
    stage, elapsed = 0, 0.0
    fresh = jax.process_count() == 1 and ckpt.latest_step() is None
    if resume and fresh:  # stopped before its first checkpoint: from the start
        _cut_rows(run_dir / "metrics.jsonl", 0)
    elif resume:
        step, tree = ckpt.restore_with_step(_checkpoint_tree(0, states, key, 0.0))
        stage, states, key = int(tree["stage"]), tree["states"], tree["key"]
        elapsed = float(tree["elapsed_s"])
        if step is not None:
            _cut_rows(run_dir / "metrics.jsonl", step)
    metrics = _Metrics(run_dir / "metrics.jsonl")
    run = _Run(config, stages, metrics, ckpt, _Clock(elapsed), run_dir, stop, task=task)
    try:
        last, states = _search(run, stage, states, key)
    finally:
        run.metrics.close()
        ckpt.close()
    times = {"compile_s": run.compile_s, "search_s": run.clock()}
    best_cost, best = _best(stages[: last + 1], states)
    counts = [_host(s.optimizer.counts(state)) for s, state in zip(stages, states)]
    totals = {name: sum(c.get(name, 0) for c in counts) for name in SUMMARY_COUNTS}
    summary = _write_outputs(task, config, run_dir, best, best_cost, totals, times, started)
    return RunResult(
        run_dir, best_cost, np.asarray(task.full_vector(best)), summary, config.task.kind
    )


def _write_outputs(task, config, run_dir, best, best_cost, totals, times, started):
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
        "best_cost": best_cost if math.isfinite(best_cost) else None,  # JSON has no inf
        "optimizer": config.optimizer.name,
        **totals,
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


def resume_experiment(
    run_dir: str | Path, stop: Interrupt | None = None, devices: int | None = None
) -> RunResult:
    """Continue the run in ``run_dir`` from its latest checkpoint, with its saved config
    (``stop`` as in :func:`run_experiment`), over ``devices`` devices if given
    (:func:`~wormjax.experiments.run_dir.resume_on_devices`)."""
    run_dir = Path(run_dir)
    config = load_config(run_dir / "config.toml")
    if devices is not None:
        config = resume_on_devices(run_dir, config, devices)
    return run_experiment(config, run_dir, resume=True, stop=stop)
