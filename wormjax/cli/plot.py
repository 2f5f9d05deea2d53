"""``wormjax plot``: draw circuits and activity traces."""

from __future__ import annotations

import argparse

from wormjax.cli._common import (
    MAX_STEPS,
    _add_network_args,
    _check_finite,
    _CliError,
    _figure,
    _int_arg,
    _load_any,
)

__all__ = ["add_parser"]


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
    _check_finite(v, f"{args.file}: potentials (step, neuron)")
    _figure(lambda: plot_traces(circuit, v, DT_S, args.out, title=title))
    print(f"wrote {args.out}")


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``plot`` and its figures with the top-level ``subparsers``.

    Args:
        subparsers: The ``COMMAND`` sub-parsers of the ``wormjax`` parser.
    """
    plot = subparsers.add_parser("plot", help="draw circuits and activity traces")
    psub = plot.add_subparsers(dest="plot_command", required=True, metavar="WHAT")
    p = psub.add_parser("circuit", help="layered drawing of a circuit")
    _add_network_args(p)
    p.add_argument("--out", required=True, help="figure file (.png or .svg)")
    p.add_argument("--park", action="store_true", help="label the authors' park binding")
    p.add_argument("--no-labels", action="store_true", help="no design-operator labels")
    p.set_defaults(run=_cmd_plot_circuit)
    p = psub.add_parser("traces", help="neuron potentials grouped by role")
    _add_network_args(p)
    p.add_argument("--out", required=True, help="figure file (.png or .svg)")
    p.add_argument(
        "--steps", type=_int_arg(1, MAX_STEPS), default=2200, help="10 ms steps (default 2200)"
    )
    p.add_argument(
        "--park",
        action="store_true",
        help="run the legacy parking closed loop instead of an open loop",
    )
    p.set_defaults(run=_cmd_plot_traces, authors_arithmetic=True, allow_fma=False)
