"""Figures of the legacy parking task: the rover's trajectory against the reference trace."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from wormjax.tasks.legacy_parking.trace import ReferenceTrace
from wormjax.viz.circuit import save_figure

__all__ = ["plot_trajectory"]


def plot_trajectory(
    trajectory: dict[str, np.ndarray],
    trace: ReferenceTrace,
    path: str | Path | None = None,
    title: str = "",
    others: dict[str, dict[str, np.ndarray]] | None = None,
) -> Figure:
    """The rover's path (x, y) against the reference points, and x, y, theta over time."""
    fig = Figure(figsize=(11, 4.2))
    ax0, ax1 = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1, 1.3]})
    runs = {"trained": trajectory, **(others or {})}
    for label, traj in runs.items():
        ax0.plot(traj["x"], traj["y"], lw=1.5, label=label)
    ax0.scatter(
        trace.xy_m[:, 0], trace.xy_m[:, 1], color="black", zorder=3, s=25, label="reference points"
    )
    for t, (x, y) in zip(trace.t_s, trace.xy_m, strict=True):
        ax0.annotate(f"{t:g}s", (x, y), fontsize=6, xytext=(3, -8), textcoords="offset points")
    ax0.set_xlabel("x (m)")
    ax0.set_ylabel("y (m)")
    ax0.set_aspect("equal", adjustable="datalim")
    ax0.legend(fontsize=7)
    t = trajectory["t"]
    for key, color in (("x", "C0"), ("y", "C1"), ("theta", "C2")):
        ax1.plot(
            t,
            trajectory[key],
            color=color,
            lw=1.2,
            label=key + (" (rad)" if key == "theta" else " (m)"),
        )
    ax1.scatter(trace.t_s, trace.xy_m[:, 0], color="C0", s=18, marker="x")
    ax1.scatter(trace.t_s, trace.xy_m[:, 1], color="C1", s=18, marker="x")
    has = trace.has_theta
    ax1.scatter(trace.t_s[has], trace.theta_rad[has], color="C2", s=18, marker="x")
    ax1.set_xlabel("t (s)")
    ax1.legend(fontsize=7)
    fig.suptitle(title or "trajectory against the reference (x: reference points)", fontsize=10)
    if path is not None:
        save_figure(fig, path)
    return fig
