"""Development record of the rear sonars' pathways (``wormjax.tasks.rover.controller``):
``BLOCKED_DEEP_W``, the weight of a blocked sonar's excitation of ``t_deep`` (0: absent);
``BLOCKED_TURN_MV``, where its inhibition of the rear aim's turns is half on; and
``SONAR_STOP_SLOPE_PER_MV``, the slope of its inhibition of ``backward``. For the shipped trained
vector and the design's weights, on MuJoCo's C engine, 100 parking and 50 avoidance scenes of the test stream of development seeds (never
reported as held out). Appends one JSON line a (vector, variant, seed) to blocked_deep.jsonl
beside this file.

    python experiments/results/rover_design/analysis/blocked_deep.py --deep-w 0 0.5 1 --turn-mv -40
    python experiments/results/rover_design/analysis/blocked_deep.py --deep-w 0.5 \\
        --turn-mv -40 -35 -30 -25 --seeds 901 902 903 --params trained
    python experiments/results/rover_design/analysis/blocked_deep.py --deep-w 0.5 1 --turn-mv -30 \\
        --stop-slope 0.25 1 --seeds 901 902 903 --params trained
"""

import argparse
import dataclasses
import json
import sys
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
TRAINED = "experiments/results/mjx_parking"


def dev_vectors(base: RoverParkingTask) -> dict:
    """``--params`` choices: (record name, vector) of the shipped trained vector and the design's."""
    return {
        "trained": (TRAINED, np.load(ROOT / TRAINED / "best.npy")),
        "design": ("design", np.asarray(base.initial_vector())),
    }


def dev_scene_arguments(p: argparse.ArgumentParser, seeds: tuple[int, ...]) -> None:
    """The development scripts' shared options: ``--seeds`` (default ``seeds``), ``--scenes``
    (parking, 200), ``--avoidance-scenes`` (50) and ``--params`` (:func:`dev_vectors`' keys)."""
    p.add_argument("--seeds", type=int, nargs="+", default=list(seeds))
    p.add_argument("--scenes", type=int, default=200)
    p.add_argument("--avoidance-scenes", type=int, default=50)
    p.add_argument(
        "--params", nargs="+", choices=("trained", "design"), default=["trained", "design"]
    )


def with_variant(deep_w: float, turn_mv: float, stop_slope: float):
    """The controller with the sonar -> t_deep weight ``deep_w``, the sonar -> aim inhibition
    half on at ``turn_mv`` and the sonar -> backward inhibition's slope ``stop_slope`` (1/mV)."""
    c = RC.rover_circuit()
    out = []
    for s in c.synapses:
        pre, post = c.neurons[s.pre].name, c.neurons[s.post].name
        if pre.startswith("sonar_") and post == "t_deep" and s.kind == SynapseType.EXCITATORY:
            s = dataclasses.replace(s, w=deep_w)
        if pre.startswith("sonar_") and post in RC._BLOCKED_TURNS:
            s = dataclasses.replace(s, mu_mv=turn_mv)
        if pre.startswith("sonar_") and post == "backward":
            s = dataclasses.replace(s, sigma_per_mv=stop_slope)
        out.append(s)
    return RC.make_rover_controller(c.with_synapses(out))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--deep-w", type=float, nargs="+", default=[RC.BLOCKED_DEEP_W])
    p.add_argument("--turn-mv", type=float, nargs="+", default=[RC.BLOCKED_TURN_MV])
    p.add_argument("--stop-slope", type=float, nargs="+", default=[RC.SONAR_STOP_SLOPE_PER_MV])
    p.add_argument("--seeds", type=int, nargs="+", default=[901, 902])
    p.add_argument(
        "--params", nargs="+", choices=("trained", "design"), default=["trained", "design"]
    )
    args = p.parse_args(argv)
    base = RoverParkingTask.build(scenes=1)
    vectors = dev_vectors(base)
    for which in args.params:
        name, x = vectors[which]
        variants = [
            (w, mv, sl) for w in args.deep_w for mv in args.turn_mv for sl in args.stop_slope
        ]
        for deep_w, turn_mv, stop_slope in variants:
            controller = with_variant(deep_w, turn_mv, stop_slope)
            task = dataclasses.replace(base, controller=controller)
            for seed in args.seeds:
                park = draw_scenes(scene_key(seed, "test"), 100, TEST_RANGES, rv.CTRL_DT_S)
                m = task.scene_metrics(x, park, "mujoco")
                av = draw_scenes(scene_key(seed, "test"), 50, TEST_RANGES, rv.CTRL_DT_S)
                metrics = run_avoidance(TEST_RANGES, task.policy(x), av, "mujoco")
                a = avoidance_summary(metrics, TEST_RANGES)
                parked = m["parked"].astype(bool)
                turned = (m["heading_error_deg"] > 60) & (m["position_error_m"] < 0.1)
                row = {
                    "analysis": "blocked_deep",
                    "params": name,
                    "blocked_deep_w": deep_w,
                    "blocked_turn_mv": turn_mv,
                    "sonar_stop_slope_per_mv": stop_slope,
                    "seed": seed,
                    "split": "test (development seed)",
                    "simulator": "mujoco",
                    "parking_scenes": 100,
                    "parked": float(m["parked"].mean()),
                    "collision_rate": float(m["contact"].mean()),
                    "stalled_in_back_in": int((~parked & turned).sum()),
                    "avoidance_scenes": 50,
                    "stopped_rate": a["stopped_rate"],
                    "parked_after_removal_rate": a["parked_after_removal_rate"],
                    "avoidance_collision_rate": a["collision_rate"],
                    "min_obstacle_clearance_m": a["min_obstacle_clearance_m"],
                    "command": "python experiments/results/rover_design/analysis/blocked_deep.py "
                    + " ".join(argv if argv is not None else sys.argv[1:]),
                    **run_record(),
                }
                print(json.dumps(row), flush=True)
                with open(HERE / "blocked_deep.jsonl", "a") as f:
                    f.write(json.dumps(row) + "\n")


if __name__ == "__main__":
    main()
