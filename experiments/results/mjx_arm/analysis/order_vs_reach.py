"""Dev-seed analysis of where the arm's command-order failures lie: the shipped vector's episodes
and the scripted inverse-kinematics reference's (:mod:`wormjax.tasks.arm.scripted`) binned by the
horizontal distance of A from the base (scenes reach 0.16-0.36 m, :data:`MAX_REACH_M`), and the
failures against the scene's other factors (the cube's yaw, mass and friction, the camera bias);
per bin, where the grip point is when the fingers close (beyond or short of the cube, above it).
Usage: python experiments/results/mjx_arm/analysis/order_vs_reach.py VECTOR.npy SEED N SIMULATOR... ;
its output on dev seeds 558 and 559 is order_vs_reach.txt for the 4-wider vector
(stages/4-wider/best.npy) and order_vs_reach_edge.txt for the edge stage's (shipped, best.npy)."""

import dataclasses
import sys

import jax
import numpy as np

from wormjax.tasks.arm.env import fold_yaw, obs_index
from wormjax.tasks.arm.episodes import run_episodes
from wormjax.tasks.arm.scenes import MAX_REACH_M
from wormjax.tasks.arm.scripted import scripted_policy
from wormjax.tasks.arm.task import MjxArmTask, command_order_ok

EDGES_M = (0.16, 0.26, 0.28, 0.30, 0.32, 0.34, MAX_REACH_M)

full = np.load(sys.argv[1])
seed, n, simulators = int(sys.argv[2]), int(sys.argv[3]), sys.argv[4:]
task = MjxArmTask.build("kinematic", scenes=1, base=full)
scenes = task.test_scenes(n, seed)
s = jax.tree.map(np.asarray, dataclasses.replace(scenes, noise_key=None))
r = np.hypot(s.place_a[:, 0], s.place_a[:, 1])
print(f"# seed {seed}, {n} test scenes, vector {sys.argv[1]}")
for sim in simulators:
    m, rec = task.episodes(task.initial_vector(), scenes, sim, record=True)
    order = np.array([command_order_ok(task.controller, v) for v in rec["v_mv"]])
    ref = None
    if sim != "surrogate":  # the reference runs in the physics only
        ref = run_episodes(task.env, scripted_policy(), scenes, sim)[0]["success"]
    # at the fingers' closing (opening below 16 mm; else the end): the grip point's distance from
    # the base minus the cube's (+: beyond it, m) and its height above the cube's centre, m
    opening = rec["obs"][..., obs_index("gripper_opening")]
    t_close = np.array([int(np.argmax(o < 0.016)) if (o < 0.016).any() else -1 for o in opening])
    grip = rec["grip"][np.arange(n), t_close]
    obj = rec["obj"][np.arange(n), t_close]
    beyond = np.hypot(grip[:, 0], grip[:, 1]) - np.hypot(obj[:, 0], obj[:, 1])
    above = grip[:, 2] - obj[:, 2]
    head = f"{sim}: network placed {m['success'].mean():.3f}, in order {order.mean():.3f}"
    print(head + (f"; scripted reference placed {ref.mean():.3f}" if ref is not None else ""))
    for lo, hi in zip(EDGES_M, EDGES_M[1:]):
        sel = (r >= lo) & (r < hi) if hi < MAX_REACH_M else (r >= lo)
        if not sel.any():
            continue
        line = (f"  A at {lo:.2f}-{hi:.2f} m: {sel.sum():3d} scenes, network placed "
                f"{m['success'][sel].mean():.2f}, order failures {int((~order[sel]).sum()):2d} "
                f"({(~order[sel]).mean():.2f}); at closing the grip beyond the cube by "
                f"{1e3 * np.median(beyond[sel]):+.0f} mm, above it by {1e3 * np.median(above[sel]):+.0f} mm "
                "(medians)")  # fmt: skip
        print(line + (f", reference placed {ref[sel].mean():.2f}" if ref is not None else ""))
    yaw = np.abs(np.degrees(np.asarray(fold_yaw(s.yaw))))
    for name, v in (("A's distance, m", r), ("|folded yaw|, deg", yaw), ("mass factor", s.mass),
                    ("friction factor", s.friction),
                    ("|camera bias|, mm", 1e3 * np.abs(s.bias_a[:, :2]).max(axis=1))):  # fmt: skip
        print(
            f"  {name:18s} in order: mean {v[order].mean():.3f} | order failed: mean "
            f"{v[~order].mean():.3f}"
        )
