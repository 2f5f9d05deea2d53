"""The ``wormjax`` command line: a thin shell over the library.

    wormjax bnn info FILE [--lenient]
    wormjax bnn simulate FILE --steps N --out CSV [--lenient] [--solver M] [--unfolds K]
    wormjax bnn park FILE --out CSV [--trace FILE] [--lenient]
    wormjax bnn convert IN OUT [--lenient]
    wormjax design build TASK.toml --out CIRCUIT.json [--plot FIG.png]
    wormjax plot circuit FILE --out FIG.png|svg [--park] [--lenient] [--no-labels]
    wormjax plot traces FILE --out FIG.png [--steps N] [--park] [--lenient]
    wormjax analyze operators [--out FIG.png] [--json] [--seed S] [--steps N] [--trials K]
    wormjax analyze bifurcation [--out FIG.png] [--json] [--weights W ...]
    wormjax analyze pathways FILE [--park] [--lateral] [--lenient]
    wormjax run CONFIG.toml [--set section.key=value ...] [--out RUN_DIR]
    wormjax run --resume RUN_DIR

FILE is a path (``.bnn``, ``.json``, or a task ``.toml`` built by the design rules) or the name of a
shipped network (``opt_1``, ``npark``, ...); ``--park`` labels a parking network's interface neurons
with the authors' park binding. Errors print one line on
stderr and exit with status 2.

The ``bnn simulate`` and ``bnn park`` commands reproduce the authors' float32 simulator. Their C++ is
compiled without fused multiply-add, so on x86-64 these commands tell XLA not to use FMA
(``--xla_cpu_max_isa=AVX``) unless ``XLA_FLAGS`` already sets ``xla_cpu_max_isa`` or ``--allow-fma``
is given; with FMA the results differ from the authors' by float32 rounding (see README).
"""

from __future__ import annotations

import argparse
import os
import platform
import signal
import sys
import warnings
from collections.abc import Sequence

__all__ = ["main", "AUTHORS_ARITHMETIC_XLA_FLAG"]

AUTHORS_ARITHMETIC_XLA_FLAG = "--xla_cpu_max_isa=AVX"
"""XLA flag that keeps the CPU backend from contracting a*b+c into FMA (the authors' arithmetic)."""


class _CliError(Exception):
    """An error reported as one line on stderr."""


def _use_authors_arithmetic() -> None:
    """Disable FMA contraction in XLA's CPU backend, before JAX is first used."""
    flags = os.environ.get("XLA_FLAGS", "")
    if "xla_cpu_max_isa" in flags or platform.machine().lower() not in ("x86_64", "amd64"):
        return
    os.environ["XLA_FLAGS"] = (flags + " " + AUTHORS_ARITHMETIC_XLA_FLAG).strip()


def _load_network(spec: str, lenient: bool):
    from wormjax.data import AUTHORS_NETWORKS, resolve_network
    from wormjax.io import load_circuit

    path = resolve_network(spec)
    if not path.exists():
        raise _CliError(
            f"{spec}: no such file, and not a shipped network ({', '.join(AUTHORS_NETWORKS)})"
        )
    return load_circuit(path, lenient=lenient)


def _load(args: argparse.Namespace):
    return _load_network(args.file, args.lenient)


def _cmd_info(args: argparse.Namespace) -> None:
    from wormjax.circuit import Role, SynapseType, count_trainable, trainable_mask
    from wormjax.tasks.legacy_parking import park_binding_problems

    circuit = _load(args)
    print(f"network: {circuit.name or args.file}")
    print(f"neurons: {circuit.n_neurons}")
    for role in Role:
        idx = circuit.neurons_with_role(role)
        if idx:
            print(
                f"  {role.value:<9} {len(idx):>3}  {' '.join(circuit.neurons[i].name for i in idx)}"
            )
    print(f"synapses: {circuit.n_synapses}")
    for kind in SynapseType:
        print(f"  {kind.value:<13} {len(circuit.synapses_of_type(kind)):>3}")
    consts = [(i, n.clamp_mv) for i, n in enumerate(circuit.neurons) if n.role is Role.CONSTANT]
    print("constants: " + (", ".join(f"{i}={v:g} mV" for i, v in consts) if consts else "none"))
    cms = sorted({n.cm for n in circuit.neurons})
    print("capacitance: " + ", ".join(f"{c:g}" for c in cms))
    print(f"chemical sparsity: {circuit.sparsity():.3f} (1 - chemical synapses / neurons^2)")
    print(f"trainable parameters: {count_trainable(trainable_mask(circuit))} (synaptic weights)")
    problems = park_binding_problems(circuit)
    print("park binding: " + ("yes" if not problems else "no (" + "; ".join(problems) + ")"))


