"""Dev-seed analysis of the 5-edge vector's tangential miss at A (docs/mjx_arm.md, "What the order
failures are now"): the grip point's tangential offset from A (mm, along the circle about the
shoulder's vertical axis; + beyond A's bearing) 0.3 s before the grasp command starts, when it
starts and 0.3 s after, binned by A's bearing, on MuJoCo's C engine and on the surrogate, with
nothing forced; and for the three scenes of the C engine that drift most, the shoulder roll's rate,
its A servo pair's and its motor pair's potentials then (the motor pair's readout is 0 only with
both at -70 mV, controller.MOTOR_RANGES). Usage: python experiments/results/mjx_arm/analysis/roll_drift.py VECTOR.npy SEED
N ; its output for the 5-edge vector on 558 is roll_drift.txt."""

import sys

import numpy as np

from wormjax.tasks.arm.env import obs_index
from wormjax.tasks.arm.task import MjxArmTask

BINS_RAD = ((0.0, 0.35), (0.35, 0.5), (0.5, 0.62), (0.62, 0.8))
SHIFT_TICKS = 30  # 0.3 s at the 10 ms control period (ArmConfig.ctrl_dt_s)

task = MjxArmTask.build("kinematic", scenes=1, base=np.load(sys.argv[1]))
x = task.initial_vector()
names = task.controller.structure.names
grasp = names.index("grasp")
dt = task.env.config.ctrl_dt_s
seed, n = int(sys.argv[2]), int(sys.argv[3])
scenes = task.test_scenes(n, seed)
a = np.asarray(scenes.place_a)
bearing, reach = np.arctan2(a[:, 1], a[:, 0]), np.hypot(a[:, 0], a[:, 1])
print(f"# seed {seed}, {n} test scenes; tangential offset of the grip from A, mm")
for simulator in ("mujoco", "surrogate"):
    _, rec = task.episodes(x, scenes, simulator, record=True)
    grip = rec["grip"]
    tangential = reach[:, None] * (np.arctan2(grip[..., 1], grip[..., 0]) - bearing[:, None]) * 1e3
    rows = []
    for i in range(n):
        on = np.flatnonzero(rec["v_mv"][i, :, grasp] > -40.0)
        if on.size == 0 or on[0] < SHIFT_TICKS or on[0] + SHIFT_TICKS >= grip.shape[1]:
            rows.append((np.nan,) * 3)
            continue
        t = int(on[0])
        rows.append(tuple(tangential[i, t + d] for d in (-SHIFT_TICKS, 0, SHIFT_TICKS)))
    rows = np.array(rows)
    print(simulator)
    for lo, hi in BINS_RAD:
        sel = (bearing >= lo) & (bearing < hi) & np.isfinite(rows[:, 0])
        med = np.median(rows[sel], axis=0)
        drift = rows[sel, 2] - rows[sel, 1]
        print(
            f"  A at bearing {lo:.2f}-{hi:.2f} rad: {sel.sum():3d} scenes, median at -0.3 s / grasp "
            f"/ +0.3 s {med[0]:+5.1f} / {med[1]:+5.1f} / {med[2]:+5.1f}; drift in the grasp's first "
            f"0.3 s median {np.median(drift):+5.1f} (90th percentile {np.quantile(drift, 0.9):+5.1f})"
        )
    if simulator != "mujoco":
        continue
    drift = np.where(np.isfinite(rows[:, 0]), rows[:, 2] - rows[:, 1], -np.inf)
    for i in np.argsort(drift)[::-1][:3]:
        t = int(np.flatnonzero(rec["v_mv"][i, :, grasp] > -40.0)[0]) + SHIFT_TICKS
        q = rec["obs"][i, :, obs_index("q_shoulder_roll")]
        v = {k: rec["v_mv"][i, t, names.index(k)] for k in names if "shoulder_roll" in k}
        pairs = ", ".join(f"{k} {val:.1f}" for k, val in v.items() if k.startswith(("a_", "shou")))
        print(
            f"  scene {i} (bearing {bearing[i]:.2f} rad): drift {drift[i]:+.1f} mm; at +0.3 s roll "
            f"rate {(q[t] - q[t - 10]) / (10 * dt):+.3f} rad/s; potentials mV: {pairs}"
        )
