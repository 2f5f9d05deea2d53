"""Figures of rover parking episodes: the street from above with the rover's path, and an
animation (GIF) of the episode (the command neurons' sequence:
:func:`wormjax.viz.controller.plot_command_neurons`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wormjax.tasks.rover.env import CTRL_DT_S, obs_index
from wormjax.tasks.rover.geometry import corners
from wormjax.tasks.rover.street import (
    ROBOT_HALF_LENGTH_M,
    ROBOT_HALF_WIDTH_M,
    Scene,
    obstacles,
)
from wormjax.viz.controller import agg_figure

__all__ = ["plot_episode", "animate_episode"]


def _draw_street(ax, scene: Scene) -> None:
    from matplotlib.patches import Rectangle

    for k, box in enumerate(np.asarray(obstacles(scene))):
        cx, cy, _, hx, hy = box
        hx = min(hx, 50.0)  # the curb is "infinitely" long
        colour = "tab:gray" if k == len(box) - 1 or hy < 0.2 else "tab:blue"
        ax.add_patch(Rectangle((cx - hx, cy - hy), 2 * hx, 2 * hy, color=colour, alpha=0.5))
    x_lo, x_hi, y_lo, y_hi = np.asarray(scene.spot)
    ax.add_patch(Rectangle((x_lo, y_lo), x_hi - x_lo, y_hi - y_lo, fill=False, ls="--", color="g"))


def _rover_xy(pose: np.ndarray) -> np.ndarray:
    rect = np.array([pose[0], pose[1], pose[2], ROBOT_HALF_LENGTH_M, ROBOT_HALF_WIDTH_M])
    return np.asarray(corners(rect))


def _limits(ax, pose: np.ndarray, scene: Scene) -> None:
    x_lo, x_hi = np.asarray(scene.spot)[:2]
    ax.set_xlim(min(pose[:, 0].min(), x_lo) - 0.8, max(pose[:, 0].max(), x_hi) + 0.8)
    ax.set_ylim(-1.3, max(pose[:, 1].max(), 0.5) + 0.6)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def plot_episode(rec: dict, scene: Scene, path: str | Path, title: str = "") -> Path:
    """The rover's true path over the street (top view), where the spot was flagged, the target
    and the rover at the end. ``rec``: an episode record with ``pose`` (ticks, 3) and ``obs``."""
    from matplotlib.patches import Polygon

    pose = np.asarray(rec["pose"])
    flag = np.asarray(rec["obs"])[:, obs_index("spot_found")]
    fig, ax = agg_figure((7, 4))
    _draw_street(ax, scene)
    ax.plot(pose[:, 0], pose[:, 1], "k-", lw=1, label="rover centre")
    if (flag > 0.5).any():
        f = int(np.argmax(flag > 0.5))
        ax.plot(pose[f, 0], pose[f, 1], "go", label="spot flagged")
    tgt = np.asarray(scene.target)
    ax.plot(tgt[0], tgt[1], "r+", ms=14, mew=2, label="target")
    ax.add_patch(Polygon(_rover_xy(pose[-1]), closed=True, fill=False, color="k", lw=1.2))
    _limits(ax, pose, scene)
    ax.set_title(title or "rover parking episode", fontsize=9)
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    return Path(path)


def animate_episode(
    rec: dict, scene: Scene, path: str | Path, every: int = 10, fps: int = 20
) -> Path:
    """A GIF of the episode from above (one frame every ``every`` ticks), via Pillow."""
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.patches import Polygon

    if every < 1:
        raise ValueError(f"every must be >= 1, got {every}")
    pose = np.asarray(rec["pose"])
    fig, ax = agg_figure((6, 3.5))
    _draw_street(ax, scene)
    tgt = np.asarray(scene.target)
    ax.plot(tgt[0], tgt[1], "r+", ms=12, mew=2)
    (line,) = ax.plot([], [], "k-", lw=1)
    patch = ax.add_patch(Polygon(_rover_xy(pose[0]), closed=True, fill=False, color="k", lw=1.2))
    _limits(ax, pose, scene)
    label = ax.set_title("")

    def draw(k):
        line.set_data(pose[: k + 1, 0], pose[: k + 1, 1])
        patch.set_xy(_rover_xy(pose[k]))
        label.set_text(f"t = {k * CTRL_DT_S:.1f} s")
        return line, patch, label

    anim = FuncAnimation(fig, draw, frames=list(range(0, pose.shape[0], every)), blit=False)
    anim.save(str(path), writer=PillowWriter(fps=fps))
    return Path(path)