def _solver(args: argparse.Namespace):
    from wormjax.dynamics import Solver

    try:
        return Solver(method=args.solver, unfolds=args.unfolds)
    except ValueError as exc:
        raise _CliError(str(exc)) from None


def _cmd_simulate(args: argparse.Namespace) -> None:
    import numpy as np

    from wormjax.circuit import compile_circuit
    from wormjax.dynamics import reset_potentials, simulate
    from wormjax.io.tables import write_csv_table
    from wormjax.tasks.legacy_parking import DT_S

    if args.steps < 0:
        raise _CliError(f"--steps must be >= 0, got {args.steps}")
    circuit = _load(args)
    structure, params = compile_circuit(circuit)
    solver = _solver(args)
    v = simulate(
        structure,
        params,
        reset_potentials(structure, params),
        None,
        DT_S,
        solver,
        n_steps=args.steps,
    )
    v = np.asarray(v, np.float64)
    header = ["step"] + [f"v_{i}" for i in range(structure.n_neurons)]
    write_csv_table(args.out, header, np.column_stack([np.arange(v.shape[0]), v]))
    print(f"wrote {args.out}: {args.steps} steps of {structure.n_neurons} neurons")


def _cmd_park(args: argparse.Namespace) -> None:
    from wormjax.circuit import compile_circuit
    from wormjax.data import robot_trace_path
    from wormjax.io.tables import write_csv_table
    from wormjax.tasks.legacy_parking import (
        bind_park,
        park_rollout,
        park_schedule,
        park_table,
        read_trace,
    )

    circuit = _load(args)
    try:
        circuit = bind_park(circuit)
    except ValueError as exc:
        raise _CliError(str(exc)) from None
    trace = read_trace(args.trace or robot_trace_path())
    structure, params = compile_circuit(circuit)
    schedule = park_schedule(trace)
    cost, trajectory = park_rollout(structure, params, schedule, solver=_solver(args), record=True)
    header, rows = park_table(structure, params, trajectory)
    write_csv_table(args.out, header, rows)
    print(f"wrote {args.out}: {schedule.n_steps} steps, {trace.n_points} trace points")
    print(f"cost={float(cost):.9g}")


def _cmd_convert(args: argparse.Namespace) -> None:
    from wormjax.io import save_circuit

    circuit = _load_network(args.input, args.lenient)
    try:
        save_circuit(circuit, args.output)
    except ValueError as exc:
        raise _CliError(str(exc).replace("\n", " ")) from None
    print(f"wrote {args.output}")


def _load_any(spec: str, lenient: bool = False, park: bool = False):
    """A circuit from a network file, a shipped name, or a task description (.toml)."""
    if spec.lower().endswith(".toml"):
        from wormjax.design import TaskError, build_circuit, load_task

        try:
            circuit = build_circuit(load_task(spec))
        except TaskError as exc:
            raise _CliError(str(exc)) from None
    else:
        circuit = _load_network(spec, lenient)
    if park:
        from wormjax.tasks.legacy_parking import bind_park

        try:
            circuit = bind_park(circuit)
        except ValueError as exc:
            raise _CliError(str(exc)) from None
    return circuit


def _print_sparsity(circuit) -> None:
    from wormjax.circuit import count_trainable, trainable_mask
    from wormjax.design import design_sparsity

    sp = design_sparsity(circuit)
    print(
        f"{circuit.name}: {sp['neurons']} neurons, {sp['synapses']} synapses, "
        f"{count_trainable(trainable_mask(circuit))} trainable parameters"
    )
    print(
        f"sparsity: layered {sp['layered']:.3f}, all pairs {sp['all_pairs']:.3f} "
        f"({sp['definition']})"
    )


