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
import json
import time
from pathlib import Path

import jax
import numpy as np

from wormjax.tasks.base import EvalOptions, load_params_vector
from wormjax.tasks.evaluation import run_record
from wormjax.tasks.rover import env as rv
from wormjax.tasks.rover.episodes import SCENE_KINDS, SIMULATORS, summary
from wormjax.tasks.rover.street import TEST_RANGES, draw_scenes, scene_key
from wormjax.tasks.rover.task import RoverParkingTask, write_per_scene

OUT = Path(__file__).resolve().parents[1] / "experiments" / "results" / "mjx_parking" / "eval.jsonl"


def _positive(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text}")
    return value


def _non_negative_float(text: str) -> float:
    value = float(text)
    if not value >= 0.0:
        raise argparse.ArgumentTypeError(f"must be a number >= 0, got {text}")
    return value


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--params", required=True, help="a results folder with best.npy, or a .npy")
    p.add_argument("--scenes", type=_positive, default=200)
    p.add_argument("--seed", type=int, required=True, help="test-scene seed (never a dev seed)")
    p.add_argument("--simulator", choices=SIMULATORS, default="mjx")
    p.add_argument("--scene", choices=SCENE_KINDS, default="parking")
    p.add_argument("--noise-std", type=_non_negative_float, default=0.0)
    p.add_argument("--noise-draws", type=_positive, default=10)
    p.add_argument("--noise-seed", type=int, default=0)
    p.add_argument("--per-scene", help="write one JSON line a scene")
    p.add_argument("--out", default=str(OUT))
    args = p.parse_args(argv)

    x = np.asarray(load_params_vector(args.params), np.float32)
    task = RoverParkingTask.build(scenes=1)
    if x.shape != (task.dim,):
        raise SystemExit(f"{args.params}: a vector of {x.shape}, the controller has {task.dim}")
    t0 = time.perf_counter()
    if args.noise_std == 0.0 or args.scene != "parking":
        if args.noise_std:
            raise SystemExit("--noise-std is for parking scenes")
        options = EvalOptions(scene=args.scene, simulator=args.simulator, per_scene=args.per_scene)
        result = task.evaluate(x, args.scenes, args.seed, options)
    else:
        scenes = draw_scenes(scene_key(args.seed, "test"), args.scenes, TEST_RANGES, rv.CTRL_DT_S)
        rng = np.random.default_rng(args.noise_seed)
        parts = []
        for d in range(args.noise_draws):
            idx = np.arange(d, args.scenes, args.noise_draws)
            if idx.size == 0:
                continue
            noisy = np.clip(x + rng.normal(0.0, args.noise_std, x.shape), 0.0, None)
            part = jax.tree.map(lambda a: a[idx], scenes)
            parts.append((idx, task.scene_metrics(noisy.astype(np.float32), part, args.simulator)))
        order = np.concatenate([i for i, _ in parts])
        metrics = {
            k: np.concatenate([m[k] for _, m in parts])[np.argsort(order)] for k in parts[0][1]
        }
        if args.per_scene:
            write_per_scene(args.per_scene, metrics)
        result = {
            "seed": args.seed,
            "split": "test",
            "scene": "parking",
            "simulator": args.simulator,
            **summary(metrics, TEST_RANGES),
        }
    result.update(
        benchmark="rover_controller",
        params=str(args.params),
        noise_std=args.noise_std,
        noise_draws=args.noise_draws if args.noise_std else 0,
        noise_seed=args.noise_seed if args.noise_std else None,
        wall_s=round(time.perf_counter() - t0, 2),
        command="python benchmarks/rover_controller.py "
        + " ".join(argv or __import__("sys").argv[1:]),
        **run_record(),
    )
    line = json.dumps(result, separators=(",", ":"))
    print(line)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("a") as f:
        f.write(line + "\n")
    return result


if __name__ == "__main__":
    main()
