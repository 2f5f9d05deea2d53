"""``wormjax run``, ``wormjax evaluate`` and ``wormjax render``: train a TOML experiment, and try a
trained controller on scenes."""

from __future__ import annotations

import argparse
import dataclasses

from wormjax.cli._common import MAX_STEPS, _CliError, _int_arg, _seed_arg

__all__ = ["add_parser"]


def _run_configs(args: argparse.Namespace) -> list:
    """The configs ``args`` will run (every stage of a schedule; none where there is nothing to
    read yet: the run itself reports what is missing)."""
    from pathlib import Path

    from wormjax.experiments.config import load_config
    from wormjax.experiments.schedule import has_schedule, saved_schedule, stage_configs

    if args.resume:
        run = Path(args.resume)
        if (run / "schedule.toml").is_file():
            return [c for _, c in stage_configs(*saved_schedule(run))]
        return [load_config(run / "config.toml")] if (run / "config.toml").is_file() else []
    if not args.config:
        return []
    if has_schedule(args.config):
        return [c for _, c in stage_configs(args.config, args.set)]
    return [load_config(args.config, args.set)]


def _request_host_devices(args: argparse.Namespace) -> None:
    """``experiment.devices`` = N > 1 on a CPU needs N host devices, which XLA makes only when JAX
    starts: ask for them (:func:`wormjax.optim.sharding.one_cpu_device_per_core`) before anything
    runs, for the largest N of the run's configs (every stage of a schedule), or for ``--devices``
    of a resumed run. Other devices (GPUs) are unaffected."""
    if args.resume and args.devices is not None:
        from pathlib import Path

        from wormjax.experiments.config import load_config
        from wormjax.experiments.run_dir import on_devices

        config = Path(args.resume) / "config.toml"
        if config.is_file():  # a bad count is named before XLA is asked for host devices
            on_devices(
                load_config(config), args.devices, f"{config} resumed with --devices {args.devices}"
            )
        devices = args.devices
    else:
        devices = max((c.experiment.devices for c in _run_configs(args)), default=1)
    if devices > 1:
        from wormjax.optim.sharding import one_cpu_device_per_core

        one_cpu_device_per_core(devices)


def _cmd_run(args: argparse.Namespace) -> int | None:
    """``wormjax run``: SIGINT / SIGTERM stop it checkpointed (status 130 / 143, one line on how
    to resume); a start that fails before any round removes the folder it made."""
    import time

    from wormjax.experiments.config import ConfigError
    from wormjax.experiments.runner import RunInterrupted, graceful_interrupts

    started = time.perf_counter()
    made: list = []  # (folder, whether it existed) once this command has written a new run there
    try:
        with graceful_interrupts() as stop:
            result = _start_run(args, started, stop, made)
    except RunInterrupted as exc:
        import sys

        folder = args.resume or (made[0][0] if made else exc.run_dir)
        print(
            f"wormjax: {exc}; resume with: wormjax run --resume {folder}",
            file=sys.stderr,
        )
        return 128 + exc.signum
    except BaseException as exc:
        if made and not isinstance(exc, KeyboardInterrupt):
            from wormjax.experiments.runner import remove_unstarted_run

            remove_unstarted_run(made[0][0], created=not made[0][1])
        if isinstance(exc, ConfigError | FileExistsError | FileNotFoundError):
            raise _CliError(str(exc)) from None
        raise
    return _report_run(result)


