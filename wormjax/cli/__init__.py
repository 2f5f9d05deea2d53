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
with the authors' park binding. Errors (bad arguments included) print one line on stderr and exit
with status 2; with ``--lenient``, the warnings about skipped lines are printed once the command
has succeeded (an error prints only its line, which says how many were skipped). Numeric arguments
are checked where they are parsed (a count >= 1, a finite number), and a simulation whose cost or
potentials are not finite is an error naming the network, never a NaN result.

The ``bnn simulate`` and ``bnn park`` commands reproduce the authors' float32 simulator. Their C++ is
compiled without fused multiply-add, so on x86-64 these commands tell XLA not to use FMA
(``--xla_cpu_max_isa=AVX``) unless ``XLA_FLAGS`` already sets ``xla_cpu_max_isa`` or ``--allow-fma``
is given; with FMA the results differ from the authors' by float32 rounding (see README).

The parser is assembled from the command groups, one module each (:mod:`wormjax.cli.bnn`,
:mod:`~wormjax.cli.design`, :mod:`~wormjax.cli.plot`, :mod:`~wormjax.cli.analyze`,
:mod:`~wormjax.cli.run` for run, evaluate and render, :mod:`~wormjax.cli.report`), each with its own
``add_parser(subparsers)``; what they share is in :mod:`wormjax.cli._common`.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import warnings
from collections.abc import Sequence

from wormjax.cli import analyze, bnn, design, plot, report, run
from wormjax.cli._common import (
    AUTHORS_ARITHMETIC_XLA_FLAG,
    _CliError,
    _format_warning,
    _Parser,
    _quiet_mjx_import,
    _start_distributed,
    _use_authors_arithmetic,
)

__all__ = ["main", "AUTHORS_ARITHMETIC_XLA_FLAG"]

_GROUPS = (bnn, design, plot, analyze, run, report)
"""The command groups, in the order ``wormjax --help`` lists their commands."""


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="wormjax", description="Design, simulate and train worm-inspired LTC controllers."
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for group in _GROUPS:
        group.add_parser(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``wormjax`` console script; returns the exit status."""
    if hasattr(signal, "SIGPIPE"):  # `wormjax bnn info FILE | head` ends quietly
        signal.signal(signal.SIGPIPE, signal.SIG_DFL)
    try:
        args = _parser().parse_args(argv)
        args.argv = list(sys.argv[1:] if argv is None else argv)  # what a --record stores
    except SystemExit as exc:  # a usage error (one line, status 2) or --help (status 0)
        return exc.code if isinstance(exc.code, int) else 2
    if getattr(args, "authors_arithmetic", False) and not args.allow_fma:
        _use_authors_arithmetic()
    warnings.formatwarning = _format_warning
    if args.command in ("run", "evaluate", "render"):
        _quiet_mjx_import()
    from wormjax.io.errors import CircuitFileError, CircuitFileWarning

    held: list[tuple] = []
    with warnings.catch_warnings():  # restores the filters and showwarning afterwards
        warnings.filterwarnings("always", category=CircuitFileWarning)
        show = warnings.showwarning

        def hold(message, category, filename, lineno, file=None, line=None):
            # the lenient readers' warnings wait for the command's end; the rest show at once
            if issubclass(category, CircuitFileWarning):
                held.append((message, category, filename, lineno))
            else:
                show(message, category, filename, lineno, file, line)

        warnings.showwarning = hold
        status = _run(args, CircuitFileError, n_skipped=lambda: len(held))
    if status == 0:
        for w in held:
            show(*w)
    return status


def _run(args: argparse.Namespace, circuit_error: type, n_skipped) -> int:
    """Run the command; its error as one line on stderr and status 2."""
    try:
        if os.environ.get("WORMJAX_DISTRIBUTED") == "1":  # multi-host: wormjax.optim.sharding
            _start_distributed()
        status = args.run(args)
    except KeyboardInterrupt:
        print("wormjax: interrupted", file=sys.stderr)
        return 130
    except (_CliError, circuit_error) as exc:
        skipped = n_skipped()
        note = f" (after {skipped} --lenient warning(s), not shown)" if skipped else ""
        print(f"wormjax: error: {exc}{note}", file=sys.stderr)
        return 2
    except OSError as exc:
        name = exc.filename if exc.filename else ""
        print(f"wormjax: error: {name}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    return status or 0
