"""Development record of the rear sonars' hold of the arc (``wormjax.tasks.rover.controller``):
``--pull-mv``, where a rear sonar's inhibition of ``t_pulled`` would be half on (a fixed synapse
this script adds, :func:`with_pull_block`; ``none``: absent, as in the controller), and
``ARC_IN_BLOCK_MV``, where its excitation of the relay that stops ``arc_in``'s turn is half on; with the P3-AT's rear transducers where ARIA's ``p3at.p`` has them, the avoidance
obstacle appearing when the rover backs up fast and straight in free space
(``wormjax.tasks.rover.env``: ``BACKING_MPS``, ``STRAIGHT_RADPS``, ``OBSTACLE_FREE_M``) and the
odometry's zero-velocity update (``wormjax.tasks.rover.sensors.STANDING_M_PER_S``).
For the shipped trained vector and the design's weights, on MuJoCo's C engine, parking and
avoidance scenes of the test stream of development seeds (never reported as held out). Appends
one JSON line a (vector, variant, seed) to rear_sonars.jsonl beside this file.

    python experiments/results/rover_design/analysis/rear_sonars.py --pull-mv none -64 \\
        --block-mv -35 -55 --seeds 901 902
"""

import argparse
import dataclasses
import json
import sys
from pathlib import Path

from blocked_deep import dev_scene_arguments, dev_vectors

from wormjax.circuit.circuit import SynapseType
from wormjax.design import inhibition
from wormjax.tasks.evaluation import run_record
from wormjax.tasks.rover import controller as RC
from wormjax.tasks.rover import env as rv
from wormjax.tasks.rover import sensors
from wormjax.tasks.rover.episodes import avoidance_summary, run_avoidance
from wormjax.tasks.rover.street import TEST_RANGES, draw_scenes, scene_key
from wormjax.tasks.rover.task import RoverParkingTask

HERE = Path(__file__).resolve().parent


def _mv(text: str) -> float | None:
    return None if text == "none" else float(text)


def with_pull_block(pull_mv: float | None):
    """The controller with each rear sonar inhibiting ``t_pulled`` (weight 2, half on at
    ``pull_mv``, slope 1 /mV; fixed), so that ``arc_in`` does not start while something is close
    behind; None: the controller as it is."""
    c = RC.rover_circuit()
    if pull_mv is None:
        return RC.make_rover_controller(c)
    n = c.n_synapses
    for side in ("left", "right"):
        reason = "blocked behind before the arc, arc_in waits"
        c = inhibition(c, f"sonar_{side}", "t_pulled", 2.0, rule=4, reason=reason)
        c = c.shape_synapse(f"sonar_{side}", "t_pulled", SynapseType.INHIBITORY, pull_mv, 1.0)
    fixed = [
        dataclasses.replace(s, trainable=frozenset()) if i >= n else s
        for i, s in enumerate(c.synapses)
    ]
    return RC.make_rover_controller(c.with_synapses(fixed))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--pull-mv", type=_mv, nargs="+", default=[None])
    p.add_argument("--block-mv", type=float, nargs="+", default=[RC.ARC_IN_BLOCK_MV])
    dev_scene_arguments(p, (901, 902))
    args = p.parse_args(argv)
    base = RoverParkingTask.build(scenes=1)
    vectors = dev_vectors(base)
    default_block = RC.ARC_IN_BLOCK_MV
    command = "python experiments/results/rover_design/analysis/rear_sonars.py " + " ".join(
        argv if argv is not None else sys.argv[1:]
    )
    try:
        for which in args.params:
            name, x = vectors[which]
            for pull_mv in args.pull_mv:
                for block_mv in args.block_mv:
                    RC.ARC_IN_BLOCK_MV = block_mv  # read when the circuit is built
                    task = dataclasses.replace(base, controller=with_pull_block(pull_mv))
                    for seed in args.seeds:
                        key = scene_key(seed, "test")
                        park = draw_scenes(key, args.scenes, TEST_RANGES, rv.CTRL_DT_S)
                        m = task.scene_metrics(x, park, "mujoco")
                        av = draw_scenes(key, args.avoidance_scenes, TEST_RANGES, rv.CTRL_DT_S)
                        a = avoidance_summary(
                            run_avoidance(TEST_RANGES, task.policy(x), av, "mujoco"), TEST_RANGES
                        )
                        row = {
                            "analysis": "rear_sonars",
                            "params": name,
                            "sonars": "p3at.p rear ring, 10 and 30 deg",
                            "obstacle_appears": {
                                n: getattr(rv, n)
                                for n in ("BACKING_MPS", "STRAIGHT_RADPS", "OBSTACLE_FREE_M")
                            },
                            "standing_m_per_s": sensors.STANDING_M_PER_S,
                            "centred_rad": RC.CENTRED_RAD,
                            "blocked_pull_mv": pull_mv,
                            "arc_in_block_mv": block_mv,
                            "seed": seed,
                            "split": "test (development seed)",
                            "simulator": "mujoco",
                            "parking_scenes": args.scenes,
                            "parked": float(m["parked"].mean()),
                            "collision_rate": float(m["contact"].mean()),
                            "mean_position_error_m": float(m["position_error_m"].mean()),
                            "avoidance_scenes": args.avoidance_scenes,
                            "stopped_rate": a["stopped_rate"],
                            "parked_after_removal_rate": a["parked_after_removal_rate"],
                            "avoidance_collision_rate": a["collision_rate"],
                            "min_obstacle_clearance_m": a["min_obstacle_clearance_m"],
                            "command": command,
                            **run_record(),
                        }
                        print(json.dumps(row), flush=True)
                        with open(HERE / "rear_sonars.jsonl", "a") as f:
                            f.write(json.dumps(row) + "\n")
    finally:
        RC.ARC_IN_BLOCK_MV = default_block


if __name__ == "__main__":
    main()