def _start_run(args: argparse.Namespace, started: float, stop, made: list):
    """The run ``args`` ask for, new or resumed; ``made`` gets ``(folder, existed)`` once a new
    run's files are written there."""
    from pathlib import Path

    from wormjax.experiments.config import load_config
    from wormjax.experiments.schedule import has_schedule, run_schedule

    _request_host_devices(args)
    if args.resume:
        from wormjax.experiments.runner import resume_experiment

        if args.config or args.set:
            raise _CliError(
                "--resume RUN_DIR takes the run's own config.toml; give no CONFIG or --set"
                " (--devices N changes the device count)"
            )
        if (Path(args.resume) / "schedule.toml").is_file():
            if args.devices is not None:
                raise _CliError(
                    f"--devices: {args.resume} is a schedule; each stage keeps its own devices"
                )
            return run_schedule(
                None,
                args.resume,
                resume=True,
                until=args.until,
                progress_fn=_print_stage,
                stop=stop,
            )[-1]
        return resume_experiment(args.resume, stop=stop, devices=args.devices)
    if args.devices is not None:
        raise _CliError("--devices goes with --resume; a new run sets experiment.devices (--set)")
    if not args.config:
        raise _CliError("give an experiment CONFIG.toml (or --resume RUN_DIR)")
    from wormjax.experiments.runner import default_run_dir, make_run_dir, run_experiment

    if has_schedule(args.config):
        from wormjax.experiments.schedule import stage_configs

        out = Path(args.out or default_run_dir(stage_configs(args.config, args.set)[0][1]))
        existed = out.exists()
        if not (out / "schedule.toml").exists():
            made.append((out, existed))
        print(f"run folder: {out}")
        return run_schedule(
            args.config, out, args.set, until=args.until, progress_fn=_print_stage, stop=stop
        )[-1]
    if args.until:
        raise _CliError(f"--until: {args.config} has no [[schedule]] stages")
    config = load_config(args.config, args.set)
    out = Path(args.out) if args.out else default_run_dir(config)
    existed = out.exists()
    run_dir = make_run_dir(config, out)
    made.append((run_dir, existed))
    print(f"run folder: {run_dir}")
    return run_experiment(config, run_dir, started=started, stop=stop)


def _report_run(result) -> None:
    """What ``wormjax run`` prints at the end; a search that found no finite cost is an error."""
    import math

    s = result.summary
    from wormjax import registry

    spec = registry.get(result.kind)
    if result.best_vector is not None and not math.isfinite(result.best_cost):
        from wormjax.experiments.config import load_run_config

        task = load_run_config(result.run_dir).task
        network = getattr(task, "network", "") or task.kind
        raise _CliError(
            f"{result.run_dir}: the search found no finite cost in {s['rounds']} round(s) and "
            f"{s['gradient_steps']} gradient step(s): every rollout of {network} diverged; "
            "check the network's constants and the bounds of the weights"
        )
    if result.best_vector is None:  # a task with its own run (the RNN baselines)
        for line in spec.report(s) if spec.report else []:
            print(line)
        print(f"wrote {result.run_dir} ({s['total_s']:.0f} s)")
        return
    print(
        f"best cost {result.best_cost:.6g} after {s['rounds']} rounds, {s['evaluations']} "
        f"evaluations, {s['gradient_steps']} gradient steps; compile {s['compile_s']:.2f} s, "
        f"search {s['search_s']:.2f} s, to best.bnn {s['to_best_bnn_s']:.2f} s"
    )
    import jax

    if jax.process_count() > 1 and jax.process_index() != 0:
        print(f"process {jax.process_index()} of {jax.process_count()}: process 0 wrote the run")
        return
    print(f"wrote {result.run_dir}")


