"""Figures of pick-and-place episodes: the grip and the cube over time, and an animation (GIF) of the
arm drawn from its recorded joint angles (MuJoCo forward kinematics on the CPU; no OpenGL needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wormjax.tasks.arm.env import JOINTS, obs_index
from wormjax.viz.controller import agg_figure

__all__ = ["arm_link_points", "plot_arm_episode", "animate_arm_episode"]


_CHAIN = ("base", "shoulder", "upper_arm", "forearm", "wrist", "hand")
_AT_Q = obs_index([f"q_{j}" for j in JOINTS] + ["gripper_opening"])


def arm_link_points(obs: np.ndarray) -> np.ndarray:
    """Joint positions of the arm's chain (base .. hand) and the two finger tips for each recorded
    observation (:data:`wormjax.tasks.arm.env.OBS_NAMES`: the joint angles rad and the finger travel
    m by name), shape (ticks, 8, 3), m."""
    import mujoco

    from wormjax.tasks.arm.env import load_model

    m = load_model()
    d = mujoco.MjData(m)
    arm_adr = [
        m.jnt_qposadr[j] for j in range(m.njnt) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
    ]
    fingers = [m.jnt_qposadr[m.joint(n).id] for n in ("finger_left", "finger_right")]
    bodies = [m.body(n).id for n in _CHAIN]
    tips = [m.geom(n).id for n in ("finger_left", "finger_right")]
    out = np.zeros((obs.shape[0], len(bodies) + 2, 3))
    for k, o in enumerate(np.asarray(obs)[:, _AT_Q]):
        d.qpos[arm_adr[:7]] = o[:7]
        d.qpos[fingers] = max(float(o[7]), 0.0)
        mujoco.mj_kinematics(m, d)
        out[k, : len(bodies)] = d.xpos[bodies]
        out[k, len(bodies) :] = d.geom_xpos[tips]
    return out


def plot_arm_episode(traj: dict, path: str | Path, title: str = "", dt_s: float = 0.01) -> Path:
    """The grip point and the cube from above (with A and B), and their heights over time (``traj``:
    the true ``grip`` and ``obj`` (ticks, 3) and the scene's ``place_a`` and ``place_b``, m)."""
    grip, cube = np.asarray(traj["grip"]), np.asarray(traj["obj"])
    a, b = np.asarray(traj["place_a"]), np.asarray(traj["place_b"])
    t = np.arange(grip.shape[0]) * dt_s
    fig, (top, side) = agg_figure((7, 6), rows=2)
    top.plot(grip[:, 0], grip[:, 1], "k-", lw=1, label="grip point")
    top.plot(cube[:, 0], cube[:, 1], "C1-", lw=2, alpha=0.7, label="cube")
    top.plot(*a[:2], "C0o", ms=8, label="A (start)")
    top.plot(*b[:2], "C3x", ms=10, mew=2, label="B (place)")
    top.set_aspect("equal")
    top.set_xlabel("x (m)")
    top.set_ylabel("y (m)")
    top.legend(fontsize=7, loc="best")
    side.plot(t, grip[:, 2], "k-", lw=1, label="grip z")
    side.plot(t, cube[:, 2], "C1-", lw=2, alpha=0.7, label="cube z")
    side.plot(t, np.linalg.norm(cube[:, :2] - b[:2], axis=1), "C3--", lw=1, label="cube to B (xy)")
    side.set_xlabel("time (s)")
    side.set_ylabel("m")
    side.legend(fontsize=7, loc="best")
    fig.suptitle(title or "pick and place")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    return Path(path)


def animate_arm_episode(
    traj: dict, path: str | Path, every: int = 10, fps: int = 20, title: str = ""
) -> Path:
    """A GIF of the episode in 3-D (one frame every ``every`` ticks), via Pillow (``traj``: the
    ``obs``, the true ``obj`` and the scene's ``place_a`` and ``place_b``)."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    obs = np.asarray(traj["obs"])
    frames = list(range(0, obs.shape[0], every))
    points = arm_link_points(obs[frames])
    fig, ax = agg_figure((5, 5), projection="3d")
    a, b = np.asarray(traj["place_a"]), np.asarray(traj["place_b"])
    objs = np.asarray(traj["obj"])
    ax.scatter(*a, c="C0", s=30, label="A")
    ax.scatter(*b, c="C3", marker="x", s=40, label="B")
    (arm_line,) = ax.plot([], [], [], "k-o", lw=2, ms=3)
    (fingers,) = ax.plot([], [], [], "C2-", lw=3)
    (cube,) = ax.plot([], [], [], "s", color="C1", ms=8)
    ax.set_xlim(-0.05, 0.45)
    ax.set_ylim(-0.25, 0.25)
    ax.set_zlim(0.0, 0.4)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.view_init(elev=25, azim=-60)
    ax.legend(fontsize=7, loc="upper left")
    label = ax.set_title("")

    def draw(i):
        p = points[i]
        arm_line.set_data_3d(p[:6, 0], p[:6, 1], p[:6, 2])
        fingers.set_data_3d(p[6:, 0], p[6:, 1], p[6:, 2])
        c = objs[frames[i]]
        cube.set_data_3d([c[0]], [c[1]], [c[2]])
        label.set_text(f"{title}  t = {frames[i] * 0.01:.1f} s".strip())
        return arm_line, fingers, cube, label

    anim = FuncAnimation(fig, draw, frames=len(frames), blit=False)
    anim.save(str(path), writer=PillowWriter(fps=fps))
    return Path(path)
