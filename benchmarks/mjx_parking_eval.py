"""Success figures of several trained MJX parking controllers on the same held-out scenes.

For each vector (a ``.npy`` or a folder with ``best.npy``) and each scene kind, runs whole episodes
(search, then parking) in ``--scenes`` scenes drawn from ``--seed`` and prints one JSON line (the
fields of ``wormjax evaluate`` plus ``params``, ``device`` and ``seconds``). One compile per scene
kind serves every vector.

Usage: python benchmarks/mjx_parking_eval.py VEC [VEC ...] [--scenes 100] [--seed 7]
       [--kinds parking avoidance] [--avoidance-seed 8]
"""

from __future__ import annotations

import argparse
import json
import time

import jax

from wormjax.experiments.runner import load_params_vector
from wormjax.tasks.parking.task import MjxParkingTask, evaluate_scenes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("params", nargs="+")
    parser.add_argument("--scenes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--avoidance-seed", type=int, default=8)
    parser.add_argument("--kinds", nargs="+", default=["parking", "avoidance"])
    args = parser.parse_args()
    task = MjxParkingTask.build(stage="mjx", scenes=1)
    device = jax.devices()[0]
    for kind in args.kinds:
        seed = args.seed if kind == "parking" else args.avoidance_seed
        for p in args.params:
            t0 = time.perf_counter()
            result = evaluate_scenes(task, load_params_vector(p), args.scenes, seed, scene=kind)
            result.update(
                params=p,
                device=f"{device.platform}:{getattr(device, 'device_kind', '')}",
                seconds=round(time.perf_counter() - t0, 1),
            )
            print(json.dumps(result), flush=True)


if __name__ == "__main__":
    main()