def _cmd_design_build(args: argparse.Namespace) -> None:
    from wormjax.io import save_circuit
    from wormjax.viz import draw_circuit

    circuit = _load_any(args.task)
    try:
        save_circuit(circuit, args.out)
    except ValueError as exc:
        raise _CliError(str(exc).replace("\n", " ")) from None
    _print_sparsity(circuit)
    print(f"wrote {args.out}")
    if args.plot:
        draw_circuit(circuit, args.plot)
        print(f"wrote {args.plot}")


def _cmd_plot_circuit(args: argparse.Namespace) -> None:
    from wormjax.viz import draw_circuit

    circuit = _load_any(args.file, args.lenient, args.park)
    _figure(lambda: draw_circuit(circuit, args.out, operator_labels=not args.no_labels))
    print(f"wrote {args.out}")


def _cmd_plot_traces(args: argparse.Namespace) -> None:
    import numpy as np

    from wormjax.circuit import compile_circuit
    from wormjax.dynamics import reset_potentials, simulate
    from wormjax.tasks.legacy_parking import DT_S
    from wormjax.viz import plot_traces

    circuit = _load_any(args.file, args.lenient, args.park)
    structure, params = compile_circuit(circuit)
    if args.park:
        from wormjax.data import robot_trace_path
        from wormjax.tasks.legacy_parking import park_rollout, park_schedule, read_trace

        schedule = park_schedule(read_trace(robot_trace_path()), n_steps=args.steps)
        cost, traj = park_rollout(structure, params, schedule, record=True)
        v0 = np.asarray(reset_potentials(structure, params))[None]
        v = np.concatenate([v0, np.asarray(traj["v"])])
        title = f"{circuit.name}: legacy parking closed loop (cost {float(cost):.4g})"
    else:
        if structure.n_inputs:
            raise _CliError(
                f"{args.file} has input neurons ({structure.n_inputs}); plot its closed loop "
                "with --park, or remove their roles"
            )
        v = np.asarray(
            simulate(
                structure,
                params,
                reset_potentials(structure, params),
                None,
                DT_S,
                n_steps=args.steps,
            )
        )
        title = f"{circuit.name}: open loop from reset"
    _figure(lambda: plot_traces(circuit, v, DT_S, args.out, title=title))
    print(f"wrote {args.out}")


def _figure(make) -> None:
    try:
        make()
    except ValueError as exc:
        raise _CliError(str(exc)) from None


def _cmd_analyze_operators(args: argparse.Namespace) -> None:
    import json

    import jax

    from wormjax.analysis.operators import analyze_operators
    from wormjax.viz import plot_operator_analysis

    results = analyze_operators(jax.random.key(args.seed), n_steps=args.steps, n_trials=args.trials)
    summary = {}
    for name, r in results.items():
        pos_lag, pos = r.peak(+1.0, (0.0, float(r.lags_s[-1])))
        neg_lag, neg = r.peak(-1.0, (float(r.lags_s[0]), 0.0))
        summary[name] = {
            "corr_at_0": r.at(0.0),
            "corr_at_1s": r.at(1.0),
            "max": pos,
            "max_lag_s": pos_lag,
            "min": neg,
            "min_lag_s": neg_lag,
        }
    if args.out:
        _figure(lambda: plot_operator_analysis(results, args.out))
    if args.json:
        print(
            json.dumps(
                {
                    "seed": args.seed,
                    "steps": args.steps,
                    "trials": args.trials,
                    "operators": summary,
                }
            )
        )
        return
    print(f"{'operator':<18} {'c(0)':>6} {'c(1 s)':>7} {'max (lag s)':>14} {'min (lag s)':>14}")
    for name, x in summary.items():
        print(
            f"{name:<18} {x['corr_at_0']:>6.2f} {x['corr_at_1s']:>7.2f} "
            f"{x['max']:>6.2f} ({x['max_lag_s']:+.2f}) {x['min']:>6.2f} ({x['min_lag_s']:+.2f})"
        )
    if args.out:
        print(f"wrote {args.out}")


