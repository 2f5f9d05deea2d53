"""Dev-seed analysis of the 5-edge vector's C-engine order failures (docs/mjx_arm.md, "What the
order failures are now"): at the tick the fingers close, the grip point's offset from the cube
(mm) across the cube's grasp axis beside the sensed position's per-scene bias across it, and
radial / tangential about the shoulder's vertical axis, on development seeds 558 and 559.
Usage: python experiments/results/mjx_arm/analysis/grasp_error_sources.py VECTOR.npy ; its
output for the 5-edge vector is grasp_error_sources.txt."""

import sys

import numpy as np

import wormjax.tasks.arm.env as E
from wormjax.tasks.arm.task import MjxArmTask, command_order_ok


def turned(v, angle):
    """(x, y) of ``v`` in a frame turned by ``angle`` (rad) about the vertical."""
    c, s = np.cos(angle), np.sin(angle)
    return c * v[0] + s * v[1], -s * v[0] + c * v[1]


task = MjxArmTask.build("kinematic", scenes=1, base=np.load(sys.argv[1]))
x = task.initial_vector()
for seed in (558, 559):
    sc = task.test_scenes(200, seed)
    m, rec = task.episodes(x, sc, "mujoco", record=True)
    opening = rec["obs"][..., E.obs_index("gripper_opening")]
    rows = []
    for i in range(200):
        closing = np.flatnonzero(opening[i] < 0.016)
        if not closing.size:
            continue
        t = closing[0]
        off = rec["grip"][i, t] - rec["obj"][i, t]
        yaw = float(np.asarray(E.fold_yaw(sc.yaw[i])))
        _, across = turned(off, yaw)
        _, bias_across = turned(np.asarray(sc.bias_a[i]), yaw)
        a = np.asarray(sc.place_a[i])
        reach, bearing = np.hypot(a[0], a[1]), np.arctan2(a[1], a[0])
        radial, tangential = turned(off, bearing)
        ok = command_order_ok(task.controller, rec["v_mv"][i])
        rows.append(
            (
                ok,
                across * 1e3,
                bias_across * 1e3,
                radial * 1e3,
                tangential * 1e3,
                reach,
                bearing,
                yaw,
            )
        )
    r = np.array(rows, float)
    corr = np.corrcoef(r[:, 1], r[:, 2])[0, 1]
    print(
        seed,
        "corr(across, bias across)",
        corr.round(2),
        "std across",
        r[:, 1].std().round(1),
        "std across-bias",
        (r[:, 1] - r[:, 2]).std().round(1),
    )
    print(
        seed,
        "radial p50/p90 |.|",
        np.percentile(abs(r[:, 3]), [50, 90]).round(1),
        "tangential",
        np.percentile(abs(r[:, 4]), [50, 90]).round(1),
    )
    print(seed, "mean radial", r[:, 3].mean().round(1), "mean tangential", r[:, 4].mean().round(1))
    print(
        seed,
        "corr(tan, bearing)",
        np.corrcoef(r[:, 4], r[:, 6])[0, 1].round(2),
        "corr(rad, range)",
        np.corrcoef(r[:, 3], r[:, 5])[0, 1].round(2),
        "corr(across, yaw)",
        np.corrcoef(r[:, 1], r[:, 7])[0, 1].round(2),
    )
    fails = r[:, 0] == 0
    print(seed, "fails (across, bias across, radial, tangential mm; A range m, bearing, yaw rad):")
    print(r[fails, 1:].round(2))
    print(seed, "bearing of A p5/p50/p95", np.percentile(r[:, 6], [5, 50, 95]).round(2))
