"""``wormjax bnn``: inspect and run the authors' ``.bnn`` networks (info, simulate, park,
convert)."""

from __future__ import annotations

import argparse

from wormjax.cli._common import (
    MAX_STEPS,
    _add_network_args,
    _check_finite,
    _CliError,
    _int_arg,
    _load,
    _load_network,
)

__all__ = ["add_parser"]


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
    from wormjax.io.tables import table_size_problem, write_csv_table
    from wormjax.tasks.legacy_parking import DT_S

    circuit = _load(args)
    problem = table_size_problem(args.steps + 1, circuit.n_neurons + 1)
    if problem:
        raise _CliError(f"{args.out}: {problem}; ask for fewer --steps")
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
    _check_finite(v, f"{args.file}: potentials (step, neuron)")
    header = ["step"] + [f"v_{i}" for i in range(structure.n_neurons)]
    write_csv_table(args.out, header, np.column_stack([np.arange(v.shape[0]), v]))
    print(f"wrote {args.out}: {args.steps} steps of {structure.n_neurons} neurons")


def _cmd_park(args: argparse.Namespace) -> None:
    from wormjax.circuit import compile_circuit
    from wormjax.data import robot_trace_path
    from wormjax.io.tables import table_size_problem, write_csv_table
    from wormjax.tasks.legacy_parking import (
        TRAJECTORY_COLUMNS,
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
    schedule = park_schedule(trace)
    problem = table_size_problem(schedule.n_steps + 1, len(TRAJECTORY_COLUMNS) + circuit.n_neurons)
    if problem:
        raise _CliError(f"{args.out}: {problem} ({circuit.n_neurons:,} neurons)")
    structure, params = compile_circuit(circuit)
    cost, trajectory = park_rollout(structure, params, schedule, solver=_solver(args), record=True)
    _check_finite(cost, f"{args.file}: closed-loop cost {float(cost)}")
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


def _add_solver_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--solver",
        default="semi_implicit",
        help="semi_implicit (authors', default), euler or rk4",
    )
    p.add_argument(
        "--unfolds", type=_int_arg(1, 1000), default=1, help="solver sub-steps per 10 ms tick"
    )
    p.add_argument(
        "--allow-fma",
        action="store_true",
        help="let XLA use fused multiply-add (faster, not the authors' rounding)",
    )


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``bnn`` and its actions with the top-level ``subparsers``.

    Args:
        subparsers: The ``COMMAND`` sub-parsers of the ``wormjax`` parser.
    """
    bnn = subparsers.add_parser("bnn", help="inspect and run the authors' .bnn networks")
    sub = bnn.add_subparsers(dest="bnn_command", required=True, metavar="ACTION")
    p = sub.add_parser("info", help="neurons by role, synapses by type, trainable parameters")
    _add_network_args(p)
    p.set_defaults(run=_cmd_info)
    p = sub.add_parser("simulate", help="open loop from reset; CSV step,v_0..v_{N-1}")
    _add_network_args(p)
    p.add_argument(
        "--steps", type=_int_arg(0, MAX_STEPS), required=True, help="number of 10 ms steps"
    )
    p.add_argument("--out", required=True, help="CSV file to write")
    _add_solver_args(p)
    p.set_defaults(run=_cmd_simulate, authors_arithmetic=True)
    p = sub.add_parser("park", help="closed loop in the authors' kinematic rover; prints cost=")
    _add_network_args(p)
    p.add_argument("--out", required=True, help="CSV file to write")
    p.add_argument("--trace", help="reference trajectory (default: the authors' robot_trace.dat)")
    _add_solver_args(p)
    p.set_defaults(run=_cmd_park, authors_arithmetic=True)
    p = sub.add_parser("convert", help="convert between .bnn and the native .json format")
    p.add_argument("input", metavar="IN")
    p.add_argument("output", metavar="OUT")
    _add_network_args(p, file_arg=False)
    p.set_defaults(run=_cmd_convert)
