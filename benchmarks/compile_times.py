"""jit compile time of each rollout: lower + compile, seconds (the first call's cost beyond running).

Rollouts: the legacy parking rollout of opt_1 (one particle; 1,024 on trailing axes), one memetic
round of the legacy experiment (population 256, 30 local steps), and the MJX closed loops of the
rover and the arm with their bare-MJX baselines (``benchmarks/mjx_closed_loop.py``'s functions).
Prints a table and appends JSON lines to ``benchmarks/results.jsonl``.

Usage: python benchmarks/compile_times.py [--skip-mjx] [--batch 16] [--ticks 100]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import jax

from wormjax.experiments.config import ExperimentConfig, config_from_dict
from wormjax.experiments.runner import _initial_state, build_task
from wormjax.optim import memetic
from wormjax.tasks.legacy_parking import park_rollout


def _compile_s(fn, *args) -> float:
    t0 = time.perf_counter()
    fn.lower(*args).compile()
    return time.perf_counter() - t0


def _legacy() -> list[tuple[str, float]]:
    task = build_task(ExperimentConfig())
    rollout = jax.jit(lambda p: park_rollout(task.structure, p, task.schedule)[0])
    batched = jax.tree.map(lambda x: jax.numpy.repeat(x[:, None], 1024, axis=1), task.params)
    config = config_from_dict({"memetic": {"pop_size": 256, "local_steps": 30}})
    mc = config.memetic.optimizer_config()
    state = _initial_state(task, config)
    round_fn = jax.jit(lambda s: memetic.run_round(s, task.population_cost, mc))
    return [
        ("legacy park_rollout, 1 particle", _compile_s(rollout, task.params)),
        ("legacy park_rollout, 1024 particles", _compile_s(rollout, batched)),
        ("legacy memetic round, 256 x 30 local steps", _compile_s(round_fn, state)),
    ]


def _mjx(batch: int, ticks: int) -> list[tuple[str, float]]:
    from mjx_closed_loop import arm_loops, rover_loops

    rows = []
    for robot, loops in (("rover", rover_loops), ("arm", arm_loops)):
        _, inputs, fns = loops(batch, ticks)
        for impl, fn in fns:
            rows.append(
                (f"MJX {robot} {impl}, batch {batch}, {ticks} ticks", _compile_s(fn, inputs))
            )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-mjx", action="store_true")
    parser.add_argument("--batch", type=int, default=16)
    parser.add_argument("--ticks", type=int, default=100)
    parser.add_argument("--out", default=str(Path(__file__).with_name("results.jsonl")))
    args = parser.parse_args()
    device = jax.devices()[0]
    name = f"{device.platform}:{getattr(device, 'device_kind', '')}"
    print(f"compile times, {name}, jax {jax.__version__}")
    rows = _legacy() + ([] if args.skip_mjx else _mjx(args.batch, args.ticks))
    with open(args.out, "a", encoding="utf-8") as f:
        for what, seconds in rows:
            print(f"{what:<55} {seconds:7.2f} s", flush=True)
            line = {"benchmark": "compile_times", "rollout": what, "compile_s": seconds,
                    "device": name, "jax": jax.__version__}  # fmt: skip
            f.write(json.dumps(line) + "\n")


if __name__ == "__main__":
    main()
