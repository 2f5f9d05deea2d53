"""Time to reach a target cost in the legacy parking experiment, over several seeds.

Runs the memetic search of ``experiments/legacy_parking.toml`` (with ``--set`` overrides) from random
weights for each seed and prints: compile time, search time until the best cost first reaches the
target (or "-" if it does not within the limit), and the best cost at the limit. Appends JSON lines to
``benchmarks/results.jsonl``.

Usage: python benchmarks/legacy_parking.py [--seeds 0 1 2 3 4] [--limit-s 60] [--target 0.0845]
       [--set memetic.pop_size=2048 ...] [--host-devices 2 --set experiment.devices=2 [--gloo]]
"""

from __future__ import annotations

import argparse
import json
import socket
import time
from pathlib import Path

import jax
import numpy as np

from wormjax.experiments.config import load_config
from wormjax.experiments.runner import _initial_state, build_task, compile_memetic_round
from wormjax.optim.sharding import one_cpu_device_per_core

CONFIG = Path(__file__).parent.parent / "experiments" / "legacy_parking.toml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--limit-s", type=float, default=60.0)
    parser.add_argument("--target", type=float, default=0.0845)
    parser.add_argument("--set", action="append", default=[])
    parser.add_argument("--out", default=str(Path(__file__).with_name("results.jsonl")))
    parser.add_argument("--label", default="")
    parser.add_argument(
        "--host-devices",
        type=int,
        default=0,
        help="CPU: split into this many host devices (use with --set experiment.devices=N)",
    )
    parser.add_argument(
        "--gloo",
        action="store_true",
        help="CPU: gloo collectives (one-process jax.distributed) instead of XLA's in-process ones",
    )
    args = parser.parse_args()
    if args.host_devices:  # before JAX creates its backends
        one_cpu_device_per_core(args.host_devices)
    if args.gloo:
        with socket.socket() as s:
            s.bind(("localhost", 0))
            port = s.getsockname()[1]
        jax.config.update("jax_cpu_collectives_implementation", "gloo")
        jax.distributed.initialize(f"localhost:{port}", num_processes=1, process_id=0)
    device = jax.devices()[0]
    machine = f"{device.platform}:{getattr(device, 'device_kind', '')}, jax {jax.__version__}"
    print(f"legacy parking from random weights, {machine}, overrides {args.set}")
    print(
        f"{'seed':>4} {'compile s':>9} {'to target s':>11} {'best@limit':>10} {'rounds':>6} {'evals/s':>8}"
    )
    rows = []
    for seed in args.seeds:
        cfg = load_config(CONFIG, args.set + [f"experiment.seed={seed}"])
        task = build_task(cfg)
        t0 = time.perf_counter()
        state, step = compile_memetic_round(task, _initial_state(task, cfg), cfg)
        compile_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        hit = None
        while time.perf_counter() - t0 < args.limit_s:
            state = step(state)
            best = float(state.best_cost)  # waits for the round: every round, not only to the hit
            if hit is None and best <= args.target:
                hit = time.perf_counter() - t0
        search_s = time.perf_counter() - t0
        rate = int(state.n_evaluations) / search_s
        row = {
            "bench": "legacy_parking",
            "seed": seed,
            "compile_s": compile_s,
            "to_target_s": hit,
            "best_at_limit": float(state.best_cost),
            "limit_s": args.limit_s,
            "rounds": int(state.round),
            "evals_per_s": rate,
            "overrides": args.set,
            "machine": machine,
            "label": args.label,
        }
        rows.append(row)
        print(
            f"{seed:>4} {compile_s:>9.2f} {('-' if hit is None else f'{hit:.2f}'):>11} "
            f"{row['best_at_limit']:>10.4f} {row['rounds']:>6} {rate:>8.0f}",
            flush=True,
        )
    hits = [r["to_target_s"] for r in rows if r["to_target_s"] is not None]
    print(
        f"reached the target in {len(hits)}/{len(rows)} seeds; median time to target "
        f"{np.median(hits) if len(hits) == len(rows) else float('nan'):.2f} s"
    )
    with open(args.out, "a") as f:
        for r in rows:
            f.write(json.dumps(r) + "\n")


if __name__ == "__main__":
    main()
