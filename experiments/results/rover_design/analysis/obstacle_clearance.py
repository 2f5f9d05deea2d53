"""Development-seed analysis of the avoidance obstacle's clearance: the trained vector's
``min_obstacle_clearance_m`` (the footprint's smallest separation from the obstacle alone) in the
50 avoidance scenes of the test stream of seeds 901-903 (C engine; the first 25 scenes of each
take the obstacle away after 5 s, the others leave it). Usage: python
experiments/results/rover_design/analysis/obstacle_clearance.py ; its output is
obstacle_clearance.txt beside it."""

from pathlib import Path

import numpy as np

from wormjax.tasks.rover import env as rv
from wormjax.tasks.rover.episodes import run_avoidance
from wormjax.tasks.rover.street import TEST_RANGES, draw_scenes, scene_key
from wormjax.tasks.rover.task import RoverParkingTask

ROOT = Path(__file__).resolve().parents[4]
task = RoverParkingTask.build(scenes=1)
x = np.load(ROOT / "experiments/results/mjx_parking/best.npy")
for seed in (901, 902, 903):
    scenes = draw_scenes(scene_key(seed, "test"), 50, TEST_RANGES, rv.CTRL_DT_S)
    m = run_avoidance(TEST_RANGES, task.policy(x), scenes, "mujoco")
    c, ok = m["min_obstacle_clearance_m"], ~m["contact"]
    for label, sel in (("removed after 5 s", m["removed"] & ok), ("stays", ~m["removed"] & ok)):
        lo, hi = np.percentile(c[sel], [0, 100]) * 100
        print(
            f"seed {seed}, obstacle {label}, no collision ({sel.sum()} scenes): {lo:.1f}-{hi:.1f} cm"
        )
    print(
        f"seed {seed}: collisions {int(m['contact'].sum())}, under 5 cm {int((c < 0.05).sum())} of 50"
    )