def _cmd_analyze_bifurcation(args: argparse.Namespace) -> None:
    import json

    import numpy as np

    from wormjax.analysis.fixed_points import bifurcation_sweep
    from wormjax.viz import plot_bifurcation

    weights = np.asarray(args.weights if args.weights else np.linspace(0.25, 5.0, 20), float)
    if np.any(weights < 0):
        raise _CliError("--weights must be >= 0")
    sweep = bifurcation_sweep(weights)
    if args.out:
        _figure(lambda: plot_bifurcation(path=args.out))
    if args.json:
        print(json.dumps(sweep))
        return
    print(
        f"self-conservation bifurcation at w* = {sweep['bifurcation_weight']:.6g} "
        f"(V = {sweep['bifurcation_v_mV']:.3f} mV); above w = "
        f"{sweep['upper_bifurcation_weight']:.6g} only the active state is left"
    )
    for row in sweep["self_conservation"]:
        fps = ", ".join(
            f"{fp['v_mV']:.2f} mV {'stable' if fp['stable'] else 'unstable'}"
            for fp in row["fixed_points"]
        )
        print(f"  w = {row['weight']:<8.4g} {fps}")
    if args.out:
        print(f"wrote {args.out}")


def _cmd_analyze_pathways(args: argparse.Namespace) -> None:
    from wormjax.analysis.pathways import sensory_motor_pathways

    circuit = _load_any(args.file, args.lenient, args.park)
    try:
        paths = sensory_motor_pathways(circuit, lateral=args.lateral, max_length=args.max_length)
    except ValueError as exc:
        raise _CliError(str(exc)) from None
    for path in paths:
        print(path)
    print(f"{len(paths)} sensory -> motor pathway(s)")


def _request_host_devices(args: argparse.Namespace) -> None:
    """``experiment.devices`` = N > 1 on a CPU needs N host devices, which XLA makes only when JAX
    starts: ask for them (:func:`wormjax.optim.sharding.one_cpu_device_per_core`) before anything
    runs, for the largest N of the run's configs (every stage of a schedule). Other devices
    (GPUs) are unaffected."""
    from pathlib import Path

    from wormjax.experiments.config import load_config
    from wormjax.experiments.schedule import has_schedule, saved_schedule, stage_configs

    if args.resume:
        run = Path(args.resume)
        if (run / "schedule.toml").is_file():
            configs = [c for _, c in stage_configs(*saved_schedule(run))]
        elif (run / "config.toml").is_file():
            configs = [load_config(run / "config.toml")]
        else:
            return  # resuming reports what is missing
    elif not args.config:
        return
    elif has_schedule(args.config):
        configs = [c for _, c in stage_configs(args.config, args.set)]
    else:
        configs = [load_config(args.config, args.set)]
    devices = max(c.experiment.devices for c in configs)
    if devices > 1:
        from wormjax.optim.sharding import one_cpu_device_per_core

        one_cpu_device_per_core(devices)


def _cmd_run(args: argparse.Namespace) -> None:
    import time
    from pathlib import Path

    from wormjax.experiments.config import ConfigError, load_config

    started = time.perf_counter()
    try:
        from wormjax.experiments.schedule import has_schedule, run_schedule

        _request_host_devices(args)

        if args.resume:
            from wormjax.experiments.runner import resume_experiment

            if args.config or args.set:
                raise _CliError(
                    "--resume RUN_DIR takes the run's own config.toml; give no CONFIG or --set"
                )
            if (Path(args.resume) / "schedule.toml").is_file():
                result = run_schedule(None, args.resume, resume=True, until=args.until)[-1]
            else:
                result = resume_experiment(args.resume)
        else:
            if not args.config:
                raise _CliError("give an experiment CONFIG.toml (or --resume RUN_DIR)")
            from wormjax.experiments.runner import default_run_dir, make_run_dir, run_experiment

            if has_schedule(args.config):
                from wormjax.experiments.schedule import stage_configs

                out = args.out or default_run_dir(stage_configs(args.config, args.set)[0][1])
                print(f"run folder: {out}")
                result = run_schedule(args.config, out, args.set, until=args.until)[-1]
            else:
                if args.until:
                    raise _CliError(f"--until: {args.config} has no [[schedule]] stages")
                config = load_config(args.config, args.set)
                run_dir = make_run_dir(config, args.out)
                print(f"run folder: {run_dir}")
                result = run_experiment(config, run_dir, started=started)
    except ConfigError as exc:
        raise _CliError(str(exc)) from None
    except (FileExistsError, FileNotFoundError) as exc:
        raise _CliError(str(exc)) from None
    s = result.summary
    from wormjax import registry

    spec = registry.get(result.kind)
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
    """``(config, task, vector)``: the task of a config (a schedule: its last stage, which trains
    the whole controller) that ``evaluate`` / ``render`` can try on scenes, and the trained vector
    in ``params`` (a ``.npy`` or a folder with ``best.npy``)."""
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
        spec = registry.get(config.task.kind)
        if spec.build is None:
            raise _CliError(f"{config_path}: task {spec.name!r} trains no controller to evaluate")
        full = load_params_vector(params)
        task = build_task(config)
        if not isinstance(task, Evaluates):
            raise _CliError(f"{config_path}: task {spec.name!r} has no scenes to evaluate")
        return config, task, checked_stage_vector(task, full, params)
    except (ConfigError, FileNotFoundError) as exc:
        raise _CliError(str(exc)) from None


