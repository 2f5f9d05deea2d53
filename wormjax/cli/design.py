"""``wormjax design build``: apply the design rules to a task description."""

from __future__ import annotations

import argparse

from wormjax.cli._common import _CliError, _load_any

__all__ = ["add_parser"]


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


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``design`` and its actions with the top-level ``subparsers``.

    Args:
        subparsers: The ``COMMAND`` sub-parsers of the ``wormjax`` parser.
    """
    design = subparsers.add_parser("design", help="build circuits from task descriptions")
    dsub = design.add_subparsers(dest="design_command", required=True, metavar="ACTION")
    p = dsub.add_parser("build", help="apply the five design rules to a task description (.toml)")
    p.add_argument("task", metavar="TASK.toml")
    p.add_argument("--out", required=True, help="circuit file to write (.json, or .bnn if it fits)")
    p.add_argument("--plot", help="also draw the circuit (.png or .svg)")
    p.set_defaults(run=_cmd_design_build)
