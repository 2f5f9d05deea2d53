"""Dev-seed listing of the shipped arm controller's C-engine failures with A nearer than 0.26 m
from the base (their commands in order): where the cube was set down against B, and how high it
was carried. Usage: python experiments/results/mjx_arm/analysis/near_a_misses.py VECTOR.npy SEED... ;
its output for the edge stage's vector (best.npy) on dev seeds 558 and 559 is near_a_misses.txt."""

import sys

import numpy as np

from wormjax.tasks.arm.task import MjxArmTask

full = np.load(sys.argv[1])
task = MjxArmTask.build("kinematic", scenes=1, base=full)
for seed in map(int, sys.argv[2:]):
    scenes = task.test_scenes(200, seed)
    m, rec = task.episodes(task.initial_vector(), scenes, "mujoco", record=True)
    a, b = np.asarray(scenes.place_a), np.asarray(scenes.place_b)
    ra, rb = np.hypot(a[:, 0], a[:, 1]), np.hypot(b[:, 0], b[:, 1])
    near = ra < 0.26
    print(f"# seed {seed}: {int(near.sum())} of 200 scenes with A nearer than 0.26 m, "
          f"{int((near & ~m['success']).sum())} not placed")  # fmt: skip
    for i in np.flatnonzero(near & ~m["success"]):
        end = rec["obj"][i][-1]
        print(
            f"  scene {i:3d}: A {ra[i]:.3f} m, B {rb[i]:.3f} m from the base, |A-B| "
            f"{np.linalg.norm(a[i, :2] - b[i, :2]):.3f} m; set down {m['place_error_m'][i]:.3f} m "
            f"from B, cube minus B (x, y) ({end[0] - b[i, 0]:+.3f}, {end[1] - b[i, 1]:+.3f}) m "
            f"(A lies at +y); carried up to {rec['obj'][i][:, 2].max():.3f} m"
        )
