"""The trained rover controller (``experiments/mjx_parking.toml``) on the test scenes of a seed:
success, errors and wall time on MJX or MuJoCo's C engine, optionally with Gaussian noise of
standard deviation ``--noise-std`` added to every trainable weight (``--noise-draws`` vectors, each
on its own scenes' slice: scene i gets draw i mod draws). Appends one JSON line to
``experiments/results/mjx_parking/eval.jsonl`` (device, versions, seed).

    python benchmarks/rover_controller.py --params experiments/results/mjx_parking --scenes 200 \\
        --seed 20261219 --simulator mujoco
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import jax
import numpy as np
from records import append_record, non_negative_float, positive_int

from wormjax.tasks.base import load_params_vector
from wormjax.tasks.evaluation import run_record
from wormjax.tasks.rover import env as rv
from wormjax.tasks.rover.episodes import (
    SCENE_KINDS,
    SIMULATORS,
    avoidance_summary,
    run_avoidance,
    summary,
)
from wormjax.tasks.rover.street import TEST_RANGES, TRAIN_RANGES, draw_scenes, scene_key
from wormjax.tasks.rover.task import RoverParkingTask, write_per_scene

OUT = Path(__file__).resolve().parents[1] / "experiments" / "results" / "mjx_parking" / "eval.jsonl"


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--params",
        required=True,
        help="a results folder with best.npy, a .npy, or 'design' (the design's own weights)",
    )
    p.add_argument("--scenes", type=positive_int, default=200)
    p.add_argument("--seed", type=int, required=True, help="scene seed (test: never a dev seed)")
    p.add_argument("--split", choices=("train", "test"), default="test")
    p.add_argument("--simulator", choices=SIMULATORS, default="mjx")
    p.add_argument("--scene", choices=SCENE_KINDS, default="parking")
    p.add_argument("--noise-std", type=non_negative_float, default=0.0)
    p.add_argument("--noise-draws", type=positive_int, default=10)
    p.add_argument("--noise-seed", type=int, default=0)
    p.add_argument("--per-scene", help="write one JSON line a scene")
    p.add_argument("--out", default=str(OUT))
    args = p.parse_args(argv)

    task = RoverParkingTask.build(scenes=1)
    if args.params == "design":
        x = np.asarray(task.initial_vector(), np.float32)
    else:
        x = np.asarray(load_params_vector(args.params), np.float32)
    if x.shape != (task.dim,):
        raise SystemExit(f"{args.params}: a vector of {x.shape}, the controller has {task.dim}")
    if args.noise_std and args.scene != "parking":
        raise SystemExit("--noise-std is for parking scenes")
    ranges = TEST_RANGES if args.split == "test" else TRAIN_RANGES
    scenes = draw_scenes(scene_key(args.seed, args.split), args.scenes, ranges, rv.CTRL_DT_S)
    t0 = time.perf_counter()
    if args.scene == "avoidance":
        metrics = run_avoidance(ranges, task.policy(x), scenes, args.simulator)
        figures = avoidance_summary(metrics, ranges)
    else:
        rng = np.random.default_rng(args.noise_seed)
        draws = args.noise_draws if args.noise_std else 1
        parts = []
        for d in range(draws):
            idx = np.arange(d, args.scenes, draws)
            if idx.size == 0:
                continue
            noisy = x + rng.normal(0.0, args.noise_std, x.shape) if args.noise_std else x
            part = jax.tree.map(lambda a, idx=idx: a[idx], scenes)
            parts.append((idx, task.scene_metrics(np.clip(noisy, 0.0, None), part, args.simulator)))
        order = np.argsort(np.concatenate([i for i, _ in parts]))
        metrics = {k: np.concatenate([m[k] for _, m in parts])[order] for k in parts[0][1]}
        figures = summary(metrics, ranges)
    if args.per_scene:
        write_per_scene(args.per_scene, metrics)
    result = {"seed": args.seed, "split": args.split, "scene": args.scene,
              "simulator": args.simulator, **figures}  # fmt: skip
    result.update(
        benchmark="rover_controller",
        params=str(args.params),
        noise_std=args.noise_std,
        noise_draws=args.noise_draws if args.noise_std else 0,
        noise_seed=args.noise_seed if args.noise_std else None,
        neurons=task.controller.circuit.n_neurons,
        trainable=task.dim,
        wall_s=round(time.perf_counter() - t0, 2),
        command="python benchmarks/rover_controller.py " + " ".join(argv or sys.argv[1:]),
        **run_record(),
    )
    print(append_record(args.out, result))
    return result


if __name__ == "__main__":
    main()
