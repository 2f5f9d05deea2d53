"""Figures of any circuit controller: its command neurons' activation over an episode."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wormjax.circuit.circuit import Role

__all__ = ["agg_figure", "plot_command_neurons"]


def agg_figure(size, rows: int = 1, sharex: bool = False, projection: str | None = None):
    """A figure with its own Agg canvas (no pyplot state) and its axes (``projection``: e.g.
    ``"3d"``)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size)
    FigureCanvasAgg(fig)
    kw = {"projection": projection} if projection else None
    return fig, fig.subplots(rows, 1, sharex=sharex, subplot_kw=kw)


def plot_command_neurons(traj: dict, controller, path: str | Path, title: str = ""):
    """Potentials of the command neurons over the episode (the sequential activation of Fig. 3C)."""
    v = np.asarray(traj["v_mv"])
    names = controller.structure.names
    commands = controller.circuit.neurons_with_role(Role.COMMAND)
    t = np.arange(v.shape[0]) * 0.01
    fig, axes = agg_figure((7, 0.8 * len(commands) + 1), rows=len(commands), sharex=True)
    for ax, i in zip(np.atleast_1d(axes), commands):
        ax.plot(t, v[:, i], lw=1)
        ax.set_ylabel(names[i], rotation=0, ha="right", fontsize=8)
        ax.set_ylim(-75, -10)
    np.atleast_1d(axes)[-1].set_xlabel("time (s)")
    fig.suptitle(title or "command neurons (mV)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    return path