def _task_and_vector(config_path, params):
    """``(config, task, vector)``: the task of a config (a schedule: its last stage) that
    ``evaluate`` / ``render`` can try on scenes, built on the trained vector in ``params`` (a
    ``.npy`` or a folder with ``best.npy``: ``task.init = "params"``), and that vector's entries
    of the task's stage."""
    from wormjax import registry
    from wormjax.experiments.config import ConfigError, load_config
    from wormjax.experiments.runner import build_task, checked_stage_vector
    from wormjax.experiments.schedule import has_schedule, stage_configs
    from wormjax.tasks.base import Evaluates, load_params_vector

    try:
        if has_schedule(config_path):  # a schedule: its last stage trains the whole controller
            config = stage_configs(config_path)[-1][1]
        else:
            config = load_config(config_path)
        # a stage whose vectors another task tries on scenes (the arm's calibration)
        evaluated = getattr(config.task, "evaluated_task", None)
        if evaluated is not None:
            config = dataclasses.replace(config, task=evaluated())
        spec = registry.get(config.task.kind)
        if not spec.evaluates:
            able = [name for name, s in registry.TASKS.items() if s.evaluates]
            raise _CliError(
                f"{config_path}: task.kind {spec.name!r} has no scenes to evaluate; "
                f"tasks that do: {', '.join(able)}"
            )
        try:
            full = load_params_vector(params)
        except ValueError as exc:  # an unreadable file, named
            raise _CliError(str(exc)) from None
        _check_finite_vector(full, params)
        # the task built on the trained vector itself: a stage that trains only part of it (the
        # arm's last stage, its weights) keeps the rest from there, not from the design
        config = dataclasses.replace(
            config, task=dataclasses.replace(config.task, init="params", init_params=str(params))
        )
        task = build_task(config)
        if not isinstance(task, Evaluates):  # pragma: no cover - a spec that says it evaluates
            raise _CliError(f"{config_path}: task {spec.name!r} does not implement evaluate")
        return config, task, checked_stage_vector(task, full, params)
    except (ConfigError, FileNotFoundError) as exc:
        raise _CliError(str(exc)) from None


def _check_finite_vector(full, source) -> None:
    """A trained vector read from ``source`` whose every entry is a finite float32."""
    import numpy as np

    from wormjax.io.errors import float32_problem

    values = np.asarray(full, dtype=np.float64).ravel()
    for i, v in enumerate(values):
        problem = float32_problem(float(v))
        if problem:
            raise _CliError(f"{source}: parameter {i} of {values.size} ({float(v)!r}) {problem}")


def _check_finite_result(result: dict, what: str) -> None:
    """Every float of an evaluation's ``result`` (nested lists and dicts too) finite: else an
    error naming ``what`` and the key (a rollout that overflowed, never a NaN in the JSON)."""
    import math

    import numpy as np

    def walk(value, key: str) -> None:
        if isinstance(value, float | np.floating) and not math.isfinite(float(value)):
            raise _CliError(f"{what}: {key} is {value} (not finite): the rollouts diverged")
        if isinstance(value, dict):
            for k, v in value.items():
                walk(v, f"{key}.{k}" if key else str(k))
        elif isinstance(value, (list, tuple)):
            for i, v in enumerate(value):
                walk(v, f"{key}[{i}]")

    walk(result, "")


def _eval_options(args: argparse.Namespace):
    from wormjax.tasks.base import EvalOptions

    return EvalOptions(
        scene=getattr(args, "scene", None),
        simulator=args.simulator,
        every=getattr(args, "every", 10),
        per_scene=getattr(args, "per_scene", None),
    )


def _cmd_evaluate(args: argparse.Namespace) -> None:
    import json
    from pathlib import Path

    config, task, x = _task_and_vector(args.config, args.params)
    per_scene = Path(args.per_scene) if args.per_scene else None
    before = per_scene.stat().st_mtime_ns if per_scene and per_scene.exists() else None
    try:
        result = task.evaluate(x, args.scenes, args.seed, _eval_options(args))
    except ValueError as exc:
        raise _CliError(str(exc)) from None
    if per_scene and (not per_scene.exists() or per_scene.stat().st_mtime_ns == before):
        raise _CliError(f"--per-scene: task {config.task.kind!r} writes no per-scene figures")
    _check_finite_result(result, f"{args.params}: evaluating it on {config.task.kind}")
    if not args.json:
        for k, v in result.items():
            print(f"{k}: {v}")
    print(json.dumps(result, separators=(",", ":")))
    if args.record:
        _record_evaluation(args, result)


def _record_evaluation(args: argparse.Namespace, result: dict) -> None:
    """``--record FILE``: append the result with what reruns it (the command, the vector, the
    seed, device, versions, commit; :mod:`wormjax.io.provenance`) as one JSON line."""
    import shlex

    from wormjax.io.provenance import append_record, provenance

    command = shlex.join(["wormjax", *args.argv])
    record = {
        "benchmark": "wormjax_evaluate",
        "config": str(args.config),
        "params": str(args.params),
        **result,
        **({"label": args.label} if args.label else {}),
        **provenance(
            ("wormjax", "jax", "jaxlib", "numpy", "mujoco", "mujoco-mjx"), command=command
        ),
    }
    try:
        append_record(args.record, record)
    except OSError as exc:
        raise _CliError(f"--record {args.record}: {exc}") from None


