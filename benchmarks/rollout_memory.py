"""Memory of a rollout against its horizon, with and without a recorded trajectory.

For each rollout (``legacy``: the legacy parking closed loop of opt_1; ``mjx_rover``: the MJX
rover's closed loop with the parking controller), horizon and batch, compiles the rollout and prints
XLA's memory accounting of the executable (``memory_analysis()``: working memory, output,
arguments; see :mod:`wormjax.experiments.memory`). Where the device reports memory statistics (a
GPU; on a CPU they are empty) it also runs the rollout once and prints the device's peak bytes in
use so far: the rows run in increasing size, so a flat peak over the horizons is flat memory.
Appends JSON lines to ``benchmarks/results.jsonl``.

Usage: python benchmarks/rollout_memory.py [--rollout legacy mjx_rover]
       [--horizons 500 2000 8000 32000] [--batch 1 1024] [--mjx-horizons 100 400 1600]
       [--mjx-batch 16]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import jax

from wormjax.experiments.config import ExperimentConfig
from wormjax.experiments.memory import mjx_rollout_memory, rollout_memory
from wormjax.experiments.runner import build_task


def _peak_bytes() -> int | None:
    stats = jax.devices()[0].memory_stats() or {}
    return stats.get("peak_bytes_in_use")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rollout", nargs="+", default=["legacy"], choices=("legacy", "mjx_rover"))
    parser.add_argument("--horizons", type=int, nargs="+", default=[500, 2000, 8000, 32000])
    parser.add_argument("--batch", type=int, nargs="+", default=[1, 1024])
    parser.add_argument("--mjx-horizons", type=int, nargs="+", default=[100, 400, 1600])
    parser.add_argument("--mjx-batch", type=int, nargs="+", default=[16])
    parser.add_argument("--out", default=str(Path(__file__).with_name("results.jsonl")))
    args = parser.parse_args()
    device = jax.devices()[0]
    name = f"{device.platform}:{getattr(device, 'device_kind', '')}"
    measure_peak = _peak_bytes() is not None
    print(f"rollout memory, {name}, jax {jax.__version__}")
    print(
        f"{'rollout':>9} {'batch':>6} {'horizon':>8} {'record':>7} {'temp B':>12} {'output B':>13}"
        f" {'args B':>11}" + (f" {'peak B':>13}" if measure_peak else "")
    )
    rows = []
    for rollout in args.rollout:
        if rollout == "legacy":
            task = build_task(ExperimentConfig())  # opt_1 and the authors' trace
            sizes, horizons = args.batch, args.horizons
            measure = lambda n, b, r: rollout_memory(task, n, b, r, run=measure_peak)  # noqa: E731
        else:
            sizes, horizons = args.mjx_batch, args.mjx_horizons
            measure = lambda n, b, r: mjx_rollout_memory(n, b, r, run=measure_peak)  # noqa: E731
        for batch in sizes:
            for record in (False, True):
                for n in horizons:
                    m = measure(n, batch, record)
                    if measure_peak:
                        m["peak_bytes_in_use"] = _peak_bytes()
                    row = {"benchmark": "rollout_memory", "rollout": rollout, "batch": batch,
                           "horizon": n, "record": record, **m, "device": name,
                           "jax": jax.__version__}  # fmt: skip
                    rows.append(row)
                    print(
                        f"{rollout:>9} {batch:>6} {n:>8} {str(record):>7} {m['temp_bytes']:>12} "
                        f"{m['output_bytes']:>13} {m['argument_bytes']:>11}"
                        + (f" {m['peak_bytes_in_use']:>13}" if measure_peak else ""),
                        flush=True,
                    )
    with open(args.out, "a", encoding="utf-8") as f:
        for r in rows:
            f.write(json.dumps(r) + "\n")


if __name__ == "__main__":
    main()
