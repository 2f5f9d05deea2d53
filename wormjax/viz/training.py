"""Figures of a training run: the cost per round or step."""

from __future__ import annotations

import json
from pathlib import Path

from matplotlib.figure import Figure

from wormjax.viz.circuit import save_figure

__all__ = ["plot_training"]


def plot_training(metrics_path: str | Path, path: str | Path | None = None) -> Figure:
    """Best cost against wall time from a run's ``metrics.jsonl``."""
    rows = [
        json.loads(line) for line in Path(metrics_path).read_text().splitlines() if line.strip()
    ]
    fig = Figure(figsize=(6, 3.6))
    ax = fig.add_subplot()
    for phase in dict.fromkeys(r["phase"] for r in rows):  # each optimiser stage, in order
        sel = [r for r in rows if r["phase"] == phase]
        if sel:
            ax.plot([r["elapsed_s"] for r in sel], [r["best_cost"] for r in sel], label=phase)
    ax.set_yscale("log")
    ax.set_xlabel("search time (s)")
    ax.set_ylabel("best cost (Eq. 2)")
    ax.legend(fontsize=8)
    if path is not None:
        save_figure(fig, path)
    return fig
