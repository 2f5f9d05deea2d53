"""Development record of the blocked-at-the-exit-line pathway (``BLOCKED_DEEP_W`` in
``wormjax.tasks.rover.controller``): its weight 0 (absent), 0.5 (shipped) and 1.0, for the
shipped trained vector and the design's weights, on MuJoCo's C engine, 100 parking and 50
avoidance scenes of the test stream of development seeds 901 and 902 (never reported as held
out). Appends one JSON line a (vector, weight, seed) to blocked_deep.jsonl beside this file.

    python experiments/results/rover_design/analysis/blocked_deep.py
"""

import dataclasses
import json
from pathlib import Path

import numpy as np

from wormjax.circuit.circuit import SynapseType
from wormjax.tasks.evaluation import run_record
from wormjax.tasks.rover import controller as RC
from wormjax.tasks.rover import env as rv
from wormjax.tasks.rover.episodes import avoidance_summary, run_avoidance
from wormjax.tasks.rover.street import TEST_RANGES, draw_scenes, scene_key
from wormjax.tasks.rover.task import RoverParkingTask

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[3]


def with_weight(w: float):
    c = RC.rover_circuit()
    out = []
    for s in c.synapses:
        pre, post = c.neurons[s.pre].name, c.neurons[s.post].name
        if post == "t_deep" and pre.startswith("sonar_") and s.kind == SynapseType.EXCITATORY:
            s = dataclasses.replace(s, w=w)
        out.append(s)
    return RC.make_rover_controller(c.with_synapses(out))


def main():
    base = RoverParkingTask.build(scenes=1)
    vectors = {
        "experiments/results/mjx_parking": np.load(
            ROOT / "experiments/results/mjx_parking/best.npy"
        ),
        "design": np.asarray(base.initial_vector()),
    }
    for name, x in vectors.items():
        for w in (0.0, RC.BLOCKED_DEEP_W, 1.0):
            task = dataclasses.replace(base, controller=with_weight(w))
            for seed in (901, 902):
                park = draw_scenes(scene_key(seed, "test"), 100, TEST_RANGES, rv.CTRL_DT_S)
                m = task.scene_metrics(x, park, "mujoco")
                av = draw_scenes(scene_key(seed, "test"), 50, TEST_RANGES, rv.CTRL_DT_S)
                a = avoidance_summary(
                    run_avoidance(TEST_RANGES, task.policy(x), av, "mujoco"), TEST_RANGES
                )
                stalled = (
                    (~m["parked"].astype(bool))
                    & (m["heading_error_deg"] > 60)
                    & (m["position_error_m"] < 0.1)
                )
                row = {
                    "analysis": "blocked_deep",
                    "params": name,
                    "blocked_deep_w": w,
                    "seed": seed,
                    "split": "test (development seed)",
                    "simulator": "mujoco",
                    "parking_scenes": 100,
                    "parked": float(m["parked"].mean()),
                    "collision_rate": float(m["contact"].mean()),
                    "stalled_in_back_in": int(stalled.sum()),
                    "avoidance_scenes": 50,
                    "stopped_rate": a["stopped_rate"],
                    "parked_after_removal_rate": a["parked_after_removal_rate"],
                    "avoidance_collision_rate": a["collision_rate"],
                    "command": "python experiments/results/rover_design/analysis/blocked_deep.py",
                    **run_record(),
                }
                print(json.dumps(row), flush=True)
                with open(HERE / "blocked_deep.jsonl", "a") as f:
                    f.write(json.dumps(row) + "\n")


if __name__ == "__main__":
    main()