def _eval_options(args: argparse.Namespace):
    from wormjax.tasks.base import EvalOptions

    return EvalOptions(
        scene=getattr(args, "scene", None),
        simulator=args.simulator,
        every=getattr(args, "every", 10),
    )


def _cmd_evaluate(args: argparse.Namespace) -> None:
    import json

    if args.scenes < 1:
        raise _CliError(f"--scenes must be >= 1, got {args.scenes}")
    _, task, x = _task_and_vector(args.config, args.params)
    try:
        result = task.evaluate(x, args.scenes, args.seed, _eval_options(args))
    except ValueError as exc:
        raise _CliError(str(exc)) from None
    if not args.json:
        for k, v in result.items():
            print(f"{k}: {v}")
    print(json.dumps(result, separators=(",", ":")))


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


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="wormjax", description="Design, simulate and train worm-inspired LTC controllers."
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    bnn = commands.add_parser("bnn", help="inspect and run the authors' .bnn networks")
    sub = bnn.add_subparsers(dest="bnn_command", required=True, metavar="ACTION")

    def common(p: argparse.ArgumentParser, file_arg: bool = True) -> None:
        if file_arg:
            p.add_argument("file", metavar="FILE", help=".bnn/.json path or shipped network name")
        p.add_argument(
            "--lenient",
            action="store_true",
            help="skip bad lines with a warning, keep the first duplicate (authors' loader)",
        )

    def solver_args(p: argparse.ArgumentParser) -> None:
        p.add_argument(
            "--solver",
            default="semi_implicit",
            help="semi_implicit (authors', default), euler or rk4",
        )
        p.add_argument("--unfolds", type=int, default=1, help="solver sub-steps per 10 ms tick")
        p.add_argument(
            "--allow-fma",
            action="store_true",
            help="let XLA use fused multiply-add (faster, not the authors' rounding)",
        )

    p = sub.add_parser("info", help="neurons by role, synapses by type, trainable parameters")
    common(p)
    p.set_defaults(run=_cmd_info)
    p = sub.add_parser("simulate", help="open loop from reset; CSV step,v_0..v_{N-1}")
    common(p)
    p.add_argument("--steps", type=int, required=True, help="number of 10 ms steps")
    p.add_argument("--out", required=True, help="CSV file to write")
    solver_args(p)
    p.set_defaults(run=_cmd_simulate, authors_arithmetic=True)
    p = sub.add_parser("park", help="closed loop in the authors' kinematic rover; prints cost=")
    common(p)
    p.add_argument("--out", required=True, help="CSV file to write")
    p.add_argument("--trace", help="reference trajectory (default: the authors' robot_trace.dat)")
    solver_args(p)
    p.set_defaults(run=_cmd_park, authors_arithmetic=True)
    p = sub.add_parser("convert", help="convert between .bnn and the native .json format")
    p.add_argument("input", metavar="IN")
    p.add_argument("output", metavar="OUT")
    common(p, file_arg=False)
    p.set_defaults(run=_cmd_convert)

    design = commands.add_parser("design", help="build circuits from task descriptions")
    dsub = design.add_subparsers(dest="design_command", required=True, metavar="ACTION")
    p = dsub.add_parser("build", help="apply the five design rules to a task description (.toml)")
    p.add_argument("task", metavar="TASK.toml")
    p.add_argument("--out", required=True, help="circuit file to write (.json, or .bnn if it fits)")
    p.add_argument("--plot", help="also draw the circuit (.png or .svg)")
    p.set_defaults(run=_cmd_design_build)

    plot = commands.add_parser("plot", help="draw circuits and activity traces")
    psub = plot.add_subparsers(dest="plot_command", required=True, metavar="WHAT")
    p = psub.add_parser("circuit", help="layered drawing of a circuit")
    common(p)
    p.add_argument("--out", required=True, help="figure file (.png or .svg)")
    p.add_argument("--park", action="store_true", help="label the authors' park binding")
    p.add_argument("--no-labels", action="store_true", help="no design-operator labels")
    p.set_defaults(run=_cmd_plot_circuit)
    p = psub.add_parser("traces", help="neuron potentials grouped by role")
    common(p)
    p.add_argument("--out", required=True, help="figure file (.png or .svg)")
    p.add_argument("--steps", type=int, default=2200, help="10 ms steps (default 2200)")
    p.add_argument(
        "--park",
        action="store_true",
        help="run the legacy parking closed loop instead of an open loop",
    )
    p.set_defaults(run=_cmd_plot_traces, authors_arithmetic=True, allow_fma=False)

    analyze = commands.add_parser("analyze", help="the analyses of paper Fig. 2 and pathways")
    asub = analyze.add_subparsers(dest="analyze_command", required=True, metavar="WHAT")
    p = asub.add_parser("operators", help="random-pulse cross-correlation of each design operator")
    p.add_argument("--out", help="figure file (.png or .svg)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--steps", type=int, default=6000, help="10 ms ticks per trial")
    p.add_argument("--trials", type=int, default=16)
    p.set_defaults(run=_cmd_analyze_operators)
    p = asub.add_parser("bifurcation", help="fixed points of self-conservation against the weight")
    p.add_argument("--out", help="figure file (.png or .svg)")
    p.add_argument("--json", action="store_true", help="print one JSON object, nothing else")
    p.add_argument(
        "--weights", type=float, nargs="+", help="self-synapse weights (default: 20 from 0.25 to 5)"
    )
    p.set_defaults(run=_cmd_analyze_bifurcation)
    p = asub.add_parser("pathways", help="list every sensory -> motor pathway")
    common(p)
    p.add_argument("--park", action="store_true", help="label the authors' park binding")
    p.add_argument("--lateral", action="store_true", help="allow moves within a layer")
    p.add_argument("--max-length", type=int, default=8, help="most synapses on a pathway")
    p.set_defaults(run=_cmd_analyze_pathways)

    p = commands.add_parser("run", help="run a TOML experiment (train a circuit)")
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
    p.set_defaults(run=_cmd_run)

    p = commands.add_parser(
        "evaluate", help="success figures of a trained MJX parking or arm controller"
    )
    p.add_argument("config", metavar="CONFIG.toml")
    p.add_argument(
        "--params", required=True, help="a run / results folder with best.npy, or a .npy"
    )
    p.add_argument("--scenes", type=int, default=100)
    p.add_argument("--seed", type=int, default=0, help="seed the scenes are drawn from")
    p.add_argument(
        "--scene",
        help="the task's kind of scene (parking: parking or avoidance; default the first)",
    )
    p.add_argument(
        "--simulator",
        help="the task's simulator (arm: mjx or surrogate; default mjx)",
    )
    p.add_argument("--json", action="store_true", help="print only the JSON line")
    p.set_defaults(run=_cmd_evaluate)

    p = commands.add_parser(
        "render", help="GIF and figures of a run's best MJX parking or arm controller"
    )
    p.add_argument("run_dir", metavar="RUN_DIR")
    p.add_argument("--seed", type=int, default=0, help="seed of the scene")
    p.add_argument("--every", type=int, default=10, help="ticks per animation frame")
    p.add_argument(
        "--simulator",
        help="the task's simulator (arm: mjx or surrogate; default mjx; parking: mjx)",
    )
    p.set_defaults(run=_cmd_render)

    report = commands.add_parser(
        "report", help="Table I and the noise experiments of an rnn_baselines run"
    )
    rsub = report.add_subparsers(dest="report_command", required=True, metavar="WHAT")
    for name, text in (
        ("table1", "Table I: RMSD of every saved baseline on the held-out episodes"),
        ("noise", "noise on the sensory inputs: output error variance, layers, closed-loop cost"),
        ("all", "both, with figures, as one Markdown report"),
    ):
        p = rsub.add_parser(name, help=text)
        p.add_argument(
            "run_dir",
            metavar="RUN_DIR",
            nargs="?",
            default=_SHIPPED_TABLE1,
            help=f"an rnn_baselines run folder (default: the shipped {_SHIPPED_TABLE1})",
        )
        if name == "all":
            p.add_argument("--out", required=True, help="folder for report.md and its figures")
        else:
            p.add_argument("--json", action="store_true", help="one JSON line per row")
            p.add_argument("--out", help="also write the Markdown (and, noise: figures) here")
        p.set_defaults(run=_cmd_report, what=name)
    return parser


