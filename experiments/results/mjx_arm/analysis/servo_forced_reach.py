"""Dev-seed check of whether the servo can reach the far edge at all: each stage vector's grip
point with the command neurons forced by the scripted phases (the motor stage's setting,
:func:`wormjax.tasks.arm.stages.forced_controller`, on the kinematic surrogate) at the end of the
descent to A (3.2 s), against the reference's grip goal there, binned by A's distance from the base
and by its bearing (the tangential part of the miss: the shoulder roll's).
Usage: python experiments/results/mjx_arm/analysis/servo_forced_reach.py SEED N STAGE... (stage
folders under experiments/results/mjx_arm/stages); its output on dev seed 558 is
servo_forced_reach.txt."""

import sys
from pathlib import Path

import jax
import numpy as np

from wormjax.controllers.base import circuit_policy
from wormjax.tasks.arm.kinematics import grip_fk
from wormjax.tasks.arm.stages import feasible, forced_controller, phase_goals
from wormjax.tasks.arm.surrogate import surrogate_episode
from wormjax.tasks.arm.task import MjxArmTask

STAGES = Path(__file__).resolve().parents[1] / "stages"
BINS_M = ((0.16, 0.26), (0.26, 0.30), (0.30, 0.32), (0.32, 0.34), (0.34, 0.37))
BINS_RAD = ((0.0, 0.35), (0.35, 0.5), (0.5, 0.62), (0.62, 0.8))
AT_A_S = 3.2  # the end of descend_a (kinematics.TIMELINE)


def binned(values, bins):
    """``(lo, hi, selection)`` of each bin ``[lo, hi)`` of ``values``."""
    for lo, hi in bins:
        yield lo, hi, (values >= lo) & (values < hi)


seed, n = int(sys.argv[1]), int(sys.argv[2])
print(
    f"# seed {seed}, {n} test scenes, commands forced, surrogate; grip at {AT_A_S} s against the goal"
)
for stage in sys.argv[3:]:
    task = MjxArmTask.build("motor", scenes=1, base=np.load(STAGES / stage / "best.npy"))
    forced = forced_controller(task.controller, task.env.config)
    params = feasible(task.params_of(task.initial_vector()))
    dt = task.env.config.ctrl_dt_s
    tick = int(round(AT_A_S / dt)) - 1

    def one(scene, forced=forced, params=params, tick=tick, task=task, dt=dt):
        policy = circuit_policy(forced, params)
        ticks = int(round(4.0 / dt))
        out = surrogate_episode(task.env, policy, scene, ticks, record=lambda s, v, o, a: s.grip)
        return out.record[tick], grip_fk(phase_goals(task.env, scene)[1][:7])

    scenes = task.test_scenes(n, seed)
    grip, goal = (np.asarray(a) for a in jax.jit(jax.vmap(one))(scenes))
    r = np.hypot(*np.asarray(scenes.place_a)[:, :2].T)
    err = np.linalg.norm(grip - goal, axis=1)
    beyond = np.hypot(*grip[:, :2].T) - np.hypot(*goal[:, :2].T)
    print(stage)
    for lo, hi, sel in binned(r, BINS_M):
        print(
            f"  A at {lo:.2f}-{hi:.2f} m: {sel.sum():3d} scenes, grip from goal median "
            f"{1e3 * np.median(err[sel]):5.1f} mm (90th percentile {1e3 * np.quantile(err[sel], 0.9):5.1f}), "
            f"beyond it {1e3 * np.median(beyond[sel]):+5.1f} mm"
        )
    a = np.asarray(scenes.place_a)
    bearing = np.arctan2(a[:, 1], a[:, 0])
    goal_bearing = np.arctan2(goal[:, 1], goal[:, 0])
    tangential = np.hypot(*goal[:, :2].T) * (np.arctan2(grip[:, 1], grip[:, 0]) - goal_bearing)
    for lo, hi, sel in binned(bearing, BINS_RAD):
        print(
            f"  A at bearing {lo:.2f}-{hi:.2f} rad: {sel.sum():3d} scenes, grip from goal median "
            f"{1e3 * np.median(err[sel]):5.1f} mm, tangential |median| "
            f"{1e3 * np.median(np.abs(tangential[sel])):4.1f} mm (90th percentile "
            f"{1e3 * np.quantile(np.abs(tangential[sel]), 0.9):4.1f}, signed median "
            f"{1e3 * np.median(tangential[sel]):+5.1f})"
        )
