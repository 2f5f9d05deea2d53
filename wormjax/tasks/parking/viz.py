"""Figures of MJX parking episodes: the street from above and an animation (GIF) of the rover
parking (the command neurons' sequence: :func:`wormjax.viz.controller.plot_command_neurons`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wormjax.viz.controller import agg_figure

__all__ = ["plot_parking_episode", "animate_episode"]


def _boxes(env, final):
    """(centre x, centre y, half x, half y) of the cars and the obstacle in the episode's scene."""
    pos = np.asarray(final.body_pos)
    half = np.asarray(env.obstacle_half_m)
    return [(pos[b, 0], pos[b, 1], half[i, 0], half[i, 1]) for i, b in enumerate(env.car_bodies)]


def _draw_street(ax, env, final):
    from matplotlib.patches import Rectangle

    for k, (cx, cy, hx, hy) in enumerate(_boxes(env, final)):
        is_obstacle = k == len(env.car_bodies) - 1
        ax.add_patch(
            Rectangle(
                (cx - hx, cy - hy),
                2 * hx,
                2 * hy,
                color="tab:orange" if is_obstacle else "tab:blue",
                alpha=0.6,
            )
        )


def _rover_patch(x, y, yaw, half):
    from matplotlib.patches import Polygon

    c, s = np.cos(yaw), np.sin(yaw)
    corners = np.array(
        [[half[0], half[1]], [-half[0], half[1]], [-half[0], -half[1]], [half[0], -half[1]]]
    )
    rot = corners @ np.array([[c, s], [-s, c]])
    return Polygon(rot + [x, y], closed=True, fill=False, color="k", lw=1.2)


def plot_parking_episode(traj: dict, env, final, path: str | Path, title: str = ""):
    """The rover's path over the street (top view), the target pose and the rover at the end."""
    from wormjax.tasks.parking.env import target_pose

    obs = np.asarray(traj["obs"])
    fig, ax = agg_figure((7, 4))
    _draw_street(ax, env, final)
    ax.plot(obs[:, 0], obs[:, 1], "k-", lw=1, label="rover centre")
    flagged = np.nonzero(obs[:, 13] > 0.5)[0]
    if flagged.size:
        f = flagged[0]
        ax.plot(obs[f, 0], obs[f, 1], "go", label="spot flagged")
    tgt = np.asarray(target_pose(env, final))
    ax.plot(tgt[0], tgt[1], "r+", ms=14, mew=2, label="target")
    ax.add_patch(_rover_patch(obs[-1, 0], obs[-1, 1], obs[-1, 2], env.chassis_half_m))
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or "MJX parking episode")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    return path


def animate_episode(
    traj: dict, env, final, path: str | Path, every: int = 10, fps: int = 20
) -> Path:
    """A GIF of the episode from above (one frame every ``every`` ticks), via Pillow."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    from wormjax.tasks.parking.env import target_pose

    obs = np.asarray(traj["obs"])
    frames = list(range(0, obs.shape[0], every))
    fig, ax = agg_figure((6, 3.5))
    _draw_street(ax, env, final)
    tgt = np.asarray(target_pose(env, final))
    ax.plot(tgt[0], tgt[1], "r+", ms=12, mew=2)
    (line,) = ax.plot([], [], "k-", lw=1)
    patch = ax.add_patch(_rover_patch(0, 0, 0, env.chassis_half_m))
    ax.set_xlim(obs[:, 0].min() - 1.0, obs[:, 0].max() + 1.0)
    ax.set_ylim(-1.8, 0.8)
    ax.set_aspect("equal")
    label = ax.set_title("")

    def draw(k):
        line.set_data(obs[: k + 1, 0], obs[: k + 1, 1])
        patch.set_xy(_rover_patch(obs[k, 0], obs[k, 1], obs[k, 2], env.chassis_half_m).get_xy())
        label.set_text(f"t = {k * 0.01:.1f} s")
        return line, patch, label

    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    anim.save(str(path), writer=PillowWriter(fps=fps))
    return Path(path)