_SHIPPED_TABLE1 = "experiments/results/table1"


def _baselines_run_config(run_dir: str):
    """The config of an ``rnn_baselines`` run folder."""
    from pathlib import Path

    from wormjax.experiments.config import load_run_config

    if not Path(run_dir).is_dir():
        raise FileNotFoundError(
            f"{run_dir}: no such run folder (give an rnn_baselines RUN_DIR; the default, the shipped "
            f"{_SHIPPED_TABLE1}, is relative to the repository root)"
        )
    return load_run_config(run_dir, kind="rnn_baselines")


def _cmd_report(args: argparse.Namespace) -> None:
    import json
    from pathlib import Path

    from wormjax.experiments.config import ConfigError

    try:
        from wormjax.tasks.rnn_baselines import report as rep

        config = _baselines_run_config(args.run_dir)
        if args.what == "all":
            print(f"wrote {rep.write_report(config, args.run_dir, args.out, progress=True)}")
            return
        if args.what == "table1":
            from wormjax.tasks.rnn_baselines.run import table1_rows
            from wormjax.tasks.rnn_baselines.table1 import table1_markdown

            rows = table1_rows(config, args.run_dir)
            text = table1_markdown(rows)
        else:
            noise = rep.noise_experiments(config, args.run_dir, progress=not args.json)
            rows = noise.rows
            figures = rep.write_noise_figures(noise, args.out, example=False) if args.out else None
            text = rep.noise_markdown(noise, figures)
    except (ConfigError, ValueError, FileNotFoundError) as exc:
        raise _CliError(str(exc)) from None
    if args.json:
        for row in rows:
            print(json.dumps(row))
    else:
        print(text, end="")
    if args.out:
        path = Path(args.out)
        path = path / f"{args.what}.md" if path.suffix != ".md" else path
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
        print(f"wrote {path}", file=sys.stderr)


