"""Time to reach a target cost in the legacy parking experiment, over several seeds.

Runs the search of ``experiments/legacy_parking.toml`` (with ``--set`` overrides; its memetic+SNES
chain unless ``optimizer.name`` says otherwise) from random weights for each seed, through the experiment
runner (``run_experiment`` in a temporary run folder, stopping only at the time limit), and prints:
compile time, search time until the best cost first reaches the target (the first metrics row at or
below it, or "-" if none within the limit), the evaluations spent until then, and the best cost at
the limit. Appends JSON lines to ``benchmarks/results.jsonl``, one a seed, with the device, versions,
command and commit (``records.provenance``).

Evaluations to target: a metrics row is written after each round (memetic) or generation (evosax)
with the optimiser's evaluation count so far, so ``evals_to_target`` is the count after the round
whose best first reached the target (exact: what the optimiser had spent when it reported it) and
``evals_to_target_min`` the count before that round (the target was met by one of that round's
evaluations, so the first such evaluation lies between the two).

Usage: python benchmarks/legacy_parking.py [--config experiments/legacy_parking.toml]
       [--seeds 0 1 2 3 4] [--limit-s 60] [--target 0.0845]
       [--set optimizer.name=evosax.CMA_ES] [--set memetic.pop_size=2048 ...] [--host-devices 2 --set experiment.devices=2 [--gloo]]
"""

from __future__ import annotations

import argparse
import json
import socket
import sys
import tempfile
from pathlib import Path

import jax
import numpy as np

from wormjax.experiments.config import load_config
from wormjax.experiments.runner import make_run_dir, run_experiment
from wormjax.optim.sharding import one_cpu_device_per_core

sys.path.insert(0, str(Path(__file__).parent))
from records import append_record, provenance  # noqa: E402

CONFIG = Path(__file__).parent.parent / "experiments" / "legacy_parking.toml"
UNTIL_THE_LIMIT = [
    "memetic.max_rounds=1000000000",
    "memetic.patience=1000000000",
    "evosax.max_rounds=1000000000",
]
"""Defaults before the command line's ``--set`` for a one-stage search: it stops only at the time
limit. A ``+``-joined chain (the shipped ``memetic+evosax.SNES+...``) keeps its stages' budgets,
which define it (each SNES restart after its 250 generations); it stops at the limit or its end."""
QUIET = ["checkpoint.every_rounds=1000000000", "output.plots=false", "output.progress=false"]
"""After it: no checkpoint but the last, no figures, no progress bar."""


def _cumulative(rows: list[dict]) -> list[dict]:
    """The metrics rows with ``evaluations`` counted from the run's start: each stage of a
    ``+``-joined optimiser (``memetic+evosax.SNES+...``, the rows' ``stage``) counts its own from 0,
    so the earlier stages' totals are added to it."""
    out, done, last = [], 0, {}
    for r in rows:
        if last and r["stage"] != last["stage"]:
            done += last["evaluations"]
        last = r
        out.append({**r, "evaluations": done + r["evaluations"]})
    return out


def run_seed(
    overrides: list[str],
    seed: int,
    limit_s: float,
    target: float,
    folder: Path,
    config_path: Path = CONFIG,
) -> dict:
    """One seed's run: ``{compile_s, to_target_s, evals_to_target, evals_to_target_min (None:
    missed), best_at_limit, rounds, evaluations, evals_per_s}`` from its summary and metrics (the
    module docstring says what the evaluation counts are)."""
    stop = [f"experiment.seed={seed}", f"experiment.max_seconds={limit_s}"]
    stop.append("experiment.target_cost=-1")  # the target is looked for in the metrics
    chain = "+" in load_config(config_path, overrides).optimizer.name
    until = [] if chain else UNTIL_THE_LIMIT
    config = load_config(config_path, until + overrides + QUIET + stop)
    result = run_experiment(config, make_run_dir(config, folder / f"seed{seed}"))
    rows = _cumulative(
        [json.loads(line) for line in (result.run_dir / "metrics.jsonl").read_text().splitlines()]
    )
    s = result.summary
    hit = next((i for i, r in enumerate(rows) if r["best_cost"] <= target), None)
    return {
        "compile_s": s["compile_s"],
        "to_target_s": None if hit is None else rows[hit]["elapsed_s"],
        "evals_to_target": None if hit is None else rows[hit]["evaluations"],
        "evals_to_target_min": None
        if hit is None
        else (rows[hit - 1]["evaluations"] if hit else 0),
        "best_at_limit": s["best_cost"],
        "rounds": s["rounds"],
        "evaluations": s["evaluations"],
        "evals_per_s": s["evaluations"] / s["search_s"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default=str(CONFIG), help="experiment config (TOML)")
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
    env = provenance(("jax", "jaxlib", "numpy", "evosax"))
    print(f"legacy parking from random weights, {machine}, overrides {args.set}")
    print(
        f"{'seed':>4} {'compile s':>9} {'to target s':>11} {'evals to target':>15} "
        f"{'best@limit':>10} {'rounds':>6} {'evals/s':>8}"
    )
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for seed in args.seeds:
            found = run_seed(
                args.set, seed, args.limit_s, args.target, Path(folder), Path(args.config)
            )
            hit, rate = found["to_target_s"], found["evals_per_s"]
            row = {
                "bench": "legacy_parking",
                "seed": seed,
                **found,
                "limit_s": args.limit_s,
                "config": Path(args.config).name,
                "overrides": args.set,
                "machine": machine,
                **env,
                "label": args.label,
            }
            rows.append(row)
            evals = found["evals_to_target"]
            print(
                f"{seed:>4} {found['compile_s']:>9.2f} {('-' if hit is None else f'{hit:.2f}'):>11} "
                f"{('-' if evals is None else evals):>15} "
                f"{row['best_at_limit']:>10.4f} {row['rounds']:>6} {rate:>8.0f}",
                flush=True,
            )
            append_record(args.out, row)  # each seed as it ends: a killed run keeps its lines
    # a missed seed counts as beyond the limit: the median is a number while fewer than half miss
    inf = float("inf")
    times = [inf if r["to_target_s"] is None else r["to_target_s"] for r in rows]
    evals = [inf if r["evals_to_target"] is None else r["evals_to_target"] for r in rows]
    hits = sum(t < inf for t in times)
    median_s, median_evals = float(np.median(times)), float(np.median(evals))
    print(
        f"reached the target in {hits}/{len(rows)} seeds; median time to target "
        f"{median_s:.2f} s, median evaluations to target {median_evals:.0f} (a miss counts as inf)"
    )


if __name__ == "__main__":
    main()
