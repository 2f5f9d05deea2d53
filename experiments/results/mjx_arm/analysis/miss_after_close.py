"""Dev-seed analysis of the arm's missed grasps: in every episode whose commands did not run in
order, the grip point from the cube's centre (along / across the cube's axis, height; mm) when
the fingers close, 1 s later and at the end, and whether it is still outside the grasp window
(15 mm along, 8 mm across) at the end: a regrasp would close where the servo has settled.
Usage: python experiments/results/mjx_arm/analysis/miss_after_close.py VECTOR.npy SIMULATOR SEED N ;
its output for the 4-wider vector (stages/4-wider/best.npy, shipped then) on dev seed 558 is
miss_after_close.txt."""

import sys

import numpy as np

import wormjax.tasks.arm.env as E
from wormjax.tasks.arm.task import MjxArmTask, command_order_ok

full = np.load(sys.argv[1])
task = MjxArmTask.build("kinematic", scenes=1, base=full)
x = task.initial_vector()
seed, n = int(sys.argv[3]), int(sys.argv[4])
scenes = task.test_scenes(n, seed)
m, rec = task.episodes(x, scenes, sys.argv[2], record=True)
op = rec["obs"][..., E.obs_index("gripper_opening")]
yaw = np.asarray(scenes.yaw)
T = rec["grip"].shape[1]
outside = total = 0
for i in range(n):
    if command_order_ok(task.controller, rec["v_mv"][i]):
        continue
    y = float(np.asarray(E.fold_yaw(yaw[i])))

    def off(t, i=i, y=y):
        o = rec["grip"][i, t] - rec["obj"][i, t]
        along = np.cos(y) * o[0] + np.sin(y) * o[1]
        across = -np.sin(y) * o[0] + np.cos(y) * o[1]
        return np.round(np.array([along, across, o[2]]) * 1000, 1)

    closed = np.flatnonzero(op[i] < 0.016)
    if closed.size == 0:
        print(i, "never closed")
        continue
    t0 = int(closed[0])
    end = off(T - 1)
    out = abs(end[0]) > 15 or abs(end[1]) > 8
    total += 1
    outside += out
    print(i, "closed at tick", t0, "off", off(t0), "+1 s", off(min(T - 1, t0 + 100)), "end", end,
          "outside the window at the end" if out else "inside at the end")  # fmt: skip
print(f"{outside} of {total} missed grasps still outside the window at the end")