def _cmd_render(args: argparse.Namespace) -> None:
    from pathlib import Path

    run_dir = Path(args.run_dir)
    if not (run_dir / "config.toml").is_file():
        raise _CliError(f"{run_dir} holds no run (no config.toml)")
    _, task, x = _task_and_vector(run_dir / "config.toml", run_dir)
    try:
        outs = task.render(x, args.seed, run_dir, _eval_options(args))
    except ValueError as exc:
        raise _CliError(str(exc)) from None
    for o in outs:
        print(f"wrote {o}")


_SIMULATOR_HELP = (
    "the task's simulator (default mjx; parking, cartpole: mjx or mujoco; arm: mjx, mujoco or "
    "surrogate)"
)
_SCENE_HELP = (
    "the task's kind of scene (default the first; parking: parking or avoidance; arm: "
    "pick_and_place, the config's or run's workspace, or workspace_10cm / 20cm / 30cm)"
)


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``run``, ``evaluate`` and ``render`` with the top-level ``subparsers``.

    Args:
        subparsers: The ``COMMAND`` sub-parsers of the ``wormjax`` parser.
    """
    p = subparsers.add_parser("run", help="run a TOML experiment (train a circuit)")
    p.add_argument("config", nargs="?", metavar="CONFIG.toml")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override a config value (repeatable)",
    )
    p.add_argument("--out", help="run folder (default: runs_dir/<name>-s<seed>-<time>)")
    p.add_argument("--resume", metavar="RUN_DIR", help="continue a run from its latest checkpoint")
    p.add_argument("--until", metavar="STAGE", help="a schedule: stop after the stage of this name")
    p.add_argument(
        "--devices",
        type=_int_arg(0, 4096),
        metavar="N",
        help="with --resume: go on over N devices of this process (0: all local ones), whatever "
        "the run was written on",
    )
    p.set_defaults(run=_cmd_run)

    p = subparsers.add_parser(
        "evaluate", help="success figures of a trained MJX parking or arm controller"
    )
    p.add_argument("config", metavar="CONFIG.toml")
    p.add_argument(
        "--params", required=True, help="a run / results folder with best.npy, or a .npy"
    )
    p.add_argument("--scenes", type=_int_arg(1, 100_000), default=100)
    p.add_argument("--seed", type=_seed_arg, default=0, help="seed the scenes are drawn from")
    p.add_argument("--scene", help=_SCENE_HELP)
    p.add_argument(
        "--simulator",
        help=_SIMULATOR_HELP,
    )
    p.add_argument(
        "--per-scene", metavar="FILE", help="write one JSON line a scene (tasks that have scenes)"
    )
    p.add_argument("--json", action="store_true", help="print only the JSON line")
    p.add_argument(
        "--record",
        metavar="FILE",
        help="append the JSON line, with the command, device, versions and commit, to FILE "
        "(e.g. experiments/results/<task>/results.jsonl)",
    )
    p.add_argument("--label", help="a note stored in the --record line (e.g. which vector)")
    p.set_defaults(run=_cmd_evaluate)

    p = subparsers.add_parser(
        "render", help="GIF and figures of a run's best MJX parking or arm controller"
    )
    p.add_argument("run_dir", metavar="RUN_DIR")
    p.add_argument("--seed", type=_seed_arg, default=0, help="seed of the scene")
    p.add_argument(
        "--every", type=_int_arg(1, MAX_STEPS), default=10, help="ticks per animation frame"
    )
    p.add_argument("--scene", help=_SCENE_HELP)
    p.add_argument(
        "--simulator",
        help=_SIMULATOR_HELP,
    )
    p.set_defaults(run=_cmd_render)


def _print_stage(folder: str) -> None:
    print(f"stage {folder}", flush=True)
