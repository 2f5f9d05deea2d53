"""Development record of the arc's start (``wormjax.tasks.rover.controller``): ``pull_up``
backs up to x = ``ARC_START_X_M`` + ``ARC_START_SLOPE`` y (target frame) before ``arc_in``, or,
flagged more than ``ARC_START_TOL_M`` short of it, drives forward to it (``PULL_FORWARD``); this
varies the three (``--tol -1``: no forward pull, the arc starts where a rover short of the start
was flagged, as before 2026-12-18 morning). For the shipped trained vector and the design's
weights, on MuJoCo's C engine, parking and avoidance scenes of the test stream of development
seeds (never reported as held out); with ``--noise-std``, parking scenes under Gaussian noise on
every trainable weight (the draws of benchmarks/rover_controller.py --noise-seed 0) instead.
Appends one JSON line a (vector, variant, seed, draw) to pull_up_reverse.jsonl beside this file.

    python experiments/results/rover_design/analysis/pull_up_reverse.py --x0 0.2 0.35 \\
        --slope 0.2 --seeds 904 905
    python experiments/results/rover_design/analysis/pull_up_reverse.py --tol -1 0.03 \\
        --seeds 901 --noise-std 0.02 --noise-draws 5 --params trained
"""

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np
from blocked_deep import dev_scene_arguments, dev_vectors

from wormjax.tasks.evaluation import run_record
from wormjax.tasks.rover import controller as RC
from wormjax.tasks.rover import env as rv
from wormjax.tasks.rover.episodes import avoidance_summary, run_avoidance
from wormjax.tasks.rover.street import TEST_RANGES, draw_scenes, scene_key
from wormjax.tasks.rover.task import RoverParkingTask

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[3]
TRAINED = "experiments/results/mjx_parking"
PULL_AT_REST = {"ARC_START_TOL_M": 1e3, "PULL_FORWARD_SCALE_M": 1e6}
"""Controller constants that leave ``pull_up``'s forward pull at rest: a tolerance of 1 km and a
1000 km scale leave q_off_start = the signed distance ahead and short_of_start at 0."""


def relay_synapses(circuit) -> str:
    """The synapses onto and from the arc_in relay, one line each (the record's own account)."""
    name = [n.name for n in circuit.neurons]
    rows = set()
    for s in circuit.synapses:
        pre, post = name[s.pre], name[s.post]
        if RC.BLOCKED_ARC_IN in (pre, post):
            pre = "a command" if pre in (*RC.PRIMITIVES, "search") else pre
            rows.add(
                f"{pre} -> {post}: w {s.w:g}, half on at {s.mu_mv:g} mV, slope {s.sigma_per_mv:g}"
            )
    return "; ".join(sorted(rows))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--x0", type=float, nargs="+", default=[RC.ARC_START_X_M])
    p.add_argument("--slope", type=float, nargs="+", default=[RC.ARC_START_SLOPE])
    p.add_argument("--block-mv", type=float, nargs="+", default=[RC.ARC_IN_BLOCK_MV])
    p.add_argument(
        "--tol", type=float, nargs="+", default=[RC.ARC_START_TOL_M], help="-1: no forward pull"
    )
    p.add_argument("--noise-std", type=float, default=0.0)
    p.add_argument("--noise-draws", type=int, default=1)
    dev_scene_arguments(p, (904, 905))
    args = p.parse_args(argv)
    base = RoverParkingTask.build(scenes=1)
    vectors = dev_vectors(base)
    names = "ARC_START_X_M", "ARC_START_SLOPE", "ARC_IN_BLOCK_MV", "ARC_START_TOL_M"
    names += ("PULL_FORWARD_SCALE_M",)
    defaults = [getattr(RC, n) for n in names]
    command = "python experiments/results/rover_design/analysis/pull_up_reverse.py " + " ".join(
        argv if argv is not None else sys.argv[1:]
    )
    draws = args.noise_draws if args.noise_std else 1
    try:
        for which in args.params:
            name, x_clean = vectors[which]
            variants = [
                (a, b, k, t)
                for a in args.x0
                for b in args.slope
                for k in args.block_mv
                for t in args.tol
            ]
            for x0, slope, block_mv, tol in variants:
                # the sensors read the module's set points when the controller is traced
                pull = (tol, tol) if tol >= 0 else tuple(PULL_AT_REST.values())
                for n, v in zip(names, (x0, slope, block_mv, *pull), strict=True):
                    setattr(RC, n, v)
                task = dataclasses.replace(base, controller=RC.make_rover_controller())
                rng = np.random.default_rng(0)  # rover_controller.py --noise-seed 0
                for seed in args.seeds:
                    key = scene_key(seed, "test")
                    park = draw_scenes(key, args.scenes, TEST_RANGES, rv.CTRL_DT_S)
                    for draw in range(draws):
                        x = x_clean
                        if args.noise_std:
                            x = x_clean + rng.normal(0.0, args.noise_std, x_clean.shape)
                        m = task.scene_metrics(x, park, "mujoco")
                        row = {
                            "analysis": "pull_up_reverse",
                            "params": name,
                            "arc_start_x_m": x0,
                            "arc_start_slope": slope,
                            "arc_start_tol_m": tol if tol >= 0 else None,
                            "forward_pull": tol >= 0,
                            "arc_in_turn_stop": f"relay {RC.BLOCKED_ARC_IN}",
                            "arc_in_block_mv": block_mv,
                            "relay_synapses": relay_synapses(task.controller.circuit),
                            "seed": seed,
                            "split": "test (development seed)",
                            "simulator": "mujoco",
                            "noise_std": args.noise_std,
                            "noise_draw": draw if args.noise_std else None,
                            "parking_scenes": args.scenes,
                            "parked": float(m["parked"].mean()),
                            "collision_rate": float(m["contact"].mean()),
                            "mean_position_error_m": float(m["position_error_m"].mean()),
                        }
                        if not args.noise_std:
                            av = draw_scenes(key, args.avoidance_scenes, TEST_RANGES, rv.CTRL_DT_S)
                            runs = run_avoidance(TEST_RANGES, task.policy(x), av, "mujoco")
                            a = avoidance_summary(runs, TEST_RANGES)
                            row |= {
                                "avoidance_scenes": args.avoidance_scenes,
                                "avoidance_obstacle_from": "reversing",
                                "stopped_rate": a["stopped_rate"],
                                "parked_after_removal_rate": a["parked_after_removal_rate"],
                                "avoidance_collision_rate": a["collision_rate"],
                                "min_obstacle_clearance_m": a["min_obstacle_clearance_m"],
                            }
                        row |= {"command": command, **run_record()}
                        print(json.dumps(row), flush=True)
                        with open(HERE / "pull_up_reverse.jsonl", "a") as f:
                            f.write(json.dumps(row) + "\n")
    finally:
        for n, v in zip(names, defaults, strict=True):
            setattr(RC, n, v)


if __name__ == "__main__":
    main()
