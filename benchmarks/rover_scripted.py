"""The scripted parking controller (wormjax.tasks.rover.scripted) on the test scenes of a seed:
success and errors on MJX or MuJoCo's C engine, and the wall time. Appends one JSON line to
``experiments/results/rover_scripted/results.jsonl`` (device, versions, seed).

    python benchmarks/rover_scripted.py --scenes 200 --seed 20261217 --simulator mujoco
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import jax
import numpy as np
from records import non_negative_int, positive_int

from wormjax.tasks.evaluation import run_record
from wormjax.tasks.rover import env as rv
from wormjax.tasks.rover.episodes import (
    AVOIDANCE_EPISODE_TICKS,
    EPISODE_TICKS,
    SCENE_KINDS,
    SIMULATORS,
    avoidance_summary,
    run_avoidance,
    run_episodes,
    summary,
)
from wormjax.tasks.rover.scripted import SCRIPT, scripted_policy
from wormjax.tasks.rover.street import TEST_RANGES, TRAIN_RANGES, draw_scenes, scene_key

OUT = Path(__file__).resolve().parents[1] / "experiments" / "results" / "rover_scripted"


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenes", type=positive_int, default=200)
    p.add_argument("--seed", type=int, default=20261217)
    p.add_argument("--split", choices=("train", "test"), default="test")
    p.add_argument("--simulator", choices=SIMULATORS, default="mujoco")
    p.add_argument("--scene", choices=SCENE_KINDS, default="parking")
    p.add_argument(
        "--ticks", type=positive_int, default=None, help="default: the scene kind's episode length"
    )
    p.add_argument(
        "--chunk", type=non_negative_int, default=0, help="scenes a batch (0: all at once)"
    )
    p.add_argument(
        "--out", default=str(OUT / "results.jsonl"), help='JSONL to append to ("": none)'
    )
    p.add_argument("--per-scene", type=Path, default=None)
    args = p.parse_args(argv)
    ranges = TEST_RANGES if args.split == "test" else TRAIN_RANGES
    env = rv.make_env(ranges)
    scenes = draw_scenes(scene_key(args.seed, args.split), args.scenes, ranges, rv.CTRL_DT_S)
    policy = scripted_policy(SCRIPT)
    chunk = args.chunk or args.scenes
    t0 = time.perf_counter()
    if args.scene == "avoidance":
        ticks = args.ticks or AVOIDANCE_EPISODE_TICKS
        metrics = run_avoidance(ranges, policy, scenes, args.simulator, ticks)
        figures = avoidance_summary(metrics, ranges)
    else:
        ticks = args.ticks or EPISODE_TICKS
        parts = []
        for lo in range(0, args.scenes, chunk):
            part = jax.tree.map(lambda a: a[lo : lo + chunk], scenes)
            parts.append(run_episodes(env, policy, part, args.simulator, ticks)[0])
        metrics = {k: np.concatenate([m[k] for m in parts]) for k in parts[0]}
        figures = summary(metrics, ranges)
    wall = time.perf_counter() - t0
    rec = {
        "what": "scripted parking controller",
        "command": "python benchmarks/rover_scripted.py "
        f"--scenes {args.scenes} --seed {args.seed} --split {args.split} "
        f"--simulator {args.simulator} --scene {args.scene} --ticks {ticks}",
        "seed": args.seed,
        "split": args.split,
        "scene": args.scene,
        "simulator": args.simulator,
        "ticks": ticks,
        "wall_s_with_compile": round(wall, 2),
        **figures,
        "failed_scenes": [int(i) for i in np.flatnonzero(~metrics["parked"])],
        **run_record(),
    }
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        with open(args.out, "a") as f:
            f.write(json.dumps(rec) + "\n")
    if args.per_scene:
        with open(args.per_scene, "w") as f:
            for i in range(args.scenes):
                f.write(json.dumps({k: float(v[i]) for k, v in metrics.items()}) + "\n")
    print(json.dumps(rec))
    return rec


if __name__ == "__main__":
    main()
