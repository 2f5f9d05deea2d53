"""Figures of cart-pole episodes: the pole angle, the cart position and the force over time."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wormjax.tasks.cartpole.env import ANGLE_LIMIT_RAD, CTRL_DT_S, X_LIMIT_M, obs_index
from wormjax.viz.controller import agg_figure

__all__ = ["plot_episode"]


def plot_episode(traj: dict, path: str | Path, title: str = "") -> Path:
    """Angle (rad), position (m) and force (N) of one episode (a :func:`closed_loop` record),
    with the failure limits dashed."""
    obs = np.asarray(traj["obs"])
    force = np.asarray(traj["action"])[:, 0]
    t = np.arange(obs.shape[0]) * CTRL_DT_S
    fig, axes = agg_figure((7, 5), rows=3, sharex=True)
    rows = (
        (obs[:, obs_index("angle_rad")], "angle (rad)", ANGLE_LIMIT_RAD),
        (obs[:, obs_index("x_m")], "x (m)", X_LIMIT_M),
        (force, "force (N)", None),
    )
    for ax, (y, label, limit) in zip(axes, rows, strict=True):
        ax.plot(t, y, lw=1)
        if limit is not None:
            for sign in (-1, 1):
                ax.axhline(sign * limit, color="tab:red", ls="--", lw=0.8)
        ax.set_ylabel(label)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(title or "cart-pole episode", fontsize=9)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    return path
