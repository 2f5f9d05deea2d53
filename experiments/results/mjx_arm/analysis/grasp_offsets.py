"""Dev-seed analysis of the arm's failures: the grip point from the cube's centre (along / across
its axis, height; mm) at the tick the fingers close, in the episodes whose commands ran in order
and in the others. Usage: python experiments/results/mjx_arm/analysis/grasp_offsets.py VECTOR.npy
SIMULATOR SEED ; its output for the 3-wide vector is grasp_offsets.txt."""
import sys

import numpy as np

import wormjax.tasks.arm.env as E
from wormjax.tasks.arm.task import MjxArmTask, command_order_ok

full = np.load(sys.argv[1])
task = MjxArmTask.build("kinematic", scenes=1, base=full)
x = task.initial_vector()

seed = int(sys.argv[3])
scenes = task.test_scenes(200, seed)
m, rec = task.episodes(x, scenes, sys.argv[2], record=True)
op = rec["obs"][..., E.obs_index("gripper_opening")]
yaw = np.asarray(scenes.yaw)
rows = []
for i in range(200):
    ok = command_order_ok(task.controller, rec["v_mv"][i])
    t = np.flatnonzero(op[i] < 0.016)
    if t.size == 0:
        continue
    t = t[0]
    off = rec["grip"][i, t] - rec["obj"][i, t]
    y = float(np.asarray(E.fold_yaw(yaw[i])))
    along = np.cos(y)*off[0] + np.sin(y)*off[1]
    across = -np.sin(y)*off[0] + np.cos(y)*off[1]
    rows.append((ok, along*1000, across*1000, off[2]*1000, np.asarray(scenes.bias_a[i])[:2]*1000 if hasattr(scenes,'bias_a') else 0))
ok = np.array([r[0] for r in rows])
a = np.array([r[1:4] for r in rows])
for lab, sel in (("ok", ok), ("fail", ~ok)):
    print(lab, sel.sum(), "along |mean| p50/p90", np.percentile(np.abs(a[sel,0]),[50,90]).round(1), "across", np.percentile(np.abs(a[sel,1]),[50,90]).round(1), "height", np.percentile(a[sel,2],[10,50,90]).round(1))
print("fail rows:")
print(np.round(a[~ok][:15],1))
