"""The RNN baselines' registry entry (its config: :mod:`wormjax.tasks.rnn_baselines.config`)."""

from __future__ import annotations

from typing import Any

from wormjax.tasks.base import TaskSpec
from wormjax.tasks.rnn_baselines.config import RnnBaselinesConfig

__all__ = ["SPEC"]


def run(config: Any, run_dir, resume: bool) -> dict[str, Any]:
    """:func:`wormjax.tasks.rnn_baselines.run.run_baselines`."""
    from wormjax.tasks.rnn_baselines.run import run_baselines

    return run_baselines(config, run_dir, resume=resume)


def report(summary: dict[str, Any]) -> list[str]:
    """Table I's rows of a finished run, one line a model."""
    return [
        f"{row['model']:<22} {row['params']:>7} params  rmsd v {row['rmsd_v']:.3e} m/s"
        f"  w {row['rmsd_w']:.3e} rad/s"
        for row in summary["table1"]
        if row["rmsd_v"] is not None
    ]


SPEC = TaskSpec(
    name="rnn_baselines",
    summary="Table I: RNN baselines trained to imitate a DO network in the legacy loop",
    config=RnnBaselinesConfig,
    run=run,
    report=report,
    tables=("baselines",),
)
