"""``wormjax report``: Table I and the noise experiments of an ``rnn_baselines`` run."""

from __future__ import annotations

import argparse
import sys

from wormjax.cli._common import _CliError

__all__ = ["add_parser"]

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


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``report`` and its reports with the top-level ``subparsers``.

    Args:
        subparsers: The ``COMMAND`` sub-parsers of the ``wormjax`` parser.
    """
    report = subparsers.add_parser(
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
