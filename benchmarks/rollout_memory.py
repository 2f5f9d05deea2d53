"""Memory of a legacy parking rollout against its horizon, with and without a recorded trajectory.

For each horizon and population size, compiles ``park_rollout`` and prints XLA's memory accounting of
the executable (``memory_analysis()``: working memory, output, arguments; see
:mod:`wormjax.legacy.memory`). Appends JSON lines to ``benchmarks/results.jsonl``. (Device peak
memory statistics on a GPU are not read yet.)

Usage: python benchmarks/rollout_memory.py [--horizons 500 2000 8000 32000] [--batch 1 1024]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import jax

from wormjax.experiments.config import ExperimentConfig
from wormjax.experiments.runner import build_task
from wormjax.legacy.memory import rollout_memory


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--horizons", type=int, nargs="+", default=[500, 2000, 8000, 32000])
    parser.add_argument("--batch", type=int, nargs="+", default=[1, 1024])
    parser.add_argument("--out", default=str(Path(__file__).with_name("results.jsonl")))
    args = parser.parse_args()
    task = build_task(ExperimentConfig())  # opt_1 and the authors' trace
    device = jax.devices()[0]
    name = f"{device.platform}:{getattr(device, 'device_kind', '')}"
    print(f"legacy rollout memory (opt_1), {name}, jax {jax.__version__}")
    print(
        f"{'batch':>6} {'horizon':>8} {'record':>7} {'temp B':>10} {'output B':>12} {'args B':>10}"
    )
    rows = []
    for batch in args.batch:
        for n in args.horizons:
            for record in (False, True):
                m = rollout_memory(task, n, batch, record)
                row = {"benchmark": "rollout_memory", "batch": batch, "horizon": n,
                       "record": record, **m, "device": name, "jax": jax.__version__}  # fmt: skip
                rows.append(row)
                print(
                    f"{batch:>6} {n:>8} {str(record):>7} {m['temp_bytes']:>10} "
                    f"{m['output_bytes']:>12} {m['argument_bytes']:>10}",
                    flush=True,
                )
    with open(args.out, "a", encoding="utf-8") as f:
        for r in rows:
            f.write(json.dumps(r) + "\n")


if __name__ == "__main__":
    main()
