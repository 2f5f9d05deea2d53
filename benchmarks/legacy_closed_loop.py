"""Particle-steps per second of the legacy parking closed loop: LTC network + kinematic rover + cost.

One particle-step is one 10 ms tick of one particle of the authors' ``opt_1.bnn`` in the authors'
closed loop (:func:`wormjax.tasks.legacy_parking.park_rollout`: the network step, the sensor and motor maps, the
delayed command queues, the kinematic rover and the Eq. 2 cost), 2,200 ticks an evaluation, every
particle with its own weights on the trailing axis, as the memetic search evaluates a population.

Variants, each measured in the same run:

* ``sigmoid``: ``per_synapse`` (the default solver) or ``per_neuron`` (one sigmoid per presynaptic
  neuron; the same numbers here, since the authors' mu and sigma are network-wide);
* ``chunk``: 0 evaluates the whole batch as one array; C > 0 evaluates it C particles at a time
  (``lax.map`` over chunks), so the working set stays in cache on a CPU
  (:func:`wormjax.optim.sharding.split_population`);
* ``devices``: the batch split over this many devices (on a CPU, one host device per core,
  :func:`wormjax.optim.sharding.one_cpu_device_per_core`: XLA runs each device's part on its own
  thread).

Usage: python benchmarks/legacy_closed_loop.py [--batch 256 1024 4096] [--chunk 0 256]
       [--sigmoid per_synapse per_neuron] [--devices 1 2] [--json]

The authors' C++ on the 2-core dev machine (the speed issue's own measurement, not repeated here):
about 1 ms for one 2,200-step evaluation of opt_1 on one thread (1.9-2.3M particle-steps/s a core)
and about 4.6M particle-steps/s inside their 2-thread optimiser.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import jax
import jax.numpy as jnp
from jax.sharding import NamedSharding, PartitionSpec
from timing import best_of

from wormjax.circuit import compile_circuit
from wormjax.data import authors_file, robot_trace_path
from wormjax.dynamics import Solver
from wormjax.io import read_bnn
from wormjax.optim.sharding import (
    PARTICLES,
    one_cpu_device_per_core,
    population_mesh,
    split_population,
)
from wormjax.tasks.legacy_parking import bind_park, park_rollout, park_schedule, read_trace


def rollout_fn(structure, params, schedule, solver: Solver, chunk: int, devices: int):
    """Jitted ``w (synapses, batch) -> costs (batch,)``, and the input sharding (or None)."""

    def costs(w):
        q = type(params)(**{**params.__dict__, "w": w})
        return park_rollout(structure, q, schedule, solver=solver)[0]

    mesh = population_mesh(devices) if devices > 1 else None
    fn = jax.jit(split_population(costs, mesh, chunk))
    if mesh is None:
        return fn, None
    return fn, NamedSharding(mesh, PartitionSpec(None, PARTICLES))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, nargs="+", default=[256, 1024, 4096])
    parser.add_argument("--chunk", type=int, nargs="+", default=[0, 256])
    parser.add_argument(
        "--sigmoid",
        nargs="+",
        default=["per_synapse", "per_neuron"],
        choices=("per_synapse", "per_neuron"),
    )
    parser.add_argument("--devices", type=int, nargs="+", default=None,
                        help="device counts to compare (default: 1 and all)")  # fmt: skip
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--out", default=str(Path(__file__).with_name("results.jsonl")))
    args = parser.parse_args()
    one_cpu_device_per_core()

    structure, params = compile_circuit(bind_park(read_bnn(authors_file("opt_1.bnn"))))
    schedule = park_schedule(read_trace(robot_trace_path()))
    ticks = schedule.n_steps
    dev = jax.devices()[0]
    device = f"{dev.platform}:{getattr(dev, 'device_kind', '')} ({os.cpu_count()} cores)"
    device_counts = args.devices or sorted({1, jax.device_count()})
    if not args.json:
        print(f"legacy closed loop, opt_1, {ticks} ticks an evaluation; {device}, "
              f"{jax.device_count()} device(s), jax {jax.__version__}")  # fmt: skip
        print(f"{'batch':>6} {'sigmoid':>12} {'chunk':>6} {'devices':>7} {'particle-steps/s':>17}")
    records = []
    for batch in args.batch:
        w = params.w[:, None] * jax.random.uniform(
            jax.random.key(batch), (params.w.shape[0], batch), minval=0.9, maxval=1.1
        )
        reference = None
        for sigmoid in args.sigmoid:
            for chunk in args.chunk:
                for devices in device_counts:
                    if chunk and (chunk >= batch or batch % (chunk * devices)):
                        continue
                    fn, sharding = rollout_fn(
                        structure, params, schedule, Solver(sigmoid=sigmoid), chunk, devices
                    )
                    x = w if sharding is None else jax.device_put(w, sharding)
                    run = lambda f=fn, a=x: jax.block_until_ready(f(a))  # noqa: E731
                    cost, _, best = best_of(run, args.repeats)
                    if reference is None:
                        reference = cost
                    elif not bool(jnp.all(cost == reference)):  # every variant: the same numbers
                        raise RuntimeError(f"batch {batch}: {sigmoid}/{chunk}/{devices} differs")
                    rate = batch * ticks / best
                    records.append(
                        {"benchmark": "legacy_closed_loop", "network": "opt_1", "batch": batch,
                         "sigmoid": sigmoid, "chunk": chunk, "devices": devices, "ticks": ticks,
                         "seconds": best, "particle_steps_per_s": rate, "device": device,
                         "jax": jax.__version__}
                    )  # fmt: skip
                    if not args.json:
                        print(f"{batch:>6} {sigmoid:>12} {chunk:>6} {devices:>7} {rate:>17.4g}",
                              flush=True)  # fmt: skip
    with open(args.out, "a", encoding="utf-8") as f:
        for r in records:
            f.write(json.dumps(r) + "\n")
    if args.json:
        for r in records:
            print(json.dumps(r))


if __name__ == "__main__":
    main()
