"""Dev-seed check of where the arm lets go (docs/mjx_arm.md): the shipped 5-edge vector carried
over to the grasp_holds design at the default hold weight, 200 C-engine scenes of development
seed 558: at the tick the ``release`` command first becomes active, the grip point's horizontal
distance from B and its height, then the grip's closest approach to B, and the cube's final
distance from B, for the placed and the failed episodes (medians, 10th and 90th percentiles, mm).
Usage: python experiments/results/mjx_arm/analysis/release_point.py ; its output is
release_point.txt."""

import numpy as np
from dev_seeds import hold_task

task = hold_task()
x = task.initial_vector()
release = task.controller.structure.names.index("release")
scenes = task.test_scenes(200, 558)
m, rec = task.episodes(x, scenes, "mujoco", record=True)
rows = {True: [], False: []}
for i in range(200):
    active = np.flatnonzero(rec["v_mv"][i][:, release] > -40.0)
    if not active.size:
        continue
    t, b, grip = active[0], np.asarray(scenes.place_b[i]), rec["grip"][i]
    off = np.linalg.norm(grip[:, :2] - b[:2], axis=1)
    cube = np.linalg.norm(rec["obj"][i][-1, :2] - b[:2])
    rows[bool(m["success"][i])].append((off[t], grip[t, 2], off[t:].min(), cube))
for placed, label in ((True, "placed"), (False, "failed")):
    r = 1000 * np.array(rows[placed])
    q = lambda k: np.percentile(r[:, k], [50, 10, 90]).round(1).tolist()  # noqa: E731
    print(
        f"seed 558, {label} ({len(r)} episodes with a release): grip from B at the release "
        f"{q(0)} mm, {q(1)} mm up; closest after {q(2)} mm; cube's final distance {q(3)} mm"
    )