def _start_distributed() -> None:
    """``jax.distributed.initialize`` from ``JAX_COORDINATOR_ADDRESS`` (host:port of process 0),
    ``JAX_NUM_PROCESSES`` and ``JAX_PROCESS_ID``, with gloo collectives between CPU processes."""
    import jax

    env = {
        k: os.environ.get(k)
        for k in ("JAX_COORDINATOR_ADDRESS", "JAX_NUM_PROCESSES", "JAX_PROCESS_ID")
    }
    missing = [k for k, v in env.items() if not v]
    if missing:
        raise _CliError(f"WORMJAX_DISTRIBUTED=1 needs {', '.join(missing)}")
    try:
        count, index = int(env["JAX_NUM_PROCESSES"]), int(env["JAX_PROCESS_ID"])
    except ValueError:
        raise _CliError("JAX_NUM_PROCESSES and JAX_PROCESS_ID must be integers") from None
    jax.config.update("jax_cpu_collectives_implementation", "gloo")
    jax.distributed.initialize(
        env["JAX_COORDINATOR_ADDRESS"], num_processes=count, process_id=index
    )


def _format_warning(message, category, filename, lineno, line=None) -> str:
    return f"wormjax: warning: {message}\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``wormjax`` console script; returns the exit status."""
    if hasattr(signal, "SIGPIPE"):  # `wormjax bnn info FILE | head` ends quietly
        signal.signal(signal.SIGPIPE, signal.SIG_DFL)
    args = _parser().parse_args(argv)
    if getattr(args, "authors_arithmetic", False) and not args.allow_fma:
        _use_authors_arithmetic()
    warnings.formatwarning = _format_warning
    from wormjax.io.errors import CircuitFileError

    try:
        if os.environ.get("WORMJAX_DISTRIBUTED") == "1":  # multi-host: wormjax.optim.sharding
            _start_distributed()
        args.run(args)
    except (_CliError, CircuitFileError) as exc:
        print(f"wormjax: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        name = exc.filename if exc.filename else ""
        print(f"wormjax: error: {name}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
